#!/usr/bin/python3
"""Figures and tables of a sweep, from its run folders only.

    /usr/bin/python3 scripts/report.py results/paper [--out DIR] [--window 20]
                                       [--paper experiments/paper_results.yaml]

Writes to <sweep>/report/ (or --out):
  curves_<env>.png/.pdf    learning curves in the style of the paper's Figures 2-4: return vs
                           episode, mean over seeds, shaded 95% bootstrap CI, trailing moving
                           average over --window episodes, one line per model
  profile_<env>.png/.pdf   performance profiles: fraction of runs whose final score > tau
  table_<env>.md/.tex      per model: final score mean +- std over seeds (the paper's
                           statistic), IQM [95% CI], greedy evaluation, episodes to the solve
                           threshold, P(model > mlp) [95% CI], wall time
  pairwise_<env>.md/.tex   P(row model > column model) [95% CI] for every pair
  table1.md/.tex           hyperparameters actually used (from the resolved configs)
  table2.md/.tex           parameter counts, ours beside the paper's
  paper_comparison.md      the paper's numbers beside ours, and a verdict per claim
  report.md                all of the above on one page;  stats.json  the numbers, as data
Runs that are missing, unfinished or diverged are listed, never silently dropped; statistics use
the completed runs and say how many.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
import stats  # noqa: E402

ENV_TITLES = {"cartpole": "CartPole-v1", "mountaincar": "MountainCar-v0", "acrobot": "Acrobot-v1"}
BASELINE = "mlp"


def fmt(x, digits=1):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}f}"


def fmt_ci(ci, digits=1):
    lo, hi = ci
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "-"
    return f"[{lo:.{digits}f}, {hi:.{digits}f}]"


def model_order(models):
    def key(m):
        if m == BASELINE:
            return (0, 0, m)
        digits = "".join(ch for ch in m if ch.isdigit())
        return (1 if m.startswith("mlp") else 2 if m.startswith("cheb") else 3,
                int(digits) if digits else 0, m)
    return sorted(models, key=key)


def env_order(groups):
    """The paper's environments first, in its order, then any others."""
    return [e for e in ENV_TITLES if e in groups] + [e for e in groups if e not in ENV_TITLES]


def count_label(counts):
    """'10' or '8-10': how many seeds / runs stand behind a figure or table."""
    counts = sorted(set(counts))
    if not counts:
        return "0"
    return str(counts[0]) if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"


def completed(runs):
    return [r for r in runs if r.status == "completed"]


def episodes_to_solve(run):
    v = run.summary.get("solved_at_episode")
    return None if v is None else int(v)


# --------------------------------------------------------------------------------- statistics
def cell_stats(runs, key, baseline_scores=None):
    done = completed(runs)
    scores = np.array([r.final_score for r in done], dtype=float)
    evals = np.array([r.final_eval for r in done], dtype=float)
    evals = evals[np.isfinite(evals)]
    solved = [episodes_to_solve(r) for r in done]
    solved_eps = [s for s in solved if s is not None]
    out = {
        "n": len(done),
        "n_planned": len(runs),
        "not_completed": {r.seed: r.status for r in runs if r.status != "completed"},
        "scores": scores.tolist(),
        "mean": float(np.mean(scores)) if len(scores) else math.nan,
        "std": float(np.std(scores, ddof=1)) if len(scores) > 1 else math.nan,
        "mean_ci": stats.bootstrap_ci(scores, np.mean, stats.rng_for(*key, "mean")),
        "iqm": stats.iqm(scores) if len(scores) else math.nan,
        "iqm_ci": stats.stratified_bootstrap_ci([scores], stats.iqm, stats.rng_for(*key, "iqm")),
        "eval_mean": float(np.mean(evals)) if len(evals) else math.nan,
        "eval_std": float(np.std(evals, ddof=1)) if len(evals) > 1 else math.nan,
        "solved": len(solved_eps),
        "solve_episodes_mean": float(np.mean(solved_eps)) if solved_eps else math.nan,
        "solve_episodes": solved,
        "wall_s": float(np.mean([r.summary.get("wall_s", math.nan) for r in done])) if done else math.nan,
        "parameters": int(done[0].summary.get("parameters")) if done and done[0].summary.get("parameters") else None,
    }
    if baseline_scores is not None and len(scores) and len(baseline_scores):
        p, ci = stats.prob_improvement([scores], [baseline_scores],
                                       stats.rng_for(key[0], key[1], BASELINE))
        out["p_vs_baseline"] = p
        out["p_vs_baseline_ci"] = ci
        out["verdict_vs_baseline"] = stats.verdict(p, ci)
    return out


