#!/usr/bin/python3
"""Figures, tables and verdicts of a sweep, from its run folders only.

    /usr/bin/python3 scripts/report.py results/paper10 [--out DIR] [--window 20]
                                       [--paper CLAIMS] [--numbers NUMBERS]
                                       [--jobs N] [--no-cache] [--from-aggregates]

Writes to <sweep>/report/ (or --out):
  curves_<env>.png/.pdf    learning curves in the style of the paper's Figures 2-4: return vs
                           episode, mean over seeds, shaded 95% bootstrap CI, trailing moving
                           average over --window episodes, one line per model
  evals_<env>.png/.pdf     greedy evaluation (epsilon = 0) at fixed env steps (runs with
                           evaluation.every_steps, the v2 study): IQM over seeds per model with
                           a 95% bootstrap band
  solves_<env>.png/.pdf    sample efficiency (the same runs): fraction of runs whose greedy
                           evaluation has reached the solve threshold by each point, Wilson 95%
                           band
  profile_<env>.png/.pdf   performance profiles: fraction of runs whose primary score > tau
  table_<env>.md/.tex      per model: the paper's statistic (last-100 mean +- std), IQMs with
                           95% CIs, greedy final, solves, P(model > mlp), wall time
  metrics_<env>.md/.tex    per model: every metric of scripts/metrics.py, mean +- std
  pairwise_<env>[_<metric>].md/.tex  P(row > column) [95% CI] for every pair (primary metric;
                           _last100, _best100: the secondaries)
  verdicts_<family>.md/.tex     each claim of a pre-declared family under the primary metric:
                           P(X > Y), exact p, Holm, TOST, the verdict, robust or not
  sensitivity_<family>.md/.tex  each claim's verdict under every metric, side by side
  power.md/.tex            the P(X > Y) detectable with 80% power at n = 3, 10, 30 seeds
  table1.md/.tex           hyperparameters actually used (from the resolved configs)
  table1_models.md/.tex    Table 1 per model (learning rate, epsilon decay, basis, ...) when
                           models differ or the claims file names a `protocol:`
  grid_<env>.md/.tex       tuning sweeps (<env>/<model>/<point>/seed<k>): per model and grid
                           point the primary metric's mean, the point select_tuned.py picks in
                           bold; every grid point is a cell of its own (model@point), figures are
                           per (env, model) with one line per point (curves_<env>_<model>, ...)
  table2.md/.tex           parameter counts, ours beside the paper's
  metric_agreement.md/.tex  (claims files with a `protocol:`, the v2 study) per claim: how many
                           metrics of its family's measure give its verdict's word, and the others'
  spread_secondary.md/.tex  (the same) SECONDARY, not pre-registered, no verdict: each model vs
                           the mlp on the primary metric, Brown-Forsythe p, runs at the env's
                           bound (SCORE_BOUNDS: MountainCar's floor -200, ...) and Fisher's p
  paper_comparison.md      the paper's numbers beside ours, the verdict rule and the verdicts
  report.md                all of the above on one page;  stats.json  the numbers, as data
The claims file (--paper; by default the sweep's entry in experiments/claims.yaml, so
experiments/protocol_v2.yaml for the v2 study) gives families of
claims with a measure (scripts/metrics.py MEASURES: performance, efficiency, area) and kinds
(better, no_difference, less_std, matches_or_beats), the TOST margin (`margin:`, top level or
per family; default [0.36, 0.64]); the family `out_of_sample` (or `out_of_sample: true`) and
its environments are reported apart, "not used to form hypotheses"; the family `shaping` (or
`reward_shaping: potential`) is judged on potential-shaped runs only, every other family never
on them. The paper's own numbers (final scores, Table 2) come from --numbers
(experiments/paper_results.yaml), whichever claims file is judged.
Runs that are missing, unfinished, diverged, whose files disagree with their summary.json or
with their folder's place in the sweep (excluded), or whose config.yaml or summary.json cannot
be read (unreadable) are listed by name with the reason, never silently dropped or moved to
another cell (scripts/chdqn_results.py `check_files` decides, in one place); tables and
intervals use the completed, consistent runs and say how many (every n is the number of values
behind the numbers beside it); the claims' tests also count each diverged run, as its model's
worst score (docs/protocol.md, Amendments).

The report folder is written whole or not at all: built in a sibling temporary folder
(.<name>.tmp-<host>-<pid>) that replaces it only once complete. Exit codes: 0 written; 2 an input of
the whole report cannot be read (plan.tsv, the claims or numbers file: one line naming the file
and line), nothing written; 1 a report file cannot be written (a full disk: one line naming the
file and the OS error), the previous report left as it was.

At scale (docs/performance.md, "Report at scale"): the run folders are read once, in parallel
(--jobs, default: the cores from 500 runs on), into per-run records and per-cell curve bands that are cached in
each cell's .cell_cache.json and reused while the cell's files are byte-identical
(scripts/cells.py); the bootstrap intervals and the power table are cached in
<sweep>/.stats_cache.json under a hash of their inputs and computed in parallel on a miss
(stats.memoised); --no-cache does neither. --from-aggregates reads the compact per-cell CSVs
of scripts/aggregate.py instead of the run folders (same tables, verdicts and figures).

This file is the report's outline (`_make_report`: read, compute, draw, then each section in
its order). The parts: report_figures.py (the figures), report_tables.py (the tables, .md and
.tex, and the per-cell numbers behind them), report_claims.py (the claims judged, their
tables, power, agreement and the secondary spread tests), report_text.py (what they write
alike: number formats, the model order, the p-value notes), report_build.py (the folder
written whole or not at all) and report_cache.py (the figure cache).
"""


