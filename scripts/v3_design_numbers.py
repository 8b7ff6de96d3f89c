#!/usr/bin/python3
"""The numbers from v2's committed runs that the v3 protocol's choices rest on.

    /usr/bin/python3 scripts/v3_design_numbers.py [--v2 results/v2] [--out FILE.md]

  * CartPole's ceiling: per model, how many runs score exactly 500 (every episode balanced to
    the time limit) under each candidate final-performance metric: v2's greedy final (last 3
    of 10 points), the last 5 of 10 points, the mean of all 10 (greedy AUC), and the mean of
    the last 100 training episodes (epsilon = 0.05);
  * the margin in return units: the normal shift d (in standard deviations) that gives
    P(X > Y) = 0.64 and 0.71, and what that is in each env's units at the spread of its MLP
    runs under the v3 primary metric (v2's greedy final standing for greedy_final5);
  * MountainCar's speed at episode resolution: how many of each model's runs reach the solve
    threshold in the training window (trailing 100 episodes) by episode 600, and their median.

Reads run folders only (scripts/chdqn_results.py, scripts/metrics.py); no randomness.
"""

import argparse
import math
import os
import sys

import numpy as np
from scipy import stats as sps

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
import metrics as mt  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
PRIMARY = {"cartpole": "last100", "mountaincar": "greedy_final", "acrobot": "greedy_final",
           "pendulum": "greedy_final"}


def groups(root):
    out = {}
    for r in cr.load_sweep(root):
        if r.status == "completed" and not r.excluded:
            out.setdefault(r.env, {}).setdefault(r.model, []).append(r)
    return out


def evals(run):
    return np.asarray(run.evals["eval_mean"], dtype=float)


def cartpole_ceiling(runs):
    lines = ["| model | runs | greedy final (last 3 of 10 points) | last 5 of 10 points | all 10 "
             "points (greedy AUC) | last 100 training episodes |", "|---|---|---|---|---|---|"]
    total = np.zeros(4, dtype=int)
    n = 0
    for model in sorted(runs):
        rs = runs[model]
        e = [evals(r) for r in rs]
        c = np.array([sum(np.mean(x[-3:]) == 500 for x in e), sum(np.mean(x[-5:]) == 500 for x in e),
                      sum(np.mean(x) == 500 for x in e),
                      sum(mt.last100(r) == 500 for r in rs)])
        total += c
        n += len(rs)
        lines.append(f"| {model} | {len(rs)} | " + " | ".join(str(v) for v in c) + " |")
    lines.append(f"| **all** | {n} | " + " | ".join(f"{v} ({v / n:.0%})" for v in total) + " |")
    return "\n".join(lines)


def margin_units(g):
    d64 = math.sqrt(2) * sps.norm.ppf(0.64)
    d71 = math.sqrt(2) * sps.norm.ppf(0.71)
    lines = [f"P(X > Y) = 0.64 is a shift of d = {d64:.3f} standard deviations between two normal "
             f"distributions of equal spread; 0.71 is d = {d71:.3f}.", "",
             "| env | v3 primary (v2 stand-in) | SD of the MLP's runs | A = 0.64 in return units | "
             "A = 0.71 in return units |", "|---|---|---|---|---|"]
    for env, metric in PRIMARY.items():
        sd = float(np.std(mt.values(g[env]["mlp"], metric), ddof=1))
        lines.append(f"| {env} | {metric} | {sd:.1f} | {d64 * sd:.1f} | {d71 * sd:.1f} |")
    return "\n".join(lines)


def mountaincar_600(runs):
    lines = ["| model | runs | training solve by episode 600 | median training solve (episodes) |",
             "|---|---|---|---|"]
    for model in sorted(runs):
        v = mt.values(runs[model], "solve_episode")
        med = np.median(v)
        lines.append(f"| {model} | {v.size} | {int(np.sum(v <= 600))} | "
                     f"{'never' if not np.isfinite(med) else f'{med:.0f}'} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--v2", default=os.path.join(ROOT, "results", "v2"))
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    g = groups(a.v2)
    text = "\n".join([
        "# v2's numbers behind the v3 protocol", "",
        "Written by `scripts/v3_design_numbers.py` from results/v2 (docs/protocol_v3.md).", "",
        "## CartPole: runs at the 500 ceiling, by metric", "", cartpole_ceiling(g["cartpole"]), "",
        "## The margin in return units", "", margin_units(g), "",
        "## MountainCar: training solve at episode resolution", "",
        "The trailing 100-episode training mean at the threshold (-110); a run that never gets "
        "there within v2's 300k steps counts as never.", "", mountaincar_600(g["mountaincar"]), ""])
    cr.emit_text(text, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
