"""Tests of scripts/stats.py: each test against scipy / statsmodels or a known answer.

Run: /usr/bin/python3 -m pytest scripts/tests (ctest runs it as `scripts`).
"""

import glob
import json
import math
import os
import sys

import numpy as np
import pytest
from scipy import optimize
from scipy import stats as sps

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import stats  # noqa: E402


def perm_test_p(x, y):
    """scipy.stats.permutation_test enumerating every split (the reference for ties)."""
    def stat(a, b, axis):
        return np.mean((a[..., :, None] > b[..., None, :]) + 0.5 * (a[..., :, None] == b[..., None, :]),
                       axis=(-1, -2))
    return sps.permutation_test((x, y), stat, permutation_type="independent", vectorized=True,
                                n_resamples=10**7, alternative="two-sided").pvalue


# -------------------------------------------------------------------------- point estimates
def test_probability_of_improvement_counts_ties_as_half():
    assert stats.prob_improvement([2, 3], [1, 1]) == 1.0
    assert stats.prob_improvement([1, 1], [1, 1]) == 0.5
    assert stats.prob_improvement([1, 3], [2, 2]) == 0.5
    assert stats.prob_improvement([1, 2, 3], [2]) == 0.5
    x, y = np.random.default_rng(0).normal(size=(2, 12))
    u = sps.mannwhitneyu(x, y).statistic
    assert stats.prob_improvement(x, y) == pytest.approx(u / 144)


@pytest.mark.parametrize("n, cut", [(3, 0), (4, 1), (7, 1), (10, 2), (30, 7)])
def test_iqm_is_scipy_trim_mean(n, cut):
    x = np.random.default_rng(n).normal(size=n)
    assert stats.iqm_trimmed(n) == cut
    assert stats.iqm(x) == pytest.approx(sps.trim_mean(x, 0.25))
    s = np.sort(x)
    assert stats.iqm(x) == pytest.approx(np.mean(s[cut:n - cut]))


def test_iqm_at_ten_runs_is_the_middle_six():
    assert stats.iqm([1, 2, 3, 4, 5, 6, 7, 8, 9, 100]) == pytest.approx(np.mean([3, 4, 5, 6, 7, 8]))
    assert stats.iqm([5, 7, 9]) == 7.0          # 3 runs: the mean


# ------------------------------------------------------------------------------- exact p-value
@pytest.mark.parametrize("n, m", [(3, 3), (5, 7), (10, 10), (30, 30)])
def test_exact_p_without_ties_is_scipys_exact_mann_whitney(n, m):
    rng = np.random.default_rng(n * 100 + m)
    for shift in (0.0, 0.8, 2.0):
        x, y = rng.normal(shift, 1, n), rng.normal(0, 1, m)
        ref = sps.mannwhitneyu(x, y, alternative="two-sided", method="exact").pvalue
        assert stats.exact_p(x, y) == pytest.approx(ref, rel=1e-12)
        # the tie code path (subset-sum counts) gives the same on tie-free data
        ranks2 = np.rint(2 * sps.rankdata(np.concatenate([x, y]))).astype(int)
        counts = stats._subset_sum_counts(ranks2, n)
        r = int(ranks2[:n].sum())
        total = math.comb(n + m, n)
        dp = min(1.0, 2 * min(counts[:r + 1].sum(), counts[r:].sum()) / total)
        assert dp == pytest.approx(ref, rel=1e-9)


def test_exact_p_with_ties_is_the_full_permutation_test():
    rng = np.random.default_rng(7)
    for _ in range(12):
        n, m = rng.integers(2, 9, 2)
        x = rng.integers(0, 4, n).astype(float)
        y = rng.integers(0, 4, m).astype(float) + rng.integers(0, 2)
        assert stats.exact_p(x, y) == pytest.approx(perm_test_p(x, y), rel=1e-12), (x, y)


