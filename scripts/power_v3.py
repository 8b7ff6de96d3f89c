#!/usr/bin/python3
"""The v3 protocol's power analysis: what the planned seed counts can decide at the margin.

    /usr/bin/python3 scripts/power_v3.py experiments/protocol_v3.yaml
                     [--v2 results/v2] [--sims 4000] [--study-sims 1000] [--out FILE.md]

Three tables (docs/protocol_v3.md, "Power"), each from a fixed random seed, so the same command
gives the same file:

1. One comparison, n runs per model, normal shift model (X ~ N(d, 1), Y ~ N(0, 1),
   P(X > Y) = Phi(d / sqrt 2)): the P(X > Y) that the two-sided Mann-Whitney test (normal
   approximation with continuity correction, what scripts/stats.py `p_value` uses beyond 50
   runs a side) detects with 80% power, and how often the TOST (scripts/stats.py `tost`:
   Brunner-Munzel, two one-sided tests) declares two models equivalent when P(X > Y) = 0.5 and
   when it is 0.55, at the level of a test alone and at the first step of the study-wide
   procedure (alpha / units for Holm-Shaffer, alpha / hypotheses for plain Holm).
2. The same for a contrast averaged over environments (the [BASES] units): the mean of the
   per-env P(X > Y), its difference test with the permutation variance, its TOST with the
   Brunner-Munzel variance.
3. The whole confirmatory procedure, simulated: each unit's runs drawn from v2's committed runs
   (results/v2: a smoothed bootstrap of each model's per-run scores; a score at the env's bound
   stays there), at the design's seed counts and at v2's 30, every unit tested, the study-wide
   procedure applied, and the verdict words counted. Units about models v2 did not run are drawn
   from a v2 stand-in named in the table (both sides from one model: no difference).

Closed forms the Monte-Carlo tables can be checked against (scripts/tests/test_power_v3.py):
Noether's P(X > Y) detectable with power 1 - beta at level alpha, 0.5 + (z_{1 - alpha/2} +
z_{1 - beta}) sqrt((n + m + 1) / (12 n m)), and the normal approximation of the TOST's rate.
"""

import argparse
import math
import os
import sys

import numpy as np
import yaml
from scipy import stats as sps

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
import metrics as mt  # noqa: E402
import stats  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, ".."))
SEED = 20261221
NS = (30, 50, 100, 150, 200)


# ------------------------------------------------------------------------------ closed forms
def noether_detectable(n, m, alpha, power=0.8):
    """Noether's (1987) P(X > Y) detectable by the two-sided rank-sum test with `power`."""
    z = sps.norm.ppf(1 - alpha / 2) + sps.norm.ppf(power)
    return 0.5 + z * math.sqrt((n + m + 1) / (12 * n * m))


def tost_rate_normal(n, m, alpha, margin, a_true=0.5):
    """Normal approximation of P(TOST declares equivalence): P(low + z se < A-hat < high - z se),
    A-hat ~ N(a_true, se^2), se^2 = (n + m + 1) / (12 n m) (its variance for identical
    distributions)."""
    se = math.sqrt((n + m + 1) / (12 * n * m))
    z = sps.norm.ppf(1 - alpha)
    lo, hi = margin
    return max(0.0, sps.norm.cdf((hi - z * se - a_true) / se) - sps.norm.cdf((lo + z * se - a_true) / se))


def shift_of(a):
    """The normal shift d with P(X > Y) = a."""
    return math.sqrt(2) * sps.norm.ppf(a)


# ------------------------------------------------------------------ multiple-test procedures
def holm(p):
    return stats.holm(p)


def holm_shaffer(p, units):
    """Adjusted p-values of Holm's step-down with Shaffer's (1986) logical restriction: the
    hypotheses of one unit cannot all be true (a unit's difference null, P(X > Y) = 1/2, and its
    equivalence null, P(X > Y) outside the margin, exclude each other). At step j the multiplier
    is the largest number of hypotheses not yet rejected that can be true together: the number
    of units that still have one. It is the closed test with Bonferroni local tests, so it
    controls the family-wise error rate under any dependence, and no multiplier exceeds Holm's.
    NaN p-values are left out (as stats.holm)."""
    p = np.asarray(p, dtype=float)
    units = np.asarray(units)
    out = np.full(p.shape, math.nan)
    ok = np.flatnonzero(np.isfinite(p))
    if ok.size == 0:
        return out
    order = ok[np.argsort(p[ok], kind="stable")]
    running = 0.0
    for j, i in enumerate(order):
        t = len(set(units[order[j:]].tolist()))
        running = max(running, min(1.0, t * p[i]))
        out[i] = running
    return out


