"""Statistics for few-seed RL comparisons: numpy-vectorised, scipy.stats where it has the test.

Everything compares two samples of per-run scores, X and Y (one number per seed), oriented so
that higher is better (report.py negates "episodes to solve" before it gets here).

* P(X > Y): the probability that a run of X scores above a run of Y, ties counting 1/2, i.e. the
  Mann-Whitney U statistic / (n m) (Vargha and Delaney's A). 0.5 means no difference.
* `p_value`: the two-sided p-value of P(X > Y) = 1/2 that the verdicts use: `exact_p` when
  both samples have at most EXACT_MAX = 50 runs, else `asymptotic_p` (the normal
  approximation of the Mann-Whitney U with tie and continuity corrections,
  scipy.stats.mannwhitneyu(method="asymptotic")). The two agree closely where both are computed
  (tested at n = 30-50 per side, with and without ties), and exact enumeration is infeasible at
  sweep scale (1,000 runs per side with ties: a 24 GB table).
* `exact_p`: its exact two-sided p-value under the permutation null (X and Y exchangeable).
  Without ties: scipy.stats.mannwhitneyu(method="exact"). With ties scipy's "exact" ignores
  them, so we compute the exact permutation distribution of the midrank sum (conditional on the
  tie pattern) by dynamic programming over the pooled midranks: the same p-value as
  scipy.stats.permutation_test with every one of the C(n+m, n) splits enumerated (tested), at
  any n, with no Monte-Carlo error and no random seed. Two-sided = 2 min(P(R <= r), P(R >= r)),
  capped at 1 (scipy's definition for both functions).
* `holm`: Holm-Bonferroni adjusted p-values within one family:
  statsmodels.stats.multitest.multipletests(method="holm") over its finite p-values.
* `tost`: equivalence of X and Y within the margin P(X > Y) in [0.36, 0.64] (Vargha and Delaney's
  "medium" effect A = 0.64, and its mirror) unless the claims file gives another (the v2
  protocol: [0.29, 0.71]): two one-sided Brunner-Munzel tests. See `tost`.
* `bootstrap_ci`, `prob_improvement_ci`, `std_ratio_ci`: 95% percentile-bootstrap intervals from
  20,000 resamples, vectorised. The generator is seeded from the data themselves (`data_rng`:
  a hash of the sorted score bytes and the statistic's name), so the same data give the same
  interval in every report, whichever sweep or model label they come from.
* `iqm`: scipy.stats.trim_mean(x, 0.25), which cuts int(0.25 n) runs from each end: n = 3 cuts
  none (the plain mean), n = 4 one per side (middle 50%), n = 10 two per side (the middle 6 of
  10, 60%), n = 30 seven per side (the middle 16 of 30, 53%). `iqm_trimmed(n)` says how many.
* `power_table`: the P(X > Y) the exact test detects with 80% power, and how often identical
  distributions come out equivalent, by simulation (normal shift model).
* `spread_comparison`: a secondary, not pre-registered look at spread that decides no verdict:
  Brown-Forsythe (scipy.stats.levene, center="median"), Fisher's exact test on the runs at a
  bound of the score (a floor such as MountainCar's -200), SD(X) / SD(Y) with a bootstrap CI.
* `verdict`: the only place numbers become verdict words (the rule is in its docstring;
  `verdict_rule(margin, claims)` gives its text at a margin, VERDICT_RULE at the default).

Bootstrap intervals are descriptive; verdicts come from the p-values and the TOST only.

Cost at sweep scale (1,000 runs per model): P(X > Y), the placements and the bootstrap of
P(X > Y) run in O(n + m) per resample from sorted samples and per-resample counts, with the same
draws and bit-identical results as the pair-matrix forms they replace; the IQM bootstrap of more
than EXACT_MAX runs computes each resample's trimmed mean from its counts (the same resamples
as `bootstrap_ci`, equal to scipy's trim_mean up to float rounding). Expensive results (bootstrap
intervals, the power table) are memoised by a hash of their inputs and of this file (`memoised`):
report.py keeps them in <sweep>/.stats_cache.json, and `deferred` collects a whole report's
misses first so that they can be computed in parallel.
"""

import contextlib
import functools
import gc
import hashlib
import json
import math
import os

import numpy as np
from scipy import special
from scipy import stats as sps

ALPHA = 0.05
MARGIN = (0.36, 0.64)   # equivalence margin on P(X > Y): Vargha-Delaney "medium", A = 0.64
N_BOOT = 20_000
EXACT_MAX = 50          # exact p-values (and index-gathering IQM bootstraps) up to 50 runs per side
CHUNK = 1 << 15         # elements per block of the bootstrap loops (256 KB of float64: blocks
                        # of MBs cost 3x the time in page faults on this VM)


