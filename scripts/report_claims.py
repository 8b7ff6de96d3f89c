"""The report's claims (scripts/report.py): the claims file's families judged by the
pre-registered rule (`judge_families`: per metric, Holm over the family, then stats.verdict;
robust or not), their verdict and sensitivity tables, the power table, and for claims files
with a `protocol:` (the v2 study) how many metrics agree with each verdict and the secondary,
not pre-registered spread tests."""

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
import formats  # noqa: E402
import metrics as mt  # noqa: E402
import stats  # noqa: E402
from report_tables import write_table  # noqa: E402
from report_text import (BASELINE, PRIMARY, fmt, fmt_ci, fmt_p, has_points,  # noqa: E402
                         model_order, p_name, p_note)


KINDS = {"better": "better", "no_difference": "equal", "less_std": "better",
         "matches_or_beats": "better_or_equal"}   # claim kind -> stats.verdict's claim type
OUT_OF_SAMPLE = "out_of_sample"   # the family id (or `out_of_sample: true`) of held-out claims


def margin_of(spec, default=stats.MARGIN):
    """The TOST margin a claims file or family gives (`margin: [low, high]`), else `default`."""
    m = spec.get("margin")
    if m is None:
        return tuple(default)
    if not (isinstance(m, (list, tuple)) and len(m) == 2 and 0 <= float(m[0]) < 0.5 < float(m[1]) <= 1):
        raise SystemExit(f"report.py: margin {m!r} (want [low, high] with low < 0.5 < high)")
    return (float(m[0]), float(m[1]))


def is_out_of_sample(fid, fam):
    return fid == OUT_OF_SAMPLE or bool(fam.get("out_of_sample"))


SHAPING_FAMILY = "shaping"   # docs/protocol.md: its claims are about potential-shaped runs only


def shaping_of(groups):
    """{(env, cell label): the set of reward_shaping.kind of its runs' resolved configs}."""
    return {(e, m): {str((r.config.get("reward_shaping") or {}).get("kind", "none"))
                     for r in runs if r.config}
            for e, models in groups.items() for m, runs in models.items()}


def shaping_fits(fid, fam, kinds):
    """Whether a cell whose runs use these reward_shaping kinds can test the family's claims: a
    family's `reward_shaping: <kind>` (default `potential` for the family `shaping`) needs every
    run of that kind; every other family needs no potential-shaped run (a potential-shaping
    sweep tests the shaping claims only, never the claims made under the paper's bonus)."""
    want = fam.get("reward_shaping") or ("potential" if fid == SHAPING_FAMILY else None)
    if want is None:
        return "potential" not in kinds
    return kinds == {want}


def claim_scores(kind, metric, x, y, x_diverged=0, y_diverged=0):
    """The two samples a claim compares, oriented so that higher supports the claim's X.
    x_diverged / y_diverged: how many runs of X / Y diverged (docs/protocol.md, Amendments):
    each enters as the worst possible score, -inf after orientation (for `less_std`, the
    farthest possible from the median), tied with the other diverged runs."""
    x, y = x[~np.isnan(x)], y[~np.isnan(y)]
    if kind == "less_std":   # tighter = closer to its own median
        never = np.isinf(np.concatenate([x, y]))
        if never.any():      # "never" (step budgets): one past the latest finite value
            cap = np.max(np.abs(np.concatenate([x, y])[~never]), initial=0.0) + 1
            x, y = np.clip(x, -cap, cap), np.clip(y, -cap, cap)
        sx, sy = -np.abs(x - np.median(x)), -np.abs(y - np.median(y))
    else:
        sx, sy = mt.oriented(x, metric), mt.oriented(y, metric)
    return (np.concatenate([sx, np.full(x_diverged, -np.inf)]),
            np.concatenate([sy, np.full(y_diverged, -np.inf)]))


