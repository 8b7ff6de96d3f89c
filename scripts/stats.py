"""Statistics for few-seed RL comparisons (numpy only), following rliable (Agarwal et al. 2021,
"Deep RL at the Edge of the Statistical Precipice"):

* interquartile mean (IQM): mean of the middle 50% of runs (scipy.stats.trim_mean(x, 0.25));
* 95% stratified-bootstrap confidence intervals: resample runs with replacement within each
  task (environment), recompute the statistic, take the 2.5 / 97.5 percentiles;
* probability of improvement P(X > Y) = P(a run of X scores higher than a run of Y), ties
  counting 1/2 (the Mann-Whitney U statistic / (n m)), averaged over tasks, with a bootstrap CI;
  "X beats Y" is claimed when the whole 95% CI of P(X > Y) lies above 0.5;
* performance profiles: the fraction of runs scoring above tau, for a grid of tau.

Every function takes a numpy Generator; the report seeds one per estimate (`rng_for`), so a
regenerated report gives the same numbers.
"""

import math
import zlib

import numpy as np

N_BOOT = 2000


def rng_for(*keys):
    """A generator seeded by what is being estimated (e.g. env, model X, model Y), so every
    number in a report is the same however many other numbers the report computes first."""
    return np.random.default_rng(zlib.crc32("|".join(str(k) for k in keys).encode()))


def trim_mean(x, proportion=0.25):
    x = np.sort(np.asarray(x, dtype=float).ravel())
    n = len(x)
    if n == 0:
        return math.nan
    cut = int(proportion * n)
    return float(np.mean(x[cut:n - cut]))


def iqm(x):
    return trim_mean(x, 0.25)


def _ci(samples, alpha=0.05):
    samples = np.asarray(samples, dtype=float)
    samples = samples[np.isfinite(samples)]
    if len(samples) == 0:
        return (math.nan, math.nan)
    return (float(np.percentile(samples, 100 * alpha / 2)),
            float(np.percentile(samples, 100 * (1 - alpha / 2))))


def bootstrap_ci(x, stat, rng, n_boot=N_BOOT):
    """95% percentile bootstrap CI of stat(x) over runs."""
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return (math.nan, math.nan)
    if len(x) == 1:
        return (float(x[0]), float(x[0]))
    idx = rng.integers(0, len(x), size=(n_boot, len(x)))
    return _ci([stat(x[i]) for i in idx])


def stratified_bootstrap_ci(tasks, stat, rng, n_boot=N_BOOT):
    """tasks: list of arrays (runs of one method per task). stat gets the concatenation."""
    tasks = [np.asarray(t, dtype=float) for t in tasks if len(t) > 0]
    if not tasks:
        return (math.nan, math.nan)
    samples = []
    for _ in range(n_boot):
        parts = [t[rng.integers(0, len(t), size=len(t))] for t in tasks]
        samples.append(stat(np.concatenate(parts)))
    return _ci(samples)


def std_ratio_ci(x, y, rng, n_boot=N_BOOT):
    """95% bootstrap CI of std(X) / std(Y) over runs (sample standard deviations)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    samples = []
    for _ in range(n_boot):
        bx = x[rng.integers(0, len(x), len(x))]
        by = y[rng.integers(0, len(y), len(y))]
        sdy = np.std(by, ddof=1) if len(by) > 1 else math.nan
        samples.append(np.std(bx, ddof=1) / sdy if sdy > 0 else math.nan)
    return _ci(samples)


def prob_improvement_one(x, y):
    """P(X > Y) for one task: mean over all pairs of [x > y] + 0.5 [x == y]."""
    x = np.asarray(x, dtype=float)[:, None]
    y = np.asarray(y, dtype=float)[None, :]
    if x.size == 0 or y.size == 0:
        return math.nan
    return float(np.mean((x > y) + 0.5 * (x == y)))


def prob_improvement(xs, ys, rng, n_boot=N_BOOT):
    """P(X > Y) averaged over tasks, with a 95% stratified-bootstrap CI.

    xs, ys: lists (one entry per task) of run scores of X and of Y."""
    pairs = [(np.asarray(x, float), np.asarray(y, float)) for x, y in zip(xs, ys)
             if len(x) > 0 and len(y) > 0]
    if not pairs:
        return math.nan, (math.nan, math.nan)
    point = float(np.mean([prob_improvement_one(x, y) for x, y in pairs]))
    samples = []
    for _ in range(n_boot):
        vals = []
        for x, y in pairs:
            xb = x[rng.integers(0, len(x), size=len(x))]
            yb = y[rng.integers(0, len(y), size=len(y))]
            vals.append(prob_improvement_one(xb, yb))
        samples.append(np.mean(vals))
    return point, _ci(samples)


def verdict(p, ci):
    """The stated test: X beats Y if the 95% CI of P(X > Y) excludes 0.5."""
    lo, hi = ci
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "n/a"
    if lo > 0.5:
        return "better"
    if hi < 0.5:
        return "worse"
    return "inconclusive"


def performance_profile(scores, taus, rng, n_boot=N_BOOT):
    """Fraction of runs with score > tau, and its 95% bootstrap band (over runs)."""
    s = np.asarray(scores, dtype=float)
    taus = np.asarray(taus, dtype=float)
    if len(s) == 0:
        nan = np.full(len(taus), math.nan)
        return nan, nan, nan
    frac = (s[:, None] > taus[None, :]).mean(axis=0)
    idx = rng.integers(0, len(s), size=(n_boot, len(s)))
    boot = (s[idx][:, :, None] > taus[None, None, :]).mean(axis=1)
    return frac, np.percentile(boot, 2.5, axis=0), np.percentile(boot, 97.5, axis=0)


def moving_average(x, window):
    """Trailing mean over the last `window` values (shorter at the start)."""
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return x
    c = np.cumsum(np.insert(x, 0, 0.0))
    n = np.arange(1, len(x) + 1)
    lo = np.maximum(0, n - window)
    return (c[n] - c[lo]) / (n - lo)


def curve_band(curves, rng, n_boot=500):
    """Mean over seeds per episode and its 95% bootstrap CI (curves: [seeds, episodes])."""
    curves = np.asarray(curves, dtype=float)
    mean = curves.mean(axis=0)
    if curves.shape[0] < 2:
        return mean, mean, mean
    idx = rng.integers(0, curves.shape[0], size=(n_boot, curves.shape[0]))
    boot = curves[idx].mean(axis=1)
    return mean, np.percentile(boot, 2.5, axis=0), np.percentile(boot, 97.5, axis=0)
