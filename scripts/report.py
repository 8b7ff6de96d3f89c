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
"""

import argparse
import contextlib
import ctypes
import errno
import hashlib
import importlib.metadata
import itertools
import json
import math
import os
import re
import resource
import shutil
import socket
import sys
import time
from multiprocessing import get_context

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cells  # noqa: E402
import chdqn_results as cr  # noqa: E402
import formats  # noqa: E402
import metrics as mt  # noqa: E402
import stats  # noqa: E402

BASELINE = "mlp"
PRIMARY = mt.MEASURES["performance"]["primary"]
PAIRWISE_METRICS = [PRIMARY] + mt.MEASURES["performance"]["secondary"]
EXPERIMENTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "experiments")
PAPER_NUMBERS = os.path.join(EXPERIMENTS, "paper_results.yaml")
CLAIMS_INDEX = os.path.join(EXPERIMENTS, "claims.yaml")
CI_METRICS = PAIRWISE_METRICS


def fmt(x, digits=1):
    if x is not None and x == math.inf:
        return "never"
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}f}"


def fmt_ci(ci, digits=1):
    lo, hi = ci
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "-"
    return f"[{lo:.{digits}f}, {hi:.{digits}f}]"


def fmt_p(p):
    if p is None or not math.isfinite(p):
        return "-"
    return f"{p:.2g}" if p < 0.001 else f"{p:.3f}"


def _point_key(point):
    """A grid point's sort key: its values as numbers where they are, in key order."""
    out = []
    for item in point.split(",") if point else []:
        key, _, value = item.partition("=")
        try:
            out.append((key, float(value), ""))
        except ValueError:
            out.append((key, math.inf, value))
    return tuple(out)


def model_order(models):
    """The baseline first, then MLP variants, Ch-DQN by degree, the others; the grid points of a
    model (model@point) after one another, by their values."""
    def key(label):
        m, point = cr.split_label(label)
        if m == BASELINE:
            return (0, 0, m, _point_key(point))
        digits = "".join(ch for ch in m if ch.isdigit())
        return (1 if m.startswith("mlp") else 2 if m.startswith("cheb") else 3,
                int(digits) if digits else 0, m, _point_key(point))
    return sorted(models, key=key)


def has_points(models):
    """Whether these cells are grid points of a tuning sweep (model@point labels)."""
    return any(cr.split_label(m)[1] for m in models)


def figure_sets(env, models):
    """[(file tag, title suffix, {line label: cell label})]: one figure per env, or in a
    tuning sweep one per (env, model) with a line per grid point (96 lines would be no figure)."""
    if not has_points(models):
        return [(env, "", {m: m for m in model_order(models)})]
    out = {}
    for label in model_order(models):
        m, point = cr.split_label(label)
        out.setdefault(m, {})[point or "(no point)"] = label
    return [(f"{env}_{m}", f", {m} by grid point", lines) for m, lines in out.items()]


def count_label(counts):
    """'10' or '8-10': how many seeds / runs stand behind a figure or table."""
    counts = sorted(set(counts))
    if not counts:
        return "0"
    return str(counts[0]) if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"


def usable(runs):
    return [r for r in runs if r.usable]


def left_out(record):
    """How the report names a run left out for its files: "unreadable" (its config.yaml or
    summary.json cannot be read) or "excluded" (its files disagree); "" for any other run."""
    if not record.excluded:
        return ""
    return "unreadable" if record.status == cr.UNREADABLE else "excluded"


def p_name(sizes):
    """The p-value column's name for comparisons of these (n, m) sample sizes (stats.p_value:
    exact up to stats.EXACT_MAX runs per side, the normal approximation beyond)."""
    methods = {stats.p_method(n, m) for n, m in sizes}
    if methods <= {"exact"}:
        return "exact p"
    return "p (normal approx.)" if methods == {"normal approximation"} else "p (exact / normal approx.)"


P_RULE = (f"p: exact (permutation) up to {stats.EXACT_MAX} runs per model; beyond, the normal "
          "approximation of the Mann-Whitney U with tie and continuity corrections "
          "(scipy.stats.mannwhitneyu, method='asymptotic'), within 0.005 of the exact p at "
          f"{stats.EXACT_MAX} runs per model (scripts/tests/test_stats.py).")


def p_note(sizes):
    """P_RULE when any of these comparisons is not exact, else nothing."""
    return "" if p_name(sizes) == "exact p" else P_RULE


def iqm_note(counts):
    """What the IQM cuts at the run counts of this table."""
    parts = [f"n = {n}: {stats.iqm_trimmed(n)} per side" for n in sorted(set(counts)) if n]
    return ("IQM = scipy.stats.trim_mean(x, 0.25), which cuts int(n/4) runs from each end"
            + (" (" + "; ".join(parts) + ")" if parts else ""))


def seed_ranges(seeds):
    """'0-3, 7, 9-10' for the seeds [0, 1, 2, 3, 7, 9, 10] (any order, ints)."""
    out = []
    for _, run in itertools.groupby(enumerate(sorted(seeds)), key=lambda t: t[1] - t[0]):
        run = [s for _, s in run]
        out.append(str(run[0]) if len(run) == 1 else f"{run[0]}-{run[-1]}")
    return ", ".join(out)


# --------------------------------------------------------------------------------- statistics
def sweep_scores(groups):
    """{env: {model: {metric: np.array over usable runs}}} from groups of cells.Record."""
    return {env: {model: {m: np.array([r.values[m] for r in usable(runs)], dtype=float)
                          for m in mt.METRICS}
                  for model, runs in models.items()}
            for env, models in groups.items()}


def cell_stats(runs, scores, base):
    done = usable(runs)
    out = {
        "n": len(done),
        "n_planned": len(runs),
        "not_counted": {r.seed: (f"{left_out(r)}: {r.excluded}" if r.excluded else r.status)
                        for r in runs if not r.usable},
        "wall_s": float(np.mean([r.summary.get("wall_s", math.nan) for r in done])) if done else math.nan,
        "parameters": next((int(r.summary["parameters"]) for r in done
                            if r.summary.get("parameters")), None),
        "metrics": {},
    }
    for name, metric in mt.METRICS.items():
        v = scores[name]
        v = v[~np.isnan(v)]
        with np.errstate(invalid="ignore"):   # "never" (inf) episode counts: std is NaN
            cell = {"values": v.tolist(),
                    "mean": float(np.mean(v)) if v.size else math.nan,
                    "std": float(np.std(v, ddof=1)) if v.size > 1 else math.nan,
                    "iqm": stats.iqm(v) if v.size else math.nan}
        if name in CI_METRICS:
            cell["iqm_ci"] = stats.iqm_ci(v)
        if metric.solved is not None:
            solved = scores[name][[r.solved[name] for r in done]] if done else v
            cell["solved"] = int(solved.size)
            cell["median"] = float(np.median(v)) if v.size else math.nan
            cell["solved_mean"] = float(np.mean(solved)) if solved.size else math.nan
        out["metrics"][name] = cell
    if base is not None:
        x, y = scores[PRIMARY], base[PRIMARY]
        x, y = x[np.isfinite(x)], y[np.isfinite(y)]
        if x.size and y.size:
            out["vs_baseline"] = {"metric": PRIMARY, "p_x_gt_y": stats.prob_improvement(x, y),
                                  "ci": stats.prob_improvement_ci(x, y), "p": stats.p_value(x, y)}
    return out


def env_stats(models, scores):
    base = scores.get(BASELINE)
    return {m: cell_stats(runs, scores[m], None if m == BASELINE else base)
            for m, runs in models.items()}


# ------------------------------------------------------------------------------------- output
class WriteError(Exception):
    """A report file that could not be written (a full disk, a read-only folder, ...): the file
    as the report names it and the OS error. The report stops (exit 1) and the previous report
    is left as it was (`Build`)."""

    def __init__(self, path, error):
        super().__init__(path, error)
        self.path, self.error = Build.final_name(path), error

    def __str__(self):
        return (f"cannot write {self.path}: {self.error.strerror or self.error}; the previous "
                "report is left as it was")


@contextlib.contextmanager
def writing(path, mode="w"):
    """A file of the report opened for writing; any OS error while it is opened, written or
    closed is a WriteError naming it."""
    try:
        f = open(path, mode, **({} if "b" in mode else {"encoding": "utf-8"}))
    except OSError as e:
        raise WriteError(path, e) from None
    try:
        with f:
            yield f
    except OSError as e:
        raise WriteError(path, e) from None