# ------------------------------------------------------------------------- vectorised tests
def mwu_p(x, y):
    """Two-sided Mann-Whitney p per row (normal approximation, tie and continuity corrections:
    scipy.stats.mannwhitneyu(method="asymptotic"), as stats.asymptotic_p), rows of x and y."""
    return sps.mannwhitneyu(x, y, alternative="two-sided", method="asymptotic", axis=1).pvalue


def bm(x, y, chunk=200):
    """stats.brunner_munzel over rows, in chunks (its stacks build the pair matrix)."""
    outs = [stats.brunner_munzel(x[a:a + chunk], y[a:a + chunk]) for a in range(0, len(x), chunk)]
    return tuple(np.concatenate([o[k] for o in outs]) for k in range(3))


def tost_p(x, y, margin):
    return stats._tost_p(*bm(x, y), margin)


def null_var_a(x, y):
    """Per row: the permutation variance of the P(X > Y) estimate, tie-corrected."""
    n, m = x.shape[1], y.shape[1]
    pooled = np.concatenate([x, y], axis=1)
    N = n + m
    ties = np.empty(len(x))
    for r, row in enumerate(pooled):
        _, t = np.unique(row, return_counts=True)
        ties[r] = np.sum(t ** 3 - t)
    return ((N + 1) - ties / (N * (N - 1))) / (12 * n * m)


def averaged_tests(xs, ys, margin):
    """Per row: (A-bar, two-sided p of A-bar = 1/2 with the permutation variance, TOST p with the
    Brunner-Munzel variance, normal), over the envs' samples xs[e], ys[e]."""
    a, v_bm, v_0 = 0.0, 0.0, 0.0
    for x, y in zip(xs, ys):
        ph, se, _ = bm(x, y)
        a = a + ph
        v_bm = v_bm + se ** 2
        v_0 = v_0 + null_var_a(x, y)
    e = len(xs)
    a, se_bm, se_0 = a / e, np.sqrt(v_bm) / e, np.sqrt(v_0) / e
    p = 2 * sps.norm.sf(np.abs(a - 0.5) / se_0)
    lo, hi = margin
    t = np.maximum(sps.norm.sf((a - lo) / se_bm), sps.norm.cdf((a - hi) / se_bm))
    return a, p, t


def bf_p(x, y):
    """Brown-Forsythe per row (scipy.stats.levene, center="median") and whether X's mean
    absolute deviation from its median is the smaller."""
    p = np.empty(len(x))
    smaller = np.empty(len(x), dtype=bool)
    for r in range(len(x)):
        with np.errstate(divide="ignore", invalid="ignore"):
            p[r] = sps.levene(x[r], y[r], center="median").pvalue
        smaller[r] = (np.mean(np.abs(x[r] - np.median(x[r])))
                      < np.mean(np.abs(y[r] - np.median(y[r]))))
    return np.nan_to_num(p, nan=1.0), smaller


# ---------------------------------------------------------------- table 1: one comparison
def detectable_mc(n, m, alpha, rng, sims, power=0.8, chunk=400):
    """The P(X > Y) detected with `power` by the asymptotic two-sided test, normal shift model,
    by common random numbers: the test rejects upward iff U > u_crit, and U(d) counts the pair
    differences y_j - x_i below d, so the d with `power` is that quantile of the
    (u_crit + 1)-th smallest pair difference (the lower side adds < alpha / 2; ignored)."""
    sd0 = math.sqrt(n * m * (n + m + 1) / 12)
    u_crit = math.floor(n * m / 2 + 0.5 + sps.norm.ppf(1 - alpha / 2) * sd0)
    k = u_crit   # 0-based index of the (u_crit + 1)-th smallest difference
    if k >= n * m:
        return math.nan
    vals = []
    for a in range(0, sims, chunk):
        s = min(chunk, sims - a)
        zx = rng.standard_normal((s, n))
        zy = rng.standard_normal((s, m))
        d = (zy[:, None, :] - zx[:, :, None]).reshape(s, n * m)
        vals.append(np.partition(d, k, axis=1)[:, k])
    delta = np.quantile(np.concatenate(vals), power)
    return float(sps.norm.cdf(delta / math.sqrt(2)))


