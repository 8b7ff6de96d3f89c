"""The report at scale: the synthetic sweep generator, the per-cell caches, the compact
aggregates and the large-sample statistics path (scripts/synth_runs.py, cells.py,
aggregate.py). Speed is measured by scripts/bench_report.sh, never asserted here.

Run: /usr/bin/python3 -m pytest scripts/tests (ctest runs it as `scripts`).
"""

import filecmp
import json
import os
import shutil
import sys
import time

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import aggregate  # noqa: E402
import cells  # noqa: E402
import chdqn_results as cr  # noqa: E402
import report  # noqa: E402
import report_figures  # noqa: E402
import report_tables  # noqa: E402
import report_text  # noqa: E402
import stats  # noqa: E402
import synth_runs  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
PAPER = os.path.join(ROOT, "experiments", "paper_results.yaml")
ENVS, MODELS = ("cartpole", "acrobot"), ("mlp", "cheb4", "cheb8")


def tree(path):
    """{relative path: bytes} of every file under path."""
    out = {}
    for d, _, files in os.walk(path):
        for f in files:
            p = os.path.join(d, f)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, path)] = fh.read()
    return out


def as_text(records):
    """Records comparable with ==, NaN included (and dicts in any key order)."""
    return [json.dumps(vars(r), sort_keys=True) for r in records]


def same_reports(a, b):
    names = sorted(os.listdir(a))
    assert names == sorted(os.listdir(b)) and len(names) > 25
    match, mismatch, errors = filecmp.cmpfiles(a, b, names, shallow=False)
    assert not mismatch and not errors, mismatch


def make_report(root, out, **kw):
    return report.make_report(root, out, paper_path=PAPER, power_sims=2000, **kw)


@pytest.fixture
def synth(tmp_path):
    """A small synthetic sweep with every kind of run: completed, diverged, partial (no
    summary.json), excluded (a torn curve.csv) and missing (planned, no folder)."""
    root = str(tmp_path / "synth")
    synth_runs.generate(root, seeds=6, envs=ENVS, models=MODELS, base_seed=3)
    cell = os.path.join(root, "cartpole", "cheb4")
    summary = os.path.join(cell, "seed1", "summary.json")
    s = json.load(open(summary))
    s["status"] = "diverged"
    json.dump(s, open(summary, "w"))
    os.remove(os.path.join(cell, "seed2", "summary.json"))
    with open(os.path.join(cell, "seed3", "curve.csv"), "rb+") as f:
        f.truncate(os.path.getsize(f.name) - 9)
    shutil.rmtree(os.path.join(root, "acrobot", "mlp", "seed5"))
    return root


def test_generator_is_deterministic_and_loads_cleanly(tmp_path):
    a, b, c = (str(tmp_path / n / "s") for n in ("a", "b", "c"))   # one sweep name: out_dir
    counts = synth_runs.generate(a, seeds=4, envs=ENVS, models=MODELS[:2], base_seed=1)
    synth_runs.generate(b, seeds=4, envs=ENVS, models=MODELS[:2], base_seed=1)
    ta, tb = tree(a), tree(b)
    assert ta == tb and len(ta) > 30
    # a run's curves do not depend on how many seeds are generated beside it
    synth_runs.generate(c, seeds=[2], envs=ENVS[:1], models=MODELS[:1], base_seed=1)
    for name in ("curve.csv", "eval.csv", "config.yaml"):
        key = os.path.join("cartpole", "mlp", "seed2", name)
        assert tree(c)[key] == ta[key]
    assert ta[os.path.join("cartpole", "mlp", "seed2", "curve.csv")] != \
        ta[os.path.join("cartpole", "mlp", "seed3", "curve.csv")]
    runs = cr.load_sweep(a)
    assert len(runs) == 16 and sum(counts.values()) == 16
    assert not any(r.excluded for r in runs), [r.excluded for r in runs if r.excluded]
    for r in runs:
        if r.status == "completed":
            assert r.returns.size == r.config["budget"]["episodes"] == r.summary["episodes"]
            assert r.summary["final_score"] == pytest.approx(np.mean(r.returns[-100:]))
            assert r.evals["episode"][-1] == r.summary["episodes"]
            assert isinstance(r.config["dqn"]["adam_eps"], float)
    d = str(tmp_path / "d" / "s")
    synth_runs.generate(d, seeds=4, envs=ENVS, models=MODELS[:2], base_seed=2)
    assert tree(d) != ta


