"""Reading chdqn run folders (the only input of the report scripts).

A run folder (docs/architecture.md) holds config.yaml (the resolved config chdqn wrote),
curve.csv (one row per episode), eval.csv (greedy evaluations) and, once the run ended,
summary.json. `load_sweep(root)` finds every run folder under a sweep root and returns Run
objects; folders that are incomplete are returned too, so the report can say so instead of
dropping them.

`read_run_files` reads the four files a report needs as bytes, once; `load_run` parses them
(callers that also hash the bytes, scripts/cells.py, pass them in instead of reading twice).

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


# ---------------------------------------------------------------------------------- grid points
def grid_point(rel):
    """The grid point of a run folder from its path relative to the sweep root: a tuning sweep's
    folders are <env>/<model>/<point>/seed<k>, the point "key=value[,key=value]" as chdqn sweep
    plan names it (e.g. "dqn.learning_rate=5.0e-4,exploration.decay_steps=25000"); "" for
    <env>/<model>/seed<k>."""
    parts = os.path.normpath(rel).split(os.sep)
    return parts[2] if len(parts) == 4 and "=" in parts[2] else ""


def cell_label(model, point=""):
    """The label of a report cell: the model, or "model@point" for one grid point of a tuning
    sweep (the points of a model are separate cells, never pooled)."""
    return f"{model}@{point}" if point else model


def split_label(label):
    """cell_label's inverse: (model, point)."""
    model, _, point = str(label).partition("@")
    return model, point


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


_SEED_LINE = re.compile(r"^seed: (\d+)$", re.M)
_configs = {}   # resolved-config text with its seed line blanked -> the parsed config


def read_config(text):
    """A run's resolved config.yaml. The runs of a cell differ only in their `seed:` line, so
    the text without it is parsed once and the result shared (a shallow copy per run with its
    own seed: treat the nested dicts as read-only)."""
    m = _SEED_LINE.search(text)
    if m is None or len(_SEED_LINE.findall(text)) != 1:
        return read_yaml(text)
    key = text[:m.start(1)] + text[m.end(1):]
    if key not in _configs:
        if len(_configs) > 256:
            _configs.clear()
        _configs[key] = read_yaml(text)
    return dict(_configs[key], seed=int(m.group(1)))


# ------------------------------------------------------------------------------------------ CSV
def _fill_empty_cells(body):
    """'1,,3\n,2,\n' -> '1,nan,3\nnan,2,nan\n' (str.replace: a regex is 10x slower here)."""
    b = ("\n" + body).replace(",,", ",nan,").replace(",,", ",nan,")
    return b.replace("\n,", "\nnan,").replace(",\n", ",nan\n")[1:]


_PLAIN = np.zeros(256, dtype=bool)   # the bytes of chdqn's numbers, commas and newlines
_PLAIN[np.frombuffer(b"0123456789.,+-eE\n", dtype=np.uint8)] = True


def _plain_rows(body, fields):
    """Whether `body` (rows ending in newlines) holds only digits, signs, points, exponents,
    commas and newlines, with `fields` fields on every row: then parse_csv's per-line checks
    cannot fail and are skipped (numpy over the bytes at once; the loop costs ~1 ms per
    2,000 rows)."""
    b = np.frombuffer(body.encode("utf-8"), dtype=np.uint8)
    if b.size == 0 or not _PLAIN[b].all():
        return False
    commas = np.searchsorted(np.flatnonzero(b == 44), np.flatnonzero(b == 10))  # before each \n
    return bool(np.all(np.diff(commas, prepend=0) == fields - 1))