import argparse
import json
import math
import os
import resource
import sys
import time
from multiprocessing import get_context

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cells  # noqa: E402
import chdqn_results as cr  # noqa: E402
import formats  # noqa: E402
import metrics as mt  # noqa: E402
import report_claims as claims_  # noqa: E402
import report_figures as figures  # noqa: E402
import report_tables as tables  # noqa: E402
import stats  # noqa: E402
from report_build import Build, WriteError, writing  # noqa: E402
from report_text import PAIRWISE_METRICS, PRIMARY, has_points, left_out  # noqa: E402

EXPERIMENTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "experiments")
PAPER_NUMBERS = os.path.join(EXPERIMENTS, "paper_results.yaml")
CLAIMS_INDEX = os.path.join(EXPERIMENTS, "claims.yaml")


# -------------------------------------------------------------------------------- the report
def make_report(root, out_dir=None, window=20, paper_path=None, power_sims=20_000, jobs=None,
                cache=True, from_aggregates=False, timings=None, numbers_path=PAPER_NUMBERS):
    """Writes the report of the sweep `root` to out_dir (default <root>/report), whole or not at
    all (`Build`: WriteError, the previous report left as it was); returns out_dir.
    paper_path: the claims file (families of claims, margin); numbers_path: the
    paper's numbers shown beside ours (paper_numbers); jobs: processes for reading run folders
    and for the statistics' cache misses (None: cells.default_jobs);
    cache: use and update <cell>/.cell_cache.json and <root>/.stats_cache.json;
    from_aggregates: read <root>/aggregate/ (scripts/aggregate.py) instead of the run folders;
    timings: a Timings to mark the phases in."""
    out_dir = out_dir or os.path.join(root, "report")
    build = Build(out_dir)
    try:
        _make_report(root, build.tmp, window, paper_path, power_sims, jobs, cache,
                     from_aggregates, timings, numbers_path)
        build.commit()
    except BaseException:
        build.abandon()
        raise
    return out_dir


