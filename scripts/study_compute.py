#!/usr/bin/python3
"""A study's measured compute: wall time, core time, agent-steps, and the Python-equivalent time.

    /usr/bin/python3 scripts/study_compute.py results/v2_tune results/v2 results/v2_shaping
                                              [--python-sps 1980] [--out FILE.md]

For each sweep folder (one with a plan.tsv):
  * wall time: the sum of its runner sessions' wall times (<sweep>/sessions.tsv, one line per
    `experiments/run_sweep.sh` session; experiments/run_sweep.sh writes it). Sweeps run as one
    queue (`run_sweep.sh A.yaml B.yaml`) share their sessions (the `queue` column names the
    sweeps of each): they are one row, "A + B", whose wall time counts each session once;
  * core time: every job is one `chdqn train` process on one core, so its core time is its
    population's training wall time (`wall_s` of its runs' summary.json, accumulated across
    resumes); summed over jobs. Work redone after an interruption (the steps since the last
    checkpoint) and process start-up are not in it;
  * packing: core time / (slots x wall time) - 1.0 means every slot was busy all the time;
  * agent-steps: the runs' env_steps summed (one gradient step per env step after
    learning_starts in every config of the study);
  * with --python-sps S: the time the Python+PyTorch reference would take for the same
    agent-steps at S steps/s per process, two processes on two cores (agent-steps / (2 S)), and
    the whole-study ratio against the measured wall time.

Exit 2 if a folder has no plan.tsv or no sessions.tsv, a job that the plan lists as done has
a run without a readable summary.json, or a session ran a queue with a sweep not given (its wall
time cannot be split between them).
"""

import argparse
import csv
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402

SESSION_COLUMNS = ("started_utc", "ended_utc", "wall_s", "slots", "completed", "failed",
                   "interrupted", "not_started", "chdqn", "cpu", "queue")
# sessions.tsv from before the queue column: each session ran its sweep alone.
LEGACY_SESSION_COLUMNS = SESSION_COLUMNS[:-1]


class InputError(Exception):
    pass


def _plan_jobs(root):
    """[(job, status, [run folder])] from root/plan.tsv."""
    path = os.path.join(root, "plan.tsv")
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file (not a sweep folder)")
    try:
        return [(d["job"], d["status"], d["run_dirs"]) for d in cr.plan_jobs(root)]
    except cr.PlanError as e:
        raise InputError(str(e)) from None


def read_sessions(root):
    """[session dict] from root/sessions.tsv (wall_s, slots, completed ... as ints)."""
    path = os.path.join(root, "sessions.tsv")
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file (experiments/run_sweep.sh writes one line per "
                         "session)")
    with open(path, encoding="utf-8", newline="") as f:
        rows = list(csv.reader(f, delimiter="\t"))
    columns = tuple(rows[0]) if rows else ()
    if columns not in (SESSION_COLUMNS, LEGACY_SESSION_COLUMNS):
        raise InputError(f"{path}: line 1: header is not {chr(9).join(SESSION_COLUMNS)}")
    name = os.path.basename(os.path.normpath(root))   # what a legacy session's queue was
    out = []
    for n, r in enumerate(rows[1:], start=2):
        if len(r) != len(columns):
            raise InputError(f"{path}: line {n}: {len(r)} columns, expected {len(columns)}")
        d = dict(zip(columns, r))
        d.setdefault("queue", name)
        d["queue"] = tuple(q for q in d["queue"].split(",") if q)
        for k in ("wall_s", "slots", "completed", "failed", "interrupted", "not_started"):
            try:
                d[k] = int(d[k])
            except ValueError:
                raise InputError(f"{path}: line {n}: {k} '{d[k]}' is not an integer") from None
        out.append(d)
    return out


def sweep_compute(root):
    """The compute of one sweep folder, as a dict (see the module docstring)."""
    jobs = _plan_jobs(root)
    sessions = read_sessions(root)
    core_s = agent_steps = 0.0
    runs = done_jobs = 0
    for job, status, dirs in jobs:
        walls = []
        for d in dirs:
            path = os.path.join(d, "summary.json")
            try:
                with open(path, encoding="utf-8") as f:
                    s = json.load(f)
            except FileNotFoundError:
                if status == "done":
                    raise InputError(f"{path}: missing, but plan.tsv lists job {job} as done") from None
                continue
            except json.JSONDecodeError as e:
                raise InputError(f"{path}: not JSON ({e})") from None
            walls.append(float(s["wall_s"]))
            agent_steps += int(s["env_steps"])
            runs += 1
        if walls:
            core_s += max(walls)   # one population = one process: its members share wall_s
        done_jobs += status == "done"
    counts = {"jobs": len(jobs), "jobs_done": done_jobs, "runs": runs, "core_s": core_s,
              "agent_steps": agent_steps}
    return _row(os.path.basename(os.path.normpath(root)), counts, sessions)