class Build:
    """A report folder built whole or not at all, as chdqn writes its run folders: every file
    goes to a sibling temporary folder (.<name>.tmp-<host>-<pid>), which replaces the report folder
    (refused, InputError, unless it is empty or a report: a report.md and no folders) only once
    it is complete (an atomic exchange where the kernel has one, renameat2, else two
    renames); on any error it is removed and the previous report stays as it was. Figures that
    the previous report already holds are linked from it, not drawn again."""

    active = {}   # temporary folder -> the report folder it is built for

    def __init__(self, final):
        self.given = final
        self.final = os.path.realpath(final) if os.path.islink(final) else os.path.abspath(final)
        parent, name = os.path.split(self.final)
        host = socket.gethostname()
        self.tmp = os.path.join(parent, f".{name}.tmp-{host}-{os.getpid()}")
        # this host's only: a report on another node of a shared file system may be running
        self._stale = re.compile(rf"^\.{re.escape(name)}\.tmp-{re.escape(host)}-(\d+)(\.old)?$")
        if os.path.isdir(self.final):   # replaced whole: it must be a report, not a sweep
            entries = os.listdir(self.final)
            folders = [e for e in entries if os.path.isdir(os.path.join(self.final, e))]
            if folders or (entries and "report.md" not in entries):
                raise cr.InputError(f"{final}: not a report folder (it holds "
                                    f"{'folders' if folders else 'no report.md'}): refusing to "
                                    "replace it; give another --out")
        try:
            os.makedirs(parent, exist_ok=True)
            self._remove_stale(parent)
            if os.path.exists(self.tmp):
                shutil.rmtree(self.tmp)
            os.mkdir(self.tmp)
        except OSError as e:
            raise WriteError(self.tmp, e) from None
        Build.active[self.tmp] = self.final

    def _remove_stale(self, parent):
        """Temporary folders of reports that died before finishing (their process is gone)."""
        for entry in os.listdir(parent):
            m = self._stale.match(entry)
            if not m or int(m.group(1)) == os.getpid():
                continue
            try:
                os.kill(int(m.group(1)), 0)
                continue   # still building
            except ProcessLookupError:
                shutil.rmtree(os.path.join(parent, entry), ignore_errors=True)
            except OSError:
                continue

    @staticmethod
    def final_name(path):
        """A path in a temporary folder as the report folder's file it stands for."""
        for tmp, final in Build.active.items():
            if path == tmp or path.startswith(tmp + os.sep):
                return final + path[len(tmp):]
        return path

    def commit(self):
        """The complete new report in place of the old one; the old one removed."""
        old = self.tmp   # where the old report is once the new one is in place
        try:
            if not os.path.isdir(self.final):
                os.rename(self.tmp, self.final)
            elif not _exchange(self.tmp, self.final):
                old = self.tmp + ".old"   # no exchange: for a moment there is no report folder
                os.rename(self.final, old)
                try:
                    os.rename(self.tmp, self.final)
                except OSError:
                    os.rename(old, self.final)
                    raise
        except OSError as e:
            self.abandon()
            raise WriteError(self.final, e) from None
        Build.active.pop(self.tmp, None)
        shutil.rmtree(old, ignore_errors=True)

    def abandon(self):
        shutil.rmtree(self.tmp, ignore_errors=True)
        Build.active.pop(self.tmp, None)


def _exchange(a, b):
    """Swaps two paths atomically (Linux renameat2 RENAME_EXCHANGE); False where the C library
    or the file system has no such call (the caller renames twice)."""
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), b)


def previous_of(stem):
    """Where the report folder being replaced holds the file stem `stem` of the one being built
    (None outside a Build)."""
    final = Build.final_name(stem)
    return final if final != stem else None


def reuse(previous, stem, exts):
    """previous.<ext> into the report being built as stem.<ext>: a hard link, else a copy."""
    for ext in exts:
        src, dst = f"{previous}.{ext}", f"{stem}.{ext}"
        try:
            try:
                os.link(src, dst)
            except OSError:
                shutil.copyfile(src, dst)
        except OSError as e:
            raise WriteError(dst, e) from None


# ------------------------------------------------------------------------------------ figures
def _figure_code():
    h = hashlib.sha256(importlib.metadata.version("matplotlib").encode())
    here = os.path.dirname(os.path.abspath(__file__))
    for name in ("report.py", "stats.py", "metrics.py", "chdqn_results.py"):
        with open(os.path.join(here, name), "rb") as f:
            h.update(f.read())
    return h.hexdigest()


FIGURE_CODE = _figure_code()


def figure_key(kind, *parts):
    """A hash of everything a figure is drawn from: its data, this code, matplotlib's version."""
    h = hashlib.sha256(f"figure {kind} {FIGURE_CODE}".encode())
    for p in parts:
        h.update(np.asarray(p, dtype=float).tobytes() if isinstance(p, (list, np.ndarray))
                 else repr(p).encode())
        h.update(b"|")
    return h.hexdigest()


def _file_digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def figure_current(stem, key):
    """Whether stem.png and stem.pdf hold what the figure of `key` was drawn as (recorded in
    the statistics cache by `save_figure`): then drawing it again would write the same bytes."""
    want = stats.memo_get(key)
    if not isinstance(want, dict) or not want:
        return False
    try:
        return all(_file_digest(f"{stem}.{ext}") == digest for ext, digest in want.items())
    except OSError:
        return False


def new_figure(stem, key, size=(7.0, 4.2)):
    """(fig, ax) to draw the figure `key` into, or None when the previous report's stem.png/.pdf
    already hold it (then they are linked into the report being built, `reuse`)."""
    previous = previous_of(stem)
    if previous and figure_current(previous, key):
        reuse(previous, stem, ("png", "pdf"))
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt.subplots(figsize=size)


def save_figure(fig, ax, stem, key=None):
    """Grid, legend, layout; writes stem.png and stem.pdf; returns the paths."""
    import matplotlib.pyplot as plt
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="best")
    else:   # a cell of a partial sweep with no finished run yet
        ax.text(0.5, 0.5, "no completed runs yet", transform=ax.transAxes, ha="center",
                va="center", fontsize=10, color="0.4")
    fig.tight_layout()
    paths = [f"{stem}.{ext}" for ext in ("png", "pdf")]
    try:
        for p in paths:
            ext = p.rsplit(".", 1)[1]
            with writing(p, "wb") as f:
                # No creation date in the PDF, so a regenerated report is byte-identical.
                fig.savefig(f, format=ext, dpi=130,
                            metadata={"CreationDate": None} if ext == "pdf" else None)
    finally:
        plt.close(fig)
    if key is not None:
        stats.memo_put(key, {p.rsplit(".", 1)[1]: _file_digest(p) for p in paths})
    return paths


def plot_curves(env, models, bands, window, out_dir, tag=None, suffix=""):
    """bands: {line label: cells.band(...) or None} (`models`: the line labels, in order): mean
    and band per line, one line each however many seeds stand behind it; written to
    curves_<tag>. Not redrawn when the files already hold this figure."""
    stem = os.path.join(out_dir, f"curves_{tag or env}")
    order = list(models) if tag else model_order(models)
    drawn = [(m, bands[m]) for m in order if bands.get(m) is not None]
    key = figure_key("curves", env, window, *[x for m, b in drawn for x in
                                              (m, b["runs"], b["mean"], b["lo"], b["hi"])])
    if tag:
        key = figure_key("curves-set", key, suffix)
    fig_ax = new_figure(stem, key)
    if fig_ax is None:
        return [f"{stem}.png", f"{stem}.pdf"]
    fig, ax = fig_ax
    counts = []
    for model in order:
        b = bands.get(model)
        if b is None:
            continue
        mean, lo, hi = (np.asarray(b[k], dtype=float) for k in ("mean", "lo", "hi"))
        x = np.arange(1, mean.size + 1)
        line, = ax.plot(x, mean, label=f"{model} (n={b['runs']})", lw=1.6)
        ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2, lw=0)
        counts.append(b["runs"])
    seeds = count_label(counts)
    ax.set_title(f"{cr.env_title(env)}{suffix}: return per episode, {seeds} seeds per model\n"
                 f"mean over seeds, shaded 95% bootstrap CI; trailing moving average over {window} "
                 f"episodes", fontsize=9)
    ax.set_xlabel("episode")
    ax.set_ylabel("return (unshaped)")
    return save_figure(fig, ax, stem, key)


def plot_profiles(env, models, scores, out_dir, tag=None, suffix=""):
    """scores: {line label: {metric: values}} (`models`: the line labels, in order); written to
    profile_<tag>. Not redrawn when the files already hold this figure."""
    order = list(models) if tag else model_order(models)
    all_scores = np.concatenate([scores[m][PRIMARY] for m in order])
    all_scores = all_scores[np.isfinite(all_scores)]
    if not all_scores.size:
        return []
    stem = os.path.join(out_dir, f"profile_{tag or env}")
    key = figure_key("profile", env, *[x for m in order
                                       for x in (m, np.sort(scores[m][PRIMARY]))])
    if tag:
        key = figure_key("profile-set", key, suffix)
    fig_ax = new_figure(stem, key, (6.0, 4.0))
    if fig_ax is None:
        return [f"{stem}.png", f"{stem}.pdf"]
    fig, ax = fig_ax
    lo, hi = all_scores.min(), all_scores.max()
    pad = 0.05 * (hi - lo if hi > lo else 1.0)
    taus = np.linspace(lo - pad, hi + pad, 200)
    counts = []
    for model in order:
        s = scores[model][PRIMARY]
        s = s[np.isfinite(s)]
        if not s.size:
            continue
        frac, blo, bhi = stats.performance_profile(s, taus)
        line, = ax.plot(taus, frac, label=f"{model} (n={s.size})", lw=1.6)
        ax.fill_between(taus, blo, bhi, color=line.get_color(), alpha=0.15, lw=0)
        counts.append(s.size)
    seeds = count_label(counts)
    ax.set_title(f"{cr.env_title(env)}{suffix}: performance profile ({seeds} runs per model)",
                 fontsize=9)
    ax.set_xlabel(rf"{mt.METRICS[PRIMARY].title} score $\tau$ "
                  f"({mt.METRICS[PRIMARY].definition})", fontsize=8)
    ax.set_ylabel(r"fraction of runs with score > $\tau$")
    return save_figure(fig, ax, stem, key)