# ------------------------------------------------------------------------------------ memo
def _source_hash():
    with open(os.path.abspath(__file__), "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()[:16]


CODE_VERSION = _source_hash()   # memo entries made by other code are not reused
_memo = {}                      # key -> result of a memoised function
_used = set()                   # keys looked up or computed in this process (what is saved)
_pending = None                 # while `deferred` records: key -> (function name, args)
_memoised = {}                  # function name -> the undecorated function


def _key_part(a):
    if isinstance(a, np.ndarray):
        return b"a%s%s|" % (str(a.dtype).encode(), str(a.shape).encode()) + a.tobytes()
    if isinstance(a, bytes):
        return b"b%d|" % len(a) + a
    return b"r" + repr(a).encode() + b"|"


def memoised(placeholder):
    """Memoise a deterministic function of arrays, bytes and plain values by a SHA-256 of its
    name, its arguments and CODE_VERSION. While `deferred` is recording, a miss is recorded and
    `placeholder` returned instead of computing."""
    def wrap(fn):
        name = fn.__name__
        _memoised[name] = fn

        @functools.wraps(fn)
        def call(*args):
            h = hashlib.sha256(CODE_VERSION.encode() + name.encode())
            for a in args:
                h.update(_key_part(a))
            key = h.hexdigest()
            _used.add(key)
            if key in _memo:
                return _memo[key]
            if _pending is not None:
                _pending[key] = (name, args)
                return placeholder
            _memo[key] = fn(*args)
            return _memo[key]
        return call
    return wrap


def memo_get(key):
    """The memoised value under `key` (a caller's own hash), or None; kept in the saved memo."""
    _used.add(key)
    return _memo.get(key)


def memo_put(key, value):
    """Memoises a JSON-able `value` under a caller's own `key`."""
    _used.add(key)
    _memo[key] = value


def _compute(item):
    key, (name, args) = item
    return key, _memoised[name](*args)


class Deferred:
    """What `deferred` recorded: `misses`, the number of results computed on leaving it (0:
    everything the block asked for was memoised, so what it computed is real)."""
    misses = 0


@contextlib.contextmanager
def deferred(pool=None):
    """Inside the block, memoised functions record their misses and return placeholders; on
    exit the misses are computed (with `pool.imap_unordered` if a pool is given) and memoised, so
    running the same code again returns real results without recomputing anything. Yields a
    `Deferred`."""
    global _pending
    _pending = {}
    record = Deferred()
    try:
        yield record
        items = sorted(_pending.items(), key=lambda kv: kv[1][0] != "_power_table")
    finally:
        _pending = None
    record.misses = len(items)
    results = (pool.imap_unordered(_compute, items) if pool is not None and len(items) > 1
               else map(_compute, items))
    for key, value in results:
        _memo[key] = value


def _jsonable(v):
    return list(v) if isinstance(v, tuple) else v


def load_memo(path):
    """Adds the entries of a memo file written by `save_memo` with this CODE_VERSION."""
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError):
        return 0
    if not isinstance(data, dict) or data.get("code") != CODE_VERSION:
        return 0
    try:   # a damaged file is ignored whole (its entries are computed again)
        entries = {key: tuple(value) if kind == "tuple" else value
                   for key, (kind, value) in data.get("entries", {}).items()}
    except (AttributeError, TypeError, ValueError):
        return 0
    for key, value in entries.items():
        _memo.setdefault(key, value)
    return len(entries)


def save_memo(path):
    """Writes the entries used in this process (looked up or computed) to `path`, atomically;
    entries nobody asked for any more are dropped. Returns False if the file cannot be written."""
    entries = {k: ["tuple" if isinstance(_memo[k], tuple) else "value", _jsonable(_memo[k])]
               for k in sorted(_used) if k in _memo}
    tmp = f"{path}.{os.getpid()}.tmp"
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump({"code": CODE_VERSION, "entries": entries}, f)
        os.replace(tmp, path)
    except OSError:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        return False
    return True


# ------------------------------------------------------------------------------------ seeding
def data_rng(name, *samples):
    """A generator seeded by the statistic's name and the data it is computed from.

    The seed is a SHA-256 of `name` and of each sample's sorted float64 bytes (in argument
    order, so P(X > Y) and P(Y > X) get different streams), hence independent of run order,
    model labels and of whatever else the report computes."""
    h = hashlib.sha256(name.encode())
    for s in samples:
        a = np.sort(np.asarray(s, dtype=np.float64).ravel()) + 0.0   # -0.0 -> 0.0
        h.update(b"|%d|" % a.size)
        h.update(a.tobytes())
    return np.random.default_rng(int.from_bytes(h.digest()[:8], "little"))


def _sample(x):
    """A 1-D float sample, sorted: results then do not depend on the order of the runs."""
    return np.sort(np.asarray(x, dtype=float).ravel())


# ----------------------------------------------------------------------------- point estimates
def iqm_trimmed(n):
    """How many runs scipy.stats.trim_mean(x, 0.25) cuts from each end of n runs."""
    return int(0.25 * n)


def iqm(x, axis=None):
    """Interquartile mean with scipy.stats.trim_mean semantics: int(0.25 n) cut per side."""
    x = np.asarray(x, dtype=float)
    if axis is None:
        x = x.ravel()
        return math.nan if x.size == 0 else float(sps.trim_mean(x, 0.25))
    return sps.trim_mean(x, 0.25, axis=axis)


def _below_and_tied(x, y):
    """For y sorted (x in any order): how many y lie below each x_i, and how many equal it."""
    lo = np.searchsorted(y, x, "left")
    return lo, np.searchsorted(y, x, "right") - lo


def prob_improvement(x, y):
    """P(X > Y) = mean over all pairs of [x > y] + 1/2 [x == y] (= U / (n m)).

    From the sorted samples in O((n + m) log m): the pair sum is an exact multiple of 1/2, so the
    value is bit-identical to averaging the n x m pair matrix."""
    x, y = _sample(x), _sample(y)
    if x.size == 0 or y.size == 0:
        return math.nan
    below, tied = _below_and_tied(x, y)
    return float((below.sum() + 0.5 * tied.sum()) / (x.size * y.size))