def test_exact_p_edge_cases():
    # 3 vs 3 complete separation: the smallest two-sided p is 2 / C(6, 3) = 0.1
    assert stats.exact_p([4, 5, 6], [1, 2, 3]) == pytest.approx(0.1)
    assert stats.exact_p([1, 1, 1], [1, 1, 1]) == 1.0
    x, y = [500, 500, 480, 500, 230], [500, 210, 500, 190, 260]
    assert stats.exact_p(x, y) == stats.exact_p(y, x)
    assert math.isnan(stats.exact_p([], [1, 2]))
    # 30 vs 30 with heavy ties (CartPole-like maxima): runs fast, and matches a Monte-Carlo
    # permutation estimate within its error
    rng = np.random.default_rng(3)
    x = np.minimum(500, rng.integers(300, 700, 30)).astype(float)
    y = np.minimum(500, rng.integers(250, 650, 30)).astype(float)
    ranks = sps.rankdata(np.concatenate([x, y]))
    ref = sps.permutation_test((ranks[:30], ranks[30:]), lambda a, b, axis: np.sum(a, axis=axis),
                               permutation_type="independent", vectorized=True, n_resamples=40_000,
                               alternative="two-sided", random_state=1).pvalue
    p = stats.exact_p(x, y)
    assert abs(p - ref) < 4 * math.sqrt(ref * (1 - ref) / 40_000) + 1e-4


# ------------------------------------------------------------------------------------- Holm
def step_down(p):
    """Holm's step-down as scripts/stats.py computed it by hand before it called statsmodels:
    p_(i) sorted ascending, m tests, adjusted p_(i) = max_{j <= i} min(1, (m - j + 1) p_(j))."""
    p = np.asarray(p, dtype=float)
    order = np.argsort(p, kind="stable")
    m = order.size
    out = np.empty(m)
    out[order] = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * p[order]))
    return out


def test_holm_is_the_step_down_bit_for_bit():
    rng = np.random.default_rng(11)
    for trial in range(2000):
        m = int(rng.integers(1, 30))
        p = rng.uniform(0, 1, m) ** rng.uniform(0.5, 4)   # small ones, and sums over 1
        for _ in range(int(rng.integers(0, 3))):
            p[rng.integers(0, m)] = p[rng.integers(0, m)]   # ties
        assert stats.holm(p).tobytes() == step_down(p).tobytes(), p


def test_holm_leaves_out_nan():
    p = [0.01, math.nan, 0.04, 0.03]
    out = stats.holm(p)
    assert math.isnan(out[1])
    assert out[[0, 2, 3]].tolist() == step_down([0.01, 0.04, 0.03]).tolist() == [0.03, 0.06, 0.06]
    assert np.isnan(stats.holm([math.nan])).all() and stats.holm([]).size == 0


def test_holm_gives_every_committed_reports_adjusted_p_values():
    """Each family's p and TOST p under each metric, Holm-adjusted again: the p_holm and
    tost_holm that results/*/report/stats.json hold, to the bit."""
    root = os.path.join(os.path.dirname(__file__), "..", "..", "results")
    checked = 0
    for path in sorted(glob.glob(os.path.join(root, "*", "report", "stats.json"))):
        with open(path, encoding="utf-8") as f:
            families = json.load(f)["families"]
        for fam in families.values():
            for metric in {m for c in fam["claims"].values() for m in c["metrics"]}:
                tested = [c["metrics"][metric] for c in fam["claims"].values()
                          if "p" in c["metrics"].get(metric, {})]
                for key, adjusted in (("p", "p_holm"), ("tost_p", "tost_holm")):
                    got = stats.holm([j[key] for j in tested]).tolist()
                    assert got == [j[adjusted] for j in tested], (path, metric, key)
                    checked += len(tested)
    assert checked > 1000


# ------------------------------------------------------------------------------- bootstrap
def test_bootstrap_is_seeded_by_the_data_not_by_labels_or_order():
    x = np.array([260.4, 227.3, 301.5, 199.0, 350.1, 280.0, 240.2, 210.9, 330.3, 222.2])
    y = x[::-1] + 40
    a = stats.prob_improvement_ci(x, y)
    assert stats.prob_improvement_ci(x[::-1].copy(), list(y[[3, 1, 2, 0, 4, 5, 6, 7, 8, 9]])) == a
    assert stats.prob_improvement_ci(y, x) != a
    assert stats.bootstrap_ci(x, stats.iqm, "iqm") == stats.bootstrap_ci(np.sort(x), stats.iqm, "iqm")
    assert stats.bootstrap_ci(x, stats.iqm, "iqm") != stats.bootstrap_ci(x, stats.iqm, "iqm2")
    assert stats.N_BOOT >= 20_000


