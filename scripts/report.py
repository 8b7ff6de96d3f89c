#!/usr/bin/python3
"""Figures, tables and verdicts of a sweep, from its run folders only.

    /usr/bin/python3 scripts/report.py results/paper10 [--out DIR] [--window 20]
                                       [--paper experiments/paper_results.yaml]

Writes to <sweep>/report/ (or --out):
  curves_<env>.png/.pdf    learning curves in the style of the paper's Figures 2-4: return vs
                           episode, mean over seeds, shaded 95% bootstrap CI, trailing moving
                           average over --window episodes, one line per model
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
  table2.md/.tex           parameter counts, ours beside the paper's
  paper_comparison.md      the paper's numbers beside ours, the verdict rule and the verdicts
  report.md                all of the above on one page;  stats.json  the numbers, as data
Runs that are missing, unfinished, diverged or whose files disagree with their summary.json
(excluded) are listed with the reason, never silently dropped; statistics use the completed,
consistent runs and say how many.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
import metrics as mt  # noqa: E402
import stats  # noqa: E402

BASELINE = "mlp"
PRIMARY = mt.MEASURES["performance"]["primary"]
PAIRWISE_METRICS = [PRIMARY] + mt.MEASURES["performance"]["secondary"]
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


def model_order(models):
    def key(m):
        if m == BASELINE:
            return (0, 0, m)
        digits = "".join(ch for ch in m if ch.isdigit())
        return (1 if m.startswith("mlp") else 2 if m.startswith("cheb") else 3,
                int(digits) if digits else 0, m)
    return sorted(models, key=key)


def count_label(counts):
    """'10' or '8-10': how many seeds / runs stand behind a figure or table."""
    counts = sorted(set(counts))
    if not counts:
        return "0"
    return str(counts[0]) if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"


def usable(runs):
    return [r for r in runs if r.usable]


def iqm_note(counts):
    """What the IQM cuts at the run counts of this table."""
    parts = [f"n = {n}: {stats.iqm_trimmed(n)} per side" for n in sorted(set(counts)) if n]
    return ("IQM = scipy.stats.trim_mean(x, 0.25), which cuts int(n/4) runs from each end ("
            + "; ".join(parts) + ")")


# --------------------------------------------------------------------------------- statistics
def sweep_scores(groups):
    """{env: {model: {metric: np.array over usable runs}}}."""
    return {env: {model: {m: mt.values(usable(runs), m) for m in mt.METRICS}
                  for model, runs in models.items()}
            for env, models in groups.items()}


def cell_stats(runs, scores, base):
    done = usable(runs)
    out = {
        "n": len(done),
        "n_planned": len(runs),
        "not_counted": {r.seed: (f"excluded: {r.excluded}" if r.excluded else r.status)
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
            cell["iqm_ci"] = stats.bootstrap_ci(v, stats.iqm, "iqm")
        if metric.solved is not None:
            solved = scores[name][[bool(metric.solved(r)) for r in done]] if done else v
            cell["solved"] = int(solved.size)
            cell["median"] = float(np.median(v)) if v.size else math.nan
            cell["solved_mean"] = float(np.mean(solved)) if solved.size else math.nan
        out["metrics"][name] = cell
    if base is not None:
        x, y = scores[PRIMARY], base[PRIMARY]
        x, y = x[np.isfinite(x)], y[np.isfinite(y)]
        if x.size and y.size:
            out["vs_baseline"] = {"metric": PRIMARY, "p_x_gt_y": stats.prob_improvement(x, y),
                                  "ci": stats.prob_improvement_ci(x, y), "p": stats.exact_p(x, y)}
    return out


def env_stats(models, scores):
    base = scores.get(BASELINE)
    return {m: cell_stats(runs, scores[m], None if m == BASELINE else base)
            for m, runs in models.items()}


# ------------------------------------------------------------------------------------ figures
def save_figure(fig, ax, stem):
    """Grid, legend, layout; writes stem.png and stem.pdf; returns the paths."""
    import matplotlib.pyplot as plt
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    paths = [f"{stem}.{ext}" for ext in ("png", "pdf")]
    for p in paths:
        # No creation date in the PDF, so a regenerated report is byte-identical.
        fig.savefig(p, dpi=130, metadata={"CreationDate": None} if p.endswith(".pdf") else None)
    plt.close(fig)
    return paths


def plot_curves(env, models, window, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    counts = []
    for model in model_order(models):
        runs = [r for r in usable(models[model]) if len(r.returns) > 0]
        if not runs:
            continue
        n = min(len(r.returns) for r in runs)
        curves = np.stack([stats.moving_average(r.returns[:n], window) for r in runs])
        mean, lo, hi = stats.curve_band(curves)
        x = np.arange(1, n + 1)
        line, = ax.plot(x, mean, label=f"{model} (n={len(runs)})", lw=1.6)
        ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2, lw=0)
        counts.append(len(runs))
    seeds = count_label(counts)
    ax.set_title(f"{cr.env_title(env)}: return per episode, {seeds} seeds per model\n"
                 f"mean over seeds, shaded 95% bootstrap CI; trailing moving average over {window} "
                 f"episodes", fontsize=9)
    ax.set_xlabel("episode")
    ax.set_ylabel("return (unshaped)")
    return save_figure(fig, ax, os.path.join(out_dir, f"curves_{env}"))


def plot_profiles(env, models, scores, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    all_scores = np.concatenate([scores[m][PRIMARY] for m in models])
    all_scores = all_scores[np.isfinite(all_scores)]
    if not all_scores.size:
        return []
    lo, hi = all_scores.min(), all_scores.max()
    pad = 0.05 * (hi - lo if hi > lo else 1.0)
    taus = np.linspace(lo - pad, hi + pad, 200)
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    counts = []
    for model in model_order(models):
        s = scores[model][PRIMARY]
        s = s[np.isfinite(s)]
        if not s.size:
            continue
        frac, blo, bhi = stats.performance_profile(s, taus)
        line, = ax.plot(taus, frac, label=f"{model} (n={s.size})", lw=1.6)
        ax.fill_between(taus, blo, bhi, color=line.get_color(), alpha=0.15, lw=0)
        counts.append(s.size)
    seeds = count_label(counts)
    ax.set_title(f"{cr.env_title(env)}: performance profile ({seeds} runs per model)",
                 fontsize=9)
    ax.set_xlabel(rf"{mt.METRICS[PRIMARY].title} score $\tau$ "
                  f"({mt.METRICS[PRIMARY].definition})", fontsize=8)
    ax.set_ylabel(r"fraction of runs with score > $\tau$")
    return save_figure(fig, ax, os.path.join(out_dir, f"profile_{env}"))


# ------------------------------------------------------------------------------------- tables
def write_table(path_stem, header, rows, caption, notes=""):
    """Writes path_stem.md and .tex; returns the markdown (with the notes below the table)."""
    md = [f"**{caption}**", "", "| " + " | ".join(header) + " |",
          "|" + "|".join("---" for _ in header) + "|"]
    md += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    text = "\n".join(md) + (("\n\n" + notes) if notes else "")
    with open(path_stem + ".md", "w", encoding="utf-8") as f:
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
    with open(path_stem + ".tex", "w", encoding="utf-8") as f:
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
    header = ["model", "params", "n", "last 100 (mean ± std)", "IQM last 100 [95% CI]",
              "greedy final (mean ± std)", "IQM greedy final [95% CI]", "best 100 (mean ± std)",
              "solved: training; greedy", f"P(model > mlp), {mt.METRICS[PRIMARY].title} [95% CI]; exact p",
              "wall s"]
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
             "threshold, with the mean episode. P(model > mlp): unadjusted, descriptive."]
    dropped = []
    for m in model_order(models):
        for seed, status in sorted(st[m]["not_counted"].items()):
            if status.startswith("excluded: "):
                dropped.append(f"- {m} seed {seed}: **excluded**: {status[10:]} (not in the "
                               f"statistics)")
            else:
                dropped.append(f"- {m} seed {seed}: **{status}** (not in the statistics)")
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


def pairwise_table(env, models, scores, metric, out_dir):
    """P(row > column) under `metric`, 95% bootstrap CI, unadjusted exact p marks."""
    order = model_order(models)
    sc = {m: mt.oriented(scores[m][metric][~np.isnan(scores[m][metric])], metric) for m in order}
    header = ["P(row > column)"] + order
    rows, data = [], {}
    for x in order:
        row = [x]
        for y in order:
            if x == y or not sc[x].size or not sc[y].size:
                row.append("-")
                continue
            c = {"p_x_gt_y": stats.prob_improvement(sc[x], sc[y]),
                 "ci": stats.prob_improvement_ci(sc[x], sc[y]), "p": stats.exact_p(sc[x], sc[y])}
            data[f"{x}>{y}"] = c
            mark = (" ▲" if c["p_x_gt_y"] > 0.5 else " ▼") if c["p"] < stats.ALPHA else ""
            row.append(f"{c['p_x_gt_y']:.2f} {fmt_ci(c['ci'], 2)}{mark}")
        rows.append(row)
    suffix = "" if metric == PRIMARY else f"_{metric}"
    md = write_table(os.path.join(out_dir, f"pairwise_{env}{suffix}"), header, rows,
                     f"{cr.env_title(env)}: probability of improvement, {mt.METRICS[metric].title} "
                     f"({count_label(v.size for v in sc.values())} runs per model); ▲ / ▼: "
                     f"exact two-sided p < 0.05, unadjusted (descriptive: verdicts are in the "
                     f"claims tables)")
    return md, data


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
                degrees = sorted({r.config["network"]["degree"] for runs in groups[e].values()
                                  for r in runs if r.config and r.config["network"]["basis"] != "none"})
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
KINDS = {"better": "better", "no_difference": "equal", "less_std": "better"}


def claim_scores(kind, metric, x, y):
    """The two samples a claim compares, oriented so that higher supports the claim's X."""
    x, y = x[~np.isnan(x)], y[~np.isnan(y)]
    if kind == "less_std":   # tighter = closer to its own median
        never = np.isinf(np.concatenate([x, y]))
        if never.any():      # "never" (step budgets): one past the latest finite value
            cap = np.max(np.abs(np.concatenate([x, y])[~never]), initial=0.0) + 1
            x, y = np.clip(x, -cap, cap), np.clip(y, -cap, cap)
        return -np.abs(x - np.median(x)), -np.abs(y - np.median(y))
    return mt.oriented(x, metric), mt.oriented(y, metric)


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


