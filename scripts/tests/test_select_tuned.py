"""scripts/select_tuned.py: the protocol's per-model selection rule on hand-made tuning sweeps."""

import json
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
import select_tuned  # noqa: E402
from formats import CURVE_HEADER as CURVE, ENVS, EVAL_HEADER as EVAL  # noqa: E402


def run(root, env, model, point, seed, evals, status="completed"):
    """A run folder whose greedy evaluation points have the means `evals`."""
    d = os.path.join(root, env, model, point, f"seed{seed}")
    os.makedirs(d)
    gym_id = ENVS[env]
    config = {"env": gym_id, "seed": seed, "network": {"model": model},
              "budget": {"episodes": 0, "steps": 1000}, "solve": {"threshold": 475}}
    for item in point.split(","):   # the grid point's values, as chdqn sweep sets them
        key, _, value = item.partition("=")
        *path, last = key.split(".")
        node = config
        for part in path:
            node = node.setdefault(part, {})
        node[last] = float(value)
    with open(os.path.join(d, "config.yaml"), "w") as f:
        json.dump(config, f)   # JSON is YAML
    with open(os.path.join(d, "curve.csv"), "w") as f:
        f.write(CURVE + "".join(f"{e},{10 * e},10,10,10,0.05,,,0,0.1\n" for e in range(1, 4)))
    with open(os.path.join(d, "eval.csv"), "w") as f:
        f.write(EVAL + "".join(f"{i},{100 * i},{v},0,{v},{v},20,0.1\n" for i, v in enumerate(evals, 1)))
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump({"status": status, "episodes": 3, "final_eval": evals[-1] if evals else None,
                   "solve_threshold": 475, "env": gym_id, "model": model, "seed": seed,
                   "env_steps": 1000, "final_score": 10.0, "best_avg": None,
                   "solved_at_episode": None, "wall_s": 1.0, "parameters": 100}, f)


def test_picks_the_best_mean_and_breaks_ties_by_median_then_lower_rate(tmp_path):
    root = str(tmp_path / "tune")
    for seed in (100, 101, 102):
        run(root, "cartpole", "mlp", "dqn.learning_rate=2.5e-4", seed, [10, 20, 30])  # mean 20
        run(root, "cartpole", "mlp", "dqn.learning_rate=1e-3", seed, [10, 40, 40 + seed - 100])
    # cheb4: the two rates tie on the mean; the lower median loses, then the lower rate wins.
    for seed, a, b in ((100, 100, 90), (101, 220, 210), (102, 280, 300)):
        run(root, "cartpole", "cheb4", "dqn.learning_rate=5e-4", seed, [a] * 3)
        run(root, "cartpole", "cheb4", "dqn.learning_rate=1e-3", seed, [b] * 3)
    for seed in (100, 101):
        run(root, "cartpole", "mlp_norm", "dqn.learning_rate=5e-4", seed, [7] * 3)
        run(root, "cartpole", "mlp_norm", "dqn.learning_rate=2.5e-4", seed, [7] * 3)
    s = select_tuned.select(root)
    assert s[("cartpole", "mlp")]["choice"] == "dqn.learning_rate=1e-3"
    assert s[("cartpole", "cheb4")]["choice"] == "dqn.learning_rate=5e-4"    # equal means, higher median
    assert s[("cartpole", "mlp_norm")]["choice"] == "dqn.learning_rate=2.5e-4"  # all equal: lower rate
    out = tmp_path / "tuned.yaml"
    text = select_tuned.write(s, root, "greedy_final", str(out))
    assert "cartpole/mlp: {dqn.learning_rate: 1e-3}" in text
    assert "<- chosen" in text


def test_a_diverged_run_loses_and_an_unfinished_sweep_is_refused(tmp_path):
    root = str(tmp_path / "tune")
    run(root, "mountaincar", "mlp", "dqn.learning_rate=1e-3,exploration.decay_steps=25000", 100,
        [-100] * 3, status="diverged")
    run(root, "mountaincar", "mlp", "dqn.learning_rate=1e-3,exploration.decay_steps=50000", 100,
        [-190] * 3)
    s = select_tuned.select(root)
    assert s[("mountaincar", "mlp")]["choice"].endswith("decay_steps=50000")
    run(root, "mountaincar", "cheb4", "dqn.learning_rate=1e-3,exploration.decay_steps=50000", 100,
        [-150] * 3, status="interrupted")
    out = str(tmp_path / "t.yaml")
    r = subprocess.run([sys.executable, os.path.join(HERE, "..", "select_tuned.py"), root, "--out", out],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "have not finished" in r.stderr
    assert not os.path.exists(out)


def test_a_sweep_without_grid_points_is_refused(tmp_path):
    run(str(tmp_path / "x"), "cartpole", "mlp", "p=1", 0, [1])
    os.makedirs(tmp_path / "flat" / "cartpole" / "mlp")
    os.replace(tmp_path / "x" / "cartpole" / "mlp" / "p=1" / "seed0",
               tmp_path / "flat" / "cartpole" / "mlp" / "seed0")  # <env>/<model>/seed<k>: no point
    root = str(tmp_path / "flat")
    with pytest.raises(SystemExit, match="tuning sweep with a grid"):
        select_tuned.select(root)


def test_plan_run_dirs_with_two_key_grid_points():
    import chdqn_results as cr
    two = "r/mc/mlp/lr=1,exploration.decay_steps=2/seed100,r/mc/mlp/lr=1,exploration.decay_steps=2/seed101"
    assert cr.split_run_dirs(two) == ["r/mc/mlp/lr=1,exploration.decay_steps=2/seed100",
                                      "r/mc/mlp/lr=1,exploration.decay_steps=2/seed101"]
    assert cr.split_run_dirs("/tmp/a,/tmp/b") == ["/tmp/a", "/tmp/b"]
    assert cr.split_run_dirs("") == []
