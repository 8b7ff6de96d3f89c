"""A sweep as the report sees it: one record per run and one curve band per cell, read once.

The report needs, per run, its status, two summary fields and its metrics (scripts/metrics.py),
and per (env, model) cell the data of its learning-curve figure (mean over runs of the trailing
moving average, and its 95% bootstrap band). `load(root, window)` reads every run folder once
(the bytes of config.yaml, summary.json, curve.csv and eval.csv are hashed and parsed in the same
pass), computes those, and keeps them in a `.cell_cache.json` in each directory that holds run
folders (a cell: <sweep>/<env>/<model>[/<grid point>]/). On the next report a directory whose
run files are byte for byte those its cache was made from (a SHA-256 of every one of those
files and of the code that reads them) is not parsed again: adding, removing or changing any
run, or changing this code, chdqn_results.py, metrics.py or stats.py, re-reads that directory
only. Checked in two steps: if no run file of the directory was touched since the cache was
written (the same names, sizes, modification and change times in ns, inodes: `_stat_key`; any
write changes a file's ctime, which no tool can set back) nothing is read at all; otherwise
the files are read and their bytes hashed, so a copied sweep keeps its caches (and a file
rewritten with the same bytes costs one read). Directories are read in parallel (`jobs`
processes).

scripts/aggregate.py writes the same records and bands as one CSV pair per cell, which
`report.py --from-aggregates` reads instead of the run folders.
"""

import hashlib
import json
import math
import os
import sys
from dataclasses import dataclass, field
from multiprocessing import get_context

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chdqn_results as cr  # noqa: E402
import formats  # noqa: E402
import metrics as mt  # noqa: E402
import stats  # noqa: E402

CACHE = ".cell_cache.json"
FORMAT = 2   # 2: cell labels with grid points, fixed-step evaluations
PARALLEL_MIN_RUNS = 500   # below this, worker processes cost more than they save (jobs=None)
SUMMARY_KEYS = ("wall_s", "parameters")   # the summary.json fields the report reads
COLUMNS = {"curve.csv": ("episode", "return")}   # the curve columns metrics.py and the checks read


def _code_version():
    h = hashlib.sha256()
    here = os.path.dirname(os.path.abspath(__file__))
    for name in ("cells.py", "chdqn_results.py", "metrics.py", "stats.py"):
        with open(os.path.join(here, name), "rb") as f:
            h.update(f.read())
    return h.hexdigest()[:16]


CODE_VERSION = _code_version()


@dataclass
class Record:
    """One run as the report uses it: no curves, the metrics already computed."""
    path: str               # the run folder (the sweep root joined with `rel`)
    rel: str                # relative to the sweep root
    env: str
    model: str              # the cell label: the model, or "model@point" in a tuning sweep
    seed: int
    status: str             # summary.json's status; "missing" / "partial" when there is none
    excluded: str = ""      # why a finished run's files cannot be trusted (chdqn_results)
    config: dict = field(default_factory=dict)    # shared by the runs of a cell: read-only
    summary: dict = field(default_factory=dict)   # SUMMARY_KEYS only
    values: dict = field(default_factory=dict)    # metric -> value (NaN unless usable)
    solved: dict = field(default_factory=dict)    # episode metric -> reached at all
    evals: list = field(default_factory=list)     # [[env step, eval_mean]] of fixed-step points

    @property
    def usable(self):
        return self.status == formats.COMPLETED and not self.excluded


@dataclass
class Sweep:
    """Every run of a sweep (planned-but-missing ones included, sorted by env, model, seed) and
    each cell's curve band for `window` ({(env, model): band or None})."""
    root: str
    window: int
    records: list
    bands: dict
    source: str = "run folders"
    read: int = 0           # directories parsed in this call (the others came from caches)
    cached: int = 0

    def groups(self):
        """{env: {cell label: [records]}}, cells in first-seen order (as chdqn_results.group);
        a label is the model, or "model@point" for each grid point of a tuning sweep. A run that
        names no cell (unreadable, in a folder whose place says none) is in none: the report
        lists it with the others it leaves out."""
        out = {}
        for r in self.records:
            if r.env and r.model:
                out.setdefault(r.env, {}).setdefault(r.model, []).append(r)
        return out


