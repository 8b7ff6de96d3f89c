"""scripts/plan_compute.py and study_compute.cell_rates: measured rates on hand-made sweep
folders, the run counts of the v3 design, the cuts, and the committed estimate regenerating."""

import copy
import os
import sys

import pytest
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, HERE)
import plan_compute as pc  # noqa: E402
import study_compute as sc  # noqa: E402
from test_study_compute import sweep  # noqa: E402

ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
PROTOCOL = os.path.join(ROOT, "experiments", "protocol_v3.yaml")


def protocol():
    with open(PROTOCOL, encoding="utf-8") as f:
        return yaml.safe_load(f)


def test_cell_rates_sum_grid_points_and_count_each_population_once(tmp_path):
    root = sweep(tmp_path, "t", [
        ("cartpole/mlp/dqn.learning_rate=1e-3", "done", {100: (600.0, 1000), 101: (600.0, 1000)}),
        ("cartpole/mlp/dqn.learning_rate=5e-4", "done", {100: (300.0, 1000), 101: (300.0, 1000)}),
        ("cartpole/cheb4", "done", {100: (100.0, 500)}),
        ("acrobot/mlp", "pending", {100: None}),
    ], sessions=[(900, 2)])
    r = sc.cell_rates(root)
    assert set(r) == {("cartpole", "mlp"), ("cartpole", "cheb4")}
    assert r[("cartpole", "mlp")] == {"core_s": 900.0, "agent_steps": 4000, "jobs": 2}
    assert r[("cartpole", "cheb4")]["core_s"] / r[("cartpole", "cheb4")]["agent_steps"] == 0.2


def test_the_v3_design_counts():
    p = protocol()
    d = p["design"]
    assert all(pc.grid_points(d, e) == 12 for e in d["envs"])
    cells = pc.cells(d)
    # 15 models; fourier_coupled only on MountainCar and Pendulum
    assert len(cells) == 4 * 15 - 2
    plan = pc.planned(d)
    assert sum(r for _, _, r, _ in plan["v3_tune"]) == 58 * 12 * 10
    # tier 1 (7 models): 200 seeds on CartPole and Pendulum, 100 on MountainCar and Acrobot;
    # tier 2 (8 models, fourier_coupled on 2 envs): 50
    assert sum(r for _, _, r, _ in plan["v3"]) == 7 * (200 + 100 + 100 + 200) + 30 * 50
    assert sum(r for _, _, r, _ in plan["v3_wc"]) == 58 * 2 * 10
    steps = {(e, m): s for e, m, _, s in plan["v3"]}
    assert steps[("mountaincar", "mlp")] == 100 * 400_000


def test_cuts_apply_in_order():
    p = protocol()
    c = p["compute"]["cuts"]
    q = pc.with_cut(pc.with_cut(p, c[0]), c[1])
    assert q["design"]["seeds"]["evaluation"]["tier2"] == [0, 39]
    assert "cheb_ln" not in q["design"]["models"] and "B10" not in q["units"]
    assert "cheb_ln" in p["design"]["models"]          # the original is untouched
    r = pc.with_cut(copy.deepcopy(q), c[3])
    assert ("acrobot", "lff") not in [(e, m) for e, m, _ in pc.cells(r["design"])]
    assert ("acrobot", "mlp") in [(e, m) for e, m, _ in pc.cells(r["design"])]
    g = pc.with_cut(r, c[4])
    assert pc.grid_points(g["design"], "cartpole") == 6


def test_rerun_table_is_read():
    rows = pc.rerun_core_hours(os.path.join(ROOT, "results", "v2", "rerun_cf1e0f2", "compute.md"))
    assert rows["v2_tune"] == 2.06 and rows["v2 + v2_shaping"] == 2.57


def test_committed_estimate_regenerates():
    path = os.path.join(ROOT, "experiments", "protocol_v3_compute.md")
    with open(path, encoding="utf-8") as f:
        committed = f.read()
    out = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"plan_compute_{os.getpid()}.md")
    try:
        assert pc.main([PROTOCOL, "--out", out]) == 0
        with open(out, encoding="utf-8") as f:
            assert f.read() == committed, \
                "experiments/protocol_v3_compute.md is stale: rerun scripts/plan_compute.py"
    finally:
        if os.path.exists(out):
            os.remove(out)


def test_an_unmeasured_model_without_an_assumption_is_refused():
    p = protocol()
    p["design"]["models"] = {"rbf": p["design"]["models"]["rbf"]}
    del p["compute"]["cost_assumptions"]["rbf"]
    rates = {"tune": {}, "eval": {}}
    with pytest.raises(pc.InputError, match="cost_assumptions"):
        pc.rate_table(p, rates, {"tune": 1.0, "eval": 1.0})
