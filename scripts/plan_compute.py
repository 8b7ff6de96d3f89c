#!/usr/bin/python3
"""A planned study's compute, from a protocol's design and the costs measured in earlier sweeps.

    /usr/bin/python3 scripts/plan_compute.py experiments/protocol_v3.yaml
                     [--rates-tune results/v2_tune] [--rates-eval results/v2 results/v2_shaping]
                     [--rerun results/v2/rerun_cf1e0f2/compute.md] [--rates-file TIMING.json]
                     [--v2-curves results/v2/mountaincar] [--out FILE.md]

What it computes (docs/protocol_v3.md, "Compute"):
  * the cost per agent-step of each (env, model) cell: measured, as core time / agent-steps of
    the same cell in the given sweeps (scripts/study_compute.py `cell_rates`; tuning-sized
    populations from --rates-tune, evaluation-sized ones from --rates-eval), scaled to the
    latest binary and machine by the measured ratio of a rerun's core time to the first run's,
    per stage (--rerun: the `core time` column of study_compute.py's table for the rerun; the
    first run's is summed from the sweep folders). A model the sweeps did not run costs what
    the protocol's `compute.cost_assumptions` say (a multiple of a measured cell of the same
    env), unless --rates-file gives measured rates ({"env/model": seconds per agent-step}: the
    timing gate's);
  * every stage's runs and agent-steps from the design (envs, budgets, grid, seeds, tiers,
    models), times the rates and `compute.eval_overhead`, in core-hours, and the wall time at
    `compute.packing` on `compute.slots` cores;
  * the same for the full design (every model at tier 1's seeds) and after each of the
    protocol's declared cuts in order, and which prefix of the cuts the cap asks for;
  * how many episodes v2's MountainCar runs had, and the steps a run needs for 1,600 / 2,000
    episodes (the budget's derivation), from --v2-curves.

Nothing is trained or read beyond summary.json, plan.tsv and curve.csv files. Exit 2 on a
protocol or sweep it cannot read.
"""

import argparse
import copy
import csv
import json
import math
import os
import re
import sys

import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
import study_compute as sc  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, ".."))
STAGES = ("timing_gate", "v3_tune", "v3", "v3_wc")
STAGE_KIND = {"timing_gate": "tune", "v3_tune": "tune", "v3": "eval", "v3_wc": "tune"}


class InputError(Exception):
    pass


def seed_count(r):
    lo, hi = r
    return hi - lo + 1


def load_protocol(path):
    try:
        with open(path, encoding="utf-8") as f:
            p = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise InputError(f"{path}: cannot be read ({e})") from None
    if not isinstance(p, dict) or "design" not in p or "compute" not in p:
        raise InputError(f"{path}: no design or compute section")
    return p


def grid_points(design, env):
    """The number of grid points of an env (decay values from the env when `per_env`)."""
    n = 1
    for key, values in design["grid"].items():
        if values == "per_env":
            values = design["envs"][env]["decay_steps"]
        n *= len(values)
    return n


def cells(design):
    """[(env, model, tier)] of the design (a model's `envs` restricts it; `tier2_envs` too)."""
    out = []
    tier2_envs = design.get("tier2_envs")
    for env in design["envs"]:
        for model, spec in design["models"].items():
            if spec.get("envs") and env not in spec["envs"]:
                continue
            if spec["tier"] == 2 and tier2_envs and env not in tier2_envs:
                continue
            out.append((env, model, spec["tier"]))
    return out


def evaluation_seeds(design, env, tier):
    """The (first, last) evaluation seed of a tier in an env (tier1_by_env where it is given)."""
    ev = design["seeds"]["evaluation"]
    if tier == 1 and env in (ev.get("tier1_by_env") or {}):
        return tuple(ev["tier1_by_env"][env])
    return tuple(ev[f"tier{tier}"])