# ------------------------------------------------------------------------------ exact p-value
def _subset_sum_counts(values, k):
    """counts[s] = number of k-element subsets of `values` (non-negative ints) summing to s."""
    values = np.asarray(values, dtype=np.int64)
    top = int(np.sort(values)[::-1][:k].sum())
    dp = np.zeros((k + 1, top + 1))
    dp[0, 0] = 1.0
    for v in values:
        nxt = dp.copy()
        if v == 0:
            nxt[1:, :] += dp[:-1, :]
        else:
            nxt[1:, v:] += dp[:-1, :top + 1 - v]
        dp = nxt
    return dp[k]


def exact_p(x, y):
    """Exact two-sided p-value of P(X > Y) = 1/2 under the permutation null.

    No ties: scipy.stats.mannwhitneyu(method="exact"). Ties: the exact conditional distribution
    of the sum of X's pooled midranks over all C(n+m, n) splits (subset-sum counts over the
    doubled midranks, which are integers), p = 2 min(P(R <= r), P(R >= r)) capped at 1: what
    scipy.stats.permutation_test computes by full enumeration, without enumerating."""
    x, y = _sample(x), _sample(y)
    n, m = x.size, y.size
    if n == 0 or m == 0:
        return math.nan
    pooled = np.concatenate([x, y])
    if np.unique(pooled).size == pooled.size:
        return float(sps.mannwhitneyu(x, y, alternative="two-sided", method="exact").pvalue)
    ranks2 = np.rint(2 * sps.rankdata(pooled)).astype(np.int64)   # doubled midranks: integers
    cells = (n + 1) * (int(np.sort(ranks2)[::-1][:n].sum()) + 1)
    if cells > 5e7:
        raise ValueError(f"exact_p: {n} vs {m} tied runs need a {8 * cells / 1e9:.1f} GB table; "
                         f"use p_value (normal approximation beyond {EXACT_MAX} runs per side)")
    observed = int(ranks2[:n].sum())
    counts = _subset_sum_counts(ranks2, n)
    total = special.comb(n + m, n)
    less = counts[:observed + 1].sum() / total
    greater = counts[observed:].sum() / total
    return float(min(1.0, 2 * min(less, greater)))


def asymptotic_p(x, y):
    """Two-sided p of P(X > Y) = 1/2 from the normal approximation of the Mann-Whitney U, with
    the tie correction of its variance and a continuity correction of 1/2:
    scipy.stats.mannwhitneyu(method="asymptotic"). 1 when every value is tied."""
    x, y = _sample(x), _sample(y)
    if x.size == 0 or y.size == 0:
        return math.nan
    if x[0] == x[-1] == y[0] == y[-1]:
        return 1.0
    return float(sps.mannwhitneyu(x, y, alternative="two-sided", method="asymptotic").pvalue)


def p_method(n, m):
    """Which p-value `p_value` gives for n vs m runs: "exact" or "normal approximation"."""
    return "exact" if max(n, m) <= EXACT_MAX else "normal approximation"


def p_value(x, y):
    """The p-value the verdicts use: `exact_p` up to EXACT_MAX = 50 runs per side, else
    `asymptotic_p` (`p_method` names which)."""
    x, y = _sample(x), _sample(y)
    if p_method(x.size, y.size) == "exact":
        return exact_p(x, y)
    return asymptotic_p(x, y)


# ----------------------------------------------------------------------------- Holm-Bonferroni
def holm(pvalues):
    """Holm-Bonferroni adjusted p-values: statsmodels.stats.multitest.multipletests(
    method="holm") over the family given, NaNs left out (multipletests would count them as tests).

    p_(i) sorted ascending, m tests: adjusted p_(i) = max_{j <= i} min(1, (m - j + 1) p_(j)).
    The same bits as the hand-written step-down this replaced, on every family of the committed
    reports and on random families with ties (scripts/tests/test_stats.py). Imported here, on
    first use: statsmodels brings pandas (about 370 modules), which only a judged family needs.
    statsmodels before 0.14 (Debian 12 has 0.13.5) runs a full gc.collect() in every Holm call
    (removed upstream, statsmodels pull request 8671): about 60-90 ms at a report's heap, 14.7 s
    of the v2 report's 58 s (168 calls). The objects that exist are frozen for the call
    (gc.freeze), so that collection scans only the call's own."""
    from statsmodels.stats.multitest import multipletests
    p = np.asarray(pvalues, dtype=float)
    out = np.full(p.shape, math.nan)
    ok = np.flatnonzero(np.isfinite(p))
    if ok.size:
        gc.freeze()
        try:
            out[ok] = multipletests(p[ok], method="holm")[1]
        finally:
            gc.unfreeze()
    return out


# --------------------------------------------------------------------------- equivalence test
def _placements(x, y):
    """Per-run placements: px[i] = P(x_i > Y) and py[j] = P(y_j < X), ties 1/2 (..., n) (..., m).

    1-D samples take O((n + m) log) counts (bit-identical: the sums are exact multiples of
    1/2); stacks of samples (the power simulation) the pair matrix."""
    if x.ndim == 1 and y.ndim == 1:
        below, tied = _below_and_tied(x, np.sort(y))
        xs = np.sort(x)
        above, y_tied = _below_and_tied(-y, -xs[::-1])
        return (below + 0.5 * tied) / y.size, (above + 0.5 * y_tied) / x.size
    gt = (x[..., :, None] > y[..., None, :]) + 0.5 * (x[..., :, None] == y[..., None, :])
    return gt.mean(axis=-1), gt.mean(axis=-2)