def test_bootstrap_intervals_cover_the_estimate():
    rng = np.random.default_rng(1)
    x = rng.normal(5.0, 1.0, size=200)
    lo, hi = stats.bootstrap_ci(x, np.mean, "mean")
    assert lo < 5.0 < hi and hi - lo < 0.5
    x, y = rng.normal(1, 1, 10), rng.normal(0, 1, 10)
    lo, hi = stats.prob_improvement_ci(x, y)
    assert lo <= stats.prob_improvement(x, y) <= hi
    assert stats.prob_improvement_ci([10, 11, 12], [1, 2, 3]) == (1.0, 1.0)
    # the count-matrix bootstrap equals resampling indices by hand
    gen = stats.data_rng("prob_improvement", x, y)
    sx, sy = np.sort(x), np.sort(y)
    cx = stats._resample_counts(10, gen, 2000)
    cy = stats._resample_counts(10, gen, 2000)
    gen = stats.data_rng("prob_improvement", x, y)
    ix = gen.integers(0, 10, (2000, 10), dtype=np.int32)
    iy = gen.integers(0, 10, (2000, 10), dtype=np.int32)
    assert np.array_equal(cx[5], np.bincount(ix[5], minlength=10))
    direct = [stats.prob_improvement(sx[ix[b]], sy[iy[b]]) for b in range(20)]
    pair = (sx[:, None] > sy[None, :]) + 0.5 * (sx[:, None] == sy[None, :])
    assert np.allclose(direct, ((cx[:20] @ pair) * cy[:20]).sum(axis=1) / 100)


def test_std_ratio_ci():
    rng = np.random.default_rng(2)
    lo, hi = stats.std_ratio_ci(rng.normal(0, 1, 40), rng.normal(0, 4, 40))
    assert lo < 0.25 < hi < 1


# ------------------------------------------------------------------------- equivalence (TOST)
def normal_pair(rng, p, n, sims):
    """sims experiments of n vs n runs with P(X > Y) = p (normal shift model)."""
    d = math.sqrt(2) * sps.norm.ppf(p)
    return rng.normal(d, 1, (sims, n)), rng.normal(0, 1, (sims, n))


def discrete_pair(rng, p, n, sims):
    """X = floor(Z + d), Y = floor(Z'): integers with many ties, d set so that
    P(X > Y) + P(X = Y) / 2 = p exactly."""
    k = np.arange(-12, 13)

    def a(d):
        px = sps.norm.cdf(k + 1 - d) - sps.norm.cdf(k - d)
        py = sps.norm.cdf(k + 1) - sps.norm.cdf(k)
        cy = np.cumsum(py) - py          # P(Y < k)
        return np.sum(px * (cy + 0.5 * py)) - p
    d = optimize.brentq(a, -3, 3)
    return np.floor(rng.normal(d, 1, (sims, n))), np.floor(rng.normal(0, 1, (sims, n)))


@pytest.mark.parametrize("n", [10, 30])
@pytest.mark.parametrize("draw", [normal_pair, discrete_pair])
def test_tost_type_one_error_at_the_margin(n, draw):
    """At the margin (true P = 0.64, or 0.36) each one-sided test of the TOST, and so the TOST,
    rejects at most alpha of the time: rate <= 0.05 + 3 Monte-Carlo standard errors."""
    rng = np.random.default_rng(n)
    sims = 20_000
    bound = stats.ALPHA + 3 * math.sqrt(0.05 * 0.95 / sims)
    low, high = stats.MARGIN
    for p in stats.MARGIN:
        x, y = draw(rng, p, n, sims)
        p_hat, se, df = stats.brunner_munzel(x, y)
        one_sided = (sps.t.cdf((p_hat - high) / se, df) if p == high      # H0: P >= 0.64
                     else sps.t.sf((p_hat - low) / se, df))               # H0: P <= 0.36
        rate = float(np.mean(one_sided < stats.ALPHA))
        assert 0.02 < rate <= bound, (p, rate)       # calibrated, not just conservative
        tost = float(np.mean(stats._tost_p(p_hat, se, df, stats.MARGIN) < stats.ALPHA))
        assert tost <= rate


def test_tost_matches_scipys_brunner_munzel_statistic():
    rng = np.random.default_rng(5)
    x, y = rng.normal(0.3, 1, 12), rng.normal(0, 1.5, 9)
    ref = sps.brunnermunzel(x, y, distribution="t")
    p_hat, se, df = stats.brunner_munzel(x, y)
    # scipy tests P(Y > X) = 1/2 with W = (p(Y > X) - 1/2) / se: the same statistic, sign flipped
    t = (p_hat - 0.5) / se
    assert -t == pytest.approx(ref.statistic, rel=1e-9)
    assert 2 * sps.t.sf(abs(t), df) == pytest.approx(ref.pvalue, rel=1e-9)