def eval_band(runs):
    """The greedy-evaluation figure of one cell: at each fixed-step evaluation point that every
    usable run has, the IQM over runs of eval_mean and its 95% bootstrap CI (stats.iqm_ci, 20,000
    data-seeded resamples). None if the cell's runs are not evaluated at fixed env steps."""
    done = [r for r in usable(runs) if r.evals]
    if not done:
        return None
    steps = [s for s, _ in done[0].evals]
    common = set(steps).intersection(*({s for s, _ in r.evals} for r in done[1:]))
    steps = [s for s in steps if s in common]
    if not steps:
        return None
    table = np.array([[dict(map(tuple, r.evals))[s] for s in steps] for r in done], dtype=float)
    cis = [stats.iqm_ci(table[:, i]) for i in range(len(steps))]
    band = {"runs": len(done), "steps": steps, "iqm": [stats.iqm(table[:, i]) for i in range(len(steps))],
            "lo": [c[0] for c in cis], "hi": [c[1] for c in cis]}
    # Sample efficiency: the fraction of runs whose greedy evaluation has reached the solve
    # threshold at or before each point (metrics.first_eval_solve's event), Wilson 95% interval.
    thresholds = {threshold_of(r) for r in done}
    if len(thresholds) == 1 and math.isfinite(next(iter(thresholds))):
        threshold = thresholds.pop()
        reached = np.maximum.accumulate(table >= threshold, axis=1).sum(axis=0)
        cis = [stats.proportion_ci(k, len(done)) for k in reached]
        band.update(threshold=threshold, solved=[int(k) for k in reached],
                    solved_lo=[c[0] for c in cis], solved_hi=[c[1] for c in cis])
    return band


def threshold_of(record):
    """A run's solve threshold (its resolved config's solve.threshold), nan if it has none."""
    t = (record.config.get("solve") or {}).get("threshold")
    return math.nan if t is None else float(t)


def plot_eval_curves(env, lines, bands, episodes, out_dir, tag=None, suffix=""):
    """Greedy evaluation (epsilon = 0) at fixed env steps: IQM over runs, shaded 95% bootstrap
    CI, one line per entry of `lines` ({line label: cell label}); written to evals_<tag>.
    Returns the paths, or [] when no cell has fixed-step evaluations."""
    drawn = [(name, bands[label]) for name, label in lines.items() if bands.get(label)]
    if not drawn:
        return []
    stem = os.path.join(out_dir, f"evals_{tag or env}")
    key = figure_key("evals", env, suffix, episodes,
                     *[x for m, b in drawn
                       for x in (m, b["runs"], b["steps"], b["iqm"], b["lo"], b["hi"])])
    fig_ax = new_figure(stem, key)
    if fig_ax is None:
        return [f"{stem}.png", f"{stem}.pdf"]
    fig, ax = fig_ax
    for name, b in drawn:
        x = np.asarray(b["steps"], dtype=float)
        line, = ax.plot(x, b["iqm"], label=f"{name} (n={b['runs']})", lw=1.6, marker="o", ms=3)
        ax.fill_between(x, b["lo"], b["hi"], color=line.get_color(), alpha=0.2, lw=0)
    seeds = count_label(b["runs"] for _, b in drawn)
    per = f"{episodes} episodes per point" if episodes else "episodes per point as configured"
    ax.set_title(f"{cr.env_title(env)}{suffix}: greedy evaluation (epsilon = 0), {seeds} seeds per "
                 f"model\nIQM over seeds, shaded 95% bootstrap CI; {per}", fontsize=9)
    ax.set_xlabel("env steps")
    ax.set_ylabel("greedy return (unshaped)")
    return save_figure(fig, ax, stem, key)


def plot_solve_curves(env, lines, bands, out_dir, tag=None, suffix=""):
    """Sample efficiency: the fraction of runs whose greedy evaluation has reached the solve
    threshold by each fixed evaluation point, Wilson 95% band, one line per entry of `lines`;
    written to solves_<tag>. Returns the paths, or [] when no cell has such a band."""
    drawn = [(name, bands[label]) for name, label in lines.items()
             if bands.get(label) and "solved" in bands[label]]
    if not drawn:
        return []
    stem = os.path.join(out_dir, f"solves_{tag or env}")
    key = figure_key("solves", env, suffix,
                     *[x for m, b in drawn for x in (m, b["runs"], b["steps"], b["threshold"],
                                                     b["solved"], b["solved_lo"], b["solved_hi"])])
    fig_ax = new_figure(stem, key)
    if fig_ax is None:
        return [f"{stem}.png", f"{stem}.pdf"]
    fig, ax = fig_ax
    for name, b in drawn:
        x = np.asarray(b["steps"], dtype=float)
        line, = ax.step(x, np.asarray(b["solved"]) / b["runs"], where="post",
                        label=f"{name} (n={b['runs']})", lw=1.6)
        ax.fill_between(x, b["solved_lo"], b["solved_hi"], step="post", color=line.get_color(),
                        alpha=0.15, lw=0)
    seeds = count_label(b["runs"] for _, b in drawn)
    threshold = count_label(fmt(b["threshold"]) for _, b in drawn)
    ax.set_title(f"{cr.env_title(env)}{suffix}: sample efficiency, {seeds} seeds per model\n"
                 f"fraction of runs whose greedy evaluation has reached {threshold} "
                 f"(Wilson 95% band)", fontsize=9)
    ax.set_xlabel("env steps")
    ax.set_ylabel("fraction of runs solved (greedy)")
    ax.set_ylim(-0.02, 1.02)
    return save_figure(fig, ax, stem, key)


# ------------------------------------------------------------------------------------- tables
def write_table(path_stem, header, rows, caption, notes=""):
    """Writes path_stem.md and .tex; returns the markdown (with the notes below the table)."""
    md = [f"**{caption}**", "", "| " + " | ".join(header) + " |",
          "|" + "|".join("---" for _ in header) + "|"]
    md += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    text = "\n".join(md) + (("\n\n" + notes) if notes else "")
    with writing(path_stem + ".md") as f:
        f.write(text + "\n")

    def tex(s):
        return (str(s).replace("\\", "\\textbackslash{}").replace("&", "\\&").replace("%", "\\%")
                .replace("_", "\\_").replace("#", "\\#").replace("±", "$\\pm$")
                .replace(">", "$>$").replace("<", "$<$").replace("▲", "$\\blacktriangle$")
                .replace("▼", "$\\blacktriangledown$").replace("**", ""))
    lines = ["\\begin{table}[htbp]", "\\centering", f"\\caption{{{tex(caption)}}}",
             "\\begin{tabular}{" + "l" * len(header) + "}", "\\toprule",
             " & ".join(tex(h) for h in header) + " \\\\", "\\midrule"]
    lines += [" & ".join(tex(c) for c in r) + " \\\\" for r in rows]
    lines += ["\\bottomrule", "\\end{tabular}", "\\end{table}"]
    with writing(path_stem + ".tex") as f:
        f.write("\n".join(lines) + "\n")
    return text


def mean_std(cell):
    return f"{fmt(cell['mean'])} ± {fmt(cell['std'])}"


def iqm_ci(cell):
    return f"{fmt(cell['iqm'])} {fmt_ci(cell['iqm_ci'])}"


def solved_text(cell, n):
    if not n:
        return "-"
    return f"{cell['solved']}/{n}" + (f" (mean {fmt(cell['solved_mean'], 0)})" if cell["solved"] else "")


def env_table(env, models, st, out_dir):
    base_n = st[BASELINE]["n"] if BASELINE in st else 0
    sizes = [(st[m]["n"], base_n) for m in models if "vs_baseline" in st[m]]
    header = ["model", "params", "n", "last 100 (mean ± std)", "IQM last 100 [95% CI]",
              "greedy final (mean ± std)", "IQM greedy final [95% CI]", "best 100 (mean ± std)",
              "solved: training; greedy",
              f"P(model > mlp), {mt.METRICS[PRIMARY].title} [95% CI]; {p_name(sizes)}", "wall s"]
    rows = []
    for m in model_order(models):
        s, mm = st[m], st[m]["metrics"]
        vs = s.get("vs_baseline")
        p = (f"{vs['p_x_gt_y']:.2f} {fmt_ci(vs['ci'], 2)}; {fmt_p(vs['p'])}" if vs else "-")
        rows.append([m, s["parameters"] or "-", f"{s['n']}/{s['n_planned']}",
                     mean_std(mm["last100"]), iqm_ci(mm["last100"]),
                     mean_std(mm["greedy_final"]), iqm_ci(mm["greedy_final"]),
                     mean_std(mm["best100"]),
                     f"{solved_text(mm['solve_episode'], s['n'])}; "
                     f"{solved_text(mm['first_eval_solve'], s['n'])}",
                     p, fmt(s["wall_s"], 0)])
    caption = (f"{cr.env_title(env)}: scores over seeds (last 100 = the paper's statistic, "
               f"greedy final = the primary metric; docs in the report's Metrics section)")
    notes = [iqm_note([st[m]["n"] for m in models]) + ". Solved: runs whose 100-episode "
             "training mean (training) or whose greedy evaluation (greedy) reaches the "
             "threshold, with the mean episode. P(model > mlp): unadjusted, descriptive."
             + (" " + p_note(sizes) if p_note(sizes) else "")]
    dropped = []
    for m in model_order(models):
        plain = {}   # status -> seeds, listed as runs of consecutive seeds
        for seed, status in sorted(st[m]["not_counted"].items()):
            word, _, why = status.partition(": ")
            if why and word in ("excluded", "unreadable"):
                dropped.append(f"- {m} seed {seed}: **{word}**: {why} (not in the statistics)")
            else:
                plain.setdefault(status, []).append(seed)
        for status, seeds in plain.items():
            label = "seed" if len(seeds) == 1 else "seeds"
            dropped.append(f"- {m} {label} {seed_ranges(seeds)}: **{status}** (not in the "
                           f"statistics)")
    if dropped:
        notes.append("Runs not in the statistics:\n" + "\n".join(dropped))
    return write_table(os.path.join(out_dir, f"table_{env}"), header, rows, caption,
                       "\n\n".join(notes))


