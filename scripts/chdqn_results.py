"""Reading chdqn run folders (the only input of the report scripts).

A run folder (docs/architecture.md) holds config.yaml (the resolved config chdqn wrote),
curve.csv (one row per episode), eval.csv (greedy evaluations) and, once the run ended,
summary.json. `load_sweep(root)` finds every run folder under a sweep root and returns Run
objects; folders that are incomplete are returned too, so the report can say so instead of
dropping them.

`read_run_files` reads the four files a report needs as bytes, once; `load_run` parses them
(callers that also hash the bytes, scripts/cells.py, pass them in instead of reading twice).

A run's status is the one chdqn wrote into summary.json ("completed", "diverged",
"interrupted", "failed"), read, never re-derived; "missing" (planned in plan.tsv, no folder)
and "partial" (a folder without summary.json) only name what is absent, and "unreadable" a
folder whose config.yaml or summary.json cannot be read as chdqn writes them (not UTF-8, not
YAML / JSON, not a mapping, a key the report reads missing or of the wrong type, a status word
chdqn never writes, no config.yaml beside a curve or summary). On top of the status,
`check_files` is the one place that decides whether a run with files can be used: its folder's
place (<env>/<model>/[<point>/]seed<k>), config.yaml and summary.json must name the same run (a
run whose config was edited stays in its folder's cell, excluded, never moves to another);
curve.csv and eval.csv must be readable and well formed, with one curve row per episode; and a
finished run's numbers must be what its summary.json says (every return and greedy mean finite;
final_score, best_avg, solved_at_episode and final_eval recomputed from the CSVs; a completed
run within its budget and with greedy evaluations). A run that fails is `excluded` (or
unreadable), with the reason; the report lists it by name and leaves it out of every statistic.

YAML is read with python3-yaml (yaml.safe_load semantics, plus YAML 1.2 floats such as 1e-08,
which chdqn writes and YAML 1.1 would read as a string).
"""

import io
import json
import math
import os
import re
import sys
from dataclasses import dataclass, field

import numpy as np
import yaml

import formats

# The environments, in the registry's (the paper's) order: label (the sweep's name) -> Gymnasium
# id, as chdqn prints them (`chdqn formats`: scripts/formats.json, read by scripts/formats.py).
# An id not listed here still loads, labelled by `env_label`, and is reported after these.
ENVS = formats.ENVS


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
    if not isinstance(_configs[key], dict):
        return _configs[key]   # not a config (load_run says so)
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
    status: str       # summary.json's status; "missing" / "partial" when there is none;
                      # "unreadable" when its config.yaml or summary.json cannot be read
    config: dict = field(default_factory=dict)
    summary: dict = field(default_factory=dict)
    curve: dict = field(default_factory=dict)
    evals: dict = field(default_factory=dict)
    excluded: str = ""  # why the run is left out although it has files (check_files)

    @property
    def usable(self):
        """Completed, and its files agree with its summary: the runs the statistics use."""
        return self.status == formats.COMPLETED and not self.excluded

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


# What reports read (file names: scripts/formats.py).
RUN_FILES = tuple(formats.RUN_FILES[k] for k in ("config", "summary", "curve", "eval"))

# The statuses chdqn writes into summary.json (scripts/formats.py, from src/dqn/run_status.h;
# "pending" and "partial" name folders without one). A summary.json with any other word is
# unreadable. DONE: nothing left to run.
SUMMARY_STATUSES = formats.SUMMARY_STATUSES
DONE = formats.DONE
MISSING = "missing"         # a run plan.tsv plans that has no folder (chdqn's "pending")
UNREADABLE = "unreadable"   # a run whose config.yaml or summary.json cannot be read


class ReadFailure:
    """A run file that exists but could not be read (read_run_files): the OS error's text."""

    def __init__(self, error):
        self.text = error.strerror or str(error)

    def __repr__(self):
        return f"ReadFailure({self.text!r})"