def test_tost_small_and_identical_samples():
    same = np.arange(30.0)
    assert stats.tost(same, same) < 0.05                    # 30 vs 30 identical: equivalent
    assert stats.tost([1, 2, 3], [1, 2, 3]) > 0.05          # 3 vs 3: cannot be
    assert stats.tost([5, 5, 5], [5, 5, 5]) > 0.05          # all tied, n = 3: still cannot
    assert stats.tost([500] * 10, [500] * 10) < 0.05        # 10 identical maxima: can
    assert stats.tost(same + 100, same) > 0.5               # separated: far from equivalent
    assert math.isnan(stats.tost([1], [1, 2]))


# ----------------------------------------------------------------------------------- verdict
@pytest.mark.parametrize("claim, p_gt, p_holm, tost_holm, size, expect", [
    ("better", 0.9, 0.01, 1.0, None, "reproduced"),
    ("better", 0.9, 0.01, 1.0, False, "direction reproduced, size not"),
    ("better", 0.9, 0.01, 1.0, True, "reproduced"),
    ("better", 0.1, 0.01, 1.0, None, "contradicted"),
    ("better", 0.1, 0.01, 1.0, False, "contradicted"),
    ("better", 0.55, 0.40, 0.01, None, "equivalent"),
    ("better", 0.55, 0.40, 0.20, None, "inconclusive"),
    ("better", 0.9, 0.05, 1.0, None, "inconclusive"),        # p_holm must be below alpha
    ("better", 0.6, 0.01, 0.01, None, "reproduced"),         # significance first
    ("equal", 0.5, 0.9, 0.01, None, "reproduced"),
    ("equal", 0.55, 0.01, 0.01, None, "reproduced"),         # equivalence first
    ("equal", 0.9, 0.01, 1.0, None, "contradicted"),
    ("equal", 0.1, 0.01, 1.0, None, "contradicted"),
    ("equal", 0.6, 0.30, 0.30, None, "inconclusive"),
    ("better", math.nan, math.nan, math.nan, None, "inconclusive"),
])
def test_verdict_rule(claim, p_gt, p_holm, tost_holm, size, expect):
    assert stats.verdict(claim, p_gt, p_holm, tost_holm, size) == expect


def words(text):
    return " ".join(text.replace("\n>", "\n").split())


def test_verdict_rule_is_written_once_in_the_code():
    """The docstring of `verdict` quotes VERDICT_RULE (test_docs.py checks the docs do too)."""
    assert words(stats.VERDICT_RULE) in words(stats.verdict.__doc__.replace(" (see `robust`)", ""))
    with pytest.raises(ValueError):
        stats.verdict("greater", 0.9, 0.01, 1, None)


def judge(pairs, claims, sizes=None):
    return [c["verdict"] for c in
            stats.judge_family([stats.compare(x, y) for x, y in pairs], claims, sizes)]


def test_verdicts_on_synthetic_data_with_known_answers():
    rng = np.random.default_rng(2024)
    base = rng.normal(0, 1, 10)
    win = rng.normal(4, 1, 10)                 # every run above every baseline run
    same30 = rng.normal(0, 1, 30)
    # one claim per family: clear win, clear loss, identical 30-run samples under both claims
    assert judge([(win, base)], ["better"]) == ["reproduced"]
    assert judge([(base, win)], ["better"]) == ["contradicted"]
    assert judge([(same30, same30.copy())], ["better"]) == ["equivalent"]
    assert judge([(same30, same30.copy())], ["equal"]) == ["reproduced"]
    # a family of two: the clear win survives Holm, and so does the clear loss
    assert judge([(win, base), (base, win)], ["better", "better"]) == ["reproduced", "contradicted"]
    # identical samples' TOST p (0.033 at 30 vs 30) does not survive Holm over a family of four
    got = judge([(win, base), (base, win), (same30, same30.copy()), (same30, same30.copy())],
                ["better", "better", "better", "equal"])
    assert got == ["reproduced", "contradicted", "inconclusive", "inconclusive"]
    # small n: complete separation at 3 vs 3 cannot reach alpha, nor can equivalence
    got = judge([([4, 5, 6], [1, 2, 3]), ([1, 2, 3], [1, 2, 3])], ["better", "equal"])
    assert got == ["inconclusive", "inconclusive"]
    # a stated size: the direction holds, the size does not
    assert judge([(win, base)], ["better"], [False]) == ["direction reproduced, size not"]


