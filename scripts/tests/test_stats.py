"""Tests of scripts/stats.py: each test against scipy / statsmodels or a known answer.

Run: /usr/bin/python3 -m pytest scripts/tests (ctest runs it as `scripts`).
"""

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
def test_holm_matches_statsmodels():
    from statsmodels.stats.multitest import multipletests
    rng = np.random.default_rng(11)
    for m in (1, 2, 5, 11, 25):
        p = rng.uniform(0, 0.2, m) ** 2
        p[rng.integers(0, m)] = p[0]           # a tie
        ref = multipletests(p, method="holm")[1]
        assert np.allclose(stats.holm(p), ref, rtol=0, atol=1e-15)


def test_holm_leaves_out_nan():
    from statsmodels.stats.multitest import multipletests
    p = [0.01, math.nan, 0.04, 0.03]
    out = stats.holm(p)
    assert math.isnan(out[1])
    assert np.allclose(out[[0, 2, 3]], multipletests([0.01, 0.04, 0.03], method="holm")[1])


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