def _make_report(root, out_dir, window, paper_path, power_sims, jobs, cache, from_aggregates,
                 timings, numbers_path):
    """make_report's work, every file written to the folder out_dir (which exists)."""
    timings = timings or Timings()
    sweep = load_input(root, window, jobs, cache, from_aggregates)
    runs = sweep.records
    if not runs:
        raise SystemExit(f"report.py: no run folders under {root}")
    excluded = [r for r in runs if left_out(r) == "excluded"]
    unreadable = [r for r in runs if left_out(r) == "unreadable"]
    for r in excluded + unreadable:
        print(f"report.py: {left_out(r).upper()} {r.path}: {r.excluded}", file=sys.stderr)
    groups = sweep.groups()
    paper = cr.read_input_yaml(paper_path) if paper_path and os.path.exists(paper_path) else {}
    # A tuning sweep (every env a grid: <env>/<model>/<point>/) chooses, it does not test: its
    # report judges no claim and compares nothing with the paper's scores.
    tuning = bool(groups) and all(has_points(groups[e]) for e in groups)
    claims = {} if tuning else paper   # what the statistics judge and compare with
    numbers = paper_numbers(paper, numbers_path)
    families = claims.get("families") or {}
    margin = claims_.margin_of(paper)
    scores = tables.sweep_scores(groups)
    timings.mark("read")

    if sweep.source == "run folders":
        print(f"report.py: {len(runs)} runs; {sweep.read + sweep.cached} run directories, "
              f"{sweep.read} read, {sweep.cached} from their {cells.CACHE}")
    memo = os.path.join(root, ".stats_cache.json") if cache else None
    if memo:
        stats.load_memo(memo)
    st, pairs, judged, power_data, eval_bands = all_statistics(
        groups, scores, families, claims, power_sims, margin,
        cells.default_jobs(len(runs)) if jobs is None else jobs)
    extra = {}
    if claims.get("protocol"):   # the v2 study: agreement of the metrics, secondary spread tests
        extra = {"metric_agreement": claims_.metric_agreement(judged),
                 "secondary_spread": claims_.spread_stats(groups, scores)}
    timings.mark("statistics")

    parts = runs_section(root, runs, excluded, unreadable)
    drawn = {env: figures.env_figures(env, groups[env], sweep.bands, scores[env], eval_bands,
                                      window, out_dir)
             for env in cr.env_order(groups)}
    timings.mark("figures")
    parts += env_sections(groups, judged, st, scores, pairs, drawn, out_dir)
    parts += ["## Metrics", "",
              tables.metric_definitions([s["n"] for e in st.values() for s in e.values()],
                                        {fam.get("measure", "performance")
                                         for fam in families.values()} or None), ""]
    parts += hyperparameters_section(groups, paper, out_dir)
    parts += ["## Parameters", "", tables.table2(groups, numbers, out_dir), ""]
    if tuning:
        parts += ["## Claims", "", "None judged: this is a tuning sweep, which chooses each "
                  "model's hyperparameters (the grid tables above) and tests nothing; the claims "
                  "are judged on the evaluation sweep (docs/protocol.md).", ""]
    elif paper:
        comparison = paper_comparison(groups, st, numbers, judged, power_data, power_sims,
                                      margin, extra, out_dir)
        parts += ["#" + comparison]   # its title one level down
    with writing(os.path.join(out_dir, "report.md")) as f:
        f.write("\n".join(parts) + "\n")
    with writing(os.path.join(out_dir, "stats.json")) as f:
        json.dump(clean({"cells": st, "pairwise": pairs, "families": judged, "power": power_data,
                         "excluded": {r.rel: r.excluded for r in excluded},
                         **({"unreadable": {r.rel: r.excluded for r in unreadable}}
                            if unreadable else {}),
                         "rule": claims_.used_rule(judged, margin), **extra}),
                  f, indent=1, sort_keys=True)
    if memo and not stats.save_memo(memo):
        print(f"report.py: cannot write {memo} (statistics not cached)", file=sys.stderr)
    timings.mark("tables")
    return out_dir