def diverged_of(groups):
    """{(env, cell label): how many of its runs diverged (status "diverged", files consistent)}."""
    return {(e, m): sum(r.status == formats.DIVERGED and not r.excluded for r in runs)
            for e, models in groups.items() for m, runs in models.items()}


def describe(kind, metric, x, y, xl, yl):
    """What was measured, in the claim's units."""
    x, y = x[~np.isnan(x)], y[~np.isnan(y)]
    if kind == "less_std":
        with np.errstate(invalid="ignore"):
            return (f"sd {xl} {fmt(np.std(x, ddof=1) if x.size > 1 else math.nan)} vs {yl} "
                    f"{fmt(np.std(y, ddof=1) if y.size > 1 else math.nan)}")
    if mt.is_episodes(metric):
        return f"median {xl} {fmt(np.median(x), 0)} vs {yl} {fmt(np.median(y), 0)} episodes"
    return f"{xl} {fmt(np.mean(x))} vs {yl} {fmt(np.mean(y))}"


def judge_families(families, scores, margin=stats.MARGIN, shaping=None, diverged=None):
    """Every family with a claim this sweep can test: per metric, Holm over the family's
    claims, then stats.verdict; per claim, robust or not over the primary and secondaries.
    margin: the claims file's TOST margin; a family's own `margin:` overrides it. shaping:
    `shaping_of` the groups (cells whose shaping does not fit a family's claims cannot test
    them: `shaping_fits`). diverged: `diverged_of` the groups (each diverged run is the worst
    score of its model in every test, and an X run outside a claim's stated size)."""
    shaping = shaping or {}
    diverged = diverged or {}
    out = {}
    for fid, fam in families.items():
        claims = fam.get("claims") or {}
        measure = fam.get("measure", "performance")
        if measure not in mt.MEASURES:
            raise SystemExit(f"report.py: family {fid}: measure {measure!r} (want one of "
                             f"{', '.join(mt.MEASURES)})")
        fam_margin = margin_of(fam, margin)
        testable = {cid: c for cid, c in claims.items()
                    if c["x"] in scores.get(c["env"], {}) and c["y"] in scores.get(c["env"], {})
                    and all(shaping_fits(fid, fam, shaping.get((c["env"], m), set()))
                            for m in (c["x"], c["y"]))}
        if not testable:
            continue
        for c in testable.values():
            if c["kind"] not in KINDS:
                raise SystemExit(f"report.py: claim kind {c['kind']!r} (want one of {', '.join(KINDS)})")
        results = {cid: {"text": c["text"], "env": c["env"], "kind": c["kind"], "x": c["x"],
                         "y": c["y"], "metrics": {}} for cid, c in testable.items()}
        roles = mt.measure_metrics(measure)
        for metric, role in roles:
            comps, kinds, sizes = [], [], []
            for cid, c in testable.items():
                xv, yv = scores[c["env"]][c["x"]][metric], scores[c["env"]][c["y"]][metric]
                dx, dy = diverged.get((c["env"], c["x"]), 0), diverged.get((c["env"], c["y"]), 0)
                sx, sy = claim_scores(c["kind"], metric, xv, yv, dx, dy)
                kinds.append(KINDS[c["kind"]])
                within = c.get("x_within")
                sizes.append(None if within is None or not mt.is_episodes(metric)
                             else bool(dx == 0 and np.all(xv[~np.isnan(xv)] <= float(within))))
                if sx.size == 0 or sy.size == 0:
                    comps.append(None)
                    continue
                comp = stats.compare(sx, sy, fam_margin)
                comp["measured"] = describe(c["kind"], metric, xv, yv, c["x"], c["y"])
                if within is not None and mt.is_episodes(metric):
                    late = int(np.sum(xv[~np.isnan(xv)] > float(within))) + dx
                    comp["measured"] += f"; {late}/{sx.size} {c['x']} runs over {within}"
                if dx or dy:
                    comp["measured"] += (f"; diverged (ranked worst): {c['x']} {dx}, "
                                         f"{c['y']} {dy}")
                comps.append(comp)
            judged = stats.judge_family(comps, kinds, sizes)
            for (cid, _), j in zip(testable.items(), judged):
                results[cid]["metrics"][metric] = (dict(j, role=role) if j is not None
                                                   else {"role": role, "verdict": "no data"})
        for r in results.values():
            core = [r["metrics"][m]["verdict"] for m, role in roles if role != "other"]
            r["verdict"] = r["metrics"][roles[0][0]]["verdict"]
            r["robust"] = "n/a" if "no data" in core else stats.robust(core)
        out[fid] = {"title": fam.get("title", fid), "measure": measure,
                    "family_size": sum(1 for r in results.values()
                                       if r["metrics"][roles[0][0]]["verdict"] != "no data"),
                    "not_run": sorted(set(claims) - set(testable)), "claims": results}
        # Only when they say something (stats.json of the committed reports stays as it was).
        if fam_margin != tuple(stats.MARGIN):
            out[fid]["margin"] = list(fam_margin)
        if is_out_of_sample(fid, fam):
            out[fid]["out_of_sample"] = True
    return out