def equivalence_mc(n, m, alphas, margin, a_true, rng, sims, chunk=400):
    """P(TOST p < alpha) for each alpha, X ~ N(d, 1), Y ~ N(0, 1), P(X > Y) = a_true."""
    d = shift_of(a_true)
    ps = []
    for a in range(0, sims, chunk):
        s = min(chunk, sims - a)
        x = rng.standard_normal((s, n)) + d
        y = rng.standard_normal((s, m))
        ps.append(tost_p(x, y, margin))
    ps = np.concatenate(ps)
    return [float(np.mean(ps < al)) for al in alphas]


def averaged_mc(n, m, envs, alphas, margin, a_true, rng, sims, chunk=400):
    """For a contrast averaged over `envs` envs (each n vs m, P(X > Y) = a_true in each): the
    rejection rate of the difference test and P(equivalent), per alpha."""
    d = shift_of(a_true)
    pd, pt = [], []
    for a in range(0, sims, chunk):
        s = min(chunk, sims - a)
        xs = [rng.standard_normal((s, n)) + d for _ in range(envs)]
        ys = [rng.standard_normal((s, m)) for _ in range(envs)]
        _, p, t = averaged_tests(xs, ys, margin)
        pd.append(p)
        pt.append(t)
    pd, pt = np.concatenate(pd), np.concatenate(pt)
    return [float(np.mean(pd < al)) for al in alphas], [float(np.mean(pt < al)) for al in alphas]


def averaged_detectable(n, m, envs, alpha, power=0.8):
    """Normal approximation: the averaged P(X > Y) detected with `power` (the averaged
    estimate's variance is the mean of the per-env variances / envs)."""
    z = sps.norm.ppf(1 - alpha / 2) + sps.norm.ppf(power)
    return 0.5 + z * math.sqrt((n + m + 1) / (12 * n * m) / envs)


# -------------------------------------------------------------- table 3: the procedure
def counts(protocol):
    units = protocol["units"]
    hyps = sum(1 if u["test"] == "spread" else 2 for u in units.values())
    return len(units), hyps


def envs_of(protocol, unit):
    e = unit.get("envs", unit.get("env"))
    if e == "all":
        return list(protocol["design"]["envs"])
    return e if isinstance(e, list) else [e]


def model_envs(protocol, model):
    spec = protocol["design"]["models"].get(model)
    return spec.get("envs") if spec else None


def resolve(protocol, env, model):
    return protocol["design"]["reference_model"][env] if model == "cheb_ref" else model


# Units about models v2 did not run: the v2 model each side is drawn from.
STAND_INS = {"legendre": "cheb_ref", "rff": "fourier", "lff": "fourier", "rbf": "cheb_ref",
             "chebykan": "cheb_ref", "mlp_ln": "mlp", "cheb_ln": "cheb_ref"}


def v2_scores(root, protocol):
    """{env: {model: {metric: np.array}}} of v2's completed runs (the metrics table 3 uses)."""
    runs = cr.load_sweep(root)
    out = {}
    for r in runs:
        if r.status != "completed" or r.excluded:
            continue
        out.setdefault(r.env, {}).setdefault(r.model, []).append(r)
    scores = {}
    for env, models in out.items():
        scores[env] = {}
        for model, rs in models.items():
            scores[env][model] = {m: mt.values(rs, m) for m in
                                  ("last100", "greedy_final", "solve_episode", "greedy_auc")}
    return scores


def primary(protocol, measure, env):
    p = protocol["measures"][measure]["primary"]
    name = p.get(env, p.get("default"))
    if name == "primary_performance":
        return primary(protocol, "performance", env)
    # v2 had 10 greedy points: its last 3 stand for v3's last 5 of 20 (greedy_final5)
    return "greedy_final" if name == "greedy_final5" else name


def bound_of(protocol, env, metric):
    b = protocol["design"]["envs"][env].get("bound")
    if not b or metric not in ("greedy_final", "last100", "greedy_auc"):
        return None
    return b