def brunner_munzel(x, y):
    """Brunner-Munzel estimate of P(X > Y), its standard error and df, vectorised over leading
    axes: the statistic for H: P(X > Y) = p0 is T = (p_hat - p0) / se, t-distributed with df.

    se^2 = var(px)/n + var(py)/m (sample variances of the placements: Brunner and Munzel
    2000's estimator, which does not assume equal distributions); df is Satterthwaite's.
    A sample whose placements are all equal (complete separation, or every value tied) would
    give se = 0; its variance is floored at that of the smallest departure from it (one
    placement moved by half a tie, 1/(2m)), so the statistic stays finite and small samples
    stay inconclusive. Returns (p_hat, se, df)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n, m = x.shape[-1], y.shape[-1]
    px, py = _placements(x, y)
    vx = np.maximum(px.var(axis=-1, ddof=1), 1.0 / (4 * m * m * n)) / n
    vy = np.maximum(py.var(axis=-1, ddof=1), 1.0 / (4 * n * n * m)) / m
    v = vx + vy
    return px.mean(axis=-1), np.sqrt(v), v * v / (vx * vx / (n - 1) + vy * vy / (m - 1))


def _tost_p(p_hat, se, df, margin):
    low, high = margin
    return np.maximum(sps.t.sf((p_hat - low) / se, df), sps.t.cdf((p_hat - high) / se, df))


def tost(x, y, margin=MARGIN):
    """TOST p-value for "P(X > Y) lies inside `margin`" (equivalence): the larger of the two
    one-sided p-values, H1: P > low (upper tail at p0 = low) and H1: P < high (lower tail at
    p0 = high), each a Brunner-Munzel t test with a shifted null. Small = equivalent.

    Why Brunner-Munzel: it estimates the variance of P-hat without assuming equal
    distributions (the Mann-Whitney permutation null does assume it, so it cannot be shifted to
    P = 0.64), handles ties through midrank placements, and its t approximation errs on the safe
    side in the direction TOST uses: at the margin (true P = 0.64, normal shift model) the
    one-sided test towards 0.5 rejects 3.4% of the time at n = 10 and 4.0% at n = 30 for a
    nominal 5% (3.5% and 4.1% with integer, heavily tied scores; 200,000 simulated experiments
    each; scripts/tests/test_stats.py pins them between 2% and alpha + Monte-Carlo error). Its
    other tail is liberal (about 7% at n = 10), which is why the tests away from 0.5 use the exact
    permutation p instead. Needs n, m >= 2; NaN otherwise."""
    x, y = _sample(x), _sample(y)
    if x.size < 2 or y.size < 2:
        return math.nan
    return float(_tost_p(*brunner_munzel(x, y), margin))


# --------------------------------------------------------------------------- bootstrap (95% CI)
def _percentile_ci(samples, level=0.95):
    samples = np.asarray(samples, dtype=float)
    samples = samples[np.isfinite(samples)]
    if samples.size == 0:
        return (math.nan, math.nan)
    a = 100 * (1 - level) / 2
    lo, hi = np.percentile(samples, [a, 100 - a])
    return (float(lo), float(hi))


def _resample(x, rng, n_boot):
    return x[rng.integers(0, x.size, size=(n_boot, x.size))]


def _blocks(n_boot, n):
    """Row ranges [a, b) of about CHUNK elements each."""
    step = max(1, CHUNK // max(n, 1))
    return [(a, min(a + step, n_boot)) for a in range(0, n_boot, step)]


def _index_blocks(n, rng, n_boot, width=None):
    """(a, b, indices) for the row blocks (of about CHUNK / `width` rows, default n) of the
    uniform indices of n_boot resamples of size n: together the values of one
    rng.integers(0, n, (n_boot, n)) call (numpy's generators carry their 32-bit half-words
    across calls, and draw int32 the values they draw for int64; both tested), without the
    n_boot x n array."""
    for a, b in _blocks(n_boot, width or n):
        yield a, b, rng.integers(0, n, size=(b - a, n), dtype=np.int32)


def _skipped(rng, n, n_boot):
    """A copy of `rng` advanced past `_index_blocks(n, rng, n_boot)` (rng itself unchanged)."""
    g = np.random.Generator(type(rng.bit_generator)())
    g.bit_generator.state = rng.bit_generator.state
    for _ in _index_blocks(n, g, n_boot):
        pass
    return g


def _counts(idx, n):
    """How often each of n runs is drawn in each row of idx: (rows, n) int64."""
    rows = idx.shape[0]
    flat = idx + (n * np.arange(rows, dtype=np.int64))[:, None]
    return np.bincount(flat.ravel(), minlength=rows * n).reshape(rows, n)


def _resample_counts(n, rng, n_boot):
    """How often each of n runs is drawn in each of n_boot resamples of size n, (n_boot, n)
    (the multinomial counts, from uniform indices: numpy's multinomial is 20x slower)."""
    out = np.empty((n_boot, n))
    for a, b, idx in _index_blocks(n, rng, n_boot):
        out[a:b] = _counts(idx, n)
    return out


def bootstrap_ci(x, stat, name, n_boot=N_BOOT):
    """95% percentile-bootstrap CI of stat(x); `stat(a, axis=1)` must reduce rows (np.mean,
    iqm, ...). `name` names the statistic for the data-seeded generator."""
    x = _sample(x)
    if x.size == 0:
        return (math.nan, math.nan)
    if x.size == 1:
        return (float(x[0]), float(x[0]))
    return _percentile_ci(stat(_resample(x, data_rng(name, x), n_boot), axis=1))


def iqm_ci(x, n_boot=N_BOOT):
    """95% bootstrap CI of the IQM: `bootstrap_ci(x, iqm, "iqm")` up to EXACT_MAX runs; beyond,
    the same resamples (the same generator and draws), each resample's trimmed mean computed
    from its counts over the sorted sample instead of by sorting it: equal up to float rounding
    (about 1e-13 relative; tested), and O(n) per resample."""
    x = _sample(x)
    if x.size <= EXACT_MAX:
        return _iqm_ci_small(x, n_boot)
    return _iqm_ci_counts(x, n_boot)


@memoised(placeholder=(math.nan, math.nan))
def _iqm_ci_small(x, n_boot):
    """`bootstrap_ci(x, iqm, "iqm")`, memoised (30 ms at 30 runs; a v2 report asks for ~400)."""
    return tuple(float(v) for v in bootstrap_ci(x, iqm, "iqm", n_boot))


@memoised(placeholder=(math.nan, math.nan))
def _iqm_ci_counts(x, n_boot):
    n = x.size
    cut = iqm_trimmed(n)
    means = np.empty(n_boot)
    for a, b, idx in _index_blocks(n, data_rng("iqm", x), n_boot):   # _resample's draws
        upto = np.cumsum(_counts(idx, n), axis=1)    # resample positions below each value
        inside = np.clip(upto, cut, n - cut)
        inside[:, 1:] -= inside[:, :-1].copy()
        inside[:, 0] -= cut
        means[a:b] = inside @ x / (n - 2 * cut)
    return _percentile_ci(means)


def prob_improvement_ci(x, y, n_boot=N_BOOT):
    """95% bootstrap CI of P(X > Y), X and Y resampled independently.

    The pair matrix M[i, j] = [x_i > y_j] + 1/2 [x_i == y_j] is built once; a resample is a
    pair of count vectors (cx, cy) and its P(X > Y) is cx M cy / (n m). P(Y > X) = 1 - P(X > Y)
    comes from the same resamples (the pair is bootstrapped in one canonical order), and a pair
    already bootstrapped is not bootstrapped again (`memoised`).

    Computed without the pair matrix: with y sorted, row i of M is 1 below x_i and 1/2 on its
    ties, so (cy M^T)_i is read off the cumulative counts of the Y resample, and the statistic
    is cx . that: O(n + m) per resample, exact (sums of halves of integers), hence bit-identical
    to the matrix product."""
    x, y = _sample(x), _sample(y)
    if x.size == 0 or y.size == 0:
        return (math.nan, math.nan)
    kx, ky = x.tobytes(), y.tobytes()
    if (kx, ky) <= (ky, kx):
        return _prob_improvement_ci(kx, ky, n_boot)
    lo, hi = _prob_improvement_ci(ky, kx, n_boot)
    return (1.0 - hi, 1.0 - lo)


@memoised(placeholder=(math.nan, math.nan))
def _prob_improvement_ci(kx, ky, n_boot):
    x, y = np.frombuffer(kx), np.frombuffer(ky)
    n, m = x.size, y.size
    rng = data_rng("prob_improvement", x, y)
    # The X resamples are drawn first, then the Y resamples, from one stream: walk both at once
    # from `rng` and from a copy of it advanced past the X draws.
    width = max(n, m)
    y_blocks = _index_blocks(m, _skipped(rng, n, n_boot), n_boot, width)
    below, tied = _below_and_tied(x, y)
    values = np.empty(n_boot)
    for (a, b, ix), (_, _, iy) in zip(_index_blocks(n, rng, n_boot, width), y_blocks):
        cy = np.zeros((b - a, m + 1), dtype=np.int64)
        np.cumsum(_counts(iy, m), axis=1, out=cy[:, 1:])   # cy[:, k]: draws of y_0 .. y_k-1
        twice = cy[:, below] + cy[:, below + tied]          # 2 (cy M^T)_i, an integer
        values[a:b] = 0.5 * (_counts(ix, n) * twice).sum(axis=1)
    return _percentile_ci(values / (n * m))


def std_ratio_ci(x, y, n_boot=N_BOOT):
    """95% bootstrap CI of sd(X) / sd(Y) (sample standard deviations)."""
    x, y = _sample(x), _sample(y)
    if x.size < 2 or y.size < 2:
        return (math.nan, math.nan)
    rng = data_rng("std_ratio", x, y)
    sx = _resample(x, rng, n_boot).std(axis=1, ddof=1)
    sy = _resample(y, rng, n_boot).std(axis=1, ddof=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(sy > 0, sx / sy, math.nan)
    return _percentile_ci(ratio)


# ------------------------------------------------------------------------------------ verdict
def margin_text(margin):
    return f"[{margin[0]:g}, {margin[1]:g}]"


_RULE_HEAD = """\
alpha = 0.05, family-wise. Within a pre-declared family of claims, each claim is tested by the
exact two-sided p-value of P(X > Y) (Mann-Whitney, ties counting 1/2), Holm-adjusted over the
family (p_holm), and by a TOST of P(X > Y) against the equivalence margin {margin}
(Brunner-Munzel, two one-sided tests), whose p-values are Holm-adjusted over the family too
(tost_holm)."""
_RULE_BETTER = """\
For a directional claim "X better than Y": "reproduced" if p_holm < alpha and P(X > Y) > 0.5;
"contradicted" if p_holm < alpha and P(X > Y) < 0.5; "equivalent" (claim not supported; no
difference within the margin) if the TOST rejects both one-sided nulls at alpha
(tost_holm < alpha); else "inconclusive"."""
_RULE_EQUAL = """\
For a "no difference" claim: "reproduced" if equivalent, "contradicted" if p_holm < alpha,
else "inconclusive"."""
_RULE_SIZE = """\
A directional claim that also states a size (every run of X within a stated number of
episodes) is "reproduced" only if the size holds too; otherwise "direction reproduced, size
not"."""
_RULE_MATCHES = """\
For "X matches or beats Y": "reproduced" if p_holm < alpha with P(X > Y) > 0.5, or equivalent;
"contradicted" if p_holm < alpha with P(X > Y) < 0.5; else "inconclusive"."""
_RULE_ROBUST = """\
A verdict is "robust" only if it is the same under the primary metric and every secondary
metric."""
CLAIM_TYPES = ("better", "equal", "better_or_equal")


def verdict_rule(margin=MARGIN, claims=CLAIM_TYPES):
    """The rule `verdict` applies, as text, for this equivalence margin; `claims`: the claim
    types to state ("better" also states the size clause), default all. A report quotes the
    clauses of the claim types it judges."""
    parts = [_RULE_HEAD.format(margin=margin_text(margin))]
    if "better" in claims:
        parts.append(_RULE_BETTER)
    if "equal" in claims:
        parts.append(_RULE_EQUAL)
    if "better" in claims:
        parts.append(_RULE_SIZE)
    if "better_or_equal" in claims:
        parts.append(_RULE_MATCHES)
    return "\n".join(parts + [_RULE_ROBUST])


VERDICT_RULE = verdict_rule()

VERDICTS = ("reproduced", "direction reproduced, size not", "contradicted", "equivalent",
            "inconclusive")


def verdict(claim, p_x_gt_y, p_holm, tost_holm, size_holds=None, alpha=ALPHA):
    """The verdict word for one claim under one metric. The rule, verbatim (the margin is the
    family's, [0.36, 0.64] unless the claims file gives another):

    alpha = 0.05, family-wise. Within a pre-declared family of claims, each claim is tested by
    the exact two-sided p-value of P(X > Y) (Mann-Whitney, ties counting 1/2), Holm-adjusted
    over the family (p_holm), and by a TOST of P(X > Y) against the equivalence margin
    [0.36, 0.64] (Brunner-Munzel, two one-sided tests), whose p-values are Holm-adjusted over
    the family too (tost_holm).
    For a directional claim "X better than Y": "reproduced" if p_holm < alpha and
    P(X > Y) > 0.5; "contradicted" if p_holm < alpha and P(X > Y) < 0.5; "equivalent" (claim not
    supported; no difference within the margin) if the TOST rejects both one-sided nulls at
    alpha (tost_holm < alpha); else "inconclusive".
    For a "no difference" claim: "reproduced" if equivalent, "contradicted" if p_holm < alpha,
    else "inconclusive".
    A directional claim that also states a size (every run of X within a stated number of
    episodes) is "reproduced" only if the size holds too; otherwise "direction reproduced, size
    not".
    For "X matches or beats Y": "reproduced" if p_holm < alpha with P(X > Y) > 0.5, or
    equivalent; "contradicted" if p_holm < alpha with P(X > Y) < 0.5; else "inconclusive".
    A verdict is "robust" only if it is the same under the primary metric and every secondary
    metric (see `robust`).

    claim: "better" (X better than Y), "equal" (no difference) or "better_or_equal" (X matches
    or beats Y). size_holds: None when the claim states no size (a "better" claim only). NaN
    inputs (no data) count as not significant."""
    significant = bool(p_holm < alpha) and p_x_gt_y != 0.5
    equivalent = bool(tost_holm < alpha)
    if claim == "better":
        if significant and p_x_gt_y > 0.5:
            return "reproduced" if size_holds in (None, True) else "direction reproduced, size not"
        if significant:
            return "contradicted"
        return "equivalent" if equivalent else "inconclusive"
    if claim == "equal":
        if equivalent:
            return "reproduced"
        return "contradicted" if significant else "inconclusive"
    if claim == "better_or_equal":
        if significant and p_x_gt_y > 0.5:
            return "reproduced"
        if significant:
            return "contradicted"
        return "reproduced" if equivalent else "inconclusive"
    raise ValueError(f"unknown claim type {claim!r} (one of {', '.join(CLAIM_TYPES)})")


def robust(verdicts):
    """"robust" if every verdict given (primary and secondaries) is the same word."""
    return "robust" if len(set(verdicts)) == 1 else "not robust"


# ----------------------------------------------------------------------------------- the tests
def compare(x, y, margin=MARGIN):
    """Everything a claim needs about X vs Y before the family's Holm step."""
    x, y = _sample(x), _sample(y)
    return {"n": [int(x.size), int(y.size)], "p_x_gt_y": prob_improvement(x, y),
            "ci": prob_improvement_ci(x, y), "p": p_value(x, y), "tost_p": tost(x, y, margin)}


def judge_family(comparisons, claims, size_holds=None, alpha=ALPHA):
    """Holm over one family under one metric, then `verdict` for each claim.

    comparisons: list of `compare` dicts (None where a claim has no data; each made with the
    family's margin); claims: a `verdict` claim type per entry; size_holds: optional list.
    Returns the dicts completed with p_holm, tost_holm and verdict (None entries stay None)."""
    idx = [i for i, c in enumerate(comparisons) if c is not None]
    p_holm = holm([comparisons[i]["p"] for i in idx])
    tost_holm = holm([comparisons[i]["tost_p"] for i in idx])
    out = list(comparisons)
    for k, i in enumerate(idx):
        c = dict(comparisons[i], p_holm=float(p_holm[k]), tost_holm=float(tost_holm[k]),
                 family_size=len(idx))
        c["verdict"] = verdict(claims[i], c["p_x_gt_y"], c["p_holm"], c["tost_holm"],
                               None if size_holds is None else size_holds[i], alpha)
        out[i] = c
    return out


# ------------------------------------------------------------- secondary: spread (no verdict)
def spread_comparison(x, y, bound=None):
    """Whether X and Y vary differently across runs, in a way that sees runs piled up at a
    bound of the score. A secondary analysis, not pre-registered: it decides no verdict and is
    in no Holm family (the pre-registered spread claims, `less_std`, are tested by P(a run of
    X lies closer to X's median than a run of Y to Y's), which reads a model whose runs sit
    at one value, such as a floor, as consistent).

    * Brown-Forsythe: scipy.stats.levene(x, y, center="median"), the one-way ANOVA of the
      absolute deviations |x - median x|, |y - median y|; two-sided p. Runs at their model's
      median count as deviation 0, but the others' deviations enter by size, not by rank.
    * At the bound: how many runs of each model score exactly `bound` (a score the runs
      cannot pass, e.g. MountainCar's -200: every evaluation episode timed out), and Fisher's
      exact test (scipy.stats.fisher_exact, two-sided) on the 2 x 2 table
      [[k_x, n_x - k_x], [k_y, n_y - k_y]]. bound=None: not applicable (None entries).
    * SD(X) / SD(Y) (sample standard deviations) with its 95% bootstrap CI
      (`std_ratio_ci`; descriptive).

    NaN scores are dropped. With fewer than 2 runs on a side, or no spread in either sample
    (every deviation 0), the Brown-Forsythe p is NaN."""
    x, y = _sample(x), _sample(y)
    x, y = x[~np.isnan(x)], y[~np.isnan(y)]
    out = {"n": [int(x.size), int(y.size)],
           "sd": [float(np.std(x, ddof=1)) if x.size > 1 else math.nan,
                  float(np.std(y, ddof=1)) if y.size > 1 else math.nan],
           "sd_ratio_ci": list(std_ratio_ci(x, y)), "bf_stat": math.nan, "bf_p": math.nan,
           "bound": None if bound is None else float(bound), "at_bound": None,
           "fisher_p": None}
    out["sd_ratio"] = (out["sd"][0] / out["sd"][1]
                       if x.size > 1 and y.size > 1 and out["sd"][1] > 0 else math.nan)
    if (x.size > 1 and y.size > 1
            and (np.any(x != np.median(x)) or np.any(y != np.median(y)))):
        with np.errstate(divide="ignore", invalid="ignore"):
            r = sps.levene(x, y, center="median")
        out["bf_stat"], out["bf_p"] = float(r.statistic), float(r.pvalue)
    if bound is not None:
        kx, ky = int(np.sum(x == bound)), int(np.sum(y == bound))
        out["at_bound"] = [kx, ky]
        if x.size and y.size:
            out["fisher_p"] = float(sps.fisher_exact([[kx, x.size - kx], [ky, y.size - ky]])[1])
    return out


# -------------------------------------------------------------------------------- power table
def _mwu_upper_critical(n, m, alpha):
    """Smallest U with exact two-sided p <= alpha (continuous data), or None if none is."""
    counts = _subset_sum_counts(np.arange(1, n + m + 1), n)   # rank sums R = U + n(n+1)/2
    sf = np.cumsum(counts[::-1])[::-1] / special.comb(n + m, n)   # P(R >= r)
    ok = np.flatnonzero(2 * sf[n * (n + 1) // 2:] <= alpha)
    return None if ok.size == 0 else int(ok[0])


def detectable_effects(n, alphas, power=0.8, sims=20_000, seed=20240531, chunk=1000):
    """The P(X > Y) that the exact two-sided test detects with `power`, n vs n runs, at each
    level in `alphas` (None where no outcome of n vs n runs reaches the level).

    Normal shift model: X ~ N(d, 1), Y ~ N(0, 1), so P(X > Y) = Phi(d / sqrt 2). With common
    random numbers the test rejects (upper side) iff d exceeds the u_crit-th smallest pair
    difference y_j - x_i, so the d with 80% power is the 80th percentile of that order
    statistic over `sims` simulated experiments (exact given the draws: no grid, no bisection;
    the lower rejection region adds < alpha / 2 and is ignored). n = 3 reaches no level below
    0.1: its smallest exact two-sided p is 2 / C(6, 3) = 0.1."""
    crit = [_mwu_upper_critical(n, n, a) for a in alphas]
    kth = sorted({u - 1 for u in crit if u is not None})
    if not kth:
        return [None] * len(alphas)
    rng = np.random.default_rng(seed + n)
    order_stats = []
    for start in range(0, sims, chunk):
        k = min(chunk, sims - start)
        zx = rng.standard_normal((k, n), dtype=np.float32)
        zy = rng.standard_normal((k, n), dtype=np.float32)
        d = (zy[:, None, :] - zx[:, :, None]).reshape(k, n * n)
        order_stats.append(np.partition(d, kth, axis=1)[:, kth])
    order_stats = np.concatenate(order_stats).astype(float)
    out = []
    for u in crit:
        if u is None:
            out.append(None)
            continue
        delta = np.quantile(order_stats[:, kth.index(u - 1)], power)
        out.append(float(sps.norm.cdf(delta / math.sqrt(2))))
    return out


def equivalence_rates(n, alphas, margin=MARGIN, sims=20_000, seed=20240601, chunk=2000):
    """How often the TOST declares equivalence at each level in `alphas` when X and Y have the
    same normal distribution, n vs n runs: the power of a "no difference" claim at its best."""
    rng = np.random.default_rng(seed + n)
    p = []
    for start in range(0, sims, chunk):
        k = min(chunk, sims - start)
        x, y = rng.standard_normal((k, n)), rng.standard_normal((k, n))
        p.append(_tost_p(*brunner_munzel(x, y), margin))
    p = np.concatenate(p)
    return [float(np.mean(p < a)) for a in alphas]


def power_table(ns=(3, 10, 30), family_sizes=(1,), alpha=ALPHA, power=0.8, sims=20_000,
                margin=MARGIN):
    """Rows {n, m, alpha, detectable, equivalence_rate}, one per (n, family size m): see
    `_power_table`, memoised."""
    return _power_table(tuple(ns), tuple(sorted(set(family_sizes))), alpha, power, sims,
                        tuple(float(b) for b in margin))


@memoised(placeholder=[])
def _power_table(ns, family_sizes, alpha, power, sims, margin=MARGIN):
    """Rows {n, m, alpha, detectable, equivalence_rate}, one per (n, family size m).

    detectable: the P(X > Y) detected with `power` (`detectable_effects`); equivalence_rate:
    how often identical distributions come out "equivalent" (`equivalence_rates`). After Holm
    over a family of m tests, a single true effect among nulls must reach alpha / m (Holm's
    first step), so both are evaluated at alpha / m: the family's worst case."""
    ms = sorted(set(family_sizes))
    alphas = [alpha / m for m in ms]
    rows = []
    for n in ns:
        det = detectable_effects(n, alphas, power, sims)
        eq = equivalence_rates(n, alphas, margin, sims=sims)
        rows += [{"n": n, "m": m, "alpha": a, "detectable": d, "equivalence_rate": e}
                 for m, a, d, e in zip(ms, alphas, det, eq)]
    return rows


# ------------------------------------------------------------------------- figures' helpers
def performance_profile(scores, taus, n_boot=2000):
    """Fraction of runs with score > tau, and its 95% bootstrap band (over runs)."""
    s = _sample(scores)
    taus = np.asarray(taus, dtype=float)
    if s.size == 0:
        nan = np.full(taus.size, math.nan)
        return nan, nan, nan
    frac = (s[:, None] > taus[None, :]).mean(axis=0)
    # A resample's fraction above tau is the count of its draws past s's last value <= tau:
    # read off cumulative counts (the same draws as resampling s; exact, so bit-identical).
    n = s.size
    at_or_below = np.searchsorted(s, taus, "right")
    boot = np.empty((n_boot, taus.size))
    for a, b, idx in _index_blocks(n, data_rng("profile", s), n_boot):   # _resample's draws
        upto = np.zeros((b - a, n + 1), dtype=np.int64)
        np.cumsum(_counts(idx, n), axis=1, out=upto[:, 1:])
        boot[a:b] = (n - upto[:, at_or_below]) / n
    return frac, np.percentile(boot, 2.5, axis=0), np.percentile(boot, 97.5, axis=0)


def proportion_ci(k, n, confidence=0.95):
    """The Wilson score interval of a proportion k / n (scipy.stats.binomtest); (nan, nan) at n = 0."""
    if n == 0:
        return math.nan, math.nan
    ci = sps.binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def moving_average(x, window):
    """Trailing mean over the last `window` values (shorter at the start)."""
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return x
    c = np.cumsum(np.insert(x, 0, 0.0))
    n = np.arange(1, len(x) + 1)
    lo = np.maximum(0, n - window)
    return (c[n] - c[lo]) / (n - lo)


def curve_band(curves, n_boot=1000):
    """Mean over seeds per episode and its 95% bootstrap CI (curves: [seeds, episodes])."""
    curves = np.asarray(curves, dtype=float)
    mean = curves.mean(axis=0)
    if curves.shape[0] < 2:
        return mean, mean, mean
    counts = _resample_counts(curves.shape[0], data_rng("curve_band", curves), n_boot)
    boot = counts @ curves / curves.shape[0]
    lo, hi = np.percentile(boot, [2.5, 97.5], axis=0)
    return mean, lo, hi