def test_holm_can_turn_a_significant_claim_inconclusive():
    rng = np.random.default_rng(9)
    y = rng.normal(0, 1, 10)
    x = y + 1.2                                   # p around 0.02 alone
    noise = [(rng.normal(0, 1, 10), rng.normal(0, 1, 10)) for _ in range(9)]
    alone = stats.judge_family([stats.compare(x, y)], ["better"])[0]
    family = stats.judge_family([stats.compare(x, y)] + [stats.compare(a, b) for a, b in noise],
                                ["better"] * 10)[0]
    assert alone["p"] < 0.05 and alone["verdict"] == "reproduced"
    assert family["p_holm"] >= 0.05 and family["verdict"] == "inconclusive"
    assert family["family_size"] == 10


def test_judge_family_skips_missing_comparisons():
    out = stats.judge_family([None, stats.compare([5, 6, 7, 8], [1, 2, 3, 4])], ["better", "better"])
    assert out[0] is None and out[1]["family_size"] == 1


def test_robust():
    assert stats.robust(["reproduced"] * 3) == "robust"
    assert stats.robust(["reproduced", "inconclusive", "reproduced"]) == "not robust"


# ----------------------------------------------------------- secondary: spread (no verdict)
def test_brown_forsythe_is_the_anova_of_absolute_deviations_from_the_median():
    """x = 1, 2, 3 (median 2: deviations 1, 0, 1), y = 0, 5, 10 (median 5: 5, 0, 5). By hand:
    group means 2/3 and 10/3, grand mean 2; between SS 32/3 (1 df), within SS 2/3 + 50/3 = 52/3
    (4 df): F = (32/3) / (13/3) = 32/13, p = P(F(1, 4) > 32/13)."""
    s = stats.spread_comparison([1, 2, 3], [0, 5, 10])
    assert s["bf_stat"] == pytest.approx(32 / 13)
    assert s["bf_p"] == pytest.approx(sps.f.sf(32 / 13, 1, 4))
    assert s["sd"] == [pytest.approx(1.0), pytest.approx(5.0)] and s["sd_ratio"] == pytest.approx(0.2)
    assert s["bound"] is None and s["at_bound"] is None and s["fisher_p"] is None


def test_fisher_on_the_runs_at_the_bound_has_the_hypergeometric_answer():
    """1 of 4 vs 3 of 4 runs at the bound: the tables with 0..4 X runs at it have probabilities
    1, 16, 36, 16, 1 (/ 70); two-sided p = (1 + 16 + 16 + 1) / 70. 0 of 10 vs 10 of 10: only this
    table and its mirror, p = 2 / C(20, 10)."""
    s = stats.spread_comparison([-200, -150, -140, -130], [-200, -200, -200, -120], bound=-200)
    assert s["at_bound"] == [1, 3] and s["fisher_p"] == pytest.approx(34 / 70)
    s = stats.spread_comparison(np.arange(10.0), np.full(10, 500.0), bound=500)
    assert s["at_bound"] == [0, 10] and s["fisher_p"] == pytest.approx(2 / math.comb(20, 10))
    assert math.isfinite(s["bf_p"]) and s["sd"][1] == 0 and math.isnan(s["sd_ratio"])