def verdict_table(fid, fam, out_dir, margin=None):
    primary = mt.MEASURES[fam["measure"]]["primary"]
    sizes = [tuple(r["metrics"][primary]["n"]) for r in fam["claims"].values()
             if "n" in r["metrics"][primary]]
    header = ["claim (paper)", f"measured ({mt.METRICS[primary].title})", "P(X > Y) [95% CI]",
              p_name(sizes), "p Holm", "TOST p Holm", "verdict", "robust"]
    rows = []
    for r in fam["claims"].values():
        j = r["metrics"][primary]
        if "p" not in j:
            rows.append([r["text"], "-", "-", "-", "-", "-", f"**{j['verdict']}**", r["robust"]])
            continue
        rows.append([r["text"], j["measured"] + f" (n = {j['n'][0]}, {j['n'][1]})",
                     f"{j['p_x_gt_y']:.2f} {fmt_ci(j['ci'], 2)}", fmt_p(j["p"]), fmt_p(j["p_holm"]),
                     fmt_p(j["tost_holm"]), f"**{j['verdict']}**", r["robust"]])
    m = fam["family_size"]
    core = ", ".join(mt.METRICS[n].title for n, role in mt.measure_metrics(fam["measure"])
                     if role != "other")
    kind = "exact p" if p_name(sizes) == "exact p" else "p"
    notes = (f"Family `{fid}`: {m} claims tested, Holm over all {m} ({kind} and TOST p "
             f"separately). X is the model the claim favours; for a spread claim P(X > Y) is "
             f"P(a run of X lies closer to X's median than a run of Y to Y's). Robust: the same "
             f"verdict under {core} (sensitivity table).")
    fam_margin = tuple(fam.get("margin", stats.MARGIN))
    if margin is not None and fam_margin != tuple(margin):
        notes += (f" This family's TOST margin: {stats.margin_text(fam_margin)} (the claims "
                  f"file's: {stats.margin_text(margin)}).")
    if fam["not_run"]:
        notes += f" Not run in this sweep: {', '.join(fam['not_run'])}."
    if p_note(sizes):
        notes += " " + p_note(sizes)
    return write_table(os.path.join(out_dir, f"verdicts_{fid}"), header, rows,
                       f"{fam['title']}: verdicts under the primary metric "
                       f"({mt.METRICS[primary].definition})", notes)