def smoothed(values, size, rng, bound=None):
    """A smoothed bootstrap sample [size[0], size[1]] of `values`: resampled, plus Gaussian noise
    with Silverman's bandwidth; values at the env's bound stay at it, no value crosses it;
    infinite values (never solved) stay infinite."""
    v = np.asarray(values, dtype=float)
    finite = v[np.isfinite(v)]
    sd = np.std(finite, ddof=1) if finite.size > 1 else 0.0
    iqr = np.subtract(*np.percentile(finite, [75, 25])) if finite.size > 1 else 0.0
    h = 0.9 * min(sd, iqr / 1.34 if iqr > 0 else sd) * finite.size ** -0.2
    draw = v[rng.integers(0, v.size, size=size)]
    noise = rng.standard_normal(size) * h
    out = np.where(np.isfinite(draw), draw + noise, draw)
    if bound is not None:
        at = draw == bound["value"]
        out = np.where(at, draw, out)
        out = (np.minimum(out, bound["value"]) if bound["kind"] == "ceiling"
               else np.maximum(out, bound["value"]))
    return out


def oriented_solve(x):
    return -x   # fewer episodes is better; never (inf) -> -inf, below every solve


def spread_ready(x, y):
    """v2's rule for "never" in a spread comparison: one episode past the latest solve of either
    model, so the distances to the median are finite."""
    both = np.concatenate([x, y], axis=1)
    finite = np.where(np.isfinite(both), both, -np.inf)
    cap = finite.max(axis=1, keepdims=True) + 1
    return np.where(np.isfinite(x), x, cap), np.where(np.isfinite(y), y, cap)


def n_of(protocol, env, model, design_n):
    """Runs per model in the design (its tier's evaluation seeds in the env), or design_n."""
    if design_n is not None:
        return design_n
    tier = protocol["design"]["models"][model]["tier"]
    ev = protocol["design"]["seeds"]["evaluation"]
    lo, hi = (ev["tier1_by_env"][env] if tier == 1 and env in (ev.get("tier1_by_env") or {})
              else ev[f"tier{tier}"])
    return hi - lo + 1


def simulate(protocol, scores, sims, rng, n=None):
    """Table 3: per claim reading a confirmatory unit, the share of simulated studies giving
    each verdict word under the declared procedure, and under plain Holm for comparison.
    n: runs per model (None: the design's tiers)."""
    alpha = protocol["alpha"]
    margin = tuple(protocol["margin"])
    units = protocol["units"]
    hyp_p, hyp_unit, hyp_kind = [], [], []
    unit_info = {}
    for uid, u in units.items():
        a_model, b_model = u["pair"]
        envs = [e for e in envs_of(protocol, u)
                if all(model_envs(protocol, m) in (None,) or e in model_envs(protocol, m)
                       for m in (a_model, b_model))]
        samples = []
        for env in envs:
            metric = primary(protocol, u["measure"], env)
            pair = []
            for side, model in enumerate((a_model, b_model)):
                source = STAND_INS.get(model, model)
                v2_model = resolve(protocol, env, source)
                k = n_of(protocol, env, resolve(protocol, env, model), n)
                vals = scores[env][v2_model][metric]
                pair.append(smoothed(vals, (sims, k), rng, bound_of(protocol, env, metric)))
            if metric == "solve_episode":
                if u["test"] == "spread":
                    pair = list(spread_ready(*pair))
                else:
                    pair = [oriented_solve(s) for s in pair]
            samples.append(pair)
        info = {"p_hat": None, "size": None}
        if u["test"] == "spread":
            x, y = samples[0]
            p, smaller = bf_p(x, y)
            hyp_p.append(p), hyp_unit.append(uid), hyp_kind.append("spread")
            info["smaller"] = smaller
        elif u["test"] == "rank":
            x, y = samples[0]
            hyp_p.append(mwu_p(x, y)), hyp_unit.append(uid), hyp_kind.append("diff")
            hyp_p.append(tost_p(x, y, margin)), hyp_unit.append(uid), hyp_kind.append("tost")
            info["p_hat"] = bm(x, y)[0]
            if u["measure"] == "efficiency":
                info["episodes"] = (-x, -y)   # back to episodes for the size parts
        else:
            a, p, t = averaged_tests([s[0] for s in samples], [s[1] for s in samples], margin)
            hyp_p.append(p), hyp_unit.append(uid), hyp_kind.append("diff")
            hyp_p.append(t), hyp_unit.append(uid), hyp_kind.append("tost")
            info["p_hat"] = a
        unit_info[uid] = info
    P = np.vstack(hyp_p).T          # [sims, hypotheses]
    results = {}
    for proc in ("holm_shaffer", "holm"):
        adj = np.vstack([holm_shaffer(row, hyp_unit) if proc == "holm_shaffer" else holm(row)
                         for row in P])
        results[proc] = verdicts(protocol, adj, hyp_unit, hyp_kind, unit_info, alpha)
    return results