def test_a_floor_that_the_median_distance_reads_as_consistency_is_seen():
    """Y fails the same way in 6 of 10 runs (-200, its median) and is far off in the other 4;
    X is tight around -100. The pre-registered spread statistic, P(a run of X lies closer to
    X's median than a run of Y to Y's), is 46/100 (X's 2 runs at its median tie Y's 6: 6 halves;
    every X run beats Y's 4 others: 40): "X is not tighter". Brown-Forsythe and the share at the
    floor see it: 0 of 10 vs 6 of 10 at -200, Fisher p = 2 C(14, 10) / C(20, 10)."""
    x = np.array([-103, -102, -101, -100.5, -100, -100, -99.5, -99, -98, -97])
    y = np.array([-200] * 6 + [-120, -130, -140, -150], dtype=float)
    closer = stats.prob_improvement(-np.abs(x - np.median(x)), -np.abs(y - np.median(y)))
    assert closer == pytest.approx(0.46)
    s = stats.spread_comparison(x, y, bound=-200)
    zx, zy = np.abs(x - np.median(x)), np.abs(y - np.median(y))
    f = (10 * ((zx.mean() - np.r_[zx, zy].mean()) ** 2 + (zy.mean() - np.r_[zx, zy].mean()) ** 2)
         / (((zx - zx.mean()) ** 2).sum() + ((zy - zy.mean()) ** 2).sum()) * 18)
    assert s["bf_stat"] == pytest.approx(f) and s["bf_p"] == pytest.approx(sps.f.sf(f, 1, 18))
    assert s["bf_p"] < 0.05   # 0.036: mean deviations 1.3 vs 26
    assert s["at_bound"] == [0, 6]
    assert s["fisher_p"] == pytest.approx(2 * math.comb(14, 10) / math.comb(20, 10))
    lo, hi = s["sd_ratio_ci"]
    assert lo <= s["sd_ratio"] <= hi < 1


def test_spread_without_spread_or_runs_is_nan_not_an_error():
    s = stats.spread_comparison([3, 3, 3], [3, 3], bound=3)
    assert math.isnan(s["bf_p"]) and s["at_bound"] == [3, 2] and s["fisher_p"] == 1.0
    s = stats.spread_comparison([1.0], [2.0, math.nan, 4.0])
    assert s["n"] == [1, 2] and math.isnan(s["bf_p"]) and math.isnan(s["sd_ratio"])


# ------------------------------------------------------------------------------------ power
def test_power_table_shape_and_known_points():
    rows = stats.power_table(ns=(3, 10), family_sizes=(1, 10), sims=4000)
    by = {(r["n"], r["m"]): r for r in rows}
    assert by[(3, 1)]["detectable"] is None           # 3 vs 3: min exact p = 0.1
    assert by[(3, 1)]["equivalence_rate"] == 0.0
    assert 0.81 < by[(10, 1)]["detectable"] < 0.87
    assert by[(10, 10)]["detectable"] > by[(10, 1)]["detectable"]
    assert by[(10, 10)]["alpha"] == pytest.approx(0.005)


def test_detectable_effect_has_the_stated_power():
    """Check the order-statistic shortcut against the exact test itself."""
    p = stats.detectable_effects(10, [0.05], sims=20_000)[0]
    rng = np.random.default_rng(77)
    x, y = normal_pair(rng, p, 10, 4000)
    power = np.mean(sps.mannwhitneyu(x, y, axis=1, method="exact").pvalue < 0.05)
    assert abs(power - 0.8) < 3 * math.sqrt(0.16 / 4000) + 0.01


# ------------------------------------------------------------------------- at sweep scale
# The pair-matrix forms the O(n + m) code replaced, kept here as references: every fast path
# must give the same bits (the sums involved are exact multiples of 1/2).
def reference_prob_improvement(x, y):
    x, y = np.sort(x), np.sort(y)
    return float(np.mean((x[:, None] > y[None, :]) + 0.5 * (x[:, None] == y[None, :])))


def reference_resample_counts(n, rng, n_boot):
    idx = rng.integers(0, n, size=(n_boot, n), dtype=np.int32) + n * np.arange(n_boot)[:, None]
    return np.bincount(idx.ravel(), minlength=n_boot * n).reshape(n_boot, n).astype(float)


def reference_prob_improvement_ci(x, y, n_boot):
    x, y = np.sort(np.asarray(x, dtype=float)), np.sort(np.asarray(y, dtype=float))
    if (x.tobytes(), y.tobytes()) > (y.tobytes(), x.tobytes()):   # the one canonical order
        lo, hi = reference_prob_improvement_ci(y, x, n_boot)
        return (1.0 - hi, 1.0 - lo)
    rng = stats.data_rng("prob_improvement", x, y)
    pair = (x[:, None] > y[None, :]) + 0.5 * (x[:, None] == y[None, :])
    cx = reference_resample_counts(x.size, rng, n_boot)
    cy = reference_resample_counts(y.size, rng, n_boot)
    return stats._percentile_ci(((cx @ pair) * cy).sum(axis=1) / (x.size * y.size))