def cell_rates(root):
    """{(env, model): {"core_s", "agent_steps", "jobs"}} of a sweep folder's finished jobs: the
    core time (each job's population wall time, as `sweep_compute`) and agent-steps per
    (env, model) cell, a tuning sweep's grid points summed into their cell. core_s /
    agent_steps is the cell's measured cost per agent-step (scripts/plan_compute.py)."""
    out = {}
    for d in cr.plan_jobs(root):
        walls, steps = [], 0
        for run in d["run_dirs"]:
            path = os.path.join(run, "summary.json")
            try:
                with open(path, encoding="utf-8") as f:
                    s = json.load(f)
            except FileNotFoundError:
                continue
            except json.JSONDecodeError as e:
                raise InputError(f"{path}: not JSON ({e})") from None
            walls.append(float(s["wall_s"]))
            steps += int(s["env_steps"])
        if not walls:
            continue
        cell = out.setdefault((d["env"], d["model"]), {"core_s": 0.0, "agent_steps": 0, "jobs": 0})
        cell["core_s"] += max(walls)
        cell["agent_steps"] += steps
        cell["jobs"] += 1
    return out


COUNTS = ("jobs", "jobs_done", "runs", "core_s", "agent_steps")   # summed over a queue's sweeps


def _row(name, counts, sessions):
    """A table row: the COUNTS of its jobs and runs, and what its runner sessions give."""
    wall_s = sum(x["wall_s"] for x in sessions)
    slots = max((x["slots"] for x in sessions), default=0)
    return {
        "sweep": name, **counts,
        "sessions": len(sessions), "wall_s": wall_s, "slots": slots,
        "packing": counts["core_s"] / (slots * wall_s) if slots and wall_s else float("nan"),
        "session_list": sessions,
        "binaries": sorted({x["chdqn"] for x in sessions}),
        "cpus": sorted({x["cpu"] for x in sessions}),
    }


def session_key(x):
    """One runner session, as every sweep of its queue records it."""
    return (x["started_utc"], x["ended_utc"], x["queue"])


def group_queues(rows):
    """Merge the rows of sweeps that ran as one queue (a session of two or more sweeps, the same
    in each one's sessions.tsv) into one row "A + B" whose wall time counts each session once.
    Raises InputError for a queue session not found in every one of its sweeps given."""
    shared = [{session_key(x) for x in r["session_list"] if len(x["queue"]) > 1} for r in rows]
    for r, keys in zip(rows, shared):
        for key in keys:
            found = {o["sweep"] for o, k in zip(rows, shared) if key in k}
            missing = [q for q in key[2] if q not in found]
            if missing:
                raise InputError(f"{r['sweep']}: the session started {key[0]} ran the queue "
                                 f"{','.join(key[2])}: give its other sweep folders too "
                                 f"(missing: {', '.join(missing)})")
    groups = []   # [[row index]]: sweeps joined by a shared queue session, in the order given
    for i in range(len(rows)):
        joined = [g for g in groups if any(shared[j] & shared[i] for j in g)]
        groups = [g for g in groups if g not in joined] + [sorted([i] + [j for g in joined for j in g])]
    out = []
    for g in sorted(groups):
        if len(g) == 1:
            out.append(rows[g[0]])
            continue
        sessions = {session_key(x): x for j in g for x in rows[j]["session_list"]}
        counts = {k: sum(rows[j][k] for j in g) for k in COUNTS}
        out.append(_row(" + ".join(rows[j]["sweep"] for j in g), counts, list(sessions.values())))
    return out


def _hours(s):
    return f"{s / 3600:.2f} h"


def table(rows, python_sps=None):
    head = ["sweep", "jobs done", "runs", "sessions", "wall time", "core time", "packing",
            "agent-steps"]
    if python_sps:
        head += [f"Python wall (2 x {python_sps:g} SPS)", "ratio"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    total = {"jobs": 0, "jobs_done": 0, "runs": 0, "sessions": 0, "wall_s": 0, "core_s": 0.0,
             "agent_steps": 0.0}
    for r in rows:
        for k in total:
            total[k] += r[k]
    slots = max(r["slots"] for r in rows)
    total["packing"] = total["core_s"] / (slots * total["wall_s"]) if total["wall_s"] else float("nan")
    for name, r in [(r["sweep"], r) for r in rows] + ([("**study**", total)] if len(rows) > 1 else []):
        cells = [name, f"{r['jobs_done']}/{r['jobs']}", str(r["runs"]), str(r["sessions"]),
                 _hours(r["wall_s"]), _hours(r["core_s"]), f"{r['packing']:.2f}",
                 f"{r['agent_steps'] / 1e9:.3f} x 10^9"]
        if python_sps:
            py = r["agent_steps"] / (2 * python_sps)
            cells += [_hours(py), f"{py / r['wall_s']:.1f}x" if r["wall_s"] else "-"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sweeps", nargs="+", help="sweep folders (each with plan.tsv, sessions.tsv)")
    ap.add_argument("--python-sps", type=float, default=None,
                    help="the Python reference's measured env steps/s per process")
    ap.add_argument("--out", help="also write the table (markdown) to this file")
    a = ap.parse_args(argv)
    if a.python_sps is not None and not a.python_sps > 0:
        print(f"study_compute.py: --python-sps must be positive (got {a.python_sps:g})",
              file=sys.stderr)
        return 2
    try:
        rows = group_queues([sweep_compute(root) for root in a.sweeps])
    except InputError as e:
        print(f"study_compute.py: {e}", file=sys.stderr)
        return 2
    text = table(rows, a.python_sps)
    binaries = sorted({b for r in rows for b in r["binaries"]})
    cpus = sorted({c for r in rows for c in r["cpus"]})
    text += f"\nchdqn: {'; '.join(binaries)}. CPU: {'; '.join(cpus)}.\n"
    cr.emit_text(text, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
