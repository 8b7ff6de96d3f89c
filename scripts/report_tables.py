"""The report's tables (scripts/report.py), each written as .md and .tex (`write_table`): per
env the scores (`env_table`), every metric, the pairwise probabilities of improvement, a tuning
sweep's grid; Table 1 (hyperparameters, per env and per model), Table 2 (parameter counts), the
paper's final scores beside ours; and the per-cell numbers behind them (`cell_stats`,
`pairwise_stats`)."""

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
import metrics as mt  # noqa: E402
import stats  # noqa: E402
from report_build import writing  # noqa: E402
from report_text import (BASELINE, CI_METRICS, PRIMARY, _point_key, count_label, fmt,  # noqa: E402
                         fmt_ci, fmt_p, iqm_note, left_out, model_order, p_name, p_note,
                         seed_ranges, usable)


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
