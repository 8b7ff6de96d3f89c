"""What the report's figures, tables and claims write alike (scripts/report.py): the baseline
and the primary metric, number formats, the model order, run counts, the p-value notes."""

import itertools
import math
import os
import sys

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