def parse_csv(text, name, columns=None):
    """CSV text (chdqn's: numbers, no quoting) -> ({column: np.array}, problem).

    Empty cells are NaN. problem is None for a well-formed file, else why it is not: empty,
    header only, cut mid-row (no newline after the last row, or a short row), or a cell that is
    not a number. `columns`: the columns the caller reads; when every row has the header's
    field count and holds nothing but digits, signs, points, exponents and commas, only those
    are converted (3x faster for chdqn's curves) and a malformed number elsewhere, such as
    "1.2.3", goes unnoticed; any other byte makes every cell checked, as without `columns`."""
    if text == "":
        return {}, f"{name} is empty"
    if not text.endswith("\n"):
        return {}, f"{name} ends mid-row (no newline after its last line)"
    header, _, body = text.partition("\n")
    header = header.rstrip("\r").split(",")
    use = None
    if not _plain_rows(body, len(header)):
        lines = body.splitlines()
        if not lines:
            return {}, f"{name} has a header and no rows"
        for i, line in enumerate(lines, start=2):
            if line.count(",") != len(header) - 1:
                return {}, f"{name} line {i} has {line.count(',') + 1} fields, the header {len(header)}"
    elif columns is not None:
        use = [i for i, h in enumerate(header) if h in columns] or None
    try:
        values = np.loadtxt(io.StringIO(_fill_empty_cells(body)), delimiter=",",
                            ndmin=2, dtype=float, usecols=use)
    except ValueError as e:
        return {}, f"{name}: {e}"
    names = header if use is None else [header[i] for i in use]
    return {h: values[:, i] for i, h in enumerate(names)}, None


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


RUN_FILES = ("config.yaml", "summary.json", "curve.csv", "eval.csv")   # what reports read


def read_run_files(path, names=None):
    """{file name: its bytes, or None if absent} for RUN_FILES in the run folder `path`
    (`names`: the folder's listing, if the caller has it)."""
    out = {}
    for name in RUN_FILES:
        if names is not None and name not in names:
            out[name] = None
            continue
        try:
            with open(os.path.join(path, name), "rb") as f:
                out[name] = f.read()
        except FileNotFoundError:
            out[name] = None
    return out


def check_files(run, files=None, columns=None):
    """Why the run's curve.csv / eval.csv cannot be trusted, or "" if they can.

    Only runs with a summary.json are read and checked (the others are not counted anyway):
    the curve must have one row per episode, episodes 1..N in order, N = summary.json's
    `episodes`; eval.csv must be well formed, end no later than the run, and have rows if
    summary.json reports a final evaluation. Fills run.curve and run.evals. `files`: the
    folder's `read_run_files` (read here if not given); `columns`: {file name: the columns
    the caller reads} (parse_csv; default every column)."""
    if not run.summary:
        return ""
    files = read_run_files(run.path) if files is None else files
    episodes = run.summary.get("episodes")
    if files["curve.csv"] is None:
        return "no curve.csv"
    columns = columns or {}
    run.curve, problem = parse_csv(files["curve.csv"].decode("utf-8"), "curve.csv",
                                   columns.get("curve.csv"))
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
    text = "" if files["eval.csv"] is None else files["eval.csv"].decode("utf-8")
    if text.count("\n") <= 1 and text.endswith("\n") or text == "":   # no evaluation rows
        if run.summary.get("final_eval") is not None:
            return "summary.json has a final evaluation, eval.csv has no rows"
        return ""
    run.evals, problem = parse_csv(text, "eval.csv", columns.get("eval.csv"))
    if problem:
        return problem
    last = run.evals.get("episode", np.array([math.nan]))[-1]
    if episodes is not None and not last <= int(episodes):
        return f"eval.csv's last row is episode {last:g}, after the run's {episodes}"
    return ""


def load_run(path, env=None, model=None, seed=None, files=None, columns=None):
    """The Run of one folder; `files`: its `read_run_files`, if already read; `columns`: as
    check_files."""
    run = Run(path=path, env=env or "", model=model or "", seed=-1 if seed is None else seed,
              status="missing")
    files = read_run_files(path) if files is None else files
    if files["config.yaml"] is not None:
        run.config = read_config(files["config.yaml"].decode("utf-8"))
        run.env = env_label(run.config.get("env")) if run.config.get("env") else run.env
        run.model = str(run.config.get("network", {}).get("model", run.model))
        run.seed = int(run.config.get("seed", run.seed))
        run.status = "partial"
    if files["summary.json"] is not None:
        try:
            run.summary = json.loads(files["summary.json"].decode("utf-8"))
            run.status = str(run.summary.get("status", "partial"))
        except ValueError as e:
            run.summary = {}
            run.excluded = f"summary.json unreadable ({e.__class__.__name__})"
    run.excluded = run.excluded or check_files(run, files, columns)
    return run