def read_run_files(path, names=None):
    """{file name: its bytes, None if absent, or a ReadFailure} for RUN_FILES in the run folder
    `path` (`names`: the folder's listing, if the caller has it)."""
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
        except OSError as e:   # a permission, a symlink loop, a directory, an I/O error
            out[name] = ReadFailure(e)
    return out


class Unreadable(ValueError):
    """A run file that is not what chdqn writes; the message names the file and the problem."""


def _text(files, name):
    """The UTF-8 text of a run file, None if absent; Unreadable if it cannot be read or
    decoded."""
    data = files[name]
    if isinstance(data, ReadFailure):
        raise Unreadable(f"{name} cannot be read ({data.text})")
    if data is None:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise Unreadable(f"{name} is not UTF-8 text (byte 0x{data[e.start]:02x} at offset "
                         f"{e.start})") from None


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _type_name(v):
    return {dict: "a mapping", list: "a list", str: "text", bool: "a boolean",
            type(None): "null"}.get(type(v), type(v).__name__)


# summary.json's keys that the report reads or cross-checks, and what each must be (chdqn
# writes every one of them: src/dqn/run_files.cpp). score_window and solve_window may be absent
# (older runs): then the config's score_window and solve.window stand for them.
_SUMMARY_KEYS = {
    "status": (str, False), "env": (str, False), "model": (str, False), "seed": (int, False),
    "episodes": (int, False), "wall_s": (float, False), "parameters": (int, False),
    "final_score": (float, True), "final_eval": (float, True), "best_avg": (float, True),
    "solved_at_episode": (int, True), "solve_threshold": (float, False),
}
_SUMMARY_OPTIONAL = {"score_window": int, "solve_window": int, "env_steps": int}


def _check_summary(s):
    """Unreadable unless summary.json's object has every key of _SUMMARY_KEYS, of its type
    (null only where chdqn writes null), finite numbers and a status chdqn writes."""
    if not isinstance(s, dict):
        raise Unreadable(f"summary.json is {_type_name(s)}, not an object")
    for key, (kind, nullable) in _SUMMARY_KEYS.items():
        if key not in s:
            raise Unreadable(f"summary.json has no {key!r}")
        _check_value(s, key, kind, nullable)
    for key, kind in _SUMMARY_OPTIONAL.items():
        if key in s:
            _check_value(s, key, kind, False)
    if s["status"] not in SUMMARY_STATUSES:
        raise Unreadable(f"summary.json's status {s['status']!r} is not one chdqn writes "
                         f"({', '.join(SUMMARY_STATUSES)})")
    for key in ("episodes", "parameters", "seed", "env_steps"):
        if key in s and s[key] < 0:
            raise Unreadable(f"summary.json's {key} is {s[key]}, below 0")
    for key in ("score_window", "solve_window"):
        if key in s and s[key] < 1:
            raise Unreadable(f"summary.json's {key} is {s[key]}, below 1")


def _check_value(s, key, kind, nullable):
    v = s[key]
    if v is None and nullable:
        return
    ok = {str: lambda x: isinstance(x, str), int: _is_int, float: _is_number}[kind](v)
    if ok and kind is float and not math.isfinite(v):
        ok = False
    if not ok:
        want = {str: "text", int: "an integer", float: "a finite number"}[kind]
        raise Unreadable(f"summary.json's {key} is {v!r}, not {want}" + (" or null" if nullable
                                                                          else ""))