# ------------------------------------------------------------------------------- per run
def label_of(run, root):
    """The cell label of a run: its model, with its grid point in a tuning sweep ("" for a run
    that names no model)."""
    if not run.model:
        return ""
    return cr.cell_label(run.model, cr.grid_point(os.path.relpath(run.path, root)))


def fixed_step_evals(run):
    """[[env step, eval_mean]] of a usable run evaluated at fixed env steps
    (evaluation.every_steps > 0: the same points in every run of a cell), else []."""
    every = (run.config.get("evaluation") or {}).get("every_steps") or 0
    if not run.usable or not every or "env_steps" not in run.evals:
        return []
    return [[int(s), float(v)] for s, v in zip(run.evals["env_steps"], run.evals["eval_mean"])]


def record_of(run, root):
    """The Record of a loaded chdqn_results.Run."""
    values, solved = {}, {}
    for name, metric in mt.METRICS.items():
        values[name] = float(metric.value(run)) if run.usable else math.nan
        if metric.solved is not None:
            solved[name] = bool(metric.solved(run)) if run.usable else False
    return Record(path=run.path, rel=os.path.relpath(run.path, root), env=run.env,
                  model=label_of(run, root), seed=run.seed, status=run.status,
                  excluded=run.excluded, config=run.config,
                  summary={k: run.summary[k] for k in SUMMARY_KEYS if k in run.summary},
                  values=values, solved=solved, evals=fixed_step_evals(run))


def band(returns, window):
    """The learning-curve figure of one cell: over the runs with at least one episode, cut to
    the shortest, the mean of their trailing `window`-episode moving averages and its 95%
    bootstrap band (stats.curve_band). None if no run has an episode."""
    returns = [r for r in returns if len(r) > 0]
    if not returns:
        return None
    n = min(len(r) for r in returns)
    curves = np.stack([stats.moving_average(r[:n], window) for r in returns])
    mean, lo, hi = stats.curve_band(curves)
    return {"runs": len(returns), "mean": mean.tolist(), "lo": lo.tolist(), "hi": hi.tolist()}


def _digest(files):
    h = hashlib.sha256()
    for name in cr.RUN_FILES:
        data = files[name]
        if isinstance(data, cr.ReadFailure):   # never cached as readable
            data = f"cannot be read: {data.text}".encode()
            name = name + "!"
        h.update(b"%s %d\n" % (name.encode(), -1 if data is None else len(data)))
        if data is not None:
            h.update(data)
    return h.hexdigest()


def _sort_key(r):
    return (r.env, r.model, r.seed)


# ----------------------------------------------------------------------------- per folder
def _read_cache(path, key, field="key"):
    """(header, payload text) of a cache file whose header's `field` is `key`, or None. The
    file is a JSON header line ({format, code, key, stat, windows}) and a JSON payload line
    ({configs, runs, bands}); the payload is parsed by the caller only (a worker passes the
    text on)."""
    try:
        with open(path, encoding="utf-8") as f:
            header = json.loads(f.readline())
            if (not isinstance(header, dict) or header.get(field) != key
                    or not isinstance(header.get("windows"), list)):
                return None
            return header, f.read()
    except (OSError, ValueError):
        return None


def _stat_key(d, names):
    """A SHA-256 of the directory's run files as the file system describes them: name, size,
    modification and change times (ns) and inode of each of RUN_FILES in each run folder. Any
    write to a file changes its ctime (which no tool can set back), a copy has new inodes and
    times: equal keys mean the files the content key was computed from are untouched."""
    h = hashlib.sha256(b"%d %s\n" % (FORMAT, CODE_VERSION.encode()))
    for n, listing in names:
        for f in cr.RUN_FILES:
            if f not in listing:
                h.update(b"%s/%s -\n" % (n.encode(), f.encode()))
                continue
            try:
                st = os.stat(os.path.join(d, n, f))
            except OSError:
                h.update(b"%s/%s ?\n" % (n.encode(), f.encode()))
                continue
            h.update(b"%s/%s %d %d %d %d\n" % (n.encode(), f.encode(), st.st_size, st.st_mtime_ns,
                                               st.st_ctime_ns, st.st_ino))
    return h.hexdigest()


