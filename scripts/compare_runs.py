#!/usr/bin/python3
"""Compare the runs of two sweep folders: are the reruns bit-identical?

    /usr/bin/python3 scripts/compare_runs.py NEW OLD [--quiet]

For every run folder under NEW (a folder with a summary.json), the folder at the same relative
path under OLD is compared: curve.csv and eval.csv line by line with the wall_s column left out
(the only column that depends on the machine's speed), and summary.json with the fields that
describe the run (not wall_s, steps_per_s, peak memory, versions). Prints one line per sweep:
identical, different (each named with its first differing line), missing from OLD, and runs
of NEW not finished (no summary.json status "completed": skipped). Exit status 0 when every
finished run of NEW is identical to OLD's, 1 otherwise, 2 on bad input.
"""

import argparse
import csv
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import formats  # noqa: E402

CSV_FILES = (formats.RUN_FILES["curve"], formats.RUN_FILES["eval"])
SUMMARY = formats.RUN_FILES["summary"]
MACHINE_COLUMNS = {"wall_s"}
# summary.json fields that measure the machine or name the binary, not the run.
MACHINE_FIELDS = {"wall_s", "steps_per_s", "peak_rss_bytes", "peak_rss_bytes_per_member",
                  "versions", "message"}


def csv_rows(path):
    """The file's rows without the machine-dependent columns (header included)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return rows
    keep = [i for i, name in enumerate(rows[0]) if name not in MACHINE_COLUMNS]
    return [[row[i] for i in keep if i < len(row)] for row in rows]


def summary_fields(path):
    with open(path) as f:
        s = json.load(f)
    return {k: v for k, v in s.items() if k not in MACHINE_FIELDS}


def compare_run(new, old):
    """None if identical, else a short reason."""
    if not (old / SUMMARY).exists():
        return "missing"
    for name in CSV_FILES:
        a, b = new / name, old / name
        if a.exists() != b.exists():
            return f"{name} only in {'NEW' if a.exists() else 'OLD'}"
        if not a.exists():
            continue
        ra, rb = csv_rows(a), csv_rows(b)
        for line, (x, y) in enumerate(zip(ra, rb), start=1):
            if x != y:
                return f"{name} line {line}"
        if len(ra) != len(rb):
            return f"{name} has {len(ra)} lines, OLD {len(rb)}"
    sa, sb = summary_fields(new / SUMMARY), summary_fields(old / SUMMARY)
    for key in sorted(set(sa) | set(sb)):
        if sa.get(key) != sb.get(key):
            return f"summary.json {key}: {sa.get(key)!r} vs {sb.get(key)!r}"
    return None


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("new", type=Path, help="sweep folder of the rerun")
    p.add_argument("old", type=Path, help="sweep folder to compare with (e.g. results/v2)")
    p.add_argument("--quiet", action="store_true", help="only the summary line")
    args = p.parse_args(argv)
    for d in (args.new, args.old):
        if not d.is_dir():
            print(f"compare_runs: {d}: not a folder", file=sys.stderr)
            return 2
    identical, different, missing, unfinished = 0, [], [], 0
    for summary in sorted(args.new.rglob(SUMMARY)):
        run = summary.parent
        with open(summary) as f:
            status = json.load(f).get("status")
        if status != formats.COMPLETED:
            unfinished += 1
            continue
        rel = run.relative_to(args.new)
        reason = compare_run(run, args.old / rel)
        if reason is None:
            identical += 1
        elif reason == "missing":
            missing.append(str(rel))
        else:
            different.append(f"{rel}: {reason}")
    if not args.quiet:
        for line in different:
            print(f"different: {line}")
        for rel in missing:
            print(f"missing from {args.old}: {rel}")
    print(f"{args.new} vs {args.old}: {identical} identical, {len(different)} different, "
          f"{len(missing)} missing from OLD, {unfinished} not finished (skipped)")
    return 0 if not different and not missing else 1


if __name__ == "__main__":
    sys.exit(main())