def metrics_table(env, models, st, out_dir):
    names = list(mt.METRICS)
    header = ["model", "n"] + [mt.METRICS[n].title for n in names]
    rows = []
    for m in model_order(models):
        mm = st[m]["metrics"]
        row = [m, st[m]["n"]]
        for n in names:
            cell = mm[n]
            if mt.is_episodes(n):
                row.append(f"median {fmt(cell['median'], 0)}; {cell['solved']}/{st[m]['n']} solved")
            else:
                row.append(mean_std(cell))
        rows.append(row)
    return write_table(os.path.join(out_dir, f"metrics_{env}"), header, rows,
                       f"{cr.env_title(env)}: every metric, mean ± std over seeds (episode "
                       f"counts: median, unsolved runs as budget + 1)")


def pairwise_samples(models, scores, metric):
    return {m: mt.oriented(scores[m][metric][~np.isnan(scores[m][metric])], metric)
            for m in model_order(models)}


def pairwise_stats(models, scores, metric):
    """{"x>y": {p_x_gt_y, ci, p}} for every ordered pair of models with data under `metric`."""
    sc = pairwise_samples(models, scores, metric)
    data = {}
    for x in sc:
        for y in sc:
            if x != y and sc[x].size and sc[y].size:
                data[f"{x}>{y}"] = {"p_x_gt_y": stats.prob_improvement(sc[x], sc[y]),
                                    "ci": stats.prob_improvement_ci(sc[x], sc[y]),
                                    "p": stats.p_value(sc[x], sc[y])}
    return data


def pairwise_table(env, models, scores, metric, data, out_dir):
    """P(row > column) under `metric`, 95% bootstrap CI, unadjusted p marks (`pairwise_stats`)."""
    sc = pairwise_samples(models, scores, metric)
    order = list(sc)
    header = ["P(row > column)"] + order
    rows = []
    for x in order:
        row = [x]
        for y in order:
            c = data.get(f"{x}>{y}")
            if c is None:
                row.append("-")
                continue
            mark = (" ▲" if c["p_x_gt_y"] > 0.5 else " ▼") if c["p"] < stats.ALPHA else ""
            row.append(f"{c['p_x_gt_y']:.2f} {fmt_ci(c['ci'], 2)}{mark}")
        rows.append(row)
    sizes = [(sc[x].size, sc[y].size) for x in order for y in order if f"{x}>{y}" in data]
    test = "exact two-sided p" if p_name(sizes) == "exact p" else "two-sided p (see below)"
    suffix = "" if metric == PRIMARY else f"_{metric}"
    return write_table(os.path.join(out_dir, f"pairwise_{env}{suffix}"), header, rows,
                       f"{cr.env_title(env)}: probability of improvement, {mt.METRICS[metric].title} "
                       f"({count_label(v.size for v in sc.values())} runs per model); ▲ / ▼: "
                       f"{test} < 0.05, unadjusted (descriptive: verdicts are in the "
                       f"claims tables)", p_note(sizes))


def table1(groups, out_dir):
    """Hyperparameters actually used, per env, from the resolved configs."""
    keys = [
        ("optimizer", lambda c: "Adam"),
        ("learning rate", lambda c: c["dqn"]["learning_rate"]),
        ("discount gamma", lambda c: c["dqn"]["gamma"]),
        ("replay capacity", lambda c: c["dqn"]["replay_capacity"]),
        ("batch size", lambda c: c["dqn"]["batch_size"]),
        ("target update C (env steps)", lambda c: c["dqn"]["target_update_every"]),
        ("learning starts (env steps)", lambda c: c["dqn"]["learning_starts"]),
        ("env steps per gradient step", lambda c: c["dqn"]["train_every"]),
        ("loss", lambda c: c["dqn"]["loss"]),
        ("epsilon start -> end (decay steps)", lambda c: f"{c['exploration']['epsilon_start']} -> "
                                                        f"{c['exploration']['epsilon_end']} ({c['exploration']['decay_steps']})"),
        ("hidden layers", lambda c: "-".join(str(h) for h in c["network"]["hidden"])),
        ("Chebyshev degrees N", None),
        ("normaliser low", lambda c: c["normalizer"]["low"]),
        ("normaliser high", lambda c: c["normalizer"]["high"]),
        ("reward shaping", lambda c: f"{c['reward_shaping']['kind']} ({c['reward_shaping']['coef']})"),
        ("budget", lambda c: (f"{c['budget']['episodes']} episodes" if c["budget"]["episodes"] else "")
         + (f" {c['budget']['steps']} steps" if c["budget"]["steps"] else "")),
        ("evaluation (every, episodes)", lambda c: f"{c['evaluation']['every_episodes']}, "
                                                   f"{c['evaluation']['episodes']}"),
        ("solve threshold (window)", lambda c: f"{c['solve']['threshold']} ({c['solve']['window']})"),
    ]
    envs = cr.env_order(groups)
    header = ["hyperparameter"] + [cr.env_title(e) for e in envs]
    rows = []
    for name, get in keys:
        row = [name]
        for e in envs:
            configs = [r.config for runs in groups[e].values() for r in runs if r.config]
            if get is None:
                degrees = sorted({r.config["network"].get("degree") for runs in groups[e].values()
                                  for r in runs if r.config
                                  and r.config["network"].get("basis", "none") != "none"} - {None})
                row.append(", ".join(str(d) for d in degrees) or "-")
                continue
            values = []
            for c in configs:
                try:
                    v = get(c)
                except (KeyError, TypeError):
                    v = "?"
                v = ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v) if isinstance(v, list) else v
                if v not in values:
                    values.append(v)
            row.append(" / ".join(str(v) for v in values) if values else "-")
        rows.append(row)
    return write_table(os.path.join(out_dir, "table1"), header, rows,
                       "Table 1: hyperparameters used (read from the resolved run configs)")


def _config_value(c, get):
    try:
        v = get(c)
    except (KeyError, TypeError):
        return "?"
    if isinstance(v, list):
        return ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v)
    return f"{v:g}" if isinstance(v, float) else str(v)


TABLE1_MODEL_KEYS = [
    ("learning rate", lambda c: c["dqn"]["learning_rate"]),
    ("epsilon decay (env steps)", lambda c: c["exploration"]["decay_steps"]),
    ("basis", lambda c: c["network"]["basis"]),
    ("N", lambda c: c["network"]["degree"] if c["network"]["basis"] != "none" else "-"),
    ("normalised input", lambda c: "yes" if c["network"].get("normalize_input") or
     c["network"]["basis"] != "none" else "no"),
    ("width matched", lambda c: "yes" if c["network"].get("match_chebyshev_parameters") else "no"),
    ("hidden", lambda c: "-".join(str(h) for h in c["network"]["hidden"])),
    ("budget", lambda c: (f"{c['budget']['episodes']} episodes" if c["budget"]["episodes"] else "")
     + (f"{c['budget']['steps']} steps" if c["budget"]["steps"] else "")),
    ("greedy evaluation", lambda c: (f"every {c['evaluation']['every_steps']} steps"
                                     if c["evaluation"].get("every_steps") else
                                     f"every {c['evaluation']['every_episodes']} episodes")
     + f", {c['evaluation']['episodes']} episodes"),
    ("reward shaping", lambda c: c["reward_shaping"]["kind"]),
]


def table1_models(groups, out_dir):
    """Table 1 per model: each cell's hyperparameters (the tuned ones first), from the resolved
    config.yaml of its runs (several values joined by " / " if its runs differ)."""
    header = ["env", "model"] + [k for k, _ in TABLE1_MODEL_KEYS] + ["parameters"]
    rows = []
    for e in cr.env_order(groups):
        for label in model_order(groups[e]):
            runs = groups[e][label]
            configs = [r.config for r in runs if r.config]
            row = [cr.env_title(e), label]
            for _, get in TABLE1_MODEL_KEYS:
                values = []
                for c in configs:
                    v = _config_value(c, get)
                    if v not in values:
                        values.append(v)
                row.append(" / ".join(values) if values else "-")
            params = next((r.summary.get("parameters") for r in runs if r.summary.get("parameters")), None)
            rows.append(row + [params if params is not None else "-"])
    return write_table(os.path.join(out_dir, "table1_models"), header, rows,
                       "Table 1 per model: the hyperparameters each model ran with (read from the "
                       "resolved run configs; learning rate and epsilon decay chosen per model by "
                       "the tuning sweep where the study has one)",
                       "Normalised input: the state is mapped to [-1, 1] by the normaliser bounds "
                       "(every basis model, and mlp_norm). Everything not listed is in the "
                       "per-env Table 1 above.")


