#!/usr/bin/python3
"""The compact report input: one pair of CSV files per (env, model) cell instead of 4-6 files per run.

    /usr/bin/python3 scripts/aggregate.py results/<sweep> [--out DIR] [--window 20] [--jobs N]
    /usr/bin/python3 scripts/report.py results/<sweep> --from-aggregates

Writes <sweep>/aggregate/ (or --out):
  <env>/<cell>.csv         one row per run (planned-but-missing runs included): its folder,
                           seed, status, why it is excluded (if it is), wall_s and parameters
                           from summary.json, every metric of scripts/metrics.py and, for the
                           episode counts, whether the run got there at all, and its fixed-step
                           greedy evaluations ("step:mean;..."); `# config <i>:` lines give the
                           cell's resolved configs (without the seed) as JSON. A cell is a model,
                           or model@point for each grid point of a tuning sweep
  <env>/<cell>.curve.csv   what the learning-curve figure draws: per episode, the mean over
                           runs of the trailing moving average (--window episodes) and its 95%
                           bootstrap band (lo, hi), with the number of runs behind it

Every number is written in its shortest round-trip form, so `report.py --from-aggregates` gives
the same tables, verdicts, stats.json and figures, byte for byte, as the report from the run
folders (scripts/tests/test_scale.py), from 2 files per cell: 24 files for the 12,000 runs of
the paper grid at 1,000 seeds, against ~72,000 (docs/slurm.md, "Storage"). The run folders are
read as report.py reads them (scripts/cells.py, its caches included).
"""

import argparse
import csv
import io
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cells  # noqa: E402
import chdqn_results as cr  # noqa: E402
import metrics as mt  # noqa: E402

FORMAT = 2   # 2: cell labels with grid points (model@point), fixed-step evaluations
DIR = "aggregate"


def _num(v):
    """A float in its shortest round-trip form (nan, inf, -inf as such); None as empty."""
    if v is None:
        return ""
    return repr(float(v)) if isinstance(v, float) else str(v)


def _float(s):
    return None if s == "" else float(s)


def columns():
    episode = [m for m, x in mt.METRICS.items() if x.solved is not None]
    return (["run", "env", "model", "seed", "status", "excluded", "config", "wall_s",
             "parameters"] + list(mt.METRICS) + [f"solved_{m}" for m in episode] + ["evals"])


def _evals_text(evals):
    """[[env step, eval_mean]] -> "step:mean;step:mean" (shortest round-trip numbers)."""
    return ";".join(f"{int(s)}:{_num(float(v))}" for s, v in evals)


def _evals_of(text):
    return [[int(s), float(v)] for s, _, v in (p.partition(":") for p in text.split(";"))] if text else []


def _cell_paths(out, env, model):
    stem = os.path.join(out, env, model)
    return stem + ".csv", stem + ".curve.csv"


def write(sweep, out):
    """Writes the aggregates of a cells.Sweep to the folder `out`; returns the files written."""
    written = []
    for env, models in sweep.groups().items():
        for model, records in models.items():
            runs_path, curve_path = _cell_paths(out, env, model)
            os.makedirs(os.path.dirname(runs_path), exist_ok=True)
            configs, index = [], []
            for r in records:
                if not r.config:
                    index.append("")
                    continue
                plain = {k: v for k, v in r.config.items() if k != "seed"}
                if plain not in configs:
                    configs.append(plain)
                index.append(str(configs.index(plain)))
            text = io.StringIO()
            text.write(f"# chdqn cell aggregate (scripts/aggregate.py), format {FORMAT}: one row "
                       f"per run of {env} / {model}\n")
            for i, c in enumerate(configs):
                text.write(f"# config {i}: {json.dumps(c)}\n")
            w = csv.writer(text, lineterminator="\n")
            w.writerow(columns())
            episode = [m for m, x in mt.METRICS.items() if x.solved is not None]
            for r, config in zip(records, index):
                w.writerow([r.rel, r.env, r.model, r.seed, r.status, r.excluded, config,
                            _num(r.summary.get("wall_s")), _num(r.summary.get("parameters"))]
                           + [_num(r.values[m]) for m in mt.METRICS]
                           + [int(r.solved[m]) for m in episode] + [_evals_text(r.evals)])
            _write_text(runs_path, text.getvalue())
            band = sweep.bands.get((env, model))
            text = io.StringIO()
            text.write(f"# chdqn cell learning curve (scripts/aggregate.py), format {FORMAT}: "
                       f"{env} / {model}\n# window: {sweep.window}\n"
                       f"# runs: {band['runs'] if band else 0}\n")
            text.write("episode,mean,lo,hi\n")
            if band:
                for e, (a, lo, hi) in enumerate(zip(band["mean"], band["lo"], band["hi"]), 1):
                    text.write(f"{e},{_num(a)},{_num(lo)},{_num(hi)}\n")
            _write_text(curve_path, text.getvalue())
            written += [runs_path, curve_path]
    return written


def _write_text(path, text):
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def _comments(lines):
    """The leading `# key: value` lines of a file -> {key: value}; the rest of the lines."""
    meta, i = {}, 0
    while i < len(lines) and lines[i].startswith("#"):
        key, sep, value = lines[i][2:].partition(": ")
        if sep:
            meta[key] = value
        i += 1
    return meta, lines[i:]