def sensitivity_table(fid, fam, out_dir):
    roles = mt.measure_metrics(fam["measure"])
    tag = {"primary": " (P)", "secondary": " (S)", "other": ""}
    header = ["claim"] + [mt.METRICS[m].title + tag[role] for m, role in roles] + ["robust"]
    rows = []
    for r in fam["claims"].values():
        row = [r["text"]]
        for m, _ in roles:
            j = r["metrics"][m]
            row.append(j["verdict"] + (f" ({j['p_x_gt_y']:.2f}; {fmt_p(j['p_holm'])})" if "p" in j else ""))
        rows.append(row + [r["robust"]])
    sizes = [tuple(j["n"]) for r in fam["claims"].values() for j in r["metrics"].values() if "n" in j]
    notes = ("(P) primary, (S) secondary: a verdict is robust only if these agree; the other "
             "columns are shown for sensitivity. Holm runs over the family within each column.")
    if p_note(sizes):
        notes += " " + p_note(sizes)
    if any(not mt.is_episodes(m) for m, _ in roles) and fam["measure"] == "efficiency":
        notes += (" Greedy AUC is not an episode count: under it a claim's stated size is not "
                  "checked, only its direction.")
    return write_table(os.path.join(out_dir, f"sensitivity_{fid}"), header, rows,
                       f"{fam['title']}: the verdict under each metric (P(X > Y); Holm-adjusted "
                       f"{'exact p' if p_name(sizes) == 'exact p' else 'p'})", notes)


def power_rows(family_sizes, sims=20_000, margin=stats.MARGIN):
    return stats.power_table(ns=(3, 10, 30), family_sizes=[1] + [m for m in family_sizes.values() if m],
                             sims=sims, margin=margin)


def power_table(family_sizes, rows_data, out_dir, sims=20_000, margin=stats.MARGIN):
    names = {}
    for fid, m in family_sizes.items():
        names.setdefault(m, []).append(fid)
    header = ["seeds per model", "tests in the family (m)", "alpha per test (Holm's first step)",
              "P(X > Y) detected with 80% power", "P(equivalent), no true difference"]
    rows = []
    for r in rows_data:
        fam = "1 (one test)" if r["m"] == 1 else f"{r['m']} ({', '.join(names.get(r['m'], []))})"
        det = "none (no outcome reaches alpha)" if r["detectable"] is None else f"{r['detectable']:.2f}"
        rows.append([r["n"], fam, fmt_p(r["alpha"]), det, f"{r['equivalence_rate']:.2f}"])
    notes = ("Simulated, normal shift model (X ~ N(d, 1), Y ~ N(0, 1), P(X > Y) = Phi(d / sqrt 2)), "
             f"{sims:,} experiments per row, n runs of each model: the P(X > Y) at which the exact "
             "two-sided test rejects with probability 0.8, and how often the TOST (margin "
             f"{stats.margin_text(margin)}) declares two identical distributions equivalent. "
             "With m tests in a "
             "family, one true effect among nulls must pass alpha / m. By symmetry an effect "
             "P(X > Y) = q is as detectable as 1 - q. At 3 seeds no outcome reaches p < 0.05 (the "
             "smallest exact two-sided p is 0.1).")
    return write_table(os.path.join(out_dir, "power"), header, rows,
                       "Power: the effect the exact test detects, by seeds per model", notes)


def used_rule(judged, margin):
    """The verdict rule's text at the claims file's margin: the directional, "no difference" and
    size clauses always, the "matches or beats" clause when a family has such a claim."""
    types = {KINDS[c["kind"]] for fam in judged.values() for c in fam["claims"].values()}
    return stats.verdict_rule(margin, ("better", "equal") + (("better_or_equal",)
                                                             if "better_or_equal" in types else ()))