def runs_section(root, runs, excluded, unreadable):
    """The title, what the runs are (used, diverged, excluded, unreadable, missing or
    unfinished) and the runs left out for their files, by name."""
    n_used = sum(r.usable for r in runs)
    parts = [f"# Report: {os.path.basename(os.path.normpath(root))}", "",
             f"Runs: {len(runs)} planned or found; {n_used} completed and used, "
             f"{sum(r.status == formats.DIVERGED and not r.excluded for r in runs)} diverged, "
             f"{len(excluded)} excluded (files disagree with summary.json), "
             + (f"{len(unreadable)} unreadable (a config.yaml or summary.json that cannot be "
                f"read), " if unreadable else "")
             + f"{sum(r.status not in cr.DONE and not r.excluded for r in runs)} "
             f"missing or unfinished. Primary metric: {mt.METRICS[PRIMARY].title} "
             f"({mt.METRICS[PRIMARY].definition}).", ""]
    if excluded:
        parts += ["## Excluded runs", "",
                  "chdqn says these finished, but their files disagree with their summary.json; "
                  "they are in no statistic, figure or table:", ""]
        parts += [f"- `{r.rel}`: {r.excluded}" for r in excluded] + [""]
    if unreadable:
        parts += ["## Unreadable runs", "",
                  "These run folders have a config.yaml or summary.json that cannot be read as "
                  "chdqn writes it; they are in no statistic, figure or table:", ""]
        parts += [f"- `{r.rel}`: {r.excluded}" for r in unreadable] + [""]
    return parts


def env_sections(groups, judged, st, scores, pairs, drawn, out_dir):
    """One section per env, the out-of-sample ones (whose claims are all in out-of-sample
    families) last under a heading of their own: figures, the score and metric tables, the
    pairwise table (a tuning sweep: the grid table, no pairwise comparisons)."""
    held_out = {c["env"] for fam in judged.values() if fam.get("out_of_sample")
                for c in fam["claims"].values()}
    held_out -= {c["env"] for fam in judged.values() if not fam.get("out_of_sample")
                 for c in fam["claims"].values()}
    envs = [e for e in cr.env_order(groups) if e not in held_out]
    envs += [e for e in cr.env_order(groups) if e in held_out]
    parts = []
    for i, env in enumerate(envs):
        models = groups[env]
        if env in held_out and (i == 0 or envs[i - 1] not in held_out):
            parts += ["## Out-of-sample environments (not used to form hypotheses)", "",
                      "Nothing about the models compared here was learnt on these environments "
                      "before this study (docs/protocol.md); their claims are judged apart, in "
                      "the out-of-sample family.", ""]
        title = cr.env_title(env) + (" (out of sample: not used to form hypotheses)"
                                     if env in held_out else "")
        if has_points(models):
            parts += [f"## {title}", ""]
            for tag, evals, solves in drawn[env]:
                parts += [f"![curves](curves_{tag}.png)", ""]
                if evals:
                    parts += [f"![greedy evaluation](evals_{tag}.png)", ""]
                if solves:
                    parts += [f"![sample efficiency](solves_{tag}.png)", ""]
            parts += [tables.grid_table(env, models, out_dir), "",
                      tables.env_table(env, models, st[env], out_dir), "",
                      tables.metrics_table(env, models, st[env], out_dir), "",
                      "Pairwise comparisons between grid points are not made (a tuning sweep "
                      "chooses, it does not test).", ""]
            parts += [f"![profile](profile_{tag}.png)" for tag, _, _ in drawn[env]] + [""]
            continue
        pair_mds = {metric: tables.pairwise_table(env, models, scores[env], metric,
                                                  pairs[env][metric], out_dir)
                    for metric in PAIRWISE_METRICS}
        evals_md = ([f"![greedy evaluation](evals_{env}.png)", ""]
                    if any(evals for _, evals, _ in drawn[env]) else [])
        evals_md += ([f"![sample efficiency](solves_{env}.png)", ""]
                     if any(solves for _, _, solves in drawn[env]) else [])
        parts += [f"## {title}", "", f"![curves](curves_{env}.png)", ""] + evals_md + [
                  tables.env_table(env, models, st[env], out_dir), "",
                  tables.metrics_table(env, models, st[env], out_dir), "", pair_mds[PRIMARY], "",
                  "Pairwise under the secondary metrics: "
                  + ", ".join(f"[{m}](pairwise_{env}_{m}.md)" for m in PAIRWISE_METRICS[1:]), "",
                  f"![profile](profile_{env}.png)", ""]
    return parts


