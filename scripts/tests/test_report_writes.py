"""The report folder is written whole or not at all ([RUNS2] 21): built in a sibling temporary
folder that replaces the old report only once complete; on a write error (a full disk: writes
to /dev/full fail with ENOSPC, no root needed) exit 1 with one line naming the file and the
error, the previous report left byte for byte as it was and no temporary folder behind.

Run: /usr/bin/python3 -m pytest scripts/tests (ctest runs it as `scripts`).
"""

import builtins
import os
import socket
import subprocess
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import report  # noqa: E402
import report_build  # noqa: E402
import report_figures  # noqa: E402
from test_report import PAPER, make_run, sweep  # noqa: E402,F401


def snapshot(folder):
    """{file name: bytes} of a folder (flat, as a report is)."""
    return {n: open(os.path.join(folder, n), "rb").read() for n in sorted(os.listdir(folder))}


def leftovers(parent):
    return sorted(n for n in os.listdir(parent) if ".tmp-" in n)


def run_main(monkeypatch, *args):
    monkeypatch.setattr(sys, "argv", ["report.py", *args, "--paper", PAPER])
    with pytest.raises(SystemExit) as e:
        report.main()
    return e.value.code


def full_disk_for(monkeypatch, name):
    """Every write to a report file called `name` goes to /dev/full (ENOSPC when flushed)."""
    real = builtins.open

    def fake(path, mode="r", *a, **k):
        if "w" in mode and os.path.basename(str(path)) == name:
            return real("/dev/full", mode, *a, **k)
        return real(path, mode, *a, **k)
    monkeypatch.setattr(report_build, "open", fake, raising=False)


@pytest.mark.parametrize("name", ["table_cartpole.md", "table1.tex", "curves_cartpole.png",
                                  "profile_cartpole.pdf", "report.md", "stats.json"])
def test_a_full_disk_leaves_the_previous_report_as_it_was(sweep, monkeypatch, capsys, name):
    out = os.path.join(sweep, "report")
    report.make_report(sweep, paper_path=PAPER, power_sims=500, jobs=1)
    before = snapshot(out)
    # the sweep changes (a run is redone), so every table and figure has to be written anew
    os.remove(os.path.join(sweep, "cartpole", "mlp", "seed2", "summary.json"))
    capsys.readouterr()
    full_disk_for(monkeypatch, name)
    assert run_main(monkeypatch, sweep) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (f"report.py: cannot write {os.path.abspath(os.path.join(out, name))}: No "
                       "space left on device; the previous report is left as it was")
    assert not any("Traceback" in line for line in err)
    assert snapshot(out) == before
    assert leftovers(sweep) == []


def test_a_report_that_cannot_be_written_at_all_leaves_nothing(sweep, monkeypatch, capsys):
    full_disk_for(monkeypatch, "report.md")
    out = os.path.join(sweep, "elsewhere", "report")
    assert run_main(monkeypatch, sweep, "--out", out) == 1
    assert "No space left on device" in capsys.readouterr().err
    assert not os.path.exists(out) and leftovers(os.path.dirname(out)) == []


def test_a_new_report_replaces_the_old_one_whole(sweep):
    out = os.path.join(sweep, "report")
    os.makedirs(out)   # an older report, of an env this sweep no longer has
    for name in ("report.md", "curves_lunarlander.png"):
        with open(os.path.join(out, name), "wb") as f:
            f.write(b"old")
    report.make_report(sweep, paper_path=PAPER, power_sims=500, jobs=1)
    assert "curves_lunarlander.png" not in os.listdir(out)
    assert "report.md" in os.listdir(out) and leftovers(sweep) == []
    first = snapshot(out)
    # again: the figures are linked from the old report (not drawn), the bytes the same
    drawn = []
    real = report_figures.save_figure
    report_figures.save_figure = lambda *a, **k: drawn.append(a[2]) or real(*a, **k)
    try:
        report.make_report(sweep, paper_path=PAPER, power_sims=500, jobs=1)
    finally:
        report_figures.save_figure = real
    assert drawn == [] and snapshot(out) == first


def test_the_temporary_folder_of_a_killed_report_is_cleared(sweep):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    host = socket.gethostname()
    stale = os.path.join(sweep, f".report.tmp-{host}-{dead}")
    os.makedirs(stale)
    live = os.path.join(sweep, f".report.tmp-{host}-{os.getppid()}")   # a live process
    elsewhere = os.path.join(sweep, f".report.tmp-{host}x-{dead}")     # another host's
    os.makedirs(live)
    os.makedirs(elsewhere)
    report.make_report(sweep, paper_path=PAPER, power_sims=500, jobs=1)
    assert not os.path.exists(stale) and os.path.isdir(live) and os.path.isdir(elsewhere)


def test_without_an_atomic_exchange_the_two_renames_still_replace_the_report(sweep, monkeypatch):
    out = os.path.join(sweep, "report")
    report.make_report(sweep, paper_path=PAPER, power_sims=500, jobs=1)
    monkeypatch.setattr(report_build, "_exchange", lambda a, b: False)
    os.remove(os.path.join(sweep, "cartpole", "mlp", "seed2", "summary.json"))
    report.make_report(sweep, paper_path=PAPER, power_sims=500, jobs=1)
    table = open(os.path.join(out, "table_cartpole.md"), encoding="utf-8").read()
    assert "| mlp | 4610 | 2/3 |" in table and leftovers(sweep) == []


def test_a_folder_that_is_not_a_report_is_never_replaced(sweep, tmp_path, monkeypatch, capsys):
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "todo.md").write_text("mine")
    for out, why in ((sweep, "it holds folders"), (str(notes), "it holds no report.md")):
        before = sorted(os.listdir(out))
        assert run_main(monkeypatch, sweep, "--out", out) == 2
        assert f"report.py: {out}: not a report folder ({why}): refusing" in capsys.readouterr().err
        assert sorted(os.listdir(out)) == before and leftovers(os.path.dirname(out)) == []
    assert (notes / "todo.md").read_text() == "mine"
