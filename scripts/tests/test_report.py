"""Tests of the report scripts on a small synthetic sweep folder (no chdqn binary needed):
statistics against hand-computed values, the YAML subset reader, and a report over runs that
include a missing and a diverged one - reported, not dropped, and no crash.

Run: /usr/bin/python3 -m pytest scripts/tests (ctest runs it as `scripts`).
"""

import json
import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import chdqn_results as cr  # noqa: E402
import report  # noqa: E402
import stats  # noqa: E402

CONFIG = """# Resolved by chdqn
env: CartPole-v1
seed: {seed}
run_name: "{{env}}/{{model}}/seed{{seed}}"
out_dir: results/synthetic
network:
  model: {model}
  basis: {basis}
  degree: 4
  hidden: [64, 64]
  activation: relu
  normalize_input: false
  match_chebyshev_parameters: false
normalizer:
  low: [-2.4, -3, -0.20943951023931953, -3.5]
  high: [2.4, 3, 0.20943951023931953, 3.5]
dqn:
  gamma: 0.99
  learning_rate: 0.00025
  adam_beta1: 0.9
  adam_beta2: 0.999
  adam_eps: 1e-08
  batch_size: 64
  replay_capacity: 50000
  target_update_every: 500
  learning_starts: 1000
  train_every: 1
  loss: mse
  huber_delta: 1
  max_grad_norm: 0
exploration:
  epsilon_start: 1
  epsilon_end: 0.05
  decay_steps: 10000
budget:
  episodes: 50
  steps: 0
evaluation:
  every_episodes: 10
  episodes: 5
checkpoint:
  every_episodes: 10
reward_shaping:
  kind: none
  coef: 0
solve:
  threshold: 475
  window: 100
score_window: 100
threads: 1
"""


def make_run(root, model, seed, level, status="completed"):
    d = os.path.join(root, "cartpole", model, f"seed{seed}")
    os.makedirs(d)
    with open(os.path.join(d, "config.yaml"), "w") as f:
        f.write(CONFIG.format(seed=seed, model=model, basis="none" if model == "mlp" else "chebyshev"))
    returns = np.linspace(10, level, 50)
    with open(os.path.join(d, "curve.csv"), "w") as f:
        f.write("episode,env_steps,return,shaped_return,length,epsilon,mean_loss,mean_q,clamp_fraction,wall_s\n")
        steps = 0
        for i, r in enumerate(returns):
            steps += int(r)
            loss = "" if i < 3 else "0.5"
            f.write(f"{i + 1},{steps},{r},{r},{int(r)},0.05,{loss},{loss},0,{i * 0.1:.3f}\n")
    with open(os.path.join(d, "eval.csv"), "w") as f:
        f.write("episode,env_steps,eval_mean,eval_std,eval_min,eval_max,eval_episodes,wall_s\n")
        f.write(f"50,{steps},{level},0,{level},{level},5,1.0\n")
    summary = {"status": status, "final_score": float(np.mean(returns[-100:])), "final_eval": level,
               "episodes": 50, "env_steps": steps, "wall_s": 12.0, "parameters": 4610 if model == "mlp" else 5634,
               "solved_at_episode": None, "env": "CartPole-v1", "model": model, "seed": seed}
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump(summary, f)
    return d


@pytest.fixture
def sweep(tmp_path):
    root = str(tmp_path / "synthetic")
    os.makedirs(root)
    for seed, level in enumerate([100, 120, 140]):
        make_run(root, "mlp", seed, level)
    for seed, level in enumerate([200, 220]):
        make_run(root, "cheb4", seed, level)
    make_run(root, "cheb4", 2, 50, status="diverged")
    # cheb8: one completed run, one planned but never run (missing).
    make_run(root, "cheb8", 0, 90)
    with open(os.path.join(root, "plan.tsv"), "w") as f:
        f.write(f"# sweep synthetic results/synthetic\n")
        f.write("job\tstatus\tenv\tmodel\tseeds\test_steps\tconfig\trun_dirs\n")
        for model in ("mlp", "cheb4", "cheb8"):
            dirs = ",".join(f"results/synthetic/cartpole/{model}/seed{s}" for s in range(3 if model != "cheb8" else 2))
            seeds = "0,1,2" if model != "cheb8" else "0,1"
            f.write(f"cartpole/{model}\tpending\tcartpole\t{model}\t{seeds}\t25000\tx\t{dirs}\n")
    return root


def test_simple_yaml_reader():
    d = cr.read_simple_yaml(CONFIG.format(seed=3, model="cheb4", basis="chebyshev"))
    assert d["seed"] == 3
    assert d["network"]["hidden"] == [64, 64]
    assert d["network"]["normalize_input"] is False
    assert d["dqn"]["adam_eps"] == 1e-08
    assert d["run_name"] == "{env}/{model}/seed{seed}"
    assert d["normalizer"]["low"][2] == -0.20943951023931953
    assert cr.read_simple_yaml("a: {x: 1, y: [2, 3]}  # comment\n") == {"a": {"x": 1, "y": [2, 3]}}


def test_iqm_and_trim_mean():
    assert stats.iqm([1, 2, 3, 4]) == 2.5           # drops 1 of 4 at each end
    assert stats.iqm([0, 1, 2, 3, 4, 5, 6, 100]) == 3.5
    assert stats.iqm([5, 7, 9]) == 7.0              # 3 runs: nothing trimmed