def _read_dir(task):
    """Reads the run folders `names` of directory `d` from its cache or from the files; returns
    {dir, parsed, cache_error, payload}, the payload as JSON text (cheap to pass between
    processes)."""
    d, names, root, windows, use_cache = task
    cache_path = os.path.join(d, CACHE)
    stat_key = _stat_key(d, names) if use_cache else None
    if use_cache:   # untouched since the cache was written: no file needs reading
        cached = _read_cache(cache_path, stat_key, "stat")
        if cached is not None and all(w in cached[0]["windows"] for w in windows):
            return {"dir": d, "parsed": False, "cache_error": "", "payload": cached[1]}
    files = {n: cr.read_run_files(os.path.join(d, n), listing) for n, listing in names}
    h = hashlib.sha256(b"%d %s\n" % (FORMAT, CODE_VERSION.encode()))
    for n, _ in names:
        h.update(f"{n} {_digest(files[n])}\n".encode())
    key = h.hexdigest()
    cached = _read_cache(cache_path, key) if use_cache else None
    out = {"dir": d, "parsed": False, "cache_error": ""}
    if cached is not None and all(w in cached[0]["windows"] for w in windows):
        out["payload"] = cached[1]   # the same bytes (a copy, a touch): record the new stat key
        _write_cache(cache_path, dict(cached[0], stat=stat_key), cached[1], out)
        return out
    # Parse: every run (no cache), or only the usable runs' curves (a cache without this window).
    out["parsed"] = True
    payload = json.loads(cached[1]) if cached is not None else None
    runs = [cr.load_run(os.path.join(d, n), files=files[n], columns=COLUMNS,
                        rel=os.path.relpath(os.path.join(d, n), root)) for n, _ in names]
    returns = {}
    for r in sorted(runs, key=_sort_key):
        if r.usable:
            returns.setdefault(f"{r.env}/{label_of(r, root)}", []).append(r.returns)
    bands = payload["bands"] if payload is not None else {}
    for w in windows:
        if str(w) not in bands:
            bands[str(w)] = {cell: band(ret, w) for cell, ret in returns.items()}
    if payload is not None:
        configs, recs = payload["configs"], payload["runs"]
    else:
        configs, recs = [], []
        for (n, _), run in zip(names, runs):
            rec = record_of(run, root)
            config = None
            if rec.config:
                plain = {k: v for k, v in rec.config.items() if k != "seed"}
                if plain not in configs:
                    configs.append(plain)
                config = configs.index(plain)
            recs.append({"name": n, "env": rec.env, "model": rec.model, "seed": rec.seed,
                         "status": rec.status, "excluded": rec.excluded, "config": config,
                         "summary": rec.summary, "values": rec.values, "solved": rec.solved,
                         "evals": rec.evals})
    out["payload"] = json.dumps({"configs": configs, "runs": recs, "bands": bands})
    if use_cache:
        header = {"format": FORMAT, "code": CODE_VERSION, "key": key, "stat": stat_key,
                  "windows": sorted(int(w) for w in bands)}
        _write_cache(cache_path, header, out["payload"], out)
    return out


def _write_cache(cache_path, header, payload, out):
    """Writes a cache file atomically; a failure is recorded in out["cache_error"]."""
    tmp = f"{cache_path}.{os.getpid()}.tmp"
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(json.dumps(header) + "\n" + payload)
        os.replace(tmp, cache_path)
    except OSError as e:
        out["cache_error"] = f"{cache_path}: {e.strerror or e}"
        try:
            os.remove(tmp)
        except OSError:
            pass


def _payload(text):
    """A directory's payload ({configs, runs, bands}) from its JSON text; None if damaged."""
    try:
        payload = json.loads(text)
    except ValueError:
        return None
    ok = isinstance(payload, dict) and all(isinstance(payload.get(k), t) for k, t in
                                           (("configs", list), ("runs", list), ("bands", dict)))
    return payload if ok else None


