#!/usr/bin/python3
"""What chdqn defines and the scripts read: scripts/formats.json, the output of
`chdqn formats --json` (src/cli/cmd_formats.cpp), committed so that the scripts need no build.

Every fact here is defined once, in the C++ that uses it, and parsed here once; the scripts take
them from this module instead of copying them:

* ENVS: the registered environments, {label: Gymnasium id} in the registry's order
  (src/envs/registry.h; the label is the env's short name, the sweeps' folder name).
* BASES: the registered feature bases (src/nets/basis.h), as in formats.json.
* RUN_FILES: the files of a run folder, {role: file name} (config, curve, eval, summary, ...).
* CURVE_COLUMNS / EVAL_COLUMNS: curve.csv's and eval.csv's columns; CURVE_HEADER / EVAL_HEADER
  their header lines as chdqn writes them (newline included).
* SUMMARY_KEYS: the keys of summary.json.
* RUN_STATUSES: a run's status words (src/dqn/run_status.h), DONE the ones that are done
  (nothing left to run). The words the scripts give a meaning of their own are named below
  (COMPLETED, DIVERGED, ...): each must be one of RUN_STATUSES, checked when this module loads,
  so a renamed status stops every script at once instead of matching nothing.
  SUMMARY_STATUSES: the ones chdqn writes into summary.json (every status but the two that
  name a folder without one, PENDING and PARTIAL), the done ones first.
* PLAN_COLUMNS: plan.tsv's columns (src/config/sweep_progress.h).

    /usr/bin/python3 scripts/formats.py --check build/chdqn

exits 1, saying how to regenerate it, unless scripts/formats.json is byte for byte what that
binary prints (ctest runs this as the test `formats`).
"""

import json
import os
import subprocess
import sys

PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "formats.json")
REGENERATE = "build/chdqn formats --json > scripts/formats.json"
FORMAT_VERSION = 1   # the format_version this module reads


class FormatError(ValueError):
    """scripts/formats.json is missing, not JSON, or not what this module reads."""


def load(path=PATH):
    """formats.json's object, checked for the format_version and the keys read here."""
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        raise FormatError(f"{path}: cannot be read ({e}); regenerate it with "
                          f"`{REGENERATE}`") from None
    version = data.get("format_version") if isinstance(data, dict) else None
    if version != FORMAT_VERSION:
        raise FormatError(f"{path}: format_version {version!r}, scripts/formats.py reads "
                          f"{FORMAT_VERSION}")
    for key in ("envs", "bases", "run_files", "curve_columns", "eval_columns", "summary_keys",
                "run_statuses", "done_statuses", "plan_columns"):
        if key not in data:
            raise FormatError(f"{path}: no {key!r}; regenerate it with `{REGENERATE}`")
    return data


FORMATS = load()

ENVS = {e["short_name"]: e["id"] for e in FORMATS["envs"]}
BASES = tuple(FORMATS["bases"])
RUN_FILES = dict(FORMATS["run_files"])
CURVE_COLUMNS = tuple(FORMATS["curve_columns"])
EVAL_COLUMNS = tuple(FORMATS["eval_columns"])
CURVE_HEADER = ",".join(CURVE_COLUMNS) + "\n"
EVAL_HEADER = ",".join(EVAL_COLUMNS) + "\n"
SUMMARY_KEYS = tuple(FORMATS["summary_keys"])
RUN_STATUSES = tuple(FORMATS["run_statuses"])
DONE = tuple(FORMATS["done_statuses"])
PLAN_COLUMNS = tuple(FORMATS["plan_columns"])


def _status(word):
    if word not in RUN_STATUSES:
        raise FormatError(f"{PATH}: the scripts read the run status {word!r}, which chdqn does not "
                          f"write ({', '.join(RUN_STATUSES)})")
    return word


PENDING = _status("pending")          # nothing written yet
PARTIAL = _status("partial")          # started, no summary.json yet
INTERRUPTED = _status("interrupted")
FAILED = _status("failed")
COMPLETED = _status("completed")      # reached its budget: the runs the statistics use
DIVERGED = _status("diverged")        # a non-finite loss: a result, counted as the worst score
SUMMARY_STATUSES = DONE + tuple(s for s in RUN_STATUSES if s not in DONE + (PENDING, PARTIAL))


def check(binary, path=PATH):
    """"" if `binary formats --json` prints exactly the bytes of `path`, else what differs and
    how to regenerate it."""
    try:
        out = subprocess.run([binary, "formats", "--json"], capture_output=True, timeout=120)
    except OSError as e:
        return f"cannot run {binary} formats --json: {e}"
    if out.returncode != 0:
        return (f"{binary} formats --json exited {out.returncode}: "
                f"{out.stderr.decode(errors='replace').strip()}")
    try:
        with open(path, "rb") as f:
            committed = f.read()
    except OSError as e:
        committed, why = None, str(e)
    if committed == out.stdout:
        return ""
    import difflib
    diff = "" if committed is None else "".join(difflib.unified_diff(
        committed.decode(errors="replace").splitlines(True),
        out.stdout.decode(errors="replace").splitlines(True),
        "scripts/formats.json (committed)", f"{binary} formats --json", n=1))
    return (f"scripts/formats.json is not what {binary} formats --json prints"
            + (f" ({why})" if committed is None else "") + " (a format the scripts read "
            f"changed in the C++, or the committed copy was edited). Regenerate it with\n"
            f"    {REGENERATE}\n"
            "and commit it (then run /usr/bin/python3 -m pytest scripts/tests).\n" + diff)


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", metavar="CHDQN", required=True,
                    help="the chdqn binary whose `formats --json` scripts/formats.json must equal")
    a = ap.parse_args(argv)
    problem = check(a.check)
    if problem:
        print(f"formats.py: {problem}", file=sys.stderr)
        return 1
    print(f"formats.py: scripts/formats.json is what {a.check} formats --json prints")
    return 0


if __name__ == "__main__":
    sys.exit(main())
