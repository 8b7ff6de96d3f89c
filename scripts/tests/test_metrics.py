"""Tests of scripts/metrics.py: each metric on a hand-made run whose answer is known, and the
training metrics against what chdqn itself wrote into every committed summary.json."""

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import chdqn_results as cr  # noqa: E402
import metrics as mt  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def hand_made_run(returns, evals, solved_at=None, budget=None, threshold=475.0):
    """A Run built in memory: returns per episode, evals = [(episode, eval_mean)]."""
    returns = np.asarray(returns, dtype=float)
    run = cr.Run(path="x", env="cartpole", model="mlp", seed=0, status="completed")
    run.curve = {"episode": np.arange(1, returns.size + 1, dtype=float), "return": returns}
    run.evals = {"episode": np.array([e for e, _ in evals], float),
                 "eval_mean": np.array([v for _, v in evals], float)}
    run.config = {"budget": {"episodes": budget if budget is not None else returns.size},
                  "solve": {"threshold": threshold}}
    run.summary = {"solved_at_episode": solved_at, "episodes": int(returns.size)}
    return run


def test_training_metrics():
    r = np.arange(1, 301, dtype=float)            # returns 1..300
    run = hand_made_run(r, [(100, 10.0)])
    assert mt.last100(run) == np.mean(r[-100:]) == 250.5
    assert mt.last50(run) == 275.5
    assert mt.whole_run(run) == 150.5
    assert mt.best100(run) == 250.5                # increasing: the last window is the best
    bump = np.concatenate([np.full(50, 0.0), np.full(100, 200.0), np.full(150, 0.0)])
    run = hand_made_run(bump, [(100, 10.0)])
    assert mt.best100(run) == 200.0
    assert mt.last100(run) == 0.0
    short = hand_made_run([1.0, 2.0, 3.0], [(3, 1.0)])
    assert mt.best100(short) == 2.0 and mt.last100(short) == 2.0


def test_greedy_metrics():
    run = hand_made_run(np.zeros(500), [(50, 10.0), (100, 500.0), (150, 200.0), (200, 300.0),
                                        (250, 400.0)])
    assert mt.greedy_final(run) == 300.0          # mean of 200, 300, 400
    assert mt.greedy_auc(run) == 282.0            # mean of all five points
    assert mt.first_eval_solve(run) == 100.0      # 500 >= 475 at episode 100
    one = hand_made_run(np.zeros(10), [(10, 42.0)])
    assert mt.greedy_final(one) == 42.0 and mt.greedy_auc(one) == 42.0


def test_episode_metrics_count_never_as_budget_plus_one():
    run = hand_made_run(np.zeros(2000), [(100, -150.0), (200, -120.0)], solved_at=None,
                        threshold=-110.0)
    assert mt.solve_episode(run) == 2001.0
    assert mt.first_eval_solve(run) == 2001.0
    run = hand_made_run(np.zeros(2000), [(100, -150.0), (200, -105.0)], solved_at=1234,
                        threshold=-110.0)
    assert mt.solve_episode(run) == 1234.0
    assert mt.first_eval_solve(run) == 200.0
    assert mt.solved_in_training(run) and mt.solved_greedy(run)
    assert mt.oriented([1234.0, 2001.0], "solve_episode").tolist() == [-1234.0, -2001.0]
    assert mt.is_episodes("solve_episode") and not mt.is_episodes("greedy_auc")


def test_a_step_budget_never_solved_is_infinite():
    """With a budget in steps, runs end at different episodes: budget + 1 would let an
    unsolved run (episode 143) look faster than a solved one (episode 150)."""
    run = hand_made_run(np.zeros(142), [(142, 20.0)], solved_at=None)
    run.config["budget"] = {"episodes": 0, "steps": 2500}
    assert mt.solve_episode(run) == math.inf and mt.first_eval_solve(run) == math.inf
    assert not mt.solved_in_training(run) and not mt.solved_greedy(run)
    assert mt.oriented([1.0], "last100").tolist() == [1.0]


def test_no_evaluations_give_nan():
    run = hand_made_run(np.zeros(10), [])
    assert math.isnan(mt.greedy_final(run)) and math.isnan(mt.greedy_auc(run))


def test_measures_name_known_metrics():
    for measure in mt.MEASURES:
        names = [m for m, _ in mt.measure_metrics(measure)]
        assert names[0] == mt.MEASURES[measure]["primary"]
        assert len(set(names)) == len(names) and all(n in mt.METRICS for n in names)
    assert mt.MEASURES["performance"]["primary"] == "greedy_final"


@pytest.mark.parametrize("sweep", ["paper", "paper10", "ablations"])
def test_training_metrics_agree_with_chdqns_summaries(sweep):
    """last100 is chdqn's final_score and best100 its best_avg (both rounded to 0.01) for every
    committed run; greedy_final's last point is its final_eval."""
    runs = cr.load_sweep(os.path.join(ROOT, "results", sweep))
    assert runs and all(r.usable for r in runs)
    for r in runs:
        assert mt.last100(r) == pytest.approx(r.summary["final_score"], abs=0.006), r.path
        assert mt.best100(r) == pytest.approx(r.summary["best_avg"], abs=0.006), r.path
        assert r.evals["eval_mean"][-1] == r.summary["final_eval"]
        assert mt.solve_episode(r) == (r.summary["solved_at_episode"] or r.budget_episodes + 1)