def grid_choice(records):
    """{point: {mean, median, n}} and the point scripts/select_tuned.py would choose for one
    model's grid points ({point: records}): the highest mean of the primary metric (oriented)
    over the tuning seeds, a run that is not usable counting as -inf; ties to the higher median,
    then the lower learning rate, then the shorter decay."""
    import select_tuned
    table = {}
    for point, runs in records.items():
        sc = np.array([(mt.oriented([r.values[PRIMARY]], PRIMARY)[0] if r.usable else -math.inf)
                       for r in runs], dtype=float)
        sc[~np.isfinite(sc)] = -math.inf
        table[point] = {"mean": float(np.mean(sc)) if np.all(np.isfinite(sc)) else -math.inf,
                        "median": float(np.median(sc)) if sc.size else -math.inf, "n": int(sc.size),
                        "done": int(sum(r.usable for r in runs))}

    def rank(p):
        kv = dict(select_tuned.parse_point(p))
        ties = tuple(select_tuned.as_number(kv[k]) if k in kv else 0.0 for k in select_tuned.TIE_KEYS)
        return (-table[p]["mean"], -table[p]["median"]) + ties + (p,)
    return table, (min(table, key=rank) if table else None)


def grid_table(env, models, out_dir):
    """A tuning sweep's grid for one env: per model, the mean (median) of the primary metric at
    each grid point over its seeds, the point select_tuned.py's rule chooses in bold."""
    by_model = {}
    for label in model_order(models):
        m, point = cr.split_label(label)
        by_model.setdefault(m, {})[point] = models[label]
    points = []
    for m in by_model:
        points += [p for p in by_model[m] if p not in points]
    points.sort(key=_point_key)
    header = ["model"] + points
    rows = []
    pending = []
    for m, cells_ in by_model.items():
        table, choice = grid_choice(cells_)
        unfinished = {p for p, runs in cells_.items() if any(r.status in cr.UNFINISHED for r in runs)}
        if unfinished:
            choice = None   # select_tuned.py chooses only once every run has finished
            pending.append(m)
        row = [m]
        for p in points:
            t = table.get(p)
            if t is None:
                row.append("-")
                continue
            if p in unfinished:
                text = f"not finished ({t['done']}/{t['n']})"
            elif math.isfinite(t["mean"]):
                text = f"{fmt(t['mean'])} ({fmt(t['median'])}; {t['done']}/{t['n']})"
            else:
                text = f"not all usable ({t['done']}/{t['n']})"
            row.append(f"**{text}**" if p == choice else text)
        rows.append(row)
    metric = mt.METRICS[PRIMARY]
    return write_table(os.path.join(out_dir, f"grid_{env}"), header, rows,
                       f"{cr.env_title(env)}: the tuning grid, mean (median; usable/runs) of "
                       f"{metric.title} over the tuning seeds per model and grid point; bold: the "
                       f"point scripts/select_tuned.py chooses",
                       "Selection rule (docs/protocol.md): the highest mean of the primary metric "
                       "over the seeds, a run that is not usable scoring as the lowest possible; "
                       "ties go to the higher median, then the lower learning rate, then the "
                       "shorter epsilon decay. Points of a model are separate cells in every "
                       "table of this report: never pooled."
                       + (f" No choice yet for {', '.join(pending)}: not every run of "
                          f"{'these models' if len(pending) > 1 else 'this model'} has finished "
                          "(select_tuned.py refuses until every run has)." if pending else ""))


def table2(groups, paper, out_dir):
    header = ["env", "model", "ours", "paper (Table 2)", "check"]
    rows = []
    for e in cr.env_order(groups):
        for m in model_order(groups[e]):
            ours = next((r.summary.get("parameters") for r in groups[e][m] if r.summary.get("parameters")), None)
            theirs = paper.get("parameters", {}).get(e, {}).get(m)
            check = "-" if ours is None or theirs is None else ("matches" if ours == theirs else f"differs by {ours - theirs:+d}")
            rows.append([cr.env_title(e), m, ours if ours is not None else "-",
                         theirs if theirs is not None else "-", check])
    return write_table(os.path.join(out_dir, "table2"), header, rows,
                       "Table 2: trainable parameters (docs/networks.md explains the differences)")


# ------------------------------------------------------------------------------------ claims
KINDS = {"better": "better", "no_difference": "equal", "less_std": "better",
         "matches_or_beats": "better_or_equal"}   # claim kind -> stats.verdict's claim type
OUT_OF_SAMPLE = "out_of_sample"   # the family id (or `out_of_sample: true`) of held-out claims


def margin_of(spec, default=stats.MARGIN):
    """The TOST margin a claims file or family gives (`margin: [low, high]`), else `default`."""
    m = spec.get("margin")
    if m is None:
        return tuple(default)
    if not (isinstance(m, (list, tuple)) and len(m) == 2 and 0 <= float(m[0]) < 0.5 < float(m[1]) <= 1):
        raise SystemExit(f"report.py: margin {m!r} (want [low, high] with low < 0.5 < high)")
    return (float(m[0]), float(m[1]))


def is_out_of_sample(fid, fam):
    return fid == OUT_OF_SAMPLE or bool(fam.get("out_of_sample"))


SHAPING_FAMILY = "shaping"   # docs/protocol.md: its claims are about potential-shaped runs only


def shaping_of(groups):
    """{(env, cell label): the set of reward_shaping.kind of its runs' resolved configs}."""
    return {(e, m): {str((r.config.get("reward_shaping") or {}).get("kind", "none"))
                     for r in runs if r.config}
            for e, models in groups.items() for m, runs in models.items()}


def shaping_fits(fid, fam, kinds):
    """Whether a cell whose runs use these reward_shaping kinds can test the family's claims: a
    family's `reward_shaping: <kind>` (default `potential` for the family `shaping`) needs every
    run of that kind; every other family needs no potential-shaped run (a potential-shaping
    sweep tests the shaping claims only, never the claims made under the paper's bonus)."""
    want = fam.get("reward_shaping") or ("potential" if fid == SHAPING_FAMILY else None)
    if want is None:
        return "potential" not in kinds
    return kinds == {want}


def claim_scores(kind, metric, x, y, x_diverged=0, y_diverged=0):
    """The two samples a claim compares, oriented so that higher supports the claim's X.
    x_diverged / y_diverged: how many runs of X / Y diverged (docs/protocol.md, Amendments):
    each enters as the worst possible score, -inf after orientation (for `less_std`, the
    farthest possible from the median), tied with the other diverged runs."""
    x, y = x[~np.isnan(x)], y[~np.isnan(y)]
    if kind == "less_std":   # tighter = closer to its own median
        never = np.isinf(np.concatenate([x, y]))
        if never.any():      # "never" (step budgets): one past the latest finite value
            cap = np.max(np.abs(np.concatenate([x, y])[~never]), initial=0.0) + 1
            x, y = np.clip(x, -cap, cap), np.clip(y, -cap, cap)
        sx, sy = -np.abs(x - np.median(x)), -np.abs(y - np.median(y))
    else:
        sx, sy = mt.oriented(x, metric), mt.oriented(y, metric)
    return (np.concatenate([sx, np.full(x_diverged, -np.inf)]),
            np.concatenate([sy, np.full(y_diverged, -np.inf)]))


def diverged_of(groups):
    """{(env, cell label): how many of its runs diverged (status "diverged", files consistent)}."""
    return {(e, m): sum(r.status == formats.DIVERGED and not r.excluded for r in runs)
            for e, models in groups.items() for m, runs in models.items()}


def describe(kind, metric, x, y, xl, yl):
    """What was measured, in the claim's units."""
    x, y = x[~np.isnan(x)], y[~np.isnan(y)]
    if kind == "less_std":
        with np.errstate(invalid="ignore"):
            return (f"sd {xl} {fmt(np.std(x, ddof=1) if x.size > 1 else math.nan)} vs {yl} "
                    f"{fmt(np.std(y, ddof=1) if y.size > 1 else math.nan)}")
    if mt.is_episodes(metric):
        return f"median {xl} {fmt(np.median(x), 0)} vs {yl} {fmt(np.median(y), 0)} episodes"
    return f"{xl} {fmt(np.mean(x))} vs {yl} {fmt(np.mean(y))}"