def verdict_section(judged, out_dir, margin=stats.MARGIN):
    parts = ["## Verdicts", "", "The rule (scripts/stats.py `verdict`):", "",
             "> " + used_rule(judged, margin).replace("\n", "\n> "), ""]
    held_out = {f: fam for f, fam in judged.items() if fam.get("out_of_sample")}
    for fid, fam in judged.items():
        if fid in held_out:
            continue
        parts += [f"### {fam['title']}", "", verdict_table(fid, fam, out_dir, margin), "",
                  sensitivity_table(fid, fam, out_dir), ""]
    if held_out:
        parts += ["## Out of sample (not used to form hypotheses)", "",
                  "These claims are about environments nothing in the study was learnt or "
                  "hypothesised on (docs/protocol.md); they are judged by the same rule, Holm "
                  "within their own family, and reported apart from the claims above.", ""]
        for fid, fam in held_out.items():
            parts += [f"### {fam['title']}", "", verdict_table(fid, fam, out_dir, margin), "",
                      sensitivity_table(fid, fam, out_dir), ""]
    return "\n".join(parts)


def metric_agreement(judged):
    """{family: {claim: ...}}: per claim, its verdict (the primary metric's), robust or not, and
    how many metrics of its family's measure give the primary's word (the primary counted):
    "agree" of "of", and the word of each metric that differs ("others", metric -> word)."""
    out = {}
    for fid, fam in judged.items():
        roles = mt.measure_metrics(fam["measure"])
        out[fid] = {}
        for cid, r in fam["claims"].items():
            words = {m: r["metrics"][m]["verdict"] for m, _ in roles}
            out[fid][cid] = {"verdict": r["verdict"], "robust": r["robust"],
                             "agree": sum(w == r["verdict"] for w in words.values()),
                             "of": len(words),
                             "others": {m: w for m, w in words.items() if w != r["verdict"]}}
    return out


ROBUST_TEXT = ("Robust (docs/protocol.md, pre-registered): the same verdict word under the "
               "primary metric and every secondary metric of the family's measure: for final "
               "performance greedy final, last 100 and best 100; for speed to solve first greedy "
               "solve and training solve; for area greedy AUC, whole run and first greedy solve. "
               "The metrics shown for sensitivity only (final performance: last 50, whole run, "
               "greedy AUC; speed to solve: greedy AUC) are not consulted, so a robust verdict can "
               "differ from them, even where they give a significant verdict the other way.")


def agreement_table(agreement, out_dir):
    header = ["family", "claim", "verdict (primary metric)", "robust", "metrics giving that word",
              "the other metrics' words"]
    rows = []
    for fid, claims in agreement.items():
        for cid, a in claims.items():
            others = "; ".join(f"{mt.METRICS[m].title}: {w}" for m, w in a["others"].items())
            rows.append([f"`{fid}`", f"`{cid}`", f"**{a['verdict']}**", a["robust"],
                         f"{a['agree']} of {a['of']}", others or "-"])
    notes = (ROBUST_TEXT + " Counted here: every metric of the family's measure (6 for final "
             "performance, 3 for speed to solve and for area; scripts/metrics.py MEASURES), the "
             "primary included, each under its own Holm step over the family (the sensitivity "
             "tables).")
    return write_table(os.path.join(out_dir, "metric_agreement"), header, rows,
                       "How many metrics agree with each verdict", notes)


# The bound of the primary metric (greedy final) per env at which runs can pile up: the return
# of an evaluation episode that lasts the whole time limit (src/envs/*.h, max_episode_steps)
# at a fixed reward per step. CartPole +1 per step, 500 steps: a ceiling (every greedy episode
# balanced to the end); MountainCar -1 per step, 200 steps, and Acrobot -1 per step, 500 steps:
# floors (every greedy episode timed out). A run's greedy final (the mean over the episodes of its
# last 3 evaluation points, 60 in v2) equals the bound only if every one of those episodes does. Pendulum has none that runs reach (a step
# costs between 0 and about -16.3, by the state): the test at the bound does not apply there.
SCORE_BOUNDS = {"cartpole": ("ceiling", 500.0), "mountaincar": ("floor", -200.0),
                "acrobot": ("floor", -500.0)}


