"""The report's figures (scripts/report.py): learning curves, performance profiles, greedy
evaluation and sample-efficiency curves, one set per env (per env and model in a tuning sweep),
as .png and .pdf. A figure whose previous files already hold what its data draw is linked from
the previous report, not drawn again (report_cache)."""

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
import metrics as mt  # noqa: E402
import report_cache as cache  # noqa: E402
import stats  # noqa: E402
from report_build import previous_of, reuse, writing  # noqa: E402
from report_text import PRIMARY, count_label, fmt, has_points, model_order, usable  # noqa: E402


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


def new_figure(stem, key, size=(7.0, 4.2)):
    """(fig, ax) to draw the figure `key` into, or None when the previous report's stem.png/.pdf
    already hold it (then they are linked into the report being built, `reuse`)."""
    previous = previous_of(stem)
    if previous and cache.figure_current(previous, key):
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
        cache.record(key, paths)
    return paths


def plot_curves(env, models, bands, window, out_dir, tag=None, suffix=""):
    """bands: {line label: cells.band(...) or None} (`models`: the line labels, in order): mean
    and band per line, one line each however many seeds stand behind it; written to
    curves_<tag>. Not redrawn when the files already hold this figure."""
    stem = os.path.join(out_dir, f"curves_{tag or env}")
    order = list(models) if tag else model_order(models)
    drawn = [(m, bands[m]) for m in order if bands.get(m) is not None]
    key = cache.figure_key("curves", env, window, *[x for m, b in drawn for x in
                                              (m, b["runs"], b["mean"], b["lo"], b["hi"])])
    if tag:
        key = cache.figure_key("curves-set", key, suffix)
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
    key = cache.figure_key("profile", env, *[x for m in order
                                       for x in (m, np.sort(scores[m][PRIMARY]))])
    if tag:
        key = cache.figure_key("profile-set", key, suffix)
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
    key = cache.figure_key("evals", env, suffix, episodes,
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
    key = cache.figure_key("solves", env, suffix,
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


def env_figures(env, models, bands, scores, eval_bands, window, out_dir):
    """Every figure of one env: learning curves and performance profiles, then greedy
    evaluation and sample efficiency where the runs have fixed-step evaluations, one set per
    `figure_sets` entry. models: {cell label: records}; bands: {(env, cell): curve band}
    (cells.py); scores: {cell: {metric: values}}; eval_bands: {(env, cell): `eval_band`}.
    Returns [(tag, greedy evaluation drawn, sample efficiency drawn)] per set."""
    episodes = sorted({r.config.get("evaluation", {}).get("episodes") for runs in models.values()
                       for r in runs if r.config} - {None})
    episodes = episodes[0] if len(episodes) == 1 else None
    out = []
    for tag, suffix, lines in figure_sets(env, models):
        if has_points(models):
            plot_curves(env, list(lines), {n: bands.get((env, c)) for n, c in lines.items()},
                        window, out_dir, tag, suffix)
            plot_profiles(env, list(lines), {n: scores[c] for n, c in lines.items()},
                          out_dir, tag, suffix)
        else:
            plot_curves(env, models, {m: bands.get((env, m)) for m in models}, window, out_dir)
            plot_profiles(env, models, scores, out_dir)
        env_bands = {c: eval_bands.get((env, c)) for c in lines.values()}
        drawn = plot_eval_curves(env, lines, env_bands, episodes, out_dir, tag, suffix)
        solves = plot_solve_curves(env, lines, env_bands, out_dir, tag, suffix)
        out.append((tag, bool(drawn), bool(solves)))
    return out