def size_holds(claim, episodes):
    """Per row: whether every part of a claim's stated size holds (x_within: every X run;
    y_median_beyond: the median Y; median_ratio_at_least: median Y / median X)."""
    x, y = episodes
    s = claim["size"]
    ok = np.ones(len(x), dtype=bool)
    if "x_within" in s:
        ok &= np.all(x <= s["x_within"], axis=1)
    mx, my = np.median(x, axis=1), np.median(y, axis=1)
    if "y_median_beyond" in s:
        ok &= my > s["y_median_beyond"]
    if "median_ratio_at_least" in s:
        with np.errstate(divide="ignore", invalid="ignore"):
            ok &= np.where(np.isinf(my), True, my / mx >= s["median_ratio_at_least"])
    return ok


WORDS = ("reproduced", "direction reproduced, size not", "contradicted", "equivalent",
         "inconclusive")


def verdicts(protocol, adj, hyp_unit, hyp_kind, unit_info, alpha):
    """{claim id: {word: share of the simulated studies}} for every confirmatory claim."""
    idx = {}
    for j, (u, k) in enumerate(zip(hyp_unit, hyp_kind)):
        idx[(u, k)] = j
    out = {}
    for fam in protocol["families"].values():
        if not fam.get("confirmatory"):
            continue
        for cid, c in fam["claims"].items():
            uid = c["unit"]
            u = protocol["units"][uid]
            info = unit_info[uid]
            kind = c["kind"]
            flip = list(u["pair"]) != [c["x"], c["y"]]   # the claim's X is the unit's second
            words = []
            if u["test"] == "spread":
                p = adj[:, idx[(uid, "spread")]]
                smaller = info["smaller"] if not flip else ~info["smaller"]
                for r in range(len(p)):
                    words.append("inconclusive" if not p[r] < alpha else
                                 "reproduced" if smaller[r] else "contradicted")
            else:
                pd, pt = adj[:, idx[(uid, "diff")]], adj[:, idx[(uid, "tost")]]
                ph = info["p_hat"] if not flip else 1 - info["p_hat"]
                ok = None
                if c.get("size") and "episodes" in info:
                    ep = info["episodes"] if not flip else info["episodes"][::-1]
                    ok = size_holds(c, ep)
                rule = {"better": "better", "no_difference": "equal",
                        "matches_or_beats": "better_or_equal"}[kind]
                for r in range(len(pd)):
                    words.append(stats.verdict(rule, float(ph[r]), float(pd[r]), float(pt[r]),
                                               None if ok is None else bool(ok[r]), alpha))
            words = np.array(words)
            out[cid] = {w: float(np.mean(words == w)) for w in WORDS}
    return out


# ----------------------------------------------------------------------------------- output
def fmt(x):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2f}"


def table1(protocol, sims, rng):
    alpha = protocol["alpha"]
    margin = tuple(protocol["margin"])
    u, h = counts(protocol)
    levels = [("alone", alpha), (f"alpha/{u}", alpha / u), (f"alpha/{h} (Holm's first step)", alpha / h)]
    lines = ["| runs per model | level | P(X > Y) detected with 80% power | P(equivalent), "
             "P(X > Y) = 0.5 | P(equivalent), P(X > Y) = 0.55 | P(equivalent), P(X > Y) = 0.5, "
             "v2's margin [0.29, 0.71] |", "|---|---|---|---|---|---|"]
    for n in NS:
        eq50 = equivalence_mc(n, n, [a for _, a in levels], margin, 0.5, rng, sims)
        eq55 = equivalence_mc(n, n, [a for _, a in levels], margin, 0.55, rng, sims)
        eq71 = equivalence_mc(n, n, [a for _, a in levels], (0.29, 0.71), 0.5, rng, sims)
        for (name, a), e50, e55, e71 in zip(levels, eq50, eq55, eq71):
            det = detectable_mc(n, n, a, rng, sims)
            lines.append(f"| {n} | {name} | {fmt(det)} | {fmt(e50)} | {fmt(e55)} | {fmt(e71)} |")
    return "\n".join(lines)