def judge_families(families, scores, margin=stats.MARGIN, shaping=None, diverged=None):
    """Every family with a claim this sweep can test: per metric, Holm over the family's
    claims, then stats.verdict; per claim, robust or not over the primary and secondaries.
    margin: the claims file's TOST margin; a family's own `margin:` overrides it. shaping:
    `shaping_of` the groups (cells whose shaping does not fit a family's claims cannot test
    them: `shaping_fits`). diverged: `diverged_of` the groups (each diverged run is the worst
    score of its model in every test, and an X run outside a claim's stated size)."""
    shaping = shaping or {}
    diverged = diverged or {}
    out = {}
    for fid, fam in families.items():
        claims = fam.get("claims") or {}
        measure = fam.get("measure", "performance")
        if measure not in mt.MEASURES:
            raise SystemExit(f"report.py: family {fid}: measure {measure!r} (want one of "
                             f"{', '.join(mt.MEASURES)})")
        fam_margin = margin_of(fam, margin)
        testable = {cid: c for cid, c in claims.items()
                    if c["x"] in scores.get(c["env"], {}) and c["y"] in scores.get(c["env"], {})
                    and all(shaping_fits(fid, fam, shaping.get((c["env"], m), set()))
                            for m in (c["x"], c["y"]))}
        if not testable:
            continue
        for c in testable.values():
            if c["kind"] not in KINDS:
                raise SystemExit(f"report.py: claim kind {c['kind']!r} (want one of {', '.join(KINDS)})")
        results = {cid: {"text": c["text"], "env": c["env"], "kind": c["kind"], "x": c["x"],
                         "y": c["y"], "metrics": {}} for cid, c in testable.items()}
        roles = mt.measure_metrics(measure)
        for metric, role in roles:
            comps, kinds, sizes = [], [], []
            for cid, c in testable.items():
                xv, yv = scores[c["env"]][c["x"]][metric], scores[c["env"]][c["y"]][metric]
                dx, dy = diverged.get((c["env"], c["x"]), 0), diverged.get((c["env"], c["y"]), 0)
                sx, sy = claim_scores(c["kind"], metric, xv, yv, dx, dy)
                kinds.append(KINDS[c["kind"]])
                within = c.get("x_within")
                sizes.append(None if within is None or not mt.is_episodes(metric)
                             else bool(dx == 0 and np.all(xv[~np.isnan(xv)] <= float(within))))
                if sx.size == 0 or sy.size == 0:
                    comps.append(None)
                    continue
                comp = stats.compare(sx, sy, fam_margin)
                comp["measured"] = describe(c["kind"], metric, xv, yv, c["x"], c["y"])
                if within is not None and mt.is_episodes(metric):
                    late = int(np.sum(xv[~np.isnan(xv)] > float(within))) + dx
                    comp["measured"] += f"; {late}/{sx.size} {c['x']} runs over {within}"
                if dx or dy:
                    comp["measured"] += (f"; diverged (ranked worst): {c['x']} {dx}, "
                                         f"{c['y']} {dy}")
                comps.append(comp)
            judged = stats.judge_family(comps, kinds, sizes)
            for (cid, _), j in zip(testable.items(), judged):
                results[cid]["metrics"][metric] = (dict(j, role=role) if j is not None
                                                   else {"role": role, "verdict": "no data"})
        for r in results.values():
            core = [r["metrics"][m]["verdict"] for m, role in roles if role != "other"]
            r["verdict"] = r["metrics"][roles[0][0]]["verdict"]
            r["robust"] = "n/a" if "no data" in core else stats.robust(core)
        out[fid] = {"title": fam.get("title", fid), "measure": measure,
                    "family_size": sum(1 for r in results.values()
                                       if r["metrics"][roles[0][0]]["verdict"] != "no data"),
                    "not_run": sorted(set(claims) - set(testable)), "claims": results}
        # Only when they say something (stats.json of the committed reports stays as it was).
        if fam_margin != tuple(stats.MARGIN):
            out[fid]["margin"] = list(fam_margin)
        if is_out_of_sample(fid, fam):
            out[fid]["out_of_sample"] = True
    return out


def verdict_table(fid, fam, out_dir, margin=None):
    primary = mt.MEASURES[fam["measure"]]["primary"]
    sizes = [tuple(r["metrics"][primary]["n"]) for r in fam["claims"].values()
             if "n" in r["metrics"][primary]]
    header = ["claim (paper)", f"measured ({mt.METRICS[primary].title})", "P(X > Y) [95% CI]",
              p_name(sizes), "p Holm", "TOST p Holm", "verdict", "robust"]
    rows = []
    for r in fam["claims"].values():
        j = r["metrics"][primary]
        if "p" not in j:
            rows.append([r["text"], "-", "-", "-", "-", "-", f"**{j['verdict']}**", r["robust"]])
            continue
        rows.append([r["text"], j["measured"] + f" (n = {j['n'][0]}, {j['n'][1]})",
                     f"{j['p_x_gt_y']:.2f} {fmt_ci(j['ci'], 2)}", fmt_p(j["p"]), fmt_p(j["p_holm"]),
                     fmt_p(j["tost_holm"]), f"**{j['verdict']}**", r["robust"]])
    m = fam["family_size"]
    core = ", ".join(mt.METRICS[n].title for n, role in mt.measure_metrics(fam["measure"])
                     if role != "other")
    kind = "exact p" if p_name(sizes) == "exact p" else "p"
    notes = (f"Family `{fid}`: {m} claims tested, Holm over all {m} ({kind} and TOST p "
             f"separately). X is the model the claim favours; for a spread claim P(X > Y) is "
             f"P(a run of X lies closer to X's median than a run of Y to Y's). Robust: the same "
             f"verdict under {core} (sensitivity table).")
    fam_margin = tuple(fam.get("margin", stats.MARGIN))
    if margin is not None and fam_margin != tuple(margin):
        notes += (f" This family's TOST margin: {stats.margin_text(fam_margin)} (the claims "
                  f"file's: {stats.margin_text(margin)}).")
    if fam["not_run"]:
        notes += f" Not run in this sweep: {', '.join(fam['not_run'])}."
    if p_note(sizes):
        notes += " " + p_note(sizes)
    return write_table(os.path.join(out_dir, f"verdicts_{fid}"), header, rows,
                       f"{fam['title']}: verdicts under the primary metric "
                       f"({mt.METRICS[primary].definition})", notes)


def sensitivity_table(fid, fam, out_dir):
    roles = mt.measure_metrics(fam["measure"])
    tag = {"primary": " (P)", "secondary": " (S)", "other": ""}
    header = ["claim"] + [mt.METRICS[m].title + tag[role] for m, role in roles] + ["robust"]
    rows = []
    for r in fam["claims"].values():
        row = [r["text"]]
        for m, _ in roles:
            j = r["metrics"][m]
            row.append(j["verdict"] + (f" ({j['p_x_gt_y']:.2f}; {fmt_p(j['p_holm'])})" if "p" in j else ""))
        rows.append(row + [r["robust"]])
    sizes = [tuple(j["n"]) for r in fam["claims"].values() for j in r["metrics"].values() if "n" in j]
    notes = ("(P) primary, (S) secondary: a verdict is robust only if these agree; the other "
             "columns are shown for sensitivity. Holm runs over the family within each column.")
    if p_note(sizes):
        notes += " " + p_note(sizes)
    if any(not mt.is_episodes(m) for m, _ in roles) and fam["measure"] == "efficiency":
        notes += (" Greedy AUC is not an episode count: under it a claim's stated size is not "
                  "checked, only its direction.")
    return write_table(os.path.join(out_dir, f"sensitivity_{fid}"), header, rows,
                       f"{fam['title']}: the verdict under each metric (P(X > Y); Holm-adjusted "
                       f"{'exact p' if p_name(sizes) == 'exact p' else 'p'})", notes)


def power_rows(family_sizes, sims=20_000, margin=stats.MARGIN):
    return stats.power_table(ns=(3, 10, 30), family_sizes=[1] + [m for m in family_sizes.values() if m],
                             sims=sims, margin=margin)


def power_table(family_sizes, rows_data, out_dir, sims=20_000, margin=stats.MARGIN):
    names = {}
    for fid, m in family_sizes.items():
        names.setdefault(m, []).append(fid)
    header = ["seeds per model", "tests in the family (m)", "alpha per test (Holm's first step)",
              "P(X > Y) detected with 80% power", "P(equivalent), no true difference"]
    rows = []
    for r in rows_data:
        fam = "1 (one test)" if r["m"] == 1 else f"{r['m']} ({', '.join(names.get(r['m'], []))})"
        det = "none (no outcome reaches alpha)" if r["detectable"] is None else f"{r['detectable']:.2f}"
        rows.append([r["n"], fam, fmt_p(r["alpha"]), det, f"{r['equivalence_rate']:.2f}"])
    notes = ("Simulated, normal shift model (X ~ N(d, 1), Y ~ N(0, 1), P(X > Y) = Phi(d / sqrt 2)), "
             f"{sims:,} experiments per row, n runs of each model: the P(X > Y) at which the exact "
             "two-sided test rejects with probability 0.8, and how often the TOST (margin "
             f"{stats.margin_text(margin)}) declares two identical distributions equivalent. "
             "With m tests in a "
             "family, one true effect among nulls must pass alpha / m. By symmetry an effect "
             "P(X > Y) = q is as detectable as 1 - q. At 3 seeds no outcome reaches p < 0.05 (the "
             "smallest exact two-sided p is 0.1).")
    return write_table(os.path.join(out_dir, "power"), header, rows,
                       "Power: the effect the exact test detects, by seeds per model", notes)