def _check_config(c):
    """Unreadable unless config.yaml is a mapping with the identity (env, seed, network.model)
    and the values the report reads, of their types."""
    if not isinstance(c, dict):
        raise Unreadable(f"config.yaml is {_type_name(c)}, not a mapping")
    if not isinstance(c.get("env"), str):
        raise Unreadable(f"config.yaml's env is {c.get('env')!r}, not an env id")
    if not _is_int(c.get("seed")) or c["seed"] < 0:
        raise Unreadable(f"config.yaml's seed is {c.get('seed')!r}, not a seed")
    network = c.get("network")
    if not isinstance(network, dict) or not isinstance(network.get("model"), str):
        raise Unreadable("config.yaml has no network.model")
    for section, key, check, want in (
            ("network", "basis", lambda v: isinstance(v, str), "text"),
            ("network", "degree", _is_int, "an integer"),
            ("reward_shaping", "kind", lambda v: isinstance(v, str), "text"),
            ("budget", "episodes", _is_int, "an integer"), ("budget", "steps", _is_int, "an integer"),
            ("evaluation", "episodes", _is_int, "an integer"),
            ("evaluation", "every_steps", _is_int, "an integer"),
            ("solve", "threshold", _is_number, "a number"),
            ("solve", "window", _is_int, "an integer")):
        block = c.get(section)
        if block is None:
            continue
        if not isinstance(block, dict):
            raise Unreadable(f"config.yaml's {section} is {_type_name(block)}, not a mapping")
        if key in block and not check(block[key]):
            raise Unreadable(f"config.yaml's {section}.{key} is {block[key]!r}, not {want}")
    if "score_window" in c and not _is_int(c["score_window"]):
        raise Unreadable(f"config.yaml's score_window is {c['score_window']!r}, not an integer")


_SEED_DIR = re.compile(r"^seed(\d+)$")
_FLAT_RUN = re.compile(r"^(.+)__(.+)__seed(\d+)$")   # chdqn's default run_name


def place_of(rel):
    """(env, model, grid point, seed) that a run folder's place under the sweep root says:
    <env>/<model>/[<point>/]seed<k> (chdqn sweep's run_name) or <env>__<model>__seed<k>
    (chdqn train's default); None for any other place."""
    parts = os.path.normpath(rel).split(os.sep)
    m = _SEED_DIR.match(parts[-1])
    if m and (len(parts) == 3 or (len(parts) == 4 and "=" in parts[2])):
        return parts[0], parts[1], parts[2] if len(parts) == 4 else "", int(m.group(1))
    m = _FLAT_RUN.match(parts[0]) if len(parts) == 1 else None
    if m:
        return m.group(1), m.group(2), "", int(m.group(3))
    return None


def _folder_safe(text):
    """What chdqn sweep makes of a grid point's text in a folder name (src/config/sweep.cpp)."""
    return re.sub(r"[/ \[\],{}]", "_", text)


def _point_disagrees(config, point):
    """The first key=value of a grid point that the config does not hold, as text; "" if none.
    Numbers compare as numbers; lists and mappings (made folder-safe by chdqn) are not checked."""
    for item in point.split(","):
        key, _, want = item.partition("=")
        value = config
        for part in key.split("."):
            value = value.get(part) if isinstance(value, dict) else None
        if isinstance(value, (list, dict)):
            continue
        if _is_number(value):
            try:
                same = float(want) == float(value)
            except ValueError:
                same = False
        elif isinstance(value, bool):
            same = want == str(value).lower()
        else:
            same = value is not None and _folder_safe(str(value)) == want
        if not same:
            return f"{key}={want} (config.yaml: {value!r})"
    return ""


def _identity(run, rel):
    """Why the run's folder, config.yaml and summary.json do not name the same run, or "".
    Sets run.env, run.model, run.seed from the folder's place when it has one, so that a run
    whose config.yaml was edited stays in its folder's cell (excluded there), never moves."""
    c, s = run.config, run.summary
    env, model, seed = env_label(c["env"]), c["network"]["model"], c["seed"]
    if s and (s["env"], s["model"], s["seed"]) != (c["env"], model, seed):
        return (f"summary.json is {s['env']} {s['model']} seed {s['seed']}, its config.yaml "
                f"{c['env']} {model} seed {seed}")
    if rel is None:
        return ""
    place = place_of(rel)
    if place is None:
        return (f"its folder is not <env>/<model>/[<point>/]seed<k> under the sweep, so its "
                f"config.yaml ({env}/{model}/seed{seed}) cannot be checked against it")
    run.env, run.model, run.seed = place[0], place[1], place[3]
    if (env, model, seed) != (place[0], place[1], place[3]):
        return (f"its folder says {place[0]}/{place[1]}/seed{place[3]}, its config.yaml "
                f"{env}/{model}/seed{seed} (left in its folder's cell, not moved)")
    wrong = _point_disagrees(c, place[2]) if place[2] else ""
    if wrong:
        return f"its folder's grid point says {wrong}"
    return ""