def table1_closed(protocol):
    alpha = protocol["alpha"]
    margin = tuple(protocol["margin"])
    u, h = counts(protocol)
    lines = ["| runs per model | level | Noether: detectable P(X > Y) | normal approximation: "
             "P(equivalent), P(X > Y) = 0.5 |", "|---|---|---|---|"]
    for n in NS:
        for name, a in (("alone", alpha), (f"alpha/{u}", alpha / u), (f"alpha/{h}", alpha / h)):
            lines.append(f"| {n} | {name} | {fmt(noether_detectable(n, n, a))} | "
                         f"{fmt(tost_rate_normal(n, n, a, margin))} |")
    return "\n".join(lines)


def table2(protocol, sims, rng):
    alpha = protocol["alpha"]
    margin = tuple(protocol["margin"])
    u, h = counts(protocol)
    levels = (("alone", alpha), (f"alpha/{u}", alpha / u), (f"alpha/{h}", alpha / h))
    lines = ["| envs | runs per model (X, Y) | level | averaged P(X > Y) detected with 80% power "
             "(normal approximation) | difference test's rejection rate at P(X > Y) = 0.5 | "
             "P(equivalent), P(X > Y) = 0.5 | P(equivalent), P(X > Y) = 0.55 |",
             "|---|---|---|---|---|---|---|"]
    for envs in (4, 3, 2):
        for n, m in ((100, 50), (50, 50), (100, 40), (40, 40)):
            rej, eq50 = averaged_mc(n, m, envs, [a for _, a in levels], margin, 0.5, rng, sims)
            _, eq55 = averaged_mc(n, m, envs, [a for _, a in levels], margin, 0.55, rng, sims)
            for k, (name, a) in enumerate(levels):
                lines.append(f"| {envs} | {n}, {m} | {name} | "
                             f"{fmt(averaged_detectable(n, m, envs, a))} | {fmt(rej[k])} | "
                             f"{fmt(eq50[k])} | {fmt(eq55[k])} |")
    return "\n".join(lines)


def table3(protocol, scores, sims, rng):
    proc = protocol["procedure"]
    other = "holm_shaffer" if proc == "holm" else "holm"
    declared = simulate(protocol, scores, sims, rng)
    at30 = simulate(protocol, scores, sims, rng, n=30)
    lines = ["| claim | kind | stand-in (v2 models drawn) | design: reproduced | direction, size not "
             "| contradicted | equivalent | inconclusive | 30 seeds: inconclusive |",
             "|---|---|---|---|---|---|---|---|---|"]
    decided = {k: 0.0 for k in (proc, other, "30")}
    for fam in protocol["families"].values():
        if not fam.get("confirmatory"):
            continue
        for cid, c in fam["claims"].items():
            d = declared[proc][cid]
            stand = [f"{m} <- {STAND_INS[m]}" for m in (c["x"], c["y"]) if m in STAND_INS]
            lines.append(f"| `{cid}` | {c['kind']} | {'; '.join(stand) or '-'} | "
                         + " | ".join(fmt(d[w]) for w in WORDS)
                         + f" | {fmt(at30[proc][cid]['inconclusive'])} |")
            decided[proc] += 1 - d["inconclusive"]
            decided[other] += 1 - declared[other][cid]["inconclusive"]
            decided["30"] += 1 - at30[proc][cid]["inconclusive"]
    n_claims = sum(len(f["claims"]) for f in protocol["families"].values() if f.get("confirmatory"))
    names = {"holm": "Holm over every hypothesis", "holm_shaffer": "Holm-Shaffer"}
    summary = (f"Expected number of the {n_claims} confirmatory claims decided (any word but "
               f"\"inconclusive\"): **{decided[proc]:.1f}** at the design's seeds under the "
               f"declared procedure ({names[proc]}); {decided[other]:.1f} under {names[other]}; "
               f"{decided['30']:.1f} at 30 seeds a model ({names[proc]}).")
    return "\n".join(lines), summary