def hyperparameters_section(groups, paper, out_dir):
    """Table 1 per env; per model too when models differ, the claims file names a `protocol:`
    or the sweep is a tuning grid."""
    table1_md = tables.table1(groups, out_dir)
    parts = ["## Hyperparameters", "", table1_md, ""]
    if " / " in table1_md or paper.get("protocol") or any(has_points(m) for m in groups.values()):
        parts += [tables.table1_models(groups, out_dir), ""]
    return parts


def paper_comparison(groups, st, numbers, judged, power_data, power_sims, margin, extra, out_dir):
    """paper_comparison.md (returned, and written): the paper's final scores beside ours, the
    verdicts, the power table, and (the v2 study) the metrics' agreement and the secondary
    spread tests."""
    scores_md = tables.paper_scores(groups, st, numbers, out_dir)
    verdict_md = claims_.verdict_section(judged, out_dir, margin)
    power_md = claims_.power_table({f: j["family_size"] for f, j in judged.items()}, power_data,
                                   out_dir, power_sims, margin)
    comparison = ["# The paper's numbers beside ours", "", scores_md, "", verdict_md,
                  "## Power", "", power_md, ""]
    if extra:   # the v2 study: reported beside the protocol's verdicts
        comparison += ["## How many metrics agree with each verdict", "",
                       claims_.agreement_table(extra["metric_agreement"], out_dir), "",
                       "## Secondary (not pre-registered): spread and floors", "",
                       claims_.spread_table(extra["secondary_spread"], judged, out_dir), ""]
    comparison = "\n".join(comparison)
    with writing(os.path.join(out_dir, "paper_comparison.md")) as f:
        f.write(comparison)
    return comparison


# -------------------------------------------------------------------------------- the numbers
def statistics(groups, scores, families, paper, power_sims, margin=stats.MARGIN):
    """Every number of the report: per-cell stats, pairwise tables (not between the grid
    points of a tuning sweep), judged families, power, greedy-evaluation bands."""
    st = {env: tables.env_stats(groups[env], scores[env]) for env in cr.env_order(groups)}
    pairs = {env: ({} if has_points(groups[env]) else
                   {metric: tables.pairwise_stats(groups[env], scores[env], metric)
                    for metric in PAIRWISE_METRICS}) for env in cr.env_order(groups)}
    judged = claims_.judge_families(families, scores, margin, claims_.shaping_of(groups),
                                    claims_.diverged_of(groups))
    power = (claims_.power_rows({f: j["family_size"] for f, j in judged.items()}, power_sims,
                                margin)
             if paper else [])
    evals = {(env, m): figures.eval_band(runs) for env in cr.env_order(groups)
             for m, runs in groups[env].items()}
    return st, pairs, judged, power, evals


def all_statistics(groups, scores, families, paper, power_sims, margin, jobs):
    """`statistics`, the bootstraps and the power table not in the cache computed by `jobs`
    processes: in parallel, a first pass records the ones that are not cached, then a second
    pass finds every one of them (with nothing to compute, the first pass was the real one).
    Alone, one pass."""
    if jobs <= 1:
        return statistics(groups, scores, families, paper, power_sims, margin)
    pool = get_context("fork").Pool(jobs)
    try:
        with stats.deferred(pool) as first:
            result = statistics(groups, scores, families, paper, power_sims, margin)
    finally:
        pool.close()
        pool.join()
    if first.misses:
        result = statistics(groups, scores, families, paper, power_sims, margin)
    return result


def clean(o):
    """JSON-ready: NaN/inf -> null, numpy scalars -> Python, keys -> str."""
    if isinstance(o, (float, np.floating)):
        return float(o) if math.isfinite(o) else None
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, dict):
        return {str(k): clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple, np.ndarray)):
        return [clean(v) for v in o]
    return o