def spread_stats(groups, scores):
    """{env: {model: stats.spread_comparison(model, BASELINE)}} on the primary metric over the
    completed runs, with the env's SCORE_BOUNDS; tuning grids and envs without a baseline are
    left out."""
    out = {}
    for env in cr.env_order(groups):
        models = groups[env]
        if has_points(models) or BASELINE not in scores[env]:
            continue
        kind, bound = SCORE_BOUNDS.get(env, (None, None))
        y = scores[env][BASELINE][PRIMARY]
        out[env] = {m: dict(stats.spread_comparison(scores[env][m][PRIMARY], y, bound),
                            bound_kind=kind)
                    for m in model_order(models) if m != BASELINE}
    return out


def spread_claims(judged):
    """{(env, model): "`claim`: verdict"} for the pre-registered spread claims (`less_std`) on
    the primary metric that compare a model with the BASELINE, either way round."""
    out = {}
    for fam in judged.values():
        if mt.MEASURES[fam["measure"]]["primary"] != PRIMARY:
            continue
        for cid, c in fam["claims"].items():
            if c["kind"] == "less_std" and BASELINE in (c["x"], c["y"]):
                other = c["y"] if c["x"] == BASELINE else c["x"]
                out.setdefault((c["env"], other), []).append(f"`{cid}`: {c['verdict']}")
    return {k: "; ".join(v) for k, v in out.items()}


def spread_table(spread, judged, out_dir):
    header = ["env", f"model vs {BASELINE}", "n", f"SD (model; {BASELINE})",
              "SD ratio [95% CI]", "Brown-Forsythe p", f"runs at the bound (model; {BASELINE})",
              "Fisher exact p", "pre-registered spread claim (its verdict)"]
    claims = spread_claims(judged)
    rows = []
    for env, models in spread.items():
        for m, s in models.items():
            if s["bound"] is None:
                at, fisher = "no bound (not applied)", "-"
            else:
                at = (f"{s['at_bound'][0]}/{s['n'][0]}; {s['at_bound'][1]}/{s['n'][1]} "
                      f"({s['bound_kind']} {fmt(s['bound'], 0)})")
                fisher = fmt_p(s["fisher_p"])
            rows.append([cr.env_title(env), m, f"{s['n'][0]}, {s['n'][1]}",
                         f"{fmt(s['sd'][0])}; {fmt(s['sd'][1])}",
                         f"{fmt(s['sd_ratio'], 2)} {fmt_ci(s['sd_ratio_ci'], 2)}",
                         fmt_p(s["bf_p"]), at, fisher, claims.get((env, m), "-")])
    bounds = "; ".join(f"{cr.env_title(e)} {k} {fmt(b, 0)}" for e, (k, b) in SCORE_BOUNDS.items()
                       if e in spread)
    notes = ("SECONDARY, not pre-registered: this table decides no verdict and is in no Holm "
             "family; its p-values are unadjusted. Each model against the "
             f"{BASELINE} of its env on the primary metric ({mt.METRICS[PRIMARY].title}), "
             "completed runs only. Brown-Forsythe: scipy.stats.levene(center='median'), the "
             "ANOVA of each run's absolute distance to its model's median, two-sided. At the "
             "bound: runs whose score is exactly the env's bound, the return of an evaluation "
             "episode that lasts the whole time limit, i.e. every greedy episode of the last 3 "
             f"evaluation points there ({bounds}); Fisher's exact test (two-sided) "
             "on the 2 x 2 table of runs at the bound and not. Envs without such a bound: not "
             "applied. SD ratio: SD(model) / SD(baseline), 95% percentile bootstrap CI "
             "(descriptive). The pre-registered spread claims (`less_std`) use P(a run of X lies "
             "closer to X's median than a run of Y to Y's), which counts runs sitting at their "
             "model's median, a floor included, as consistent; these tests weigh the other runs' "
             "distances by size and count the runs at the bound.")
    return write_table(os.path.join(out_dir, "spread_secondary"), header, rows,
                       "Secondary (not pre-registered): spread and runs at the bound, "
                       f"each model vs {BASELINE}", notes)
