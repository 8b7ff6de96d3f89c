"""Reading chdqn run folders (the only input of the report scripts).

A run folder (docs/architecture.md) holds config.yaml (the resolved config chdqn wrote),
curve.csv (one row per episode), eval.csv (greedy evaluations) and, once the run ended,
summary.json. `load_sweep(root)` finds every run folder under a sweep root and returns Run
objects; folders that are incomplete are returned too, so the report can say so instead of
dropping them.

A run's status is the one chdqn wrote into summary.json ("completed", "diverged", ...), read,
never re-derived; "missing" (planned in plan.tsv, no folder) and "partial" (a folder without
summary.json) only name what is absent. On top of the status, `check_files` cross-checks a
finished run's files against its summary: a curve.csv that is empty, header-only, cut mid-row
or whose rows disagree with summary.json's episode count (and the same for eval.csv) makes
the run `excluded`, with the reason; the report lists it and leaves it out of every statistic.

YAML is read with python3-yaml (yaml.safe_load semantics, plus YAML 1.2 floats such as 1e-08,
which chdqn writes and YAML 1.1 would read as a string).
"""

import io
import json
import math
import os
import re
from dataclasses import dataclass, field

import numpy as np
import yaml

# The environments, in the paper's order: label (the sweep's name) -> Gymnasium id. The source
# of truth is the C++ registry (src/envs/registry.h and each env's EnvSpec::id); keep this one
# table in step with it until chdqn can print it. An id not listed here still loads, labelled
# by `env_label`, and is reported after these.
ENVS = {
    "cartpole": "CartPole-v1",
    "mountaincar": "MountainCar-v0",
    "acrobot": "Acrobot-v1",
    "pendulum": "Pendulum-v1",
}


def env_label(gym_id):
    """'CartPole-v1' -> 'cartpole' (the ENVS label, else the id without its version, lower)."""
    for label, gid in ENVS.items():
        if gid == gym_id:
            return label
    return re.sub(r"-v\d+$", "", str(gym_id)).lower()


def env_title(label):
    """'cartpole' -> 'CartPole-v1' (the Gymnasium id; the label itself if unknown)."""
    return ENVS.get(label, label)


def env_order(labels):
    """The ENVS environments first, in their order, then any others in the order given."""
    labels = list(labels)
    return [e for e in ENVS if e in labels] + [e for e in labels if e not in ENVS]