def metric_definitions(counts, measures=None):
    """measures: the measures this report's claims use (default every one of mt.MEASURES)."""
    measures = [m for m in mt.MEASURES if measures is None or m in measures]
    lines = ["| metric | definition | role (final performance / sample efficiency) |", "|---|---|---|"]
    for name, m in mt.METRICS.items():
        roles = [f"{meas}: {role}" for meas in measures for mname, role in mt.measure_metrics(meas)
                 if mname == name]
        lines.append(f"| {m.title} (`{name}`) | {m.definition} | {'; '.join(roles)} |")
    return "\n".join(lines + ["", iqm_note(counts) + ".",
                              "Episode counts are oriented so that fewer is better; a run that "
                              "never solves counts as budget + 1 (infinity when the budget is in "
                              "steps): worse than any solve, tied with every other unsolved run."])


def paper_scores(groups, st, paper, out_dir):
    header = ["env", "model", "paper final score", "ours: last 100 (n)", "ours: best 100",
              "ours: greedy final", "ours: IQM last 100 [95% CI]"]
    rows = []
    for e in cr.env_order(groups):
        ps = paper.get(e, {})
        for m in model_order(groups[e]):
            p = ps.get("final_score", {}).get(m)
            pstd = ps.get("final_score_std", {}).get(m)
            ptxt = "-" if p is None else (f"{p}" + (f" ± {pstd}" if pstd is not None else ""))
            mm = st[e][m]["metrics"]
            rows.append([cr.env_title(e), m, ptxt, f"{mean_std(mm['last100'])} ({st[e][m]['n']})",
                         mean_std(mm["best100"]), mean_std(mm["greedy_final"]),
                         iqm_ci(mm["last100"])])
    return write_table(os.path.join(out_dir, "paper_scores"), header, rows,
                       "Final scores: the paper's vs ours (mean ± std over seeds)")


def used_rule(judged, margin):
    """The verdict rule's text at the claims file's margin: the directional, "no difference" and
    size clauses always, the "matches or beats" clause when a family has such a claim."""
    types = {KINDS[c["kind"]] for fam in judged.values() for c in fam["claims"].values()}
    return stats.verdict_rule(margin, ("better", "equal") + (("better_or_equal",)
                                                             if "better_or_equal" in types else ()))


def verdict_section(judged, out_dir, margin=stats.MARGIN):
    parts = ["## Verdicts", "", "The rule (scripts/stats.py `verdict`):", "",
             "> " + used_rule(judged, margin).replace("\n", "\n> "), ""]
    held_out = {f: fam for f, fam in judged.items() if fam.get("out_of_sample")}
    for fid, fam in judged.items():
        if fid in held_out:
            continue
        parts += [f"### {fam['title']}", "", verdict_table(fid, fam, out_dir, margin), "",
                  sensitivity_table(fid, fam, out_dir), ""]
    if held_out:
        parts += ["## Out of sample (not used to form hypotheses)", "",
                  "These claims are about environments nothing in the study was learnt or "
                  "hypothesised on (docs/protocol.md); they are judged by the same rule, Holm "
                  "within their own family, and reported apart from the claims above.", ""]
        for fid, fam in held_out.items():
            parts += [f"### {fam['title']}", "", verdict_table(fid, fam, out_dir, margin), "",
                      sensitivity_table(fid, fam, out_dir), ""]
    return "\n".join(parts)


# ------------------------------------------------------- agreement and spread (v2 protocol)
def metric_agreement(judged):
    """{family: {claim: ...}}: per claim, its verdict (the primary metric's), robust or not, and
    how many metrics of its family's measure give the primary's word (the primary counted):
    "agree" of "of", and the word of each metric that differs ("others", metric -> word)."""
    out = {}
    for fid, fam in judged.items():
        roles = mt.measure_metrics(fam["measure"])
        out[fid] = {}
        for cid, r in fam["claims"].items():
            words = {m: r["metrics"][m]["verdict"] for m, _ in roles}
            out[fid][cid] = {"verdict": r["verdict"], "robust": r["robust"],
                             "agree": sum(w == r["verdict"] for w in words.values()),
                             "of": len(words),
                             "others": {m: w for m, w in words.items() if w != r["verdict"]}}
    return out


ROBUST_TEXT = ("Robust (docs/protocol.md, pre-registered): the same verdict word under the "
               "primary metric and every secondary metric of the family's measure: for final "
               "performance greedy final, last 100 and best 100; for speed to solve first greedy "
               "solve and training solve; for area greedy AUC, whole run and first greedy solve. "
               "The metrics shown for sensitivity only (final performance: last 50, whole run, "
               "greedy AUC; speed to solve: greedy AUC) are not consulted, so a robust verdict can "
               "differ from them, even where they give a significant verdict the other way.")


def agreement_table(agreement, out_dir):
    header = ["family", "claim", "verdict (primary metric)", "robust", "metrics giving that word",
              "the other metrics' words"]
    rows = []
    for fid, claims in agreement.items():
        for cid, a in claims.items():
            others = "; ".join(f"{mt.METRICS[m].title}: {w}" for m, w in a["others"].items())
            rows.append([f"`{fid}`", f"`{cid}`", f"**{a['verdict']}**", a["robust"],
                         f"{a['agree']} of {a['of']}", others or "-"])
    notes = (ROBUST_TEXT + " Counted here: every metric of the family's measure (6 for final "
             "performance, 3 for speed to solve and for area; scripts/metrics.py MEASURES), the "
             "primary included, each under its own Holm step over the family (the sensitivity "
             "tables).")
    return write_table(os.path.join(out_dir, "metric_agreement"), header, rows,
                       "How many metrics agree with each verdict", notes)


# The bound of the primary metric (greedy final) per env at which runs can pile up: the return
# of an evaluation episode that lasts the whole time limit (src/envs/*.h, max_episode_steps)
# at a fixed reward per step. CartPole +1 per step, 500 steps: a ceiling (every greedy episode
# balanced to the end); MountainCar -1 per step, 200 steps, and Acrobot -1 per step, 500 steps:
# floors (every greedy episode timed out). A run's greedy final (the mean over the episodes of its
# last 3 evaluation points, 60 in v2) equals the bound only if every one of those episodes does. Pendulum has none that runs reach (a step
# costs between 0 and about -16.3, by the state): the test at the bound does not apply there.
SCORE_BOUNDS = {"cartpole": ("ceiling", 500.0), "mountaincar": ("floor", -200.0),
                "acrobot": ("floor", -500.0)}


def spread_stats(groups, scores):
    """{env: {model: stats.spread_comparison(model, BASELINE)}} on the primary metric over the
    completed runs, with the env's SCORE_BOUNDS; tuning grids and envs without a baseline are
    left out."""
    out = {}
    for env in cr.env_order(groups):
        models = groups[env]
        if has_points(models) or BASELINE not in scores[env]:
            continue
        kind, bound = SCORE_BOUNDS.get(env, (None, None))
        y = scores[env][BASELINE][PRIMARY]
        out[env] = {m: dict(stats.spread_comparison(scores[env][m][PRIMARY], y, bound),
                            bound_kind=kind)
                    for m in model_order(models) if m != BASELINE}
    return out


def spread_claims(judged):
    """{(env, model): "`claim`: verdict"} for the pre-registered spread claims (`less_std`) on
    the primary metric that compare a model with the BASELINE, either way round."""
    out = {}
    for fam in judged.values():
        if mt.MEASURES[fam["measure"]]["primary"] != PRIMARY:
            continue
        for cid, c in fam["claims"].items():
            if c["kind"] == "less_std" and BASELINE in (c["x"], c["y"]):
                other = c["y"] if c["x"] == BASELINE else c["x"]
                out.setdefault((c["env"], other), []).append(f"`{cid}`: {c['verdict']}")
    return {k: "; ".join(v) for k, v in out.items()}


def spread_table(spread, judged, out_dir):
    header = ["env", f"model vs {BASELINE}", "n", f"SD (model; {BASELINE})",
              "SD ratio [95% CI]", "Brown-Forsythe p", f"runs at the bound (model; {BASELINE})",
              "Fisher exact p", "pre-registered spread claim (its verdict)"]
    claims = spread_claims(judged)
    rows = []
    for env, models in spread.items():
        for m, s in models.items():
            if s["bound"] is None:
                at, fisher = "no bound (not applied)", "-"
            else:
                at = (f"{s['at_bound'][0]}/{s['n'][0]}; {s['at_bound'][1]}/{s['n'][1]} "
                      f"({s['bound_kind']} {fmt(s['bound'], 0)})")
                fisher = fmt_p(s["fisher_p"])
            rows.append([cr.env_title(env), m, f"{s['n'][0]}, {s['n'][1]}",
                         f"{fmt(s['sd'][0])}; {fmt(s['sd'][1])}",
                         f"{fmt(s['sd_ratio'], 2)} {fmt_ci(s['sd_ratio_ci'], 2)}",
                         fmt_p(s["bf_p"]), at, fisher, claims.get((env, m), "-")])
    bounds = "; ".join(f"{cr.env_title(e)} {k} {fmt(b, 0)}" for e, (k, b) in SCORE_BOUNDS.items()
                       if e in spread)
    notes = ("SECONDARY, not pre-registered: this table decides no verdict and is in no Holm "
             "family; its p-values are unadjusted. Each model against the "
             f"{BASELINE} of its env on the primary metric ({mt.METRICS[PRIMARY].title}), "
             "completed runs only. Brown-Forsythe: scipy.stats.levene(center='median'), the "
             "ANOVA of each run's absolute distance to its model's median, two-sided. At the "
             "bound: runs whose score is exactly the env's bound, the return of an evaluation "
             "episode that lasts the whole time limit, i.e. every greedy episode of the last 3 "
             f"evaluation points there ({bounds}); Fisher's exact test (two-sided) "
             "on the 2 x 2 table of runs at the bound and not. Envs without such a bound: not "
             "applied. SD ratio: SD(model) / SD(baseline), 95% percentile bootstrap CI "
             "(descriptive). The pre-registered spread claims (`less_std`) use P(a run of X lies "
             "closer to X's median than a run of Y to Y's), which counts runs sitting at their "
             "model's median, a floor included, as consistent; these tests weigh the other runs' "
             "distances by size and count the runs at the bound.")
    return write_table(os.path.join(out_dir, "spread_secondary"), header, rows,
                       "Secondary (not pre-registered): spread and runs at the bound, "
                       f"each model vs {BASELINE}", notes)