# ---------------------------------------------------------------------------------- the inputs
def load_input(root, window, jobs, cache, from_aggregates):
    if from_aggregates:
        import aggregate
        return aggregate.read(root, window)
    return cells.load(root, window, jobs, cache,
                      warn=lambda msg: print(f"report.py: {msg}", file=sys.stderr))


def paper_numbers(claims, numbers_path):
    """What the paper reports (its final scores per env, its Table 2 parameter counts), set
    beside ours: the numbers file's (experiments/paper_results.yaml), overlaid by any the claims
    file gives itself. A claims file such as experiments/protocol_v2.yaml holds claims only."""
    numbers = (cr.read_input_yaml(numbers_path) if numbers_path and os.path.exists(numbers_path)
               else {})
    merged = {k: v for k, v in numbers.items() if k != "families"}
    merged.update({k: v for k, v in claims.items() if k != "families"})
    return merged


def claims_file_for(root, index=CLAIMS_INDEX):
    """The claims file that judges the sweep in `root`: experiments/claims.yaml's entry for the
    sweep's name (root's folder name), else its default."""
    table = cr.read_input_yaml(index)
    name = os.path.basename(os.path.normpath(root))
    chosen = (table.get("sweeps") or {}).get(name) or table["default"]
    return os.path.normpath(os.path.join(os.path.dirname(index), chosen))


# ---------------------------------------------------------------------------------------- main
class Timings:
    """Wall and CPU seconds (this process and its finished workers) per phase of a report."""

    def __init__(self):
        self.phases = []
        self._last = self._now()

    @staticmethod
    def _now():
        me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        return time.perf_counter(), me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime

    def mark(self, phase):
        now = self._now()
        self.phases.append((phase, now[0] - self._last[0], now[1] - self._last[1]))
        self._last = now

    def text(self):
        return "; ".join(f"{p} {w:.1f} s ({c:.1f} s CPU)" for p, w, c in self.phases)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("root", help="sweep folder, e.g. results/paper10")
    ap.add_argument("--out", help="output folder (default: <root>/report)")
    ap.add_argument("--window", type=int, default=20, help="moving-average window (episodes)")
    ap.add_argument("--paper", default=None,
                    help="the claims file (default: the sweep's entry in experiments/claims.yaml:"
                         " experiments/protocol_v2.yaml for the v2 sweeps, else "
                         "experiments/paper_results.yaml)")
    ap.add_argument("--numbers", default=PAPER_NUMBERS,
                    help="the paper's numbers set beside ours (default: "
                         "experiments/paper_results.yaml)")
    ap.add_argument("--jobs", type=int, default=None,
                    help=f"processes (default: the cores, at most 8, from {cells.PARALLEL_MIN_RUNS} "
                         f"runs on; 1 below)")
    ap.add_argument("--no-cache", action="store_true",
                    help="neither read nor write .cell_cache.json / .stats_cache.json")
    ap.add_argument("--from-aggregates", action="store_true",
                    help="read <root>/aggregate/ (scripts/aggregate.py), not the run folders")
    ap.add_argument("--timings", action="store_true", help="print where the time went")
    a = ap.parse_args()
    timings = Timings()
    try:
        out = make_report(a.root, a.out, a.window, a.paper or claims_file_for(a.root),
                          numbers_path=a.numbers,
                          jobs=None if a.jobs is None else max(1, a.jobs), cache=not a.no_cache,
                          from_aggregates=a.from_aggregates, timings=timings)
    except cr.InputError as e:   # plan.tsv, a claims or numbers file: the report as a whole
        print(f"report.py: {e}", file=sys.stderr)
        sys.exit(2)
    except WriteError as e:      # after the first write, as chdqn: 1 (the old report intact)
        print(f"report.py: {e}", file=sys.stderr)
        sys.exit(1)
    if a.timings:
        print(f"report.py: {timings.text()}")
    print(f"report: {os.path.join(out, 'report.md')}")


if __name__ == "__main__":
    main()