def judge_families(families, scores):
    """Every family with a claim this sweep can test: per metric, Holm over the family's
    claims, then stats.verdict; per claim, robust or not over the primary and secondaries."""
    out = {}
    for fid, fam in families.items():
        claims = fam.get("claims") or {}
        measure = fam.get("measure", "performance")
        testable = {cid: c for cid, c in claims.items()
                    if c["x"] in scores.get(c["env"], {}) and c["y"] in scores.get(c["env"], {})}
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
                sx, sy = claim_scores(c["kind"], metric, xv, yv)
                kinds.append(KINDS[c["kind"]])
                within = c.get("x_within")
                sizes.append(None if within is None or not mt.is_episodes(metric)
                             else bool(np.all(xv[~np.isnan(xv)] <= float(within))))
                if sx.size == 0 or sy.size == 0:
                    comps.append(None)
                    continue
                comp = stats.compare(sx, sy)
                comp["measured"] = describe(c["kind"], metric, xv, yv, c["x"], c["y"])
                if within is not None and mt.is_episodes(metric):
                    late = int(np.sum(xv[~np.isnan(xv)] > float(within)))
                    comp["measured"] += f"; {late}/{sx.size} {c['x']} runs over {within}"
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
    return out


def verdict_table(fid, fam, out_dir):
    primary = mt.MEASURES[fam["measure"]]["primary"]
    header = ["claim (paper)", f"measured ({mt.METRICS[primary].title})", "P(X > Y) [95% CI]",
              "exact p", "p Holm", "TOST p Holm", "verdict", "robust"]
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
    notes = (f"Family `{fid}`: {m} claims tested, Holm over all {m} (exact p and TOST p "
             f"separately). X is the model the claim favours; for a spread claim P(X > Y) is "
             f"P(a run of X lies closer to X's median than a run of Y to Y's). Robust: the same "
             f"verdict under {core} (sensitivity table).")
    if fam["not_run"]:
        notes += f" Not run in this sweep: {', '.join(fam['not_run'])}."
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
    notes = ("(P) primary, (S) secondary: a verdict is robust only if these agree; the other "
             "columns are shown for sensitivity. Holm runs over the family within each column.")
    if any(not mt.is_episodes(m) for m, _ in roles) and fam["measure"] == "efficiency":
        notes += (" Greedy AUC is not an episode count: under it a claim's stated size is not "
                  "checked, only its direction.")
    return write_table(os.path.join(out_dir, f"sensitivity_{fid}"), header, rows,
                       f"{fam['title']}: the verdict under each metric (P(X > Y); Holm-adjusted "
                       f"exact p)", notes)