def reference_profile(s, taus, n_boot=2000):
    s = np.sort(s)
    boot = (stats._resample(s, stats.data_rng("profile", s), n_boot)[:, :, None] > taus).mean(axis=1)
    return np.percentile(boot, 2.5, axis=0), np.percentile(boot, 97.5, axis=0)


def scores(rng, n, tied):
    x = rng.normal(0, 1, n)
    return np.round(2 * x) if tied else x


@pytest.mark.parametrize("n, m, tied", [(3, 3, False), (10, 10, True), (7, 12, True),
                                        (40, 25, False), (300, 200, True)])
def test_fast_forms_are_bit_identical_to_the_pair_matrix(n, m, tied):
    rng = np.random.default_rng(n + m)
    x, y = scores(rng, n, tied) + 0.2, scores(rng, m, tied)
    assert stats.prob_improvement(x, y) == reference_prob_improvement(x, y)
    assert stats.prob_improvement_ci(x, y, 3000) == reference_prob_improvement_ci(x, y, 3000)
    xs, ys = np.sort(x), np.sort(y)
    gt = (xs[:, None] > ys[None, :]) + 0.5 * (xs[:, None] == ys[None, :])
    px, py = stats._placements(x, y)   # in the samples' own order
    assert np.array_equal(np.sort(px), np.sort(gt.mean(axis=1)))
    assert np.array_equal(np.sort(py), np.sort(gt.mean(axis=0)))
    taus = np.linspace(x.min() - 1, x.max() + 1, 57)
    _, lo, hi = stats.performance_profile(x, taus)
    ref_lo, ref_hi = reference_profile(x, taus)
    assert np.array_equal(lo, ref_lo) and np.array_equal(hi, ref_hi)
    gen = stats.data_rng("c", x)
    assert np.array_equal(stats._resample_counts(n, gen, 999),
                          reference_resample_counts(n, stats.data_rng("c", x), 999))


def test_blockwise_int32_draws_are_one_int64_draw():
    """_index_blocks stands in for _resample's one int64 call: numpy must draw the same values
    for int32 and in row blocks (its generators keep their spare 32-bit half-words), and
    _skipped must land where the draws end."""
    for n in (2, 3, 10, 999, 1000, 40_000):
        one = np.random.default_rng(n).integers(0, n, size=(300, n))
        rng = np.random.default_rng(n)
        blocks = list(stats._index_blocks(n, rng, 300, width=n * 37))
        assert len(blocks) > 1 or n < 4000
        assert all(i.dtype == np.int32 for _, _, i in blocks)
        assert np.array_equal(one, np.concatenate([i for _, _, i in blocks]))
        after = np.random.default_rng(n)
        after.integers(0, n, size=(300, n))
        skipped = stats._skipped(np.random.default_rng(n), n, 300)
        assert np.array_equal(after.integers(0, 7, 99), skipped.integers(0, 7, 99))


@pytest.mark.parametrize("n, tied", [(51, False), (120, True), (400, False)])
def test_iqm_ci_from_counts_equals_the_index_bootstrap(n, tied):
    x = scores(np.random.default_rng(n), n, tied) * 40 + 300
    fast = stats.iqm_ci(x, 4000)
    slow = stats.bootstrap_ci(x, stats.iqm, "iqm", 4000)
    assert fast == pytest.approx(slow, rel=1e-12, abs=1e-12)
    small = x[:stats.EXACT_MAX]
    assert stats.iqm_ci(small, 4000) == stats.bootstrap_ci(small, stats.iqm, "iqm", 4000)


@pytest.mark.parametrize("n", [30, 40, 50])
@pytest.mark.parametrize("tied", [False, True])
def test_exact_and_normal_approximation_agree_where_both_are_computed(n, tied):
    """The rule switches from exact_p to asymptotic_p above 50 runs per side; at and below the
    switch both are computed here: within 0.005 everywhere, within 20% (relative) for
    p >= 0.001 at n = 50, and never smaller than the exact p below 0.05 at n = 50 (the
    approximation errs on the conservative side in the tail)."""
    rng = np.random.default_rng(1000 * n + tied)
    for shift in np.linspace(0, 1.2, 13):
        x, y = scores(rng, n, tied) + shift, scores(rng, n, tied)
        if tied:
            x = np.round(x)
        exact, approx = stats.exact_p(x, y), stats.asymptotic_p(x, y)
        assert abs(exact - approx) < 0.005, (shift, exact, approx)
        if n == 50 and exact >= 1e-3:
            assert abs(math.log(approx / exact)) < 0.2, (shift, exact, approx)
        if n == 50 and exact < 0.05:
            assert approx >= exact, (shift, exact, approx)