# ----------------------------------------------------------------------------------------- YAML
class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """yaml.(C)SafeLoader (libyaml when installed) that also reads exponent floats without a
    dot (1e-08) as floats."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def read_yaml(text):
    data = yaml.load(text, Loader=_Loader)  # noqa: S506 (a safe loader)
    return {} if data is None else data


def read_yaml_file(path):
    with open(path, encoding="utf-8") as f:
        return read_yaml(f.read())


# ------------------------------------------------------------------------------------------ CSV
def _fill_empty_cells(body):
    """'1,,3\n,2,\n' -> '1,nan,3\nnan,2,nan\n' (str.replace: a regex is 10x slower here)."""
    b = ("\n" + body).replace(",,", ",nan,").replace(",,", ",nan,")
    return b.replace("\n,", "\nnan,").replace(",\n", ",nan\n")[1:]


def parse_csv(text, name):
    """CSV text (chdqn's: numbers, no quoting) -> ({column: np.array}, problem).

    Empty cells are NaN. problem is None for a well-formed file, else why it is not: empty,
    header only, cut mid-row (no newline after the last row, or a short row), or a cell that is
    not a number."""
    if text == "":
        return {}, f"{name} is empty"
    if not text.endswith("\n"):
        return {}, f"{name} ends mid-row (no newline after its last line)"
    header, _, body = text.partition("\n")
    header = header.rstrip("\r").split(",")
    lines = body.splitlines()
    if not lines:
        return {}, f"{name} has a header and no rows"
    for i, line in enumerate(lines, start=2):
        if line.count(",") != len(header) - 1:
            return {}, f"{name} line {i} has {line.count(',') + 1} fields, the header {len(header)}"
    try:
        values = np.loadtxt(io.StringIO(_fill_empty_cells(body)), delimiter=",",
                            ndmin=2, dtype=float)
    except ValueError as e:
        return {}, f"{name}: {e}"
    return {h: values[:, i] for i, h in enumerate(header)}, None


@dataclass
class Run:
    path: str
    env: str          # env label (cartpole, mountaincar, acrobot)
    model: str        # model label (mlp, cheb4, ...)
    seed: int
    status: str       # summary.json's status; "missing" / "partial" when there is none
    config: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)
    curve: dict = field(default_factory=dict)
    evals: dict = field(default_factory=dict)
    excluded: str = ""  # why a run chdqn calls finished is left out (its files disagree)

    @property
    def usable(self):
        """Completed, and its files agree with its summary: the runs the statistics use."""
        return self.status == "completed" and not self.excluded

    @property
    def returns(self):
        return self.curve.get("return", np.array([]))

    @property
    def budget_episodes(self):
        b = (self.config.get("budget") or {}).get("episodes") or 0
        return int(b) if b else int(self.summary.get("episodes") or 0)

    @property
    def solve_threshold(self):
        t = self.summary.get("solve_threshold")
        if t is None:
            t = (self.config.get("solve") or {}).get("threshold")
        return math.nan if t is None else float(t)


def check_files(run):
    """Why the run's curve.csv / eval.csv cannot be trusted, or "" if they can.

    Only runs with a summary.json are read and checked (the others are not counted anyway):
    the curve must have one row per episode, episodes 1..N in order, N = summary.json's
    `episodes`; eval.csv must be well formed, end no later than the run, and have rows if
    summary.json reports a final evaluation. Fills run.curve and run.evals."""
    if not run.summary:
        return ""
    episodes = run.summary.get("episodes")
    path = os.path.join(run.path, "curve.csv")
    if not os.path.exists(path):
        return "no curve.csv"
    with open(path, encoding="utf-8", newline="") as f:
        run.curve, problem = parse_csv(f.read(), "curve.csv")
    if problem:
        return problem
    ep = run.curve.get("episode")
    if ep is None or "return" not in run.curve:
        return "curve.csv has no episode or return column"
    if not np.array_equal(ep, np.arange(1, ep.size + 1)):
        bad = int(np.flatnonzero(ep != np.arange(1, ep.size + 1))[0])
        return f"curve.csv episodes are not 1..{ep.size} (line {bad + 2} says {ep[bad]:g})"
    if episodes is not None and ep.size != int(episodes):
        return (f"curve.csv has {ep.size} rows (last episode {int(ep[-1])}), summary.json says "
                f"episodes = {episodes}")
    path = os.path.join(run.path, "eval.csv")
    text = ""
    if os.path.exists(path):
        with open(path, encoding="utf-8", newline="") as f:
            text = f.read()
    if text.count("\n") <= 1 and text.endswith("\n") or text == "":   # no evaluation rows
        if run.summary.get("final_eval") is not None:
            return "summary.json has a final evaluation, eval.csv has no rows"
        return ""
    run.evals, problem = parse_csv(text, "eval.csv")
    if problem:
        return problem
    last = run.evals.get("episode", np.array([math.nan]))[-1]
    if episodes is not None and not last <= int(episodes):
        return f"eval.csv's last row is episode {last:g}, after the run's {episodes}"
    return ""


def load_run(path, env=None, model=None, seed=None):
    run = Run(path=path, env=env or "", model=model or "", seed=-1 if seed is None else seed,
              status="missing")
    cfg_path = os.path.join(path, "config.yaml")
    if os.path.exists(cfg_path):
        run.config = read_yaml_file(cfg_path)
        run.env = env_label(run.config.get("env")) if run.config.get("env") else run.env
        run.model = str(run.config.get("network", {}).get("model", run.model))
        run.seed = int(run.config.get("seed", run.seed))
        run.status = "partial"
    summary = os.path.join(path, "summary.json")
    if os.path.exists(summary):
        try:
            with open(summary, encoding="utf-8") as f:
                run.summary = json.load(f)
            run.status = str(run.summary.get("status", "partial"))
        except (OSError, ValueError) as e:
            run.summary = {}
            run.excluded = f"summary.json unreadable ({e.__class__.__name__})"
    run.excluded = run.excluded or check_files(run)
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