def _close(a, b):
    """chdqn's own number and ours, computed in another order: equal to 1e-9 relative."""
    return abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))


def _check_numbers(run, ep):
    """Why the numbers of a finished run's curve.csv and eval.csv disagree with its
    summary.json, or "" (chdqn computes final_score, best_avg, solved_at_episode from the same
    returns and final_eval is its last evaluation: src/dqn/run.cpp)."""
    s, c = run.summary, run.config
    returns = run.curve["return"]
    bad = np.flatnonzero(~np.isfinite(returns))
    if bad.size:
        return f"curve.csv line {int(bad[0]) + 2}: return is {returns[bad[0]]:g}"
    window = s.get("score_window") or c.get("score_window") or 100
    tail = float(np.mean(returns[-window:])) if returns.size else None
    if (tail is None) != (s["final_score"] is None) or (tail is not None
                                                        and not _close(tail, s["final_score"])):
        return (f"summary.json's final_score is {s['final_score']}, the mean of curve.csv's "
                f"last {window} returns {tail}")
    solve_window = s.get("solve_window") or (c.get("solve") or {}).get("window") or 100
    avgs = (np.convolve(returns, np.ones(solve_window), "valid") / solve_window
            if returns.size >= solve_window else np.array([]))
    best = float(avgs.max()) if avgs.size else None
    if (best is None) != (s["best_avg"] is None) or (best is not None
                                                     and not _close(best, s["best_avg"])):
        return (f"summary.json's best_avg is {s['best_avg']}, curve.csv's best {solve_window}-"
                f"episode mean {best}")
    th, at = s["solve_threshold"], s["solved_at_episode"]
    tol = 1e-9 * max(1.0, abs(th))
    reached = np.flatnonzero(avgs >= th - tol) + solve_window   # episodes, within rounding
    surely = np.flatnonzero(avgs >= th + tol) + solve_window
    if at is None:   # never: no window mean above the threshold
        ok = surely.size == 0
    else:            # at `at`, and at no episode before it beyond rounding
        ok = at in reached and (surely.size == 0 or surely[0] >= at)
    if not ok:
        mine = int(reached[0]) if reached.size else None
        return (f"summary.json's solved_at_episode is {at}, curve.csv's {solve_window}-episode "
                f"mean first reaches {th:g} at episode {mine}")
    threshold = (c.get("solve") or {}).get("threshold")
    if threshold is not None and float(threshold) != float(th):
        return f"summary.json's solve_threshold is {th:g}, config.yaml's solve.threshold {threshold:g}"
    budget = c.get("budget") or {}
    if run.status == formats.COMPLETED and budget.get("episodes"):
        if ep.size > budget["episodes"] or (not budget.get("steps") and ep.size != budget["episodes"]):
            return (f"completed with {ep.size} episodes, config.yaml's budget.episodes is "
                    f"{budget['episodes']}")
    return ""