def test_p_value_follows_the_rule():
    rng = np.random.default_rng(7)
    x, y = rng.normal(0.5, 1, 50), rng.normal(0, 1, 51)
    assert stats.p_method(50, 50) == "exact" and stats.p_method(50, 51) == "normal approximation"
    assert stats.p_value(x, y[:50]) == stats.exact_p(x, y[:50])
    assert stats.p_value(x, y) == stats.asymptotic_p(x, y)
    big = np.round(rng.normal(0, 1, (2, 1000)) * 3)
    assert 0 < stats.p_value(big[0], big[1]) <= 1
    assert stats.p_value(np.ones(60), np.ones(70)) == 1.0
    with pytest.raises(ValueError, match="use p_value"):
        stats.exact_p(big[0], big[1])        # would need a 24 GB table


def test_memo_defers_reuses_and_persists(tmp_path):
    rng = np.random.default_rng(8)
    x, y = rng.normal(0.5, 1, 80), rng.normal(0, 1, 90)
    stats._memo.clear()
    stats._used.clear()
    with stats.deferred():
        assert all(math.isnan(v) for v in stats.prob_improvement_ci(x, y))   # recorded only
        assert all(math.isnan(v) for v in stats.iqm_ci(x))
    assert len(stats._memo) == 2                      # computed on leaving the block
    ci, iqm_ci = stats.prob_improvement_ci(x, y), stats.iqm_ci(x)
    assert ci == reference_prob_improvement_ci(x, y, stats.N_BOOT)
    assert iqm_ci == pytest.approx(stats.bootstrap_ci(x, stats.iqm, "iqm"), rel=1e-12)
    path = str(tmp_path / "memo.json")
    assert stats.save_memo(path)
    stats._memo.clear()
    assert stats.load_memo(path) == 2
    assert stats.prob_improvement_ci(x, y) == ci and stats.iqm_ci(x) == iqm_ci
    assert len(stats._memo) == 2                      # nothing recomputed
    data = json.load(open(path))
    data["code"] = "another version"
    json.dump(data, open(path, "w"))
    stats._memo.clear()
    assert stats.load_memo(path) == 0                 # made by other code: not reused


@pytest.mark.parametrize("p_gt, p_holm, tost_holm, expect", [
    (0.80, 0.01, 0.90, "reproduced"),      # significantly better
    (0.52, 0.90, 0.01, "reproduced"),      # equivalent within the margin: matches
    (0.20, 0.01, 0.90, "contradicted"),    # significantly worse
    (0.60, 0.30, 0.20, "inconclusive"),
    (0.50, 0.01, 0.30, "inconclusive"),    # P = 1/2 is never significant
])
def test_matches_or_beats_follows_the_protocols_rule(p_gt, p_holm, tost_holm, expect):
    assert stats.verdict("better_or_equal", p_gt, p_holm, tost_holm) == expect


def test_matches_or_beats_on_data_of_known_answers():
    """n = 30 per side at the v2 margin: identical samples match, a shifted-up X beats, a
    shifted-down X is contradicted; the same through judge_family's Holm step."""
    base = np.arange(30, dtype=float)
    margin = (0.29, 0.71)
    comps = [stats.compare(base + 0.5, base, margin), stats.compare(base + 40, base, margin),
             stats.compare(base - 40, base, margin)]
    judged = stats.judge_family(comps, ["better_or_equal"] * 3)
    assert [j["verdict"] for j in judged] == ["reproduced", "reproduced", "contradicted"]
    assert judged[0]["p_holm"] > 0.05 and judged[0]["tost_holm"] < 0.05   # matched, not beaten
    # The wider v2 margin makes the same near-identical samples more clearly equivalent.
    assert stats.compare(base + 0.5, base, margin)["tost_p"] < stats.compare(base + 0.5, base)["tost_p"]


def test_the_rule_text_follows_the_margin_and_the_claim_types():
    assert "[0.29, 0.71]" in stats.verdict_rule((0.29, 0.71))
    assert stats.verdict_rule() == stats.VERDICT_RULE
    assert "matches or beats" in stats.VERDICT_RULE
    assert "matches or beats" not in stats.verdict_rule(stats.MARGIN, ("better", "equal"))
