"""scripts/compare_runs.py: reruns compared with wall_s (and only wall_s) left out."""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import compare_runs  # noqa: E402
from formats import CURVE_HEADER, EVAL_HEADER  # noqa: E402

CURVE = (CURVE_HEADER +
         "1,200,-200,-200,200,0.9962,,,0,0.008\n"
         "2,400,-200,-200,200,0.9924,0.5,1.25,0,0.016\n")


def make_run(root, rel, curve=CURVE, status="completed", wall=1.5, final=-200.0):
    run = root / rel
    run.mkdir(parents=True)
    (run / "curve.csv").write_text(curve)
    (run / "eval.csv").write_text(EVAL_HEADER + "2,400,-200,0,-200,-200,10,0.5\n")
    (run / "summary.json").write_text(json.dumps(
        {"status": status, "final_score": final, "episodes": 2, "wall_s": wall,
         "steps_per_s": 400 / wall, "versions": {"git_commit": str(wall)}}))
    return run


def test_identical_but_for_the_machine(tmp_path, capsys):
    new, old = tmp_path / "new", tmp_path / "old"
    for root, wall in ((new, 1.0), (old, 2.0)):
        make_run(root, "mountaincar/mlp/seed0", curve=CURVE.replace("0.016", str(wall)), wall=wall)
        make_run(root, "mountaincar/mlp/seed1", wall=wall)
    assert compare_runs.main([str(new), str(old)]) == 0
    assert "2 identical, 0 different, 0 missing" in capsys.readouterr().out


def test_a_changed_value_is_named_with_its_line(tmp_path, capsys):
    new, old = tmp_path / "new", tmp_path / "old"
    make_run(new, "cartpole/cheb4/seed3", curve=CURVE.replace("1.25", "1.2500001"))
    make_run(old, "cartpole/cheb4/seed3")
    assert compare_runs.main([str(new), str(old)]) == 1
    out = capsys.readouterr().out
    assert "different: cartpole/cheb4/seed3: curve.csv line 3" in out
    new2, old2 = tmp_path / "new2", tmp_path / "old2"
    make_run(new2, "a/b/seed0", final=-199.0)
    make_run(old2, "a/b/seed0")
    assert compare_runs.main([str(new2), str(old2)]) == 1
    assert "summary.json final_score: -199.0 vs -200.0" in capsys.readouterr().out


def test_missing_and_unfinished(tmp_path, capsys):
    new, old = tmp_path / "new", tmp_path / "old"
    make_run(new, "acrobot/mlp/seed0")
    make_run(new, "acrobot/mlp/seed1", status="running")  # a run in progress: skipped
    old.mkdir()
    assert compare_runs.main([str(new), str(old)]) == 1
    out = capsys.readouterr().out
    assert "missing from" in out and "1 not finished (skipped)" in out
    assert compare_runs.main([str(new), str(tmp_path / "nowhere")]) == 2
