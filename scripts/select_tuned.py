#!/usr/bin/python3
"""Picks each (env, model)'s hyperparameters from a tuning sweep, by docs/protocol.md's rule.

    /usr/bin/python3 scripts/select_tuned.py results/v2_tune --out experiments/tuned/v2.yaml
                                            [--metric greedy_final]

A tuning sweep runs every cell at every grid point (folders <env>/<model>/<point>/seed<k>, the
point being "key=value[,key=value]" as chdqn sweep plan names it). For each (env, model) the
rule picks the point with the highest mean over the tuning seeds of the primary metric; ties
(equal means) go to the higher median, then to the lower learning rate, then to the shorter
epsilon decay. A diverged run scores -inf, so a point with one can only win if every point
has one.

Writes the choices as the evaluation sweep's `cell_overrides` file (env/model: {key: value}),
with every point's scores as comments, and prints the same table. Exit 2 if the sweep has no
grid points or any run has not finished (chdqn_results.UNFINISHED: missing, partial,
interrupted, failed; rerun the tuning sweep to finish them); nothing is written then.
"""

import argparse
import math
import os
import sys
from collections import defaultdict

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
import metrics  # noqa: E402

TIE_KEYS = ("dqn.learning_rate", "exploration.decay_steps")  # lower wins a tie, in this order


def parse_point(text):
    """'dqn.learning_rate=2.5e-4,exploration.decay_steps=25000' -> [(key, value text)]."""
    out = []
    for item in text.split(","):
        key, sep, value = item.partition("=")
        if not sep or not key or not value:
            raise ValueError(f"not a grid point folder: {text!r}")
        out.append((key, value))
    return out


def as_number(text):
    try:
        return float(text)
    except ValueError:
        return math.inf


def point_of(run, root):
    """The grid point of a run from its folder: <root>/<env>/<model>/<point>/seed<k>."""
    rel = os.path.relpath(run.path, root).split(os.sep)
    return rel[2] if len(rel) == 4 else None


def score(run, metric):
    if not run.usable:
        return -math.inf
    v = metrics.METRICS[metric].value(run)
    if not math.isfinite(v):
        return -math.inf
    return v if metrics.METRICS[metric].higher_is_better else -v


def select(root, metric="greedy_final"):
    """{(env, model): {"choice": point, "points": {point: {"mean", "median", "n", "scores"}}}}"""
    runs = cr.load_sweep(root)
    unfinished = [r for r in runs if r.status in cr.UNFINISHED]
    if unfinished:
        raise SystemExit(f"select_tuned.py: {len(unfinished)} run(s) of {root} have not finished "
                         f"(e.g. {unfinished[0].path}: {unfinished[0].status}); finish the tuning "
                         "sweep first (rerun experiments/run_sweep.sh on it)")
    cells = defaultdict(lambda: defaultdict(list))
    for r in runs:
        p = point_of(r, root)
        if p is None:
            raise SystemExit(f"select_tuned.py: {r.path} is not <env>/<model>/<point>/seed<k>: "
                             "is this a tuning sweep with a grid?")
        cells[(r.env, r.model)][p].append(score(r, metric))
    if not cells:
        raise SystemExit(f"select_tuned.py: no runs under {root}")
    out = {}
    for cell, points in sorted(cells.items()):
        sizes = {len(v) for v in points.values()}
        if len(sizes) != 1:
            raise SystemExit(f"select_tuned.py: {cell[0]}/{cell[1]} has points with "
                             f"{sorted(sizes)} runs: the sweep is incomplete")
        table = {}
        for p, scores in points.items():
            s = np.array(scores, dtype=float)
            finite = bool(np.all(np.isfinite(s)))
            table[p] = {"mean": float(np.mean(s)) if finite else -math.inf,
                        "median": float(np.median(s)), "n": len(s), "scores": scores}

        def rank(p):
            kv = dict(parse_point(p))
            ties = tuple(as_number(kv[k]) if k in kv else 0.0 for k in TIE_KEYS)
            return (-table[p]["mean"], -table[p]["median"]) + ties + (p,)
        out[cell] = {"choice": min(table, key=rank), "points": table}
    return out


def fmt(v):
    return "-inf" if v == -math.inf else f"{v:.2f}"


def write(selection, root, metric, path):
    lines = [f"# Per-model hyperparameters chosen from {os.path.normpath(root)} by",
             f"# scripts/select_tuned.py (docs/protocol.md): for each env/model, the grid point with",
             f"# the highest mean {metric} over the tuning seeds (ties: higher median, then lower",
             "# learning rate, then shorter decay). Read by the evaluation sweep (cell_overrides).",
             "# Every point's mean / median over the seeds is listed under its cell."]
    for (env, model), s in selection.items():
        lines.append("")
        for p, t in sorted(s["points"].items()):
            mark = "  <- chosen" if p == s["choice"] else ""
            lines.append(f"#   {p}: mean {fmt(t['mean'])}, median {fmt(t['median'])}, n {t['n']}{mark}")
        body = ", ".join(f"{k}: {v}" for k, v in parse_point(s["choice"]))
        lines.append(f"{env}/{model}: {{{body}}}")
    text = "\n".join(lines) + "\n"
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("root", help="the tuning sweep's folder, e.g. results/v2_tune")
    ap.add_argument("--out", required=True, help="cell_overrides file to write")
    ap.add_argument("--metric", default=metrics.MEASURES["performance"]["primary"],
                    choices=sorted(metrics.METRICS), help="the selection metric (the protocol's primary)")
    a = ap.parse_args()
    try:
        selection = select(a.root, a.metric)
    except ValueError as e:
        print(f"select_tuned.py: {e}", file=sys.stderr)
        return 2
    except SystemExit as e:
        print(e, file=sys.stderr)
        return 2
    print(write(selection, a.root, a.metric, a.out), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