def _check_evals(run):
    """Why a finished run's eval.csv cannot be trusted, or "": finite numbers, strictly
    increasing env steps, each mean within its row's min and max, the last mean summary.json's
    final_eval; rows for every completed run (chdqn's final evaluation: the greedy metrics,
    the primary one among them, need them)."""
    s, e = run.summary, run.evals
    if not e:
        if run.status == formats.COMPLETED:
            return ("completed, but eval.csv has no rows: the greedy metrics (the primary one "
                    "among them) cannot be computed")
        return ""
    for col in ("episode", "env_steps", "eval_mean"):
        if col not in e:
            return f"eval.csv has no {col} column"
        bad = np.flatnonzero(~np.isfinite(e[col]))
        if bad.size:
            return f"eval.csv line {int(bad[0]) + 2}: {col} is {e[col][bad[0]]:g}"
    steps = e["env_steps"]
    back = np.flatnonzero(np.diff(steps) <= 0)
    if back.size:
        i = int(back[0]) + 1
        return (f"eval.csv line {i + 2}: env step {steps[i]:g}, not after line {i + 1}'s "
                f"{steps[i - 1]:g}")
    if "env_steps" in s and steps[-1] > s["env_steps"]:
        return f"eval.csv's last row is at env step {steps[-1]:g}, after the run's {s['env_steps']}"
    if "eval_min" in e and "eval_max" in e:
        mean, lo, hi = e["eval_mean"], e["eval_min"], e["eval_max"]
        tol = 1e-9 * np.maximum(1.0, np.abs(mean))
        with np.errstate(invalid="ignore"):
            outside = np.flatnonzero(~((mean >= lo - tol) & (mean <= hi + tol)))
        if outside.size:
            i = int(outside[0])
            return (f"eval.csv line {i + 2}: eval_mean {mean[i]:g} outside its eval_min "
                    f"{lo[i]:g} and eval_max {hi[i]:g}")
    if s["final_eval"] is None:
        return f"summary.json's final_eval is null, eval.csv has {steps.size} rows"
    if not _close(float(e["eval_mean"][-1]), s["final_eval"]):
        return (f"summary.json's final_eval is {s['final_eval']}, eval.csv's last eval_mean "
                f"{e['eval_mean'][-1]:g}")
    return ""


def check_files(run, files=None, columns=None, rel=None):
    """Why the run cannot be used although it has files, or "" if it can: the one place that
    decides (the report lists every such run with this reason and leaves it out of every
    statistic, figure and table).

    Checked, for runs with a config.yaml and a summary.json (the others are not counted
    anyway): that the folder (its place `rel` under the sweep root: <env>/<model>/[<point>/]
    seed<k>), config.yaml and summary.json name the same run; that curve.csv has one row per
    episode, episodes 1..N in order, N = summary.json's `episodes`; that eval.csv is well
    formed and ends no later than the run. For completed and diverged runs also: every return
    and evaluation finite, and summary.json's final_score, best_avg, solved_at_episode and
    final_eval what the CSVs give (`_check_numbers`, `_check_evals`), a completed run within its
    budget. Fills run.curve and run.evals. `files`: the folder's `read_run_files` (read here if
    not given); `columns`: {file name: the columns the caller reads} (parse_csv; default every
    column). Unreadable (the caller marks the run "unreadable") if a file cannot be read as
    text, or config.yaml / summary.json not as chdqn writes them."""
    files = read_run_files(run.path) if files is None else files
    if not run.config:
        return ""
    wrong = _identity(run, rel)
    if wrong:   # neither file can be trusted to describe this folder's run
        run.config, run.summary = {}, {}
        return wrong
    if not run.summary:
        return ""
    episodes = run.summary["episodes"]
    columns = columns or {}
    try:   # a curve or evaluation that cannot be read: excluded (chdqn's status is known)
        text, evals = _text(files, "curve.csv"), _text(files, "eval.csv")
    except Unreadable as e:
        return str(e)
    if text is None:
        return "no curve.csv"
    run.curve, problem = parse_csv(text, "curve.csv", columns.get("curve.csv"))
    if problem:
        return problem
    ep = run.curve.get("episode")
    if ep is None or "return" not in run.curve:
        return "curve.csv has no episode or return column"
    if not np.array_equal(ep, np.arange(1, ep.size + 1)):
        bad = int(np.flatnonzero(ep != np.arange(1, ep.size + 1))[0])
        return f"curve.csv episodes are not 1..{ep.size} (line {bad + 2} says {ep[bad]:g})"
    if ep.size != episodes:
        return (f"curve.csv has {ep.size} rows (last episode {int(ep[-1])}), summary.json says "
                f"episodes = {episodes}")
    text = evals or ""
    if text.count("\n") <= 1 and text.endswith("\n") or text == "":   # no evaluation rows
        if run.summary["final_eval"] is not None:
            return "summary.json has a final evaluation, eval.csv has no rows"
    else:
        run.evals, problem = parse_csv(text, "eval.csv", columns.get("eval.csv"))
        if problem:
            return problem
        last = run.evals.get("episode", np.array([math.nan]))[-1]
        if not last <= episodes:
            return f"eval.csv's last row is episode {last:g}, after the run's {episodes}"
    if run.status not in DONE:
        return ""
    return _check_numbers(run, ep) or _check_evals(run)