# ---------------------------------------------------------------------------------------- main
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


def statistics(groups, scores, families, paper, power_sims, margin=stats.MARGIN):
    """Every number of the report: per-cell stats, pairwise tables (not between the grid
    points of a tuning sweep), judged families, power, greedy-evaluation bands."""
    st = {env: env_stats(groups[env], scores[env]) for env in cr.env_order(groups)}
    pairs = {env: ({} if has_points(groups[env]) else
                   {metric: pairwise_stats(groups[env], scores[env], metric)
                    for metric in PAIRWISE_METRICS}) for env in cr.env_order(groups)}
    judged = judge_families(families, scores, margin, shaping_of(groups), diverged_of(groups))
    power = (power_rows({f: j["family_size"] for f, j in judged.items()}, power_sims, margin)
             if paper else [])
    evals = {(env, m): eval_band(runs) for env in cr.env_order(groups)
             for m, runs in groups[env].items()}
    return st, pairs, judged, power, evals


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
    margin = margin_of(paper)
    scores = sweep_scores(groups)
    timings.mark("read")

    if sweep.source == "run folders":
        print(f"report.py: {len(runs)} runs; {sweep.read + sweep.cached} run directories, "
              f"{sweep.read} read, {sweep.cached} from their {cells.CACHE}")
    memo = os.path.join(root, ".stats_cache.json") if cache else None
    if memo:
        stats.load_memo(memo)
    # In parallel, a first pass records the bootstraps and the power table that are not
    # cached; they are computed by `jobs` processes, then a second pass finds every one of them
    # (with nothing to compute, the first pass was the real one). Alone, one pass.
    jobs = cells.default_jobs(len(runs)) if jobs is None else jobs
    if jobs > 1:
        pool = get_context("fork").Pool(jobs)
        try:
            with stats.deferred(pool) as first:
                result = statistics(groups, scores, families, claims, power_sims, margin)
        finally:
            pool.close()
            pool.join()
        if first.misses:
            result = statistics(groups, scores, families, claims, power_sims, margin)
    else:
        result = statistics(groups, scores, families, claims, power_sims, margin)
    st, pairs, judged, power_data, eval_bands = result
    extra = {}
    if claims.get("protocol"):   # the v2 study: agreement of the metrics, secondary spread tests
        agreement, spread = metric_agreement(judged), spread_stats(groups, scores)
        extra = {"metric_agreement": agreement, "secondary_spread": spread}
    timings.mark("statistics")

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
    figures = {}
    for env in cr.env_order(groups):
        models = groups[env]
        episodes = sorted({r.config.get("evaluation", {}).get("episodes") for runs in models.values()
                           for r in runs if r.config} - {None})
        episodes = episodes[0] if len(episodes) == 1 else None
        figures[env] = []
        for tag, suffix, lines in figure_sets(env, models):
            if has_points(models):
                plot_curves(env, list(lines), {n: sweep.bands.get((env, c)) for n, c in lines.items()},
                            window, out_dir, tag, suffix)
                plot_profiles(env, list(lines), {n: scores[env][c] for n, c in lines.items()},
                              out_dir, tag, suffix)
            else:
                plot_curves(env, models, {m: sweep.bands.get((env, m)) for m in models}, window,
                            out_dir)
                plot_profiles(env, models, scores[env], out_dir)
            env_bands = {c: eval_bands.get((env, c)) for c in lines.values()}
            drawn = plot_eval_curves(env, lines, env_bands, episodes, out_dir, tag, suffix)
            solves = plot_solve_curves(env, lines, env_bands, out_dir, tag, suffix)
            figures[env].append((tag, bool(drawn), bool(solves)))
    timings.mark("figures")
    held_out = {c["env"] for fam in judged.values() if fam.get("out_of_sample")
                for c in fam["claims"].values()}
    held_out -= {c["env"] for fam in judged.values() if not fam.get("out_of_sample")
                 for c in fam["claims"].values()}
    envs = [e for e in cr.env_order(groups) if e not in held_out]
    envs += [e for e in cr.env_order(groups) if e in held_out]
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
            for tag, drawn, solves in figures[env]:
                parts += [f"![curves](curves_{tag}.png)", ""]
                if drawn:
                    parts += [f"![greedy evaluation](evals_{tag}.png)", ""]
                if solves:
                    parts += [f"![sample efficiency](solves_{tag}.png)", ""]
            parts += [grid_table(env, models, out_dir), "",
                      env_table(env, models, st[env], out_dir), "",
                      metrics_table(env, models, st[env], out_dir), "",
                      "Pairwise comparisons between grid points are not made (a tuning sweep "
                      "chooses, it does not test).", ""]
            parts += [f"![profile](profile_{tag}.png)" for tag, _, _ in figures[env]] + [""]
            continue
        pair_mds = {metric: pairwise_table(env, models, scores[env], metric, pairs[env][metric],
                                           out_dir)
                    for metric in PAIRWISE_METRICS}
        evals_md = ([f"![greedy evaluation](evals_{env}.png)", ""]
                    if any(drawn for _, drawn, _ in figures[env]) else [])
        evals_md += ([f"![sample efficiency](solves_{env}.png)", ""]
                     if any(solves for _, _, solves in figures[env]) else [])
        parts += [f"## {title}", "", f"![curves](curves_{env}.png)", ""] + evals_md + [
                  env_table(env, models, st[env], out_dir), "",
                  metrics_table(env, models, st[env], out_dir), "", pair_mds[PRIMARY], "",
                  "Pairwise under the secondary metrics: "
                  + ", ".join(f"[{m}](pairwise_{env}_{m}.md)" for m in PAIRWISE_METRICS[1:]), "",
                  f"![profile](profile_{env}.png)", ""]
    measures = {fam.get("measure", "performance") for fam in families.values()} or None
    parts += ["## Metrics", "", metric_definitions([s["n"] for e in st.values() for s in e.values()],
                                                   measures), ""]
    table1_md = table1(groups, out_dir)
    parts += ["## Hyperparameters", "", table1_md, ""]
    if " / " in table1_md or paper.get("protocol") or any(has_points(m) for m in groups.values()):
        parts += [table1_models(groups, out_dir), ""]
    parts += ["## Parameters", "", table2(groups, numbers, out_dir), ""]
    if tuning:
        parts += ["## Claims", "", "None judged: this is a tuning sweep, which chooses each "
                  "model's hyperparameters (the grid tables above) and tests nothing; the claims "
                  "are judged on the evaluation sweep (docs/protocol.md).", ""]
    elif paper:
        scores_md = paper_scores(groups, st, numbers, out_dir)
        verdict_md = verdict_section(judged, out_dir, margin)
        power_md = power_table({f: j["family_size"] for f, j in judged.items()}, power_data,
                               out_dir, power_sims, margin)
        comparison = ["# The paper's numbers beside ours", "", scores_md, "", verdict_md,
                      "## Power", "", power_md, ""]
        if extra:   # the v2 study: reported beside the protocol's verdicts
            comparison += ["## How many metrics agree with each verdict", "",
                           agreement_table(agreement, out_dir), "",
                           "## Secondary (not pre-registered): spread and floors", "",
                           spread_table(spread, judged, out_dir), ""]
        comparison = "\n".join(comparison)
        with writing(os.path.join(out_dir, "paper_comparison.md")) as f:
            f.write(comparison)
        parts += ["#" + comparison]   # its title one level down
    with writing(os.path.join(out_dir, "report.md")) as f:
        f.write("\n".join(parts) + "\n")
    with writing(os.path.join(out_dir, "stats.json")) as f:
        json.dump(clean({"cells": st, "pairwise": pairs, "families": judged, "power": power_data,
                         "excluded": {r.rel: r.excluded for r in excluded},
                         **({"unreadable": {r.rel: r.excluded for r in unreadable}}
                            if unreadable else {}),
                         "rule": used_rule(judged, margin), **extra}), f, indent=1, sort_keys=True)
    if memo and not stats.save_memo(memo):
        print(f"report.py: cannot write {memo} (statistics not cached)", file=sys.stderr)
    timings.mark("tables")
    return out_dir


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