def test_records_are_the_metrics_of_fully_parsed_runs(synth):
    """cells reads only the curve columns it needs (chdqn_results.parse_csv `columns`): the
    records must be those of runs parsed in full."""
    sweep = cells.load(synth, cache=False)
    full = [cells.record_of(r, synth) for r in cr.load_sweep(synth)]
    assert as_text(sweep.records) == as_text(full)
    # what `columns` gives up: a malformed number in a column nobody reads
    path = os.path.join(synth, "acrobot", "cheb4", "seed0", "curve.csv")
    lines = open(path).read().splitlines(keepends=True)
    fields = lines[7].split(",")
    fields[5] = "0.5.5"                               # epsilon
    lines[7] = ",".join(fields)
    text = "".join(lines)
    assert cr.parse_csv(text, "curve.csv")[1].startswith("curve.csv: could not convert")
    values, problem = cr.parse_csv(text, "curve.csv", ("episode", "return"))
    assert problem is None and sorted(values) == ["episode", "return"]
    fields[5] = "abc"                                 # not number characters: checked in full
    lines[7] = ",".join(fields)
    assert cr.parse_csv("".join(lines), "curve.csv", ("episode", "return"))[1].startswith(
        "curve.csv: could not convert")


def test_cache_is_reused_while_the_files_are_the_same(synth, tmp_path):
    first = cells.load(synth)
    assert first.read == 6 and first.cached == 0
    assert os.path.exists(os.path.join(synth, "cartpole", "mlp", cells.CACHE))
    again = cells.load(synth)
    assert again.read == 0 and again.cached == 6
    assert as_text(again.records) == as_text(first.records) and again.bands == first.bands
    kinds = {(r.model, r.seed): r.status for r in again.records if r.env == "cartpole"}
    assert kinds[("cheb4", 1)] == "diverged" and kinds[("cheb4", 2)] == "partial"
    assert [r for r in again.records if r.excluded][0].rel == os.path.join("cartpole", "cheb4", "seed3")
    assert [r.status for r in again.records if r.env == "acrobot" and r.model == "mlp"][-1] == "missing"
    # a copy (new inodes, new mtimes) keeps its caches: they are keyed by content
    copy = str(tmp_path / "copy")
    shutil.copytree(synth, copy)
    moved = cells.load(copy)
    assert moved.read == 0
    assert [r.rel for r in moved.records] == [r.rel for r in first.records]
    assert moved.records[0].path.startswith(copy)


def resummarise(run_dir):
    """Rewrites summary.json's final_score, best_avg and solved_at_episode from curve.csv, as
    chdqn computes them (a run whose curve changed, consistently)."""
    path = os.path.join(run_dir, "summary.json")
    s = json.load(open(path))
    r = cr.parse_csv(open(os.path.join(run_dir, "curve.csv")).read(), "curve.csv")[0]["return"]
    means = np.convolve(r, np.ones(s["solve_window"]), "valid") / s["solve_window"]
    hit = np.flatnonzero(means >= s["solve_threshold"])
    s.update(final_score=float(np.mean(r[-s["score_window"]:])), best_avg=float(means.max()),
             solved_at_episode=int(hit[0]) + s["solve_window"] if hit.size else None)
    with open(path, "w") as f:
        json.dump(s, f)