def load_run(path, env=None, model=None, seed=None, files=None, columns=None, rel=None):
    """The Run of one folder; `files`: its `read_run_files`, if already read; `columns`: as
    check_files; `rel`: the folder's place under the sweep root (check_files checks it against
    config.yaml; None: not checked). A run whose config.yaml or summary.json cannot be read is
    "unreadable", its place (if it has one) naming it and `excluded` saying why."""
    run = Run(path=path, env=env or "", model=model or "", seed=-1 if seed is None else seed,
              status=MISSING)
    place = place_of(rel) if rel is not None else None
    if place is not None:
        run.env, run.model, run.seed = place[0], place[1], place[3]
    files = read_run_files(path) if files is None else files
    try:
        text = _text(files, "config.yaml")
        if text is None and any(files[n] is not None for n in RUN_FILES):
            raise Unreadable("no config.yaml")
        if text is not None:
            try:
                config = read_config(text)
            except yaml.YAMLError as e:
                raise Unreadable(f"config.yaml is not YAML ({_one_line(e)})") from None
            _check_config(config)
            run.config = config
            run.env, run.model, run.seed = (env_label(config["env"]),
                                            config["network"]["model"], config["seed"])
            run.status = formats.PARTIAL
        text = _text(files, "summary.json")
        if text is not None:
            try:
                summary = json.loads(text)
            except ValueError as e:
                raise Unreadable(f"summary.json is not JSON ({e})") from None
            _check_summary(summary)
            run.summary = summary
            run.status = summary["status"]
        run.excluded = _one_line(check_files(run, files, columns, rel))
    except Unreadable as e:
        run.status, run.excluded = UNREADABLE, _one_line(e)
        run.config, run.summary, run.curve, run.evals = {}, {}, {}, {}
    if place is not None:   # agrees with config.yaml, or the run is excluded for it
        run.env, run.model, run.seed = place[0], place[1], place[3]
    return run


def _one_line(e):
    return " ".join(str(e).split())


# Statuses of a run that has not finished for good: rerunning the sweep continues or redoes it
# (chdqn's "failed" runs resume from their last checkpoint). select_tuned.py refuses to choose,
# and the report marks no choice, while any run of a tuning cell has one of them.
UNFINISHED = (MISSING,) + tuple(s for s in formats.RUN_STATUSES
                              if s not in DONE and s != formats.PENDING)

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


class InputError(ValueError):
    """An input of a whole report (not of one run) that cannot be read: the message names the
    file (and line); the report stops with exit 2."""


class PlanError(InputError):
    """A plan.tsv that cannot be read (the message names the file and line)."""