def _records(result, root):
    d = result["dir"]
    rel_dir = os.path.relpath(d, root)
    configs = result["configs"]
    out = []
    for r in result["runs"]:
        path = os.path.join(d, r["name"])
        config = {} if r["config"] is None else dict(configs[r["config"]], seed=r["seed"])
        out.append(Record(path=path, rel=os.path.normpath(os.path.join(rel_dir, r["name"])),
                          env=r["env"], model=r["model"], seed=r["seed"], status=r["status"],
                          excluded=r["excluded"], config=config, summary=r["summary"],
                          values=r["values"], solved=r["solved"], evals=r["evals"]))
    return out


def default_jobs(runs):
    """Processes for `runs` runs when the caller does not say: the cores (at most 8) from
    PARALLEL_MIN_RUNS runs on, else 1 (forking and copy-on-write page faults cost more than a
    small sweep's whole report)."""
    return max(1, min(os.cpu_count() or 1, 8)) if runs >= PARALLEL_MIN_RUNS else 1


def load(root, window=20, jobs=1, cache=True, warn=print):
    """The Sweep under `root`: every run folder (read or from its directory's cache) and every
    run root/plan.tsv plans that has no folder ("missing"). `jobs` processes read directories
    in parallel (None: `default_jobs`); cache=False neither reads nor writes caches. Cache files
    that cannot be written are reported once through `warn` and otherwise ignored."""
    by_dir = {}
    for path, names in cr.run_folders(root):
        d, n = os.path.split(path)
        by_dir.setdefault(d, []).append((n, frozenset(names)))
    tasks = [(d, names, root, (window,), cache) for d, names in by_dir.items()]
    if jobs is None:
        jobs = default_jobs(sum(len(names) for names in by_dir.values()))
    order = sorted(range(len(tasks)), key=lambda i: -len(tasks[i][1]))   # big first
    if jobs > 1 and len(tasks) > 1:
        with get_context("fork").Pool(min(jobs, len(tasks))) as pool:
            done = dict(zip(order, pool.map(_read_dir, [tasks[i] for i in order], chunksize=1)))
    else:
        done = {i: _read_dir(tasks[i]) for i in order}
    results = [done[i] for i in range(len(tasks))]
    for i, r in enumerate(results):
        payload = _payload(r.pop("payload"))
        if payload is None:   # a damaged cache file: read the directory again, rewrite it
            try:
                os.remove(os.path.join(r["dir"], CACHE))
            except OSError:
                pass
            r = results[i] = _read_dir(tasks[i])
            payload = _payload(r.pop("payload"))
        r.update(payload)
    errors = [r["cache_error"] for r in results if r["cache_error"]]
    if errors:
        warn(f"cells: cannot write {len(errors)} cache file(s), e.g. {errors[0]}")
    records = [rec for res in results for rec in _records(res, root)]
    found = [r.path for r in records]
    for run in cr.missing_runs(root, found):
        records.append(Record(path=run.path, rel=os.path.relpath(run.path, root), env=run.env,
                              model=label_of(run, root), seed=run.seed, status=cr.MISSING,
                              values={m: math.nan for m in mt.METRICS},
                              solved={m: False for m, x in mt.METRICS.items() if x.solved}))
    records.sort(key=_sort_key)
    bands = _cell_bands(records, results, window)
    return Sweep(root=root, window=window, records=records, bands=bands,
                 read=sum(r["parsed"] for r in results),
                 cached=sum(not r["parsed"] for r in results))


def _cell_bands(records, results, window):
    """{(env, cell label): band}: from the directory that holds all of a cell's usable runs, or,
    for a cell spread over several directories, recomputed from the curves of all of them
    (the grid points of a tuning sweep are cells of their own: one directory each)."""
    where = {}
    for r in records:
        if r.usable:
            where.setdefault((r.env, r.model), set()).add(os.path.dirname(r.path))
    by_dir = {res["dir"]: res["bands"][str(window)] for res in results}
    out = {}
    for r in records:
        cell = (r.env, r.model)
        if cell in out:
            continue
        dirs = where.get(cell, set())
        if not dirs:
            out[cell] = None
        elif len(dirs) == 1:
            out[cell] = by_dir[next(iter(dirs))].get(f"{r.env}/{r.model}")
        else:
            runs = [cr.load_run(x.path, rel=x.rel) for x in records
                    if (x.env, x.model) == cell and x.usable]
            out[cell] = band([run.returns for run in runs], window)
    return out