def test_probability_of_improvement():
    assert stats.prob_improvement_one([2, 3], [1, 1]) == 1.0
    assert stats.prob_improvement_one([1, 1], [1, 1]) == 0.5   # ties count 1/2
    assert stats.prob_improvement_one([1, 3], [2, 2]) == 0.5
    rng = np.random.default_rng(0)
    p, ci = stats.prob_improvement([[10, 11, 12]], [[1, 2, 3]], rng)
    assert p == 1.0 and ci == (1.0, 1.0) and stats.verdict(p, ci) == "better"
    p, ci = stats.prob_improvement([[1, 5, 9]], [[2, 4, 8]], rng)
    assert stats.verdict(p, ci) == "inconclusive"
    assert ci[0] <= p <= ci[1]


def test_bootstrap_ci_covers_the_mean():
    rng = np.random.default_rng(1)
    x = rng.normal(5.0, 1.0, size=200)
    lo, hi = stats.bootstrap_ci(x, np.mean, rng)
    assert lo < 5.0 < hi and hi - lo < 0.5
    lo, hi = stats.stratified_bootstrap_ci([x[:100], x[100:] + 10], stats.iqm, rng)
    assert lo < stats.iqm(np.concatenate([x[:100], x[100:] + 10])) < hi


def test_performance_profile_and_moving_average():
    rng = np.random.default_rng(0)
    frac, lo, hi = stats.performance_profile([1, 2, 3, 4], [0, 2.5, 10], rng)
    assert list(frac) == [1.0, 0.5, 0.0]
    assert np.all(lo <= frac) and np.all(frac <= hi)
    assert list(stats.moving_average([1, 3, 5, 7], 2)) == [1, 2, 4, 6]


def test_loader_reports_missing_and_diverged(sweep):
    runs = cr.load_sweep(sweep)
    status = {(r.model, r.seed): r.status for r in runs}
    assert status[("cheb4", 2)] == "diverged"
    assert status[("cheb8", 1)] == "missing"
    assert status[("mlp", 0)] == "completed"
    assert len(runs) == 8


def test_report_end_to_end(sweep):
    out = report.make_report(sweep, paper_path=os.path.join(os.path.dirname(__file__), "..", "..",
                                                             "experiments", "paper_results.yaml"))
    for name in ("report.md", "table_cartpole.md", "table_cartpole.tex", "curves_cartpole.png",
                 "curves_cartpole.pdf", "profile_cartpole.png", "table1.md", "table1.tex",
                 "table2.md", "paper_comparison.md", "stats.json"):
        assert os.path.exists(os.path.join(out, name)), name
    table = open(os.path.join(out, "table_cartpole.md")).read()
    assert "cheb4 seed 2: **diverged**" in table
    assert "cheb8 seed 1: **missing**" in table
    assert "| cheb4 | 5634 | 2/3 |" in table
    s = json.load(open(os.path.join(out, "stats.json")))
    mlp = s["cells"]["cartpole"]["mlp"]
    assert mlp["n"] == 3
    assert math.isclose(mlp["mean"], np.mean([np.mean(np.linspace(10, l, 50)) for l in (100, 120, 140)]))
    cheb4 = s["cells"]["cartpole"]["cheb4"]
    assert cheb4["p_vs_baseline"] == 1.0          # both completed cheb4 runs beat every mlp run
    assert s["claims"]["cartpole_n4_beats_mlp"]["verdict"] == "reproduced"
    assert s["claims"]["mountaincar_cheb4_beats_mlp"]["verdict"] == "not run"
    pw = open(os.path.join(out, "pairwise_cartpole.md")).read()
    assert "| cheb4 | 1.00 [1.00, 1.00] ▲ | - |" in pw
    assert s["pairwise"]["cartpole"]["mlp>cheb4"]["verdict"] == "worse"
    tex = open(os.path.join(out, "table_cartpole.tex")).read()
    assert "\\toprule" in tex and "\\bottomrule" in tex
    t1 = open(os.path.join(out, "table1.md")).read()
    assert "| learning rate | 0.00025 |" in t1
    t2 = open(os.path.join(out, "table2.md")).read()
    assert "| CartPole-v1 | mlp | 4610 | 4610 | matches |" in t2


def test_report_on_an_empty_folder_fails_clearly(tmp_path):
    with pytest.raises(SystemExit, match="no run folders"):
        report.make_report(str(tmp_path))


def test_solve_faster_claim_checks_the_stated_size(sweep):
    for seed, episode in ((0, 30), (1, 45)):
        path = os.path.join(sweep, "cartpole", "cheb4", f"seed{seed}", "summary.json")
        summary = json.load(open(path))
        summary["solved_at_episode"] = episode
        json.dump(summary, open(path, "w"))
    groups = cr.group(cr.load_sweep(sweep))
    claim = {"env": "cartpole", "kind": "solve_faster", "x": "cheb4", "y": "mlp"}
    assert report.judge_claim(claim, groups)["verdict"] == "reproduced"
    assert report.judge_claim(dict(claim, x_within=50), groups)["verdict"] == "reproduced"
    late = report.judge_claim(dict(claim, x_within=40), groups)
    assert late["verdict"] == "direction reproduced; size not (1/2 cheb4 runs need more than 40 episodes)"
    assert "2/2 solved, mean 38 episodes" in late["measured"]