def read_input_yaml(path):
    """A YAML file that a report reads as a whole (a claims file, the paper's numbers, the
    claims index): its mapping, or InputError naming the file."""
    try:
        with open(path, "rb") as f:
            data = f.read()
        data = read_yaml(data.decode("utf-8"))
    except OSError as e:
        raise InputError(f"{path}: cannot be read ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise InputError(f"{path}: not UTF-8 text (byte 0x{data[e.start]:02x} at offset "
                         f"{e.start})") from None
    except yaml.YAMLError as e:
        raise InputError(f"{path}: not YAML ({_one_line(e)})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: {_type_name(data)}, not a mapping")
    return data


def plan_jobs(root):
    """root/plan.tsv's job lines as dicts by column name (chdqn sweep plan names them), with
    "run_dirs" as a list of run folders under `root` (the plan names them under the root it was
    planned at). [] when there is no plan.tsv; PlanError on a line with the wrong column count."""
    plan = os.path.join(root, "plan.tsv")
    if not os.path.exists(plan):
        return []
    try:
        with open(plan, "rb") as f:
            data = f.read()
        lines = data.decode("utf-8").splitlines()
    except OSError as e:
        raise PlanError(f"{plan}: cannot be read ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise PlanError(f"{plan}: not UTF-8 text (byte 0x{data[e.start]:02x} at offset "
                        f"{e.start})") from None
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
    if "run_dirs" not in header:
        raise PlanError(f"{plan}: line {rows[0][0]}: no run_dirs column (the header is "
                        f"{' '.join(header)!r})")
    for n, r in rows[1:]:
        if len(r) != len(header):
            raise PlanError(f"{plan}: line {n}: {len(r)} columns, the header has {len(header)}")
        d = dict(zip(header, r))
        d["_where"] = f"{plan}: line {n}"
        d["run_dirs"] = [os.path.join(root, os.path.relpath(p, plan_root) if plan_root else p)
                         for p in split_run_dirs(d["run_dirs"])]
        out.append(d)
    return out


def _expected_runs(root):
    """Run folders the sweep planned (root/plan.tsv), as (path under `root`, env, model, seed).
    PlanError on a job line without env, model or seeds, or with a seed that is not a number."""
    out = []
    for d in plan_jobs(root):
        for key in ("env", "model", "seeds"):
            if key not in d:
                raise PlanError(f"{d['_where']}: no {key} column")
        seeds = d["seeds"].split(",")
        if not all(s.isdigit() for s in seeds) or len(seeds) != len(d["run_dirs"]):
            raise PlanError(f"{d['_where']}: seeds {d['seeds']!r} are not one seed (a number) "
                            f"per run folder ({len(d['run_dirs'])})")
        out += [(run_dir, d["env"], d["model"], int(seed))
                for seed, run_dir in zip(seeds, d["run_dirs"])]
    return out


def run_folders(root):
    """[(run folder, its file names)] under `root`: folders with a curve.csv or summary.json
    (a config.yaml alone is a run that has not started; without a config.yaml a folder with
    either is "unreadable", load_run), in walk order (sorted), outside report/, logs/ and slurm/
    folders."""
    out = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d not in ("report", "logs", "slurm"))
        if "curve.csv" in filenames or "summary.json" in filenames:
            out.append((dirpath, set(filenames)))
    return out


def missing_runs(root, found):
    """Runs that root/plan.tsv plans and that are not among the folders `found` (paths)."""
    seen = {os.path.abspath(p) for p in found}
    runs = []
    for run_dir, env, model, seed in _expected_runs(root):
        if os.path.abspath(run_dir) not in seen:
            runs.append(Run(path=run_dir, env=env, model=model, seed=seed, status=MISSING))
            seen.add(os.path.abspath(run_dir))
    return runs


def load_sweep(root):
    """Every run under `root` (folders with a config.yaml) plus planned runs that do not exist."""
    runs, seen = [], set()
    for dirpath, names in run_folders(root):
        runs.append(load_run(dirpath, files=read_run_files(dirpath, names),
                             rel=os.path.relpath(dirpath, root)))
        seen.add(os.path.abspath(dirpath))
    for run_dir, env, model, seed in _expected_runs(root):
        if os.path.abspath(run_dir) not in seen:
            runs.append(Run(path=run_dir, env=env, model=model, seed=seed, status=MISSING))
            seen.add(os.path.abspath(run_dir))
    runs.sort(key=lambda r: (r.env, r.model, r.seed))
    return runs


def group(runs):
    """{env: {model: [runs]}} preserving first-seen model order."""
    out = {}
    for r in runs:
        out.setdefault(r.env, {}).setdefault(r.model, []).append(r)
    return out


def emit_text(text, out=None):
    """Prints a generated text and, with `out`, writes it there whole or not at all (a
    temporary file beside it, then a rename): the committed tables the scripts regenerate."""
    sys.stdout.write(text)
    if out:
        tmp = out + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, out)