def planned(design):
    """{stage: [(env, model, runs, agent_steps)]} of the design."""
    seeds = design["seeds"]
    n_tune = seed_count(seeds["tuning"])
    n_wc = seed_count(seeds["winners_curse"])
    n_time = seed_count(seeds["timing"])
    out = {s: [] for s in STAGES}
    for env, model, tier in cells(design):
        b = design["envs"][env]["budget_steps"]
        g = grid_points(design, env)
        n_eval = seed_count(evaluation_seeds(design, env, tier))
        out["timing_gate"].append((env, model, n_time, n_time * b // 10))
        out["v3_tune"].append((env, model, g * n_tune, g * n_tune * b))
        out["v3"].append((env, model, n_eval, n_eval * b))
        out["v3_wc"].append((env, model, 2 * n_wc, 2 * n_wc * b))
    return out


def first_run_core_s(roots):
    return sum(c["core_s"] for r in roots for c in sc.cell_rates(r).values())


ROW = re.compile(r"^\| (?P<sweep>[^|]+?) \| [^|]+ \| [^|]+ \| [^|]+ \| [^|]+ \| (?P<core>[\d.]+) h \|")


def rerun_core_hours(path):
    """{sweep row name: core hours} from a study_compute.py table (e.g. 'v2_tune',
    'v2 + v2_shaping')."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise InputError(f"{path}: cannot be read ({e})") from None
    out = {m["sweep"]: float(m["core"]) for m in map(ROW.match, text.splitlines()) if m}
    if not out:
        raise InputError(f"{path}: no study_compute.py table rows")
    return out


def stage_factors(rates_tune, rates_eval, rerun):
    """{"tune": f, "eval": f}: rerun core time / first-run core time, per stage."""
    rows = rerun_core_hours(rerun)
    tune_names = [os.path.basename(os.path.normpath(r)) for r in rates_tune]
    eval_names = [os.path.basename(os.path.normpath(r)) for r in rates_eval]

    def hours(names):
        joined = " + ".join(names)
        if joined in rows:
            return rows[joined]
        if all(n in rows for n in names):
            return sum(rows[n] for n in names)
        raise InputError(f"{rerun}: no row for {joined} (rows: {', '.join(rows)})")

    return {"tune": hours(tune_names) * 3600 / first_run_core_s(rates_tune),
            "eval": hours(eval_names) * 3600 / first_run_core_s(rates_eval)}


def measured(roots):
    """{(env, model): seconds per agent-step} summed over the sweep folders given."""
    acc = {}
    for r in roots:
        for k, c in sc.cell_rates(r).items():
            a = acc.setdefault(k, [0.0, 0])
            a[0] += c["core_s"]
            a[1] += c["agent_steps"]
    return {k: s / n for k, (s, n) in acc.items() if n}


def v2_label(design, env, model):
    """The v2 cell whose cost stands for a v3 model (cheb_ref: the env's reference model)."""
    return design["reference_model"][env] if model == "cheb_ref" else model


def rate_table(protocol, rates, factors, gate=None):
    """{(env, model): {"tune": s, "eval": s, "source": text}} for every cell of the design."""
    design = protocol["design"]
    assume = protocol["compute"].get("cost_assumptions", {})
    out = {}
    for env, model, _ in cells(design):
        key = f"{env}/{model}"
        if gate and key in gate:
            out[(env, model)] = {"tune": gate[key], "eval": gate[key], "source": "timing gate"}
            continue
        if (env, model) in rates["tune"] and (env, model) in rates["eval"]:
            out[(env, model)] = {"tune": rates["tune"][(env, model)] * factors["tune"],
                                 "eval": rates["eval"][(env, model)] * factors["eval"],
                                 "source": "v2, measured"}
            continue
        if model not in assume:
            raise InputError(f"{env}/{model}: not measured in the sweeps given and no "
                             "compute.cost_assumptions entry")
        a = assume[model]
        like = v2_label(design, env, a["like"])
        if (env, like) not in rates["tune"] or (env, like) not in rates["eval"]:
            raise InputError(f"{env}/{model}: cost_assumptions names {like}, not measured")
        out[(env, model)] = {"tune": rates["tune"][(env, like)] * factors["tune"] * a["factor"],
                             "eval": rates["eval"][(env, like)] * factors["eval"] * a["factor"],
                             "source": f"assumed: {a['factor']:g} x {like}"}
    return out


def estimate(protocol, rate):
    """{"stages": {stage: {"runs", "agent_steps", "core_h", "by_env": {env: core_h}}},
    "core_h", "wall_h"} of the protocol's design at the given rates."""
    design = protocol["design"]
    over = protocol["compute"].get("eval_overhead", 1.0)
    stages = {}
    for stage, rows in planned(design).items():
        kind = STAGE_KIND[stage]
        s = {"runs": 0, "agent_steps": 0, "core_h": 0.0, "by_env": {}}
        for env, model, runs, steps in rows:
            c = steps * rate[(env, model)][kind] * over / 3600
            s["runs"] += runs
            s["agent_steps"] += steps
            s["core_h"] += c
            s["by_env"][env] = s["by_env"].get(env, 0.0) + c
        stages[stage] = s
    core = sum(s["core_h"] for s in stages.values())
    comp = protocol["compute"]
    return {"stages": stages, "core_h": core,
            "wall_h": core / (comp["slots"] * comp["packing"])}


def with_cut(protocol, cut):
    """The protocol with one declared cut applied (a new object)."""
    p = copy.deepcopy(protocol)
    d = p["design"]
    if "tier2_evaluation_seeds" in cut:
        d["seeds"]["evaluation"]["tier2"] = cut["tier2_evaluation_seeds"]
    for m in cut.get("drop_models", []):
        d["models"].pop(m, None)
    for u in cut.get("drop_units", []):
        p.get("units", {}).pop(u, None)
    if "tier2_envs" in cut:
        d["tier2_envs"] = cut["tier2_envs"]
    for key, values in cut.get("grid", {}).items():
        d["grid"][key] = values
    return p


def full_design(protocol):
    """Every model at tier 1's evaluation seeds, no cut."""
    p = copy.deepcopy(protocol)
    for spec in p["design"]["models"].values():
        spec["tier"] = 1
    return p


def issue_design(protocol):
    """What issue [V3] asked for: every model at seeds 0-99 in every env, no cut."""
    p = full_design(protocol)
    p["design"]["seeds"]["evaluation"]["tier1_by_env"] = {}
    p["design"]["seeds"]["evaluation"]["tier1"] = [0, 99]
    return p


def mountaincar_episodes(folder):
    """Per model of a v2 MountainCar folder: episodes per run (min, median, max), how many runs
    had exactly budget/200 episodes (every episode timed out), and the most steps any run took
    to reach episode 1,600."""
    out = {}
    for model in sorted(os.listdir(folder)):
        mdir = os.path.join(folder, model)
        if not os.path.isdir(mdir):
            continue
        eps, at1600, budgets, timed_out = [], [], set(), 0
        for seed in sorted(os.listdir(mdir)):
            path = os.path.join(mdir, seed, "curve.csv")
            summary = os.path.join(mdir, seed, "summary.json")
            if not os.path.exists(path) or not os.path.exists(summary):
                continue
            with open(path, encoding="utf-8", newline="") as f:
                rows = list(csv.DictReader(f))
            with open(summary, encoding="utf-8") as f:
                budgets.add(int(json.load(f)["env_steps"]))
            eps.append(len(rows))
            timed_out += all(int(r["length"]) == 200 for r in rows)
            if len(rows) >= 1600:
                at1600.append(int(rows[1599]["env_steps"]))
        if eps:
            eps.sort()
            out[model] = {"runs": len(eps), "min": eps[0], "median": eps[len(eps) // 2],
                          "max": eps[-1], "all_timed_out": timed_out,
                          "reached_1600": len(at1600),
                          "max_steps_to_1600": max(at1600) if at1600 else None,
                          "budget": max(budgets)}
    return out


# ----------------------------------------------------------------------------------- output
def _h(x):
    return f"{x:.1f}"


def text(protocol, rates, factors, rate, gate_used, mc):
    envs = list(protocol["design"]["envs"])
    lines = ["# The v3 study's compute, planned", "",
             "Written by `scripts/plan_compute.py` (docs/protocol_v3.md, \"Compute\"); every "
             "number below is from the protocol's design and the files named.", ""]
    lines += ["## Cost per agent-step", "",
              f"Measured per cell in v2 (core time / agent-steps; tuning-sized populations of 5 "
              f"and evaluation-sized ones of 30, binary `1787415`, first VM), scaled to the "
              f"latest measured binary and machine by the rerun's core time over the first "
              f"run's, per stage: tuning x {factors['tune']:.4f}, evaluation x "
              f"{factors['eval']:.4f} (results/v2/rerun_cf1e0f2/compute.md). Models v2 did not "
              f"run: `compute.cost_assumptions`"
              + (", or the timing gate's measured rates where given." if gate_used else "."),
              "", "| env | model | µs per agent-step, tuning | µs, evaluation | source |",
              "|---|---|---|---|---|"]
    for (env, model), r in rate.items():
        lines.append(f"| {env} | {model} | {r['tune'] * 1e6:.0f} | {r['eval'] * 1e6:.0f} | "
                     f"{r['source']} |")
    est = estimate(protocol, rate)
    lines += ["", "## The declared design", "",
              "| stage | runs | agent-steps | " + " | ".join(envs) + " | core-hours |",
              "|---|---|---|" + "---|" * len(envs) + "---|"]
    for stage, s in est["stages"].items():
        lines.append(f"| {stage} | {s['runs']:,} | {s['agent_steps'] / 1e9:.3f} x 10^9 | "
                     + " | ".join(_h(s["by_env"].get(e, 0.0)) for e in envs)
                     + f" | {_h(s['core_h'])} |")
    tot_runs = sum(s["runs"] for s in est["stages"].values())
    tot_steps = sum(s["agent_steps"] for s in est["stages"].values())
    comp = protocol["compute"]
    lines.append(f"| **study** | {tot_runs:,} | {tot_steps / 1e9:.3f} x 10^9 | "
                 + " | ".join(_h(sum(s["by_env"].get(e, 0.0) for s in est["stages"].values()))
                              for e in envs)
                 + f" | **{_h(est['core_h'])}** |")
    cheap = copy.deepcopy(protocol)
    for a in cheap["compute"].get("cost_assumptions", {}).values():
        a["factor"] = 1.0
    low = estimate(protocol, rate_table(cheap, rates, factors, None))
    lines += ["", f"Wall time at packing {comp['packing']} on {comp['slots']} cores: "
              f"**{_h(est['wall_h'])} h**. Cap: {comp['cap_core_hours']} core-hours. If every "
              f"model v2 did not run cost no more than the v2 cell it is assumed a multiple of "
              f"(every factor 1.0): {_h(low['core_h'])} core-hours, {_h(low['wall_h'])} h.", ""]
    issue = estimate(issue_design(protocol), rate)
    flat = copy.deepcopy(protocol)
    flat["design"]["seeds"]["evaluation"]["tier1_by_env"] = {}
    flat = estimate(flat, rate)
    full = estimate(full_design(protocol), rate)
    lines += ["## The full design and the declared cuts", "",
              "Issue [V3]'s design runs every model at seeds 0-99; the full design every model "
              "at tier 1's seeds. Each cut applies on top of the ones above it; the cap selects "
              "the shortest prefix within it.", "",
              "| design | evaluation runs | core-hours | wall hours | cost to the study |",
              "|---|---|---|---|---|",
              f"| issue [V3] (every model at 100 seeds) | {issue['stages']['v3']['runs']:,} | "
              f"{_h(issue['core_h'])} | {_h(issue['wall_h'])} | - |",
              f"| full (every model at tier 1's seeds) | {full['stages']['v3']['runs']:,} | "
              f"{_h(full['core_h'])} | {_h(full['wall_h'])} | - |",
              f"| declared, but tier 1 at seeds 0-99 in every env | {flat['stages']['v3']['runs']:,} | "
              f"{_h(flat['core_h'])} | {_h(flat['wall_h'])} | - |",
              f"| declared (tier 2 at {seed_count(protocol['design']['seeds']['evaluation']['tier2'])} seeds) | "
              f"{est['stages']['v3']['runs']:,} | {_h(est['core_h'])} | {_h(est['wall_h'])} | - |"]
    p, chosen = protocol, None
    if est["core_h"] <= comp["cap_core_hours"]:
        chosen = "none"
    for cut in comp.get("cuts", []):
        p = with_cut(p, cut)
        e = estimate(p, {k: v for k, v in rate.items() if k[1] in p["design"]["models"]})
        lines.append(f"| + {cut['id']} | {e['stages']['v3']['runs']:,} | {_h(e['core_h'])} | "
                     f"{_h(e['wall_h'])} | {cut['cost']} |")
        if chosen is None and e["core_h"] <= comp["cap_core_hours"]:
            chosen = cut["id"]
    lines += ["", "Cuts the cap asks for at these rates: "
              + ("none" if chosen == "none" else
                 f"C1 to {chosen}" if chosen else "all, and still over the cap") + ".", ""]
    if mc:
        budget = next(iter(mc.values()))["budget"]
        lines += ["## MountainCar's budget, from v2's curves", "",
                  f"Episodes per run in v2's MountainCar runs (budget {budget:,} steps; an "
                  "episode lasts at most 200 steps):", "",
                  "| model | runs | episodes: min | median | max | runs with fewer than 1,600 "
                  "episodes | runs in which every episode timed out | most steps any run took "
                  "to episode 1,600 |", "|---|---|---|---|---|---|---|---|"]
        for m, r in mc.items():
            most = f"{r['max_steps_to_1600']:,}" if r["max_steps_to_1600"] else "-"
            lines.append(f"| {m} | {r['runs']} | {r['min']:,} | {r['median']:,} | {r['max']:,} | "
                         f"{r['runs'] - r['reached_1600']} | {r['all_timed_out']} | {most} |")
        lines += ["", "Whatever a run learns, it reaches episode 1,600 within 200 x 1,600 = "
                  "320,000 steps and episode 2,000 within 200 x 2,000 = 400,000.", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("protocol")
    ap.add_argument("--rates-tune", nargs="+", default=[os.path.join(ROOT, "results", "v2_tune")])
    ap.add_argument("--rates-eval", nargs="+",
                    default=[os.path.join(ROOT, "results", "v2"), os.path.join(ROOT, "results", "v2_shaping")])
    ap.add_argument("--rerun", default=os.path.join(ROOT, "results", "v2", "rerun_cf1e0f2", "compute.md"))
    ap.add_argument("--rates-file", help="measured seconds per agent-step, {\"env/model\": s}")
    ap.add_argument("--v2-curves", default=os.path.join(ROOT, "results", "v2", "mountaincar"))
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    try:
        protocol = load_protocol(a.protocol)
        rates = {"tune": measured(a.rates_tune), "eval": measured(a.rates_eval)}
        factors = stage_factors(a.rates_tune, a.rates_eval, a.rerun)
        gate = None
        if a.rates_file:
            with open(a.rates_file, encoding="utf-8") as f:
                gate = json.load(f)
        rate = rate_table(protocol, rates, factors, gate)
        mc = mountaincar_episodes(a.v2_curves) if a.v2_curves and os.path.isdir(a.v2_curves) else {}
        out = text(protocol, rates, factors, rate, bool(gate), mc)
    except (InputError, sc.InputError, OSError, ValueError) as e:
        print(f"plan_compute.py: {e}", file=sys.stderr)
        return 2
    cr.emit_text(out, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