# Statuses of a run that has not finished for good: rerunning the sweep continues or redoes it
# (chdqn's "failed" runs resume from their last checkpoint). select_tuned.py refuses to choose,
# and the report marks no choice, while any run of a tuning cell has one of them.
UNFINISHED = ("missing", "partial", "interrupted", "failed")

_GRID_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*=")


def split_run_dirs(text):
    """plan.tsv's comma-separated run_dirs -> [run folder]. A grid point of two keys has a comma
    in its folder name (<env>/<model>/key=a,key=b/seed<k>): a piece that starts with
    "key.path=" continues the folder before it (src/config/sweep_progress.h likewise)."""
    out = []
    for piece in text.split(",") if text else []:
        if out and _GRID_KEY.match(piece):
            out[-1] += "," + piece
        else:
            out.append(piece)
    return out


class PlanError(ValueError):
    """A plan.tsv that cannot be read (the message names the file and line)."""


def plan_jobs(root):
    """root/plan.tsv's job lines as dicts by column name (chdqn sweep plan names them), with
    "run_dirs" as a list of run folders under `root` (the plan names them under the root it was
    planned at). [] when there is no plan.tsv; PlanError on a line with the wrong column count."""
    plan = os.path.join(root, "plan.tsv")
    if not os.path.exists(plan):
        return []
    with open(plan, encoding="utf-8") as f:
        lines = f.read().splitlines()
    plan_root = None
    rows = []
    for n, line in enumerate(lines, start=1):
        if line.startswith("# sweep "):
            parts = line.split(" ", 3)
            plan_root = parts[3] if len(parts) == 4 else None
        elif line and not line.startswith("#"):
            rows.append((n, line.split("\t")))
    if not rows:
        return []
    header, out = rows[0][1], []
    for n, r in rows[1:]:
        if len(r) != len(header):
            raise PlanError(f"{plan}: line {n}: {len(r)} columns, the header has {len(header)}")
        d = dict(zip(header, r))
        d["run_dirs"] = [os.path.join(root, os.path.relpath(p, plan_root) if plan_root else p)
                         for p in split_run_dirs(d["run_dirs"])]
        out.append(d)
    return out


def _expected_runs(root):
    """Run folders the sweep planned (root/plan.tsv), as (path under `root`, env, model, seed)."""
    return [(run_dir, d["env"], d["model"], int(seed))
            for d in plan_jobs(root)
            for seed, run_dir in zip(d["seeds"].split(","), d["run_dirs"])]


def run_folders(root):
    """[(run folder, its file names)] under `root`: folders with a config.yaml and a curve.csv
    or summary.json, in walk order (sorted), outside report/, logs/ and slurm/ folders."""
    out = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d not in ("report", "logs", "slurm"))
        if "config.yaml" in filenames and ("curve.csv" in filenames or "summary.json" in filenames):
            out.append((dirpath, set(filenames)))
    return out


def missing_runs(root, found):
    """Runs that root/plan.tsv plans and that are not among the folders `found` (paths)."""
    seen = {os.path.abspath(p) for p in found}
    runs = []
    for run_dir, env, model, seed in _expected_runs(root):
        if os.path.abspath(run_dir) not in seen:
            runs.append(Run(path=run_dir, env=env, model=model, seed=seed, status="missing"))
            seen.add(os.path.abspath(run_dir))
    return runs


def load_sweep(root):
    """Every run under `root` (folders with a config.yaml) plus planned runs that do not exist."""
    runs, seen = [], set()
    for dirpath, names in run_folders(root):
        runs.append(load_run(dirpath, files=read_run_files(dirpath, names)))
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