def read(root, window=20, folder=None):
    """The cells.Sweep of the aggregates in `folder` (default <root>/aggregate/)."""
    folder = folder or os.path.join(root, DIR)
    if not os.path.isdir(folder):
        raise SystemExit(f"aggregate: no {folder} (run scripts/aggregate.py {root} first)")
    records, bands = [], {}
    episode = [m for m, x in mt.METRICS.items() if x.solved is not None]
    for env in sorted(os.listdir(folder)):
        env_dir = os.path.join(folder, env)
        if not os.path.isdir(env_dir):
            continue
        for name in sorted(os.listdir(env_dir)):
            if not name.endswith(".csv") or name.endswith(".curve.csv"):
                continue
            path = os.path.join(env_dir, name)
            try:
                records += _read_cell(path, root, episode)
            except (OSError, ValueError, KeyError, IndexError, TypeError, StopIteration) as e:
                raise cr.InputError(f"aggregate: {path}: unreadable ({e.__class__.__name__}: "
                                    f"{e}; rerun aggregate.py)") from None
            model = name[:-len(".csv")]
            band_path = os.path.join(env_dir, model + ".curve.csv")
            try:
                bands[(env, model)] = _read_band(band_path, window)
            except (OSError, ValueError, IndexError) as e:
                raise cr.InputError(f"aggregate: {band_path}: unreadable ({e.__class__.__name__}: "
                                    f"{e}; rerun aggregate.py)") from None
    records.sort(key=lambda r: (r.env, r.model, r.seed))
    return cells.Sweep(root=root, window=window, records=records, bands=bands,
                       source="aggregates")


def _read_cell(path, root, episode):
    """The records of one cell's aggregate CSV (ValueError, KeyError, ... if it is damaged)."""
    with open(path, encoding="utf-8", newline="") as f:
        lines = f.read().splitlines()
    meta, rows = _comments(lines)
    configs = {int(k.split()[1]): json.loads(v) for k, v in meta.items()
               if k.startswith("config ")}
    table = csv.reader(rows)
    header = next(table)
    if header != columns():
        raise SystemExit(f"aggregate: {path}: columns "
                         f"{header} (this report reads {columns()}: rerun aggregate.py)")
    records = []
    for line, row in enumerate(table, start=len(lines) - len(rows) + 2):
        if len(row) != len(header):
            raise ValueError(f"line {line} has {len(row)} fields, the header {len(header)}")
        d = dict(zip(header, row))
        seed = int(d["seed"])
        config = {} if d["config"] == "" else dict(configs[int(d["config"])], seed=seed)
        summary = {}
        if d["wall_s"] != "":
            summary["wall_s"] = float(d["wall_s"])
        if d["parameters"] != "":
            summary["parameters"] = int(d["parameters"])
        record = cells.Record(
            path=os.path.join(root, d["run"]), rel=d["run"], env=d["env"],
            model=d["model"], seed=seed, status=d["status"], excluded=d["excluded"],
            config=config, summary=summary,
            values={m: float(d[m]) for m in mt.METRICS},
            solved={m: d[f"solved_{m}"] == "1" for m in episode},
            evals=_evals_of(d["evals"]))
        missing = [m for m, v in record.values.items() if math.isnan(v)]
        if record.usable and missing:   # every n of the report is the values behind it
            raise ValueError(f"line {line}: a usable run without {', '.join(missing)}")
        records.append(record)
    return records


def _read_band(path, window):
    with open(path, encoding="utf-8") as f:
        meta, rows = _comments(f.read().splitlines())
    if int(meta.get("window", -1)) != window:
        raise SystemExit(f"aggregate: {path} was written for a {meta.get('window')}-episode "
                         f"window, the report asks for {window} (rerun aggregate.py --window "
                         f"{window}, or report.py --window {meta.get('window')})")
    runs = int(meta.get("runs", 0))
    if runs == 0:
        return None
    values = [line.split(",") for line in rows[1:]]
    return {"runs": runs, "mean": [float(v[1]) for v in values],
            "lo": [float(v[2]) for v in values], "hi": [float(v[3]) for v in values]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("root", help="sweep folder, e.g. results/paper10")
    ap.add_argument("--out", help=f"output folder (default: <root>/{DIR})")
    ap.add_argument("--window", type=int, default=20, help="moving-average window (episodes)")
    ap.add_argument("--jobs", type=int, default=None, help="processes (default: as report.py)")
    ap.add_argument("--no-cache", action="store_true", help="do not use .cell_cache.json files")
    a = ap.parse_args()
    sweep = cells.load(a.root, a.window, None if a.jobs is None else max(1, a.jobs), not a.no_cache,
                       warn=lambda msg: print(f"aggregate.py: {msg}", file=sys.stderr))
    if not sweep.records:
        raise SystemExit(f"aggregate.py: no run folders under {a.root}")
    out = a.out or os.path.join(a.root, DIR)
    files = write(sweep, out)
    print(f"aggregate: {len(sweep.records)} runs in {len(files) // 2} cells -> {out} "
          f"({len(files)} files, {sum(os.path.getsize(f) for f in files):,} bytes)")


if __name__ == "__main__":
    main()