def test_cache_is_invalidated_by_any_change_to_a_cells_files(synth):
    cells.load(synth)
    curve = os.path.join(synth, "acrobot", "cheb8", "seed0", "curve.csv")
    before = cells.load(synth)
    text = open(curve).read()
    lines = text.splitlines(keepends=True)
    row = lines[-1].split(",")
    row[2] = str(int(float(row[2])) + 1)            # the last return, one higher: same size or +1
    with open(curve, "w") as f:
        f.write("".join(lines[:-1]) + ",".join(row))
    resummarise(os.path.dirname(curve))
    after = cells.load(synth)
    assert after.read == 1 and after.cached == 5       # that cell only
    old = {(r.env, r.model, r.seed): r for r in before.records}
    new = {(r.env, r.model, r.seed): r for r in after.records}
    assert new[("acrobot", "cheb8", 0)].values["last100"] == pytest.approx(
        old[("acrobot", "cheb8", 0)].values["last100"] + 0.01)
    assert after.bands[("acrobot", "cheb8")] != before.bands[("acrobot", "cheb8")]
    assert after.bands[("acrobot", "cheb4")] == before.bands[("acrobot", "cheb4")]
    fresh = cells.load(synth, cache=False)
    assert as_text(fresh.records) == as_text(after.records) and fresh.bands == after.bands
    # a run added, a run removed, a summary touched: re-read each time
    seed = os.path.join(synth, "cartpole", "mlp", "seed5")
    shutil.copytree(seed, seed + "_copy")
    assert cells.load(synth).read == 1
    shutil.rmtree(seed + "_copy")
    assert cells.load(synth).read == 1
    with open(os.path.join(seed, "summary.json"), "a") as f:
        f.write(" ")
    assert cells.load(synth).read == 1
    assert cells.load(synth).read == 0
    # another window: the records come from the cache, the curves are recomputed
    other = cells.load(synth, window=7)
    assert other.read == 6 and as_text(other.records) == as_text(cells.load(synth, cache=False).records)
    assert cells.load(synth, window=7).read == 0 and cells.load(synth).read == 0


def test_unreadable_or_unwritable_caches_are_not_fatal(synth):
    cells.load(synth)
    path = os.path.join(synth, "cartpole", "mlp", cells.CACHE)
    with open(path, "w") as f:
        f.write("{not json")
    assert cells.load(synth).read == 1
    os.remove(path)
    os.mkdir(path)                                     # neither readable nor replaceable
    warnings = []
    sweep = cells.load(synth, warn=warnings.append)
    assert sweep.read == 1 and len(warnings) == 1 and "cannot write 1 cache file" in warnings[0]
    assert as_text(sweep.records) == as_text(cells.load(synth, cache=False).records)


def test_report_with_caches_and_jobs_is_the_report_without(synth, tmp_path):
    plain = make_report(synth, str(tmp_path / "plain"), cache=False)
    assert not os.path.exists(os.path.join(synth, ".stats_cache.json"))
    cold = make_report(synth, str(tmp_path / "cold"), jobs=2)
    assert os.path.exists(os.path.join(synth, ".stats_cache.json"))
    calls = []
    real = stats._memoised["_prob_improvement_ci"]
    stats._memoised["_prob_improvement_ci"] = lambda *a: calls.append(1) or real(*a)
    try:
        stats._memo.clear()                             # only the file can answer now
        warm = make_report(synth, str(tmp_path / "warm"))
    finally:
        stats._memoised["_prob_improvement_ci"] = real
    assert calls == []
    same_reports(plain, cold)
    same_reports(plain, warm)
    # figures whose files already hold what their data draw are not drawn again
    drawn = []
    real_save = report_figures.save_figure
    report_figures.save_figure = lambda *a, **k: drawn.append(a[2]) or real_save(*a, **k)
    try:
        make_report(synth, warm)
        assert drawn == []
        with open(os.path.join(warm, "profile_acrobot.pdf"), "ab") as f:
            f.write(b"%")
        os.remove(os.path.join(warm, "curves_cartpole.png"))
        make_report(synth, warm)
    finally:
        report_figures.save_figure = real_save
    assert sorted(os.path.basename(d) for d in drawn) == ["curves_cartpole", "profile_acrobot"]
    same_reports(plain, warm)
    md = open(os.path.join(warm, "report.md")).read()
    assert "1 excluded (files disagree with summary.json)" in md and "1 diverged" in md


