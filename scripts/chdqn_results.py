"""Reading chdqn run folders (the only input of the report scripts).

A run folder (docs/architecture.md) holds config.yaml (the resolved config chdqn wrote),
curve.csv, eval.csv and, once the run ended, summary.json. `load_sweep(root)` finds every run
folder under a sweep root and returns Run objects; folders that are incomplete are returned too,
with their status ("missing", "partial", "diverged", ...), so the report can say so instead of
dropping them.

Only numpy is used. The resolved YAML is read with `read_simple_yaml`, a parser for the subset
chdqn writes (block mappings, scalars, flow lists) and that experiments/paper_results.yaml uses.
"""

import csv
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np


def _scalar(text):
    t = text.strip()
    if t == "" or t in ("~", "null"):
        return None
    if len(t) >= 2 and t[0] == t[-1] and t[0] in "'\"":
        return t[1:-1]
    low = t.lower()
    if low in ("true", "yes"):
        return True
    if low in ("false", "no"):
        return False
    try:
        return int(t)
    except ValueError:
        pass
    try:
        return float(t)
    except ValueError:
        return t


def _split_flow(text):
    """Splits 'a, [b, c], d' at top-level commas."""
    parts, depth, cur = [], 0, ""
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    if cur.strip():
        parts.append(cur)
    return parts


def _value(text):
    t = text.strip()
    if t.startswith("[") and t.endswith("]"):
        return [_value(p) for p in _split_flow(t[1:-1])]
    if t.startswith("{") and t.endswith("}"):
        out = {}
        for p in _split_flow(t[1:-1]):
            k, _, v = p.partition(":")
            out[_scalar(k)] = _value(v)
        return out
    return _scalar(t)


def _strip_comment(line):
    out, quote = "", None
    for ch in line:
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            break
        out += ch
    return out.rstrip()


def read_simple_yaml(text):
    """Parses block mappings of scalars / flow lists / flow maps (the YAML chdqn writes)."""
    root = {}
    stack = [(-1, root)]
    for raw in text.splitlines():
        line = _strip_comment(raw)
        if not line.strip() or line.strip() == "---":
            continue
        indent = len(line) - len(line.lstrip(" "))
        key, sep, rest = line.strip().partition(":")
        if not sep:
            raise ValueError(f"cannot parse line: {raw!r}")
        while stack and indent <= stack[-1][0]:
            stack.pop()
        parent = stack[-1][1]
        key = _scalar(key)
        if rest.strip() == "":
            child = {}
            parent[key] = child
            stack.append((indent, child))
        else:
            parent[key] = _value(rest)
    return root


def read_yaml_file(path):
    with open(path, encoding="utf-8") as f:
        return read_simple_yaml(f.read())


def _float(x):
    if x is None or x == "":
        return math.nan
    return float(x)


def read_csv_columns(path):
    """CSV -> {column: np.array} (empty cells are NaN)."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    cols = {}
    for i, name in enumerate(header):
        cols[name] = np.array([_float(r[i]) if i < len(r) else math.nan for r in body], dtype=float)
    return cols


@dataclass
class Run:
    path: str
    env: str          # env label (cartpole, mountaincar, acrobot)
    model: str        # model label (mlp, cheb4, ...)
    seed: int
    status: str       # completed | diverged | failed | interrupted | partial | missing
    config: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)
    curve: dict = field(default_factory=dict)
    evals: dict = field(default_factory=dict)

    @property
    def final_score(self):
        v = self.summary.get("final_score")
        return math.nan if v is None else float(v)

    @property
    def final_eval(self):
        v = self.summary.get("final_eval")
        return math.nan if v is None else float(v)

    @property
    def returns(self):
        return self.curve.get("return", np.array([]))


ENV_LABELS = {"CartPole-v1": "cartpole", "MountainCar-v0": "mountaincar", "Acrobot-v1": "acrobot"}


def load_run(path, env=None, model=None, seed=None):
    run = Run(path=path, env=env or "", model=model or "", seed=-1 if seed is None else seed,
              status="missing")
    cfg_path = os.path.join(path, "config.yaml")
    if os.path.exists(cfg_path):
        run.config = read_yaml_file(cfg_path)
        run.env = ENV_LABELS.get(run.config.get("env"), run.env or str(run.config.get("env")))
        run.model = str(run.config.get("network", {}).get("model", run.model))
        run.seed = int(run.config.get("seed", run.seed))
        run.status = "partial"
    if os.path.exists(os.path.join(path, "curve.csv")):
        run.curve = read_csv_columns(os.path.join(path, "curve.csv"))
    if os.path.exists(os.path.join(path, "eval.csv")):
        run.evals = read_csv_columns(os.path.join(path, "eval.csv"))
    summary = os.path.join(path, "summary.json")
    if os.path.exists(summary):
        try:
            with open(summary, encoding="utf-8") as f:
                run.summary = json.load(f)
            run.status = run.summary.get("status", "partial")
            if run.status == "interrupted":
                run.status = "partial"
        except (OSError, ValueError):
            run.status = "partial"
    return run


def _expected_runs(root):
    """Run folders the sweep planned (root/plan.tsv), as paths under `root`."""
    plan = os.path.join(root, "plan.tsv")
    if not os.path.exists(plan):
        return []
    with open(plan, encoding="utf-8") as f:
        lines = f.read().splitlines()
    plan_root = None
    rows = []
    for line in lines:
        if line.startswith("# sweep "):
            plan_root = line.split(" ", 3)[3] if len(line.split(" ")) >= 4 else None
        elif line and not line.startswith("#"):
            rows.append(line.split("\t"))
    if not rows:
        return []
    header, out = rows[0], []
    for r in rows[1:]:
        if len(r) != len(header):
            continue
        d = dict(zip(header, r))
        for seed, run_dir in zip(d["seeds"].split(","), d["run_dirs"].split(",")):
            rest = os.path.relpath(run_dir, plan_root) if plan_root else run_dir
            out.append((os.path.join(root, rest), d["env"], d["model"], int(seed)))
    return out


def load_sweep(root):
    """Every run under `root` (folders with a config.yaml) plus planned runs that do not exist."""
    runs, seen = [], set()
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d not in ("report", "logs", "slurm"))
        if "config.yaml" in filenames and ("curve.csv" in filenames or "summary.json" in filenames):
            runs.append(load_run(dirpath))
            seen.add(os.path.abspath(dirpath))
    for run_dir, env, model, seed in _expected_runs(root):
        if os.path.abspath(run_dir) not in seen:
            runs.append(Run(path=run_dir, env=env, model=model, seed=seed, status="missing"))
            seen.add(os.path.abspath(run_dir))
    runs.sort(key=lambda r: (r.env, r.model, r.seed))
    return runs


def group(runs):
    """{env: {model: [runs]}} preserving first-seen model order."""
    out = {}
    for r in runs:
        out.setdefault(r.env, {}).setdefault(r.model, []).append(r)
    return out
