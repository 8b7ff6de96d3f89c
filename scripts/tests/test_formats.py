"""scripts/formats.py: the formats chdqn defines (scripts/formats.json, `chdqn formats --json`)
are read from there, never copied. That formats.json is what the built binary prints is the
ctest test `formats` (scripts/formats.py --check); these tests need no build.

Run: /usr/bin/python3 -m pytest scripts/tests (ctest runs it as `scripts`).
"""

import glob
import json
import os
import re
import stat
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import cells  # noqa: E402
import chdqn_results as cr  # noqa: E402
import compare_runs  # noqa: E402
import formats  # noqa: E402
import synth_runs  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))


def test_the_facts_are_parsed_once_and_the_scripts_take_them_from_there():
    with open(formats.PATH, encoding="utf-8") as f:
        raw = json.load(f)
    assert list(formats.ENVS.items()) == [(e["short_name"], e["id"]) for e in raw["envs"]]
    assert formats.CURVE_HEADER == ",".join(raw["curve_columns"]) + "\n"
    assert formats.EVAL_HEADER == ",".join(raw["eval_columns"]) + "\n"
    assert cr.ENVS is formats.ENVS and cr.DONE is formats.DONE
    assert cr.SUMMARY_STATUSES is formats.SUMMARY_STATUSES
    assert synth_runs.CURVE_HEADER is formats.CURVE_HEADER
    assert synth_runs.EVAL_HEADER is formats.EVAL_HEADER
    assert set(cr.RUN_FILES) <= set(formats.RUN_FILES.values())
    assert set(compare_runs.CSV_FILES) <= set(formats.RUN_FILES.values())


def test_the_status_words_the_scripts_use():
    assert set(formats.DONE) <= set(formats.RUN_STATUSES)
    # summary.json's words: every status but the two of a folder without one, done ones first
    assert formats.SUMMARY_STATUSES == ("completed", "diverged", "interrupted", "failed")
    assert cr.UNFINISHED == ("missing", "partial", "interrupted", "failed")
    assert not set(cr.UNFINISHED) & set(formats.DONE)
    # the scripts' own words, for runs chdqn says nothing about, are none of chdqn's
    assert {cr.MISSING, cr.UNREADABLE}.isdisjoint(formats.RUN_STATUSES)


def test_summary_keys_the_scripts_read_or_write_are_chdqns():
    keys = set(formats.SUMMARY_KEYS)
    assert set(cr._SUMMARY_KEYS) | set(cr._SUMMARY_OPTIONAL) <= keys
    assert set(cells.SUMMARY_KEYS) <= keys
    assert compare_runs.MACHINE_FIELDS <= keys


def test_no_script_copies_a_header(tmp_path):
    headers = (formats.CURVE_HEADER.strip(), formats.EVAL_HEADER.strip(),
               ",".join(formats.CURVE_COLUMNS[:3]), ",".join(formats.EVAL_COLUMNS[:3]))
    for py in glob.glob(os.path.join(ROOT, "scripts", "**", "*.py"), recursive=True):
        with open(py, encoding="utf-8") as f:
            text = f.read()
        for h in headers:
            assert h not in text, f"{py} copies {h!r}: use scripts/formats.py"
        assert not re.search(r"""\(["']completed["'], ["']diverged["']\)""", text), \
            f"{py} copies the done statuses: use formats.DONE"


def test_synthetic_runs_are_in_chdqns_formats(tmp_path):
    root = str(tmp_path / "synth")
    synth_runs.generate(root, seeds=3, envs=("cartpole",), models=("mlp",))
    synth_runs.generate_v2(str(tmp_path / "v2"), seeds=2, envs=("acrobot",), models=("cheb4",))
    for run in glob.glob(str(tmp_path / "*" / "*" / "*" / "seed*")):
        with open(os.path.join(run, formats.RUN_FILES["curve"]), encoding="utf-8") as f:
            assert f.readline() == formats.CURVE_HEADER
        with open(os.path.join(run, formats.RUN_FILES["eval"]), encoding="utf-8") as f:
            assert f.readline() == formats.EVAL_HEADER
        summary = os.path.join(run, formats.RUN_FILES["summary"])
        if os.path.exists(summary):
            with open(summary, encoding="utf-8") as f:
                s = json.load(f)
            assert set(s) <= set(formats.SUMMARY_KEYS) and s["status"] in formats.SUMMARY_STATUSES
    with open(os.path.join(root, "plan.tsv"), encoding="utf-8") as f:
        header = [line for line in f if not line.startswith("#")][0].rstrip("\n").split("\t")
    assert set(header) <= set(formats.PLAN_COLUMNS)


def fake_chdqn(tmp_path, prints, code=0):
    """An executable that prints the file `prints` for `formats --json`, exits `code`."""
    path = tmp_path / "chdqn"
    path.write_text(f"#!/bin/sh\n[ \"$1 $2\" = 'formats --json' ] || exit 9\ncat '{prints}'\n"
                    f"exit {code}\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return str(path)


def test_the_check_passes_on_the_same_bytes_and_says_how_to_regenerate_otherwise(tmp_path, capsys):
    assert formats.check(fake_chdqn(tmp_path, formats.PATH)) == ""
    assert formats.main(["--check", fake_chdqn(tmp_path, formats.PATH)]) == 0
    changed = tmp_path / "changed.json"
    with open(formats.PATH, encoding="utf-8") as f:
        changed.write_text(f.read().replace('"wall_s"\n ],\n "eval_columns"',
                                            '"wall_s",\n  "grad_norm"\n ],\n "eval_columns"'))
    binary = fake_chdqn(tmp_path, changed)
    assert formats.main(["--check", binary]) == 1
    err = capsys.readouterr().err
    assert f"scripts/formats.json is not what {binary} formats --json prints" in err
    assert "Regenerate it with\n    build/chdqn formats --json > scripts/formats.json\n" in err
    assert '+  "grad_norm"' in err   # what changed
    assert "exited 3" in formats.check(fake_chdqn(tmp_path, formats.PATH, code=3))
    assert "cannot run" in formats.check(str(tmp_path / "no-such-chdqn"))


def test_a_format_version_it_does_not_read_stops_with_the_file_named(tmp_path):
    bad = tmp_path / "formats.json"
    bad.write_text('{"format_version": 2}')
    try:
        formats.load(str(bad))
    except formats.FormatError as e:
        assert str(bad) in str(e) and "format_version 2" in str(e)
    else:
        raise AssertionError("format_version 2 was read")