def decided(protocol, scores, sims, rng):
    res = simulate(protocol, scores, sims, rng)[protocol["procedure"]]
    return sum(1 - d["inconclusive"] for d in res.values()), len(res)


def cut_summary(protocol, scores, sims, rng):
    """The expected number of decided claims after each prefix of the declared cuts."""
    import plan_compute as pc   # noqa: E402 (the cuts' one definition)
    lines = ["After the declared cuts (docs/protocol_v3.md, \"Compute\"), the same simulation:",
             "", "| design | units | hypotheses | confirmatory claims | expected claims decided |",
             "|---|---|---|---|---|"]
    p = protocol
    rows = [("declared", p)]
    for cut in protocol["compute"].get("cuts", [])[:4]:
        p = pc.with_cut(p, cut)
        for fam in p["families"].values():
            fam["claims"] = {c: v for c, v in fam["claims"].items()
                             if "unit" not in v or v["unit"] in p["units"]}
        rows.append((f"+ {cut['id']}", p))
    for name, q in rows:
        design_sims = simulate_design(q, scores, sims, rng)
        u, h = counts(q)
        lines.append(f"| {name} | {u} | {h} | {design_sims[1]} | {design_sims[0]:.1f} |")
    return "\n".join(lines)


def simulate_design(protocol, scores, sims, rng):
    """decided() for a protocol whose tier-2 envs may be restricted (cut C4)."""
    envs = protocol["design"].get("tier2_envs")
    if envs:
        protocol = dict(protocol, units={
            k: dict(u, envs=[e for e in envs_of(protocol, u) if e in envs]) if u["test"] == "averaged"
            and any(protocol["design"]["models"].get(m, {}).get("tier") == 2 for m in u["pair"])
            else u for k, u in protocol["units"].items()})
    return decided(protocol, scores, sims, rng)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("protocol")
    ap.add_argument("--v2", default=os.path.join(ROOT, "results", "v2"))
    ap.add_argument("--sims", type=int, default=4000, help="simulated experiments per cell, tables 1-2")
    ap.add_argument("--study-sims", type=int, default=1000, help="simulated studies, table 3")
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    with open(a.protocol, encoding="utf-8") as f:
        protocol = yaml.safe_load(f)
    u, h = counts(protocol)
    rng = np.random.default_rng(SEED)
    parts = ["# The v3 study's power, planned", "",
             f"Written by `scripts/power_v3.py` ({a.sims:,} simulated experiments per cell in "
             f"tables 1-2, {a.study_sims:,} simulated studies in table 3, random seed {SEED}; "
             "docs/protocol_v3.md, \"Power\"). The confirmatory set: "
             f"{u} units, {h} hypotheses; alpha = {protocol['alpha']}, margin "
             f"[{protocol['margin'][0]}, {protocol['margin'][1]}].", "",
             "## 1. One comparison (normal shift model)", "", table1(protocol, a.sims, rng), "",
             "The closed forms for the same cells (Noether's formula; the normal approximation "
             "of the TOST):", "", table1_closed(protocol), "",
             "## 2. A contrast averaged over environments", "", table2(protocol, a.sims, rng), ""]
    scores = v2_scores(a.v2, protocol)
    t3, summary = table3(protocol, scores, a.study_sims, rng)
    summary += "\n\n" + cut_summary(protocol, scores, a.study_sims, rng)
    parts += ["## 3. The confirmatory procedure, with v2's runs as the truth", "",
              "Each model's runs drawn from its v2 runs (smoothed bootstrap; v2's greedy final "
              "over its last 3 of 10 points stands for greedy_final5; MountainCar's training "
              "solve from v2's 300k-step runs), at the design's seeds (tier 1: 200 on CartPole and "
              "Pendulum, 100 on MountainCar and Acrobot; tier 2: 50) "
              "and at 30; every unit tested; the declared procedure "
              f"({protocol['procedure']}) over all {h} hypotheses; shares of the "
              f"{a.study_sims:,} simulated studies.", "", t3, "",
              summary, ""]
    text = "\n".join(parts)
    cr.emit_text(text, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