def test_report_from_aggregates_is_the_report_from_run_folders(synth, tmp_path):
    full = make_report(synth, str(tmp_path / "full"))
    sweep = cells.load(synth)
    files = aggregate.write(sweep, os.path.join(synth, "aggregate"))
    assert len(files) == 2 * len(ENVS) * len(MODELS)
    # the aggregates alone: a folder with nothing else in it
    alone = str(tmp_path / "elsewhere" / "synth")
    shutil.copytree(os.path.join(synth, "aggregate"), os.path.join(alone, "aggregate"))
    assert as_text(aggregate.read(alone).records) == as_text(
        cells.Record(**dict(vars(r), path=os.path.join(alone, r.rel))) for r in sweep.records)
    small = make_report(alone, str(tmp_path / "small"), from_aggregates=True)
    same_reports(full, small)
    with pytest.raises(SystemExit, match="20-episode window"):
        make_report(alone, str(tmp_path / "w"), from_aggregates=True, window=10)
    with pytest.raises(SystemExit, match="run scripts/aggregate.py"):
        make_report(str(tmp_path), str(tmp_path / "none"), from_aggregates=True)


def test_large_cells_take_the_normal_approximation_and_say_so(tmp_path):
    """60 seeds per model: past the exact rule's 50 runs per side. The tables name the
    p-value and state the rule; the statistics stay those of stats.p_value / iqm_ci. A timing
    smoke, printed only (pytest -s): the cold and the warm report of 240 runs."""
    root = str(tmp_path / "big")
    synth_runs.generate(root, seeds=60, envs=("cartpole",), base_seed=5)
    t0 = time.perf_counter()
    out = make_report(root, str(tmp_path / "a"), jobs=2)
    t1 = time.perf_counter()
    make_report(root, str(tmp_path / "b"), jobs=2)
    t2 = time.perf_counter()
    print(f"\n240 synthetic runs: cold report {t1 - t0:.1f} s, warm {t2 - t1:.1f} s")
    same_reports(out, str(tmp_path / "b"))
    table = open(os.path.join(out, "table_cartpole.md")).read()
    assert "; p (normal approx.) |" in table and report_text.P_RULE in table
    v = open(os.path.join(out, "verdicts_paper_performance.md")).read()
    assert "| p (normal approx.) | p Holm |" in v and report_text.P_RULE in v
    s = json.load(open(os.path.join(out, "stats.json")))
    scores = report_tables.sweep_scores(cells.load(root).groups())["cartpole"]
    x, y = scores["cheb4"]["greedy_final"], scores["mlp"]["greedy_final"]
    assert x.size > 50 and y.size > 50
    assert s["cells"]["cartpole"]["cheb4"]["vs_baseline"]["p"] == stats.asymptotic_p(x, y)
    assert s["cells"]["cartpole"]["mlp"]["metrics"]["last100"]["iqm_ci"] == list(
        stats.iqm_ci(scores["mlp"]["last100"]))
    claim = s["families"]["paper_performance"]["claims"]["cartpole_n4_beats_mlp"]
    assert claim["metrics"]["greedy_final"]["p"] == stats.asymptotic_p(x, y)


def test_untouched_cells_are_not_read_and_touched_ones_are_checked_by_content(synth, monkeypatch):
    cells.load(synth)
    reads = []
    real = cr.read_run_files
    monkeypatch.setattr(cr, "read_run_files", lambda *a, **k: reads.append(a[0]) or real(*a, **k))
    again = cells.load(synth)
    assert again.read == 0 and reads == []                   # the stat key: nothing opened
    curve = os.path.join(synth, "acrobot", "mlp", "seed0", "curve.csv")
    st = os.stat(curve)
    data = open(curve, "rb").read()
    with open(curve, "wb") as f:                              # the same bytes, rewritten,
        f.write(data)
    os.utime(curve, ns=(st.st_atime_ns, st.st_mtime_ns))      # its mtime put back: ctime moved
    touched = cells.load(synth)
    assert touched.read == 0                                  # hashed, not parsed
    assert {os.path.dirname(p) for p in reads} == {os.path.join(synth, "acrobot", "mlp")}
    reads.clear()
    assert cells.load(synth).read == 0 and reads == []        # its new stat key was recorded
    with open(curve, "r+b") as f:                             # one byte, same size, same mtime
        f.seek(len(data) - 3)
        f.write(b"9" if data[-3:-2] != b"9" else b"8")
    os.utime(curve, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert cells.load(synth).read == 1