def env_stats(env, models):
    base = models.get(BASELINE)
    base_scores = np.array([r.final_score for r in completed(base)], float) if base else None
    return {m: cell_stats(runs, (env, m), None if m == BASELINE else base_scores)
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
        runs = [r for r in models[model] if len(r.returns) > 0 and r.status != "missing"]
        if not runs:
            continue
        n = min(len(r.returns) for r in runs)
        curves = np.stack([stats.moving_average(r.returns[:n], window) for r in runs])
        mean, lo, hi = stats.curve_band(curves, stats.rng_for(env, model, "curve"))
        x = np.arange(1, n + 1)
        line, = ax.plot(x, mean, label=f"{model} (n={len(runs)})", lw=1.6)
        ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2, lw=0)
        counts.append(len(runs))
    title = ENV_TITLES.get(env, env)
    seeds = count_label(counts)
    ax.set_title(f"{title}: return per episode, {seeds} seeds per model\n"
                 f"mean over seeds, shaded 95% bootstrap CI; trailing moving average over {window} "
                 f"episodes", fontsize=9)
    ax.set_xlabel("episode")
    ax.set_ylabel("return (unshaped)")
    return save_figure(fig, ax, os.path.join(out_dir, f"curves_{env}"))


def plot_profiles(env, models, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    all_scores = [r.final_score for runs in models.values() for r in completed(runs)]
    if not all_scores:
        return []
    lo, hi = min(all_scores), max(all_scores)
    pad = 0.05 * (hi - lo if hi > lo else 1.0)
    taus = np.linspace(lo - pad, hi + pad, 200)
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    counts = []
    for model in model_order(models):
        scores = [r.final_score for r in completed(models[model])]
        if not scores:
            continue
        frac, blo, bhi = stats.performance_profile(scores, taus, stats.rng_for(env, model, "profile"))
        line, = ax.plot(taus, frac, label=f"{model} (n={len(scores)})", lw=1.6)
        ax.fill_between(taus, blo, bhi, color=line.get_color(), alpha=0.15, lw=0)
        counts.append(len(scores))
    seeds = count_label(counts)
    ax.set_title(f"{ENV_TITLES.get(env, env)}: performance profile ({seeds} runs per model)",
                 fontsize=9)
    ax.set_xlabel(r"final score $\tau$ (mean return, last 100 training episodes)")
    ax.set_ylabel(r"fraction of runs with score > $\tau$")
    return save_figure(fig, ax, os.path.join(out_dir, f"profile_{env}"))


# ------------------------------------------------------------------------------------- tables
def write_table(path_stem, header, rows, caption):
    md = [f"**{caption}**", "", "| " + " | ".join(header) + " |",
          "|" + "|".join("---" for _ in header) + "|"]
    md += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    with open(path_stem + ".md", "w", encoding="utf-8") as f:
        f.write("\n".join(md) + "\n")

    def tex(s):
        return (str(s).replace("\\", "\\textbackslash{}").replace("&", "\\&").replace("%", "\\%")
                .replace("_", "\\_").replace("#", "\\#").replace("±", "$\\pm$")
                .replace(">", "$>$").replace("<", "$<$"))
    lines = ["\\begin{table}[htbp]", "\\centering", f"\\caption{{{tex(caption)}}}",
             "\\begin{tabular}{" + "l" * len(header) + "}", "\\toprule",
             " & ".join(tex(h) for h in header) + " \\\\", "\\midrule"]
    lines += [" & ".join(tex(c) for c in r) + " \\\\" for r in rows]
    lines += ["\\bottomrule", "\\end{tabular}", "\\end{table}"]
    with open(path_stem + ".tex", "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    return "\n".join(md)


def env_table(env, models, st, out_dir):
    header = ["model", "params", "n", "final score (mean ± std)", "IQM [95% CI]",
              "greedy eval (mean ± std)", "episodes to solve (mean; solved/n)",
              "P(model > mlp) [95% CI]", "wall s"]
    rows = []
    for m in model_order(models):
        s = st[m]
        solve = (f"{fmt(s['solve_episodes_mean'], 0)}; {s['solved']}/{s['n']}" if s["n"] else "-")
        p = (f"{s['p_vs_baseline']:.2f} {fmt_ci(s['p_vs_baseline_ci'], 2)} ({s['verdict_vs_baseline']})"
             if "p_vs_baseline" in s else "-")
        rows.append([m, s["parameters"] or "-", f"{s['n']}/{s['n_planned']}",
                     f"{fmt(s['mean'])} ± {fmt(s['std'])}", f"{fmt(s['iqm'])} {fmt_ci(s['iqm_ci'])}",
                     f"{fmt(s['eval_mean'])} ± {fmt(s['eval_std'])}", solve, p, fmt(s["wall_s"], 0)])
    caption = (f"{ENV_TITLES.get(env, env)}: final score = mean return of the last 100 training "
               f"episodes, over seeds")
    md = write_table(os.path.join(out_dir, f"table_{env}"), header, rows, caption)
    notes = []
    for m in model_order(models):
        for seed, status in sorted(st[m]["not_completed"].items()):
            notes.append(f"- {m} seed {seed}: **{status}** (not in the statistics)")
    if notes:
        extra = "\n\nRuns not in the statistics:\n" + "\n".join(notes)
        md += extra
        with open(os.path.join(out_dir, f"table_{env}.md"), "a", encoding="utf-8") as f:
            f.write(extra + "\n")
    return md


def pairwise_table(env, models, out_dir):
    """P(row > column) over final scores, 95% bootstrap CI, for every pair of models."""
    order = model_order(models)
    scores = {m: np.array([r.final_score for r in completed(models[m])], float) for m in order}
    header = ["P(row > column)"] + order
    rows, data = [], {}
    for x in order:
        row = [x]
        for y in order:
            if x == y or not len(scores[x]) or not len(scores[y]):
                row.append("-")
                continue
            p, ci = stats.prob_improvement([scores[x]], [scores[y]], stats.rng_for(env, x, y))
            data[f"{x}>{y}"] = {"p": p, "ci": ci, "verdict": stats.verdict(p, ci)}
            mark = {"better": " ▲", "worse": " ▼"}.get(stats.verdict(p, ci), "")
            row.append(f"{p:.2f} {fmt_ci(ci, 2)}{mark}")
        rows.append(row)
    md = write_table(os.path.join(out_dir, f"pairwise_{env}"), header, rows,
                     f"{ENV_TITLES.get(env, env)}: probability of improvement over final scores "
                     f"({count_label(len(v) for v in scores.values())} runs "
                     f"per model); ▲ / ▼: the 95% CI lies above / below 0.5")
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
        ("solve threshold (window)", lambda c: f"{c['solve']['threshold']} ({c['solve']['window']})"),
    ]
    envs = env_order(groups)
    header = ["hyperparameter"] + [ENV_TITLES.get(e, e) for e in envs]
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
    for e in [e for e in ENV_TITLES if e in groups]:
        for m in model_order(groups[e]):
            ours = next((r.summary.get("parameters") for r in groups[e][m] if r.summary.get("parameters")), None)
            theirs = paper.get("parameters", {}).get(e, {}).get(m)
            check = "-" if ours is None or theirs is None else ("matches" if ours == theirs else f"differs by {ours - theirs:+d}")
            rows.append([ENV_TITLES[e], m, ours if ours is not None else "-",
                         theirs if theirs is not None else "-", check])
    return write_table(os.path.join(out_dir, "table2"), header, rows,
                       "Table 2: trainable parameters (docs/networks.md explains the differences)")


# ------------------------------------------------------------------------- paper comparison
CLAIM_VERDICTS = {"better": "reproduced", "worse": "contradicted", "inconclusive": "inconclusive"}


def judge_claim(claim, groups):
    env, kind, x, y = claim["env"], claim["kind"], claim["x"], claim["y"]
    rng = stats.rng_for(env, x, y, kind)
    if env not in groups or x not in groups[env] or y not in groups[env]:
        return {"verdict": "not run", "measured": "-"}
    xs = np.array([r.final_score for r in completed(groups[env][x])], float)
    ys = np.array([r.final_score for r in completed(groups[env][y])], float)
    if len(xs) == 0 or len(ys) == 0:
        return {"verdict": "no data", "measured": "-"}
    if kind == "greater":
        p, ci = stats.prob_improvement([xs], [ys], stats.rng_for(env, x, y))
        verdict = CLAIM_VERDICTS.get(stats.verdict(p, ci), "n/a")
        measured = (f"{x} {fmt(np.mean(xs))} vs {y} {fmt(np.mean(ys))}; P({x} > {y}) = {p:.2f} "
                    f"{fmt_ci(ci, 2)} (n = {len(xs)}, {len(ys)})")
        return {"verdict": verdict, "measured": measured, "p": p, "ci": ci}
    if kind == "less_std":
        sx = float(np.std(xs, ddof=1)) if len(xs) > 1 else math.nan
        sy = float(np.std(ys, ddof=1)) if len(ys) > 1 else math.nan
        ci = stats.std_ratio_ci(xs, ys, rng)
        verdict = ("reproduced" if ci[1] < 1 else "contradicted" if ci[0] > 1 else "inconclusive")
        return {"verdict": verdict, "measured": f"std {x} {fmt(sx)} vs {y} {fmt(sy)}; ratio 95% CI {fmt_ci(ci, 2)}"}
    if kind == "solve_faster":
        budget = max((r.summary.get("episodes", 0) for r in completed(groups[env][x]) + completed(groups[env][y])), default=0)
        ex = np.array([episodes_to_solve(r) or math.inf for r in completed(groups[env][x])], float)
        ey = np.array([episodes_to_solve(r) or math.inf for r in completed(groups[env][y])], float)
        p, ci = stats.prob_improvement([-ex], [-ey], rng)  # fewer episodes is better
        verdict = CLAIM_VERDICTS.get(stats.verdict(p, ci), "n/a")
        # The paper's size of the effect, if the claim states one: x solves within `x_within`
        # episodes. The direction alone does not reproduce a claim about its size.
        within = claim.get("x_within")
        if verdict == "reproduced" and within is not None and not np.all(ex <= float(within)):
            late = int(np.sum(ex > float(within)))
            verdict = f"direction reproduced; size not ({late}/{len(ex)} {x} runs need more than {within} episodes)"

        def show(e):
            solved = [int(v) for v in e if math.isfinite(v)]
            return f"{len(solved)}/{len(e)} solved" + (f", mean {np.mean(solved):.0f} episodes" if solved else "")
        return {"verdict": verdict,
                "measured": f"{x}: {show(ex)}; {y}: {show(ey)} (budget {budget} episodes); "
                            f"P({x} faster) = {p:.2f} {fmt_ci(ci, 2)}"}
    return {"verdict": "unknown claim kind", "measured": "-"}


def paper_comparison(groups, st, paper, out_dir):
    lines = ["# The paper's numbers beside ours", ""]
    header = ["env", "model", "paper final score", "ours: mean ± std (n)", "ours: IQM [95% CI]"]
    rows = []
    for e in [e for e in ENV_TITLES if e in groups]:
        ps = paper.get(e, {})
        for m in model_order(groups[e]):
            p = ps.get("final_score", {}).get(m)
            pstd = ps.get("final_score_std", {}).get(m)
            ptxt = "-" if p is None else (f"{p}" + (f" ± {pstd}" if pstd is not None else ""))
            s = st[e][m]
            rows.append([ENV_TITLES[e], m, ptxt, f"{fmt(s['mean'])} ± {fmt(s['std'])} ({s['n']})",
                         f"{fmt(s['iqm'])} {fmt_ci(s['iqm_ci'])}"])
    lines.append(write_table(os.path.join(out_dir, "paper_scores"), header, rows,
                             "Final scores: the paper's vs ours"))
    lines += ["", "## Claims", "",
              "Test: P(X > Y) over final scores with a 95% bootstrap CI; reproduced if the CI lies "
              "above 0.5, contradicted if below, inconclusive if it contains 0.5.", "",
              "| claim (paper) | measured here | verdict |", "|---|---|---|"]
    verdicts = {}
    for cid, claim in paper.get("claims", {}).items():
        j = judge_claim(claim, groups)
        verdicts[cid] = {"text": claim["text"], **{k: v for k, v in j.items() if k in ("verdict", "measured")}}
        lines.append(f"| {claim['text']} | {j['measured']} | **{j['verdict']}** |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(out_dir, "paper_comparison.md"), "w", encoding="utf-8") as f:
        f.write(text)
    return text, verdicts


# ---------------------------------------------------------------------------------------- main
def make_report(root, out_dir=None, window=20, paper_path=None):
    out_dir = out_dir or os.path.join(root, "report")
    os.makedirs(out_dir, exist_ok=True)
    runs = cr.load_sweep(root)
    if not runs:
        raise SystemExit(f"report.py: no run folders under {root}")
    groups = cr.group(runs)
    paper = cr.read_yaml_file(paper_path) if paper_path and os.path.exists(paper_path) else {}
    pairs = {}
    st, parts = {}, [f"# Report: {os.path.basename(os.path.normpath(root))}", "",
                     f"Runs: {len(runs)} planned or found; "
                     f"{sum(r.status == 'completed' for r in runs)} completed, "
                     f"{sum(r.status == 'diverged' for r in runs)} diverged, "
                     f"{sum(r.status not in ('completed', 'diverged') for r in runs)} missing or unfinished. "
                     f"Final score: mean return over the last 100 training episodes (unshaped).", ""]
    envs = env_order(groups)
    for env in envs:
        models = groups[env]
        st[env] = env_stats(env, models)
        plot_curves(env, models, window, out_dir)
        plot_profiles(env, models, out_dir)
        pair_md, pairs[env] = pairwise_table(env, models, out_dir)
        parts += [f"## {ENV_TITLES.get(env, env)}", "", f"![curves](curves_{env}.png)", "",
                  env_table(env, models, st[env], out_dir), "", pair_md, "",
                  f"![profile](profile_{env}.png)", ""]
    parts += ["## Hyperparameters", "", table1(groups, out_dir), ""]
    parts += ["## Parameters", "", table2(groups, paper, out_dir), ""]
    verdicts = {}
    if paper:
        text, verdicts = paper_comparison(groups, st, paper, out_dir)
        parts += [text]
    with open(os.path.join(out_dir, "report.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(parts) + "\n")

    def clean(o):
        if isinstance(o, float):
            return o if math.isfinite(o) else None
        if isinstance(o, dict):
            return {str(k): clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        return o
    with open(os.path.join(out_dir, "stats.json"), "w", encoding="utf-8") as f:
        json.dump(clean({"cells": st, "pairwise": pairs, "claims": verdicts}), f, indent=1,
                  sort_keys=True)
    return out_dir


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("root", help="sweep folder, e.g. results/paper")
    ap.add_argument("--out", help="output folder (default: <root>/report)")
    ap.add_argument("--window", type=int, default=20, help="moving-average window (episodes)")
    ap.add_argument("--paper", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..",
                                                    "experiments", "paper_results.yaml"))
    a = ap.parse_args()
    out = make_report(a.root, a.out, a.window, a.paper)
    print(f"report: {os.path.join(out, 'report.md')}")


if __name__ == "__main__":
    main()