def power_table(family_sizes, out_dir, sims=20_000):
    rows_data = stats.power_table(ns=(3, 10, 30), family_sizes=[1] + list(family_sizes.values()),
                                  sims=sims)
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
             "[0.36, 0.64]) declares two identical distributions equivalent. With m tests in a "
             "family, one true effect among nulls must pass alpha / m. By symmetry an effect "
             "P(X > Y) = q is as detectable as 1 - q. At 3 seeds no outcome reaches p < 0.05 (the "
             "smallest exact two-sided p is 0.1).")
    return write_table(os.path.join(out_dir, "power"), header, rows,
                       "Power: the effect the exact test detects, by seeds per model", notes), rows_data


def metric_definitions(counts):
    lines = ["| metric | definition | role (final performance / sample efficiency) |", "|---|---|---|"]
    for name, m in mt.METRICS.items():
        roles = [f"{meas}: {role}" for meas in mt.MEASURES for mname, role in mt.measure_metrics(meas)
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


def verdict_section(judged, out_dir):
    parts = ["## Verdicts", "", "The rule (scripts/stats.py `verdict`):", "",
             "> " + stats.VERDICT_RULE.replace("\n", "\n> "), ""]
    for fid, fam in judged.items():
        parts += [f"### {fam['title']}", "", verdict_table(fid, fam, out_dir), "",
                  sensitivity_table(fid, fam, out_dir), ""]
    return "\n".join(parts)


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


def make_report(root, out_dir=None, window=20, paper_path=None, power_sims=20_000):
    out_dir = out_dir or os.path.join(root, "report")
    os.makedirs(out_dir, exist_ok=True)
    runs = cr.load_sweep(root)
    if not runs:
        raise SystemExit(f"report.py: no run folders under {root}")
    excluded = [r for r in runs if r.excluded]
    for r in excluded:
        print(f"report.py: EXCLUDED {r.path}: {r.excluded}", file=sys.stderr)
    groups = cr.group(runs)
    paper = cr.read_yaml_file(paper_path) if paper_path and os.path.exists(paper_path) else {}
    scores = sweep_scores(groups)
    n_used = sum(r.usable for r in runs)
    parts = [f"# Report: {os.path.basename(os.path.normpath(root))}", "",
             f"Runs: {len(runs)} planned or found; {n_used} completed and used, "
             f"{sum(r.status == 'diverged' and not r.excluded for r in runs)} diverged, "
             f"{len(excluded)} excluded (files disagree with summary.json), "
             f"{sum(r.status not in ('completed', 'diverged') and not r.excluded for r in runs)} "
             f"missing or unfinished. Primary metric: {mt.METRICS[PRIMARY].title} "
             f"({mt.METRICS[PRIMARY].definition}).", ""]
    if excluded:
        parts += ["## Excluded runs", "",
                  "chdqn says these finished, but their files disagree with their summary.json; "
                  "they are in no statistic, figure or table:", ""]
        parts += [f"- `{os.path.relpath(r.path, root)}`: {r.excluded}" for r in excluded] + [""]
    st, pairs = {}, {}
    for env in cr.env_order(groups):
        models = groups[env]
        st[env] = env_stats(models, scores[env])
        plot_curves(env, models, window, out_dir)
        plot_profiles(env, models, scores[env], out_dir)
        pair_mds = {}
        pairs[env] = {}
        for metric in PAIRWISE_METRICS:
            pair_mds[metric], pairs[env][metric] = pairwise_table(env, models, scores[env], metric, out_dir)
        parts += [f"## {cr.env_title(env)}", "", f"![curves](curves_{env}.png)", "",
                  env_table(env, models, st[env], out_dir), "",
                  metrics_table(env, models, st[env], out_dir), "", pair_mds[PRIMARY], "",
                  "Pairwise under the secondary metrics: "
                  + ", ".join(f"[{m}](pairwise_{env}_{m}.md)" for m in PAIRWISE_METRICS[1:]), "",
                  f"![profile](profile_{env}.png)", ""]
    parts += ["## Metrics", "", metric_definitions([s["n"] for e in st.values() for s in e.values()]), ""]
    parts += ["## Hyperparameters", "", table1(groups, out_dir), ""]
    parts += ["## Parameters", "", table2(groups, paper, out_dir), ""]
    judged = judge_families(paper.get("families") or {}, scores)
    power_rows = []
    if paper:
        scores_md = paper_scores(groups, st, paper, out_dir)
        verdict_md = verdict_section(judged, out_dir)
        power_md, power_rows = power_table({f: j["family_size"] for f, j in judged.items()}, out_dir,
                                           power_sims)
        comparison = "\n".join(["# The paper's numbers beside ours", "", scores_md, "", verdict_md,
                                "## Power", "", power_md, ""])
        with open(os.path.join(out_dir, "paper_comparison.md"), "w", encoding="utf-8") as f:
            f.write(comparison)
        parts += ["#" + comparison]   # its title one level down
    with open(os.path.join(out_dir, "report.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(parts) + "\n")
    with open(os.path.join(out_dir, "stats.json"), "w", encoding="utf-8") as f:
        json.dump(clean({"cells": st, "pairwise": pairs, "families": judged, "power": power_rows,
                         "excluded": {os.path.relpath(r.path, root): r.excluded for r in excluded},
                         "rule": stats.VERDICT_RULE}), f, indent=1, sort_keys=True)
    return out_dir


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("root", help="sweep folder, e.g. results/paper10")
    ap.add_argument("--out", help="output folder (default: <root>/report)")
    ap.add_argument("--window", type=int, default=20, help="moving-average window (episodes)")
    ap.add_argument("--paper", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..",
                                                    "experiments", "paper_results.yaml"))
    a = ap.parse_args()
    out = make_report(a.root, a.out, a.window, a.paper)
    print(f"report: {os.path.join(out, 'report.md')}")


if __name__ == "__main__":
    main()
