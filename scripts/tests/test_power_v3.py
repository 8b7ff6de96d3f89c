"""scripts/power_v3.py: its Monte-Carlo numbers against closed forms, its tests against
scripts/stats.py and scipy, and the multiple-test procedures on hand-worked examples."""

import math
import os
import sys

import numpy as np
import pytest
from scipy import stats as sps

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
import power_v3 as pv  # noqa: E402
import stats  # noqa: E402


def test_noether_closed_form():
    # 0.5 + (1.95996 + 0.84162) sqrt(201 / 120000) = 0.5 + 2.80158 x 0.040927 = 0.61466
    assert pv.noether_detectable(100, 100, 0.05) == pytest.approx(0.61466, abs=1e-4)
    # 0.5 + 2.80158 sqrt(61 / 10800) = 0.5 + 2.80158 x 0.075154 = 0.71055
    assert pv.noether_detectable(30, 30, 0.05) == pytest.approx(0.71055, abs=1e-4)


def test_detectable_effect_by_simulation_is_noethers():
    rng = np.random.default_rng(1)
    for n, alpha in ((100, 0.05), (100, 0.05 / 34)):
        mc = pv.detectable_mc(n, n, alpha, rng, sims=3000)
        assert mc == pytest.approx(pv.noether_detectable(n, n, alpha), abs=0.01)


def test_equivalence_rate_by_simulation_is_the_normal_approximation():
    # Brunner-Munzel's TOST is a little conservative at small n (its t reference); from n = 100
    # on the normal approximation is within a few points
    rng = np.random.default_rng(2)
    for n, alpha in ((100, 0.05), (150, 0.05 / 34)):
        mc = pv.equivalence_mc(n, n, [alpha], (0.36, 0.64), 0.5, rng, sims=3000)[0]
        assert mc == pytest.approx(pv.tost_rate_normal(n, n, alpha, (0.36, 0.64)), abs=0.04)


def test_tost_rate_normal_by_hand():
    # se = sqrt(201 / 120000) = 0.040927; z_0.95 = 1.644854
    # P(0.36 + z se < A < 0.64 - z se) = 2 Phi((0.14 - z se) / se) - 1
    se = math.sqrt(201 / 120000)
    z = sps.norm.ppf(0.95)
    want = 2 * sps.norm.cdf((0.14 - z * se) / se) - 1
    assert pv.tost_rate_normal(100, 100, 0.05, (0.36, 0.64)) == pytest.approx(want, rel=1e-12)
    assert want == pytest.approx(0.9252, abs=1e-3)


def test_averaged_difference_test_has_its_size():
    rng = np.random.default_rng(3)
    rej, _ = pv.averaged_mc(100, 50, 4, [0.05], (0.36, 0.64), 0.5, rng, sims=3000)
    assert 0.035 < rej[0] < 0.065


def test_averaged_tests_with_one_env_are_mann_whitney_without_continuity():
    rng = np.random.default_rng(4)
    x, y = rng.standard_normal((5, 40)) + 0.3, rng.standard_normal((5, 30))
    x[:, :5] = 0.0   # ties
    y[:, :5] = 0.0
    _, p, _ = pv.averaged_tests([x], [y], (0.36, 0.64))
    for r in range(5):
        want = sps.mannwhitneyu(x[r], y[r], alternative="two-sided", method="asymptotic",
                                use_continuity=False).pvalue
        assert p[r] == pytest.approx(want, rel=1e-9)


def test_row_tests_are_the_reports():
    rng = np.random.default_rng(5)
    x, y = np.round(rng.standard_normal((4, 60)) * 3), np.round(rng.standard_normal((4, 55)) * 3)
    p = pv.mwu_p(x, y)
    t = pv.tost_p(x, y, (0.36, 0.64))
    for r in range(4):
        assert p[r] == pytest.approx(stats.asymptotic_p(x[r], y[r]), rel=1e-12)
        assert t[r] == pytest.approx(stats.tost(x[r], y[r], (0.36, 0.64)), rel=1e-12)


def test_holm_shaffer_by_hand():
    # sorted: 0.01 (a), 0.02 (a), 0.03 (b), 0.04 (b); units left: 2, 2, 1, 1
    adj = pv.holm_shaffer([0.01, 0.02, 0.03, 0.04], ["a", "a", "b", "b"])
    assert adj == pytest.approx([0.02, 0.04, 0.04, 0.04])
    assert pv.holm([0.01, 0.02, 0.03, 0.04]) == pytest.approx([0.04, 0.06, 0.06, 0.06])


def test_holm_shaffer_is_holm_with_one_hypothesis_a_unit_and_never_above_it():
    rng = np.random.default_rng(6)
    for _ in range(50):
        p = rng.uniform(0, 0.2, 12)
        assert pv.holm_shaffer(p, list(range(12))) == pytest.approx(pv.holm(p))
        units = rng.integers(0, 6, 12)
        assert np.all(pv.holm_shaffer(p, units) <= pv.holm(p) + 1e-15)


def test_size_parts():
    claim = {"size": {"x_within": 600, "y_median_beyond": 1600, "median_ratio_at_least": 2.5}}
    x = np.array([[500.0, 550, 600], [500, 550, 601], [500, 550, 600]])
    y = np.array([[np.inf, np.inf, 1000], [np.inf] * 3, [1500, 1500, 1500]])
    # row 0: every x <= 600, median y never (> 1,600, ratio infinite): holds
    # row 1: one x over 600; row 2: median y 1,500, not beyond 1,600
    assert pv.size_holds(claim, (x, y)).tolist() == [True, False, False]


def test_smoothed_bootstrap_keeps_bounds_and_never():
    rng = np.random.default_rng(7)
    v = np.array([-200.0] * 10 + list(np.linspace(-150, -110, 20)))
    s = pv.smoothed(v, (200, 30), rng, {"kind": "floor", "value": -200})
    assert s.min() >= -200 and np.mean(s == -200) == pytest.approx(1 / 3, abs=0.05)
    e = pv.smoothed(np.array([400.0, 500, np.inf]), (100, 3), rng)
    assert np.mean(np.isinf(e)) == pytest.approx(1 / 3, abs=0.1)
