"""Tests of the report scripts on small synthetic sweep folders (no chdqn binary needed): the
YAML reader, the run loader (missing, diverged and torn runs), the claims and a full report
that must regenerate byte-identically.

Run: /usr/bin/python3 -m pytest scripts/tests (ctest runs it as `scripts`).
"""

import filecmp
import glob
import json
import math
import os
import re
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import cells  # noqa: E402
import chdqn_results as cr  # noqa: E402
import formats  # noqa: E402
import metrics as mt  # noqa: E402
import report  # noqa: E402
import report_claims  # noqa: E402
import report_tables  # noqa: E402
import report_text  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
PAPER = os.path.join(ROOT, "experiments", "paper_results.yaml")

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

CURVE_HEADER, EVAL_HEADER = formats.CURVE_HEADER, formats.EVAL_HEADER


def make_run(root, model, seed, level, status="completed", env="cartpole"):
    d = os.path.join(root, env, model, f"seed{seed}")
    os.makedirs(d)
    with open(os.path.join(d, "config.yaml"), "w") as f:
        f.write(CONFIG.format(seed=seed, model=model, basis="none" if model == "mlp" else "chebyshev"))
    returns = np.linspace(10, level, 50)
    steps = np.cumsum(returns.astype(int))
    with open(os.path.join(d, "curve.csv"), "w") as f:
        f.write(CURVE_HEADER)
        for i, r in enumerate(returns):
            loss = "" if i < 3 else "0.5"
            f.write(f"{i + 1},{steps[i]},{r},{r},{int(r)},0.05,{loss},{loss},0,{i * 0.1:.3f}\n")
    with open(os.path.join(d, "eval.csv"), "w") as f:
        f.write(EVAL_HEADER)
        for e in range(10, 51, 10):
            f.write(f"{e},{steps[e - 1]},{level},0,{level},{level},5,1.0\n")
    # as chdqn writes it: best_avg and solved_at_episode null (50 episodes, a 100-episode window)
    summary = {"status": status, "final_score": float(np.mean(returns[-100:])), "final_eval": level,
               "episodes": 50, "env_steps": int(steps[-1]), "wall_s": 12.0,
               "parameters": 4610 if model == "mlp" else 5634, "solved_at_episode": None,
               "env": "CartPole-v1", "model": model, "seed": seed, "best_avg": None,
               "solve_threshold": 475.0}
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump(summary, f)
    return d


def write_plan(root, plan):
    with open(os.path.join(root, "plan.tsv"), "w") as f:
        f.write("# sweep synthetic results/synthetic\n")
        f.write("job\tstatus\tenv\tmodel\tseeds\test_steps\tconfig\trun_dirs\n")
        for model, seeds in plan.items():
            dirs = ",".join(f"results/synthetic/cartpole/{model}/seed{s}" for s in seeds)
            f.write(f"cartpole/{model}\tpending\tcartpole\t{model}\t{','.join(map(str, seeds))}"
                    f"\t25000\tx\t{dirs}\n")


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
    write_plan(root, {"mlp": [0, 1, 2], "cheb4": [0, 1, 2], "cheb8": [0, 1]})
    return root


# ----------------------------------------------------------------------------------- YAML
def test_yaml_reader():
    d = cr.read_yaml(CONFIG.format(seed=3, model="cheb4", basis="chebyshev"))
    assert d["seed"] == 3
    assert d["network"]["hidden"] == [64, 64]
    assert d["network"]["normalize_input"] is False
    assert d["dqn"]["adam_eps"] == 1e-08 and isinstance(d["dqn"]["adam_eps"], float)
    assert d["run_name"] == "{env}/{model}/seed{seed}"
    assert d["normalizer"]["low"][2] == -0.20943951023931953
    assert cr.read_yaml("a: {x: 1, y: [2, 3e9, -1.5E-3]}  # comment\n") == {"a": {"x": 1, "y": [2, 3e9, -1.5e-3]}}
    assert cr.read_yaml("") == {}
    assert cr.read_yaml("v: 1.0.2\nw: 1e\n") == {"v": "1.0.2", "w": "1e"}


def test_every_committed_config_loads_with_numbers_as_numbers():
    paths = glob.glob(os.path.join(ROOT, "results", "*", "*", "*", "seed*", "config.yaml"))
    assert len(paths) > 300
    for p in paths[::7]:
        c = cr.read_yaml_file(p)
        assert isinstance(c["dqn"]["adam_eps"], float) and isinstance(c["dqn"]["learning_rate"], float)
        assert isinstance(c["seed"], int) and isinstance(c["network"]["hidden"], list)


# ---------------------------------------------------------------------------- env names
def test_env_names_live_in_one_table_that_matches_the_cpp_registry():
    # The table is chdqn's (`chdqn formats`, scripts/formats.json; the ctest test `formats`
    # checks it against the binary); here, against the sources, with no build needed.
    assert cr.ENVS is formats.ENVS
    cpp = set()
    for h in glob.glob(os.path.join(ROOT, "src", "envs", "*.h")):
        with open(h, encoding="utf-8") as f:
            cpp |= set(re.findall(r'EnvSpec kSpec\{\.id = "([^"]+)"', f.read()))
    assert cpp == set(cr.ENVS.values()), "scripts/formats.json's envs must be src/envs' ids"
    for py in glob.glob(os.path.join(ROOT, "scripts", "*.py")):
        if os.path.basename(py) == "chdqn_results.py":   # its docstrings' examples
            continue
        with open(py, encoding="utf-8") as f:
            text = f.read()
        for gid in cr.ENVS.values():
            assert gid not in text, f"{py} hard-codes {gid}: use chdqn_results.ENVS"
    assert cr.env_label("CartPole-v1") == "cartpole"
    assert cr.env_label("LunarLander-v3") == "lunarlander"
    assert cr.env_order(["x", "acrobot", "cartpole"]) == ["cartpole", "acrobot", "x"]


# --------------------------------------------------------------------------------- loader
def test_loader_reports_missing_and_diverged(sweep):
    runs = cr.load_sweep(sweep)
    status = {(r.model, r.seed): r.status for r in runs}
    assert status[("cheb4", 2)] == "diverged"
    assert status[("cheb8", 1)] == "missing"
    assert status[("mlp", 0)] == "completed"
    assert len(runs) == 8 and not any(r.excluded for r in runs)


def cut(path, n):
    with open(path, "rb") as f:
        data = f.read()
    with open(path, "wb") as f:
        f.write(data[:len(data) - n])


def rewrite(path, fn):
    with open(path) as f:
        lines = f.read().splitlines(keepends=True)
    with open(path, "w") as f:
        f.write("".join(fn(lines)))


CORRUPTIONS = {
    "torn mid-row": (lambda d: cut(os.path.join(d, "curve.csv"), 7), "curve.csv ends mid-row"),
    "header only": (lambda d: rewrite(os.path.join(d, "curve.csv"), lambda l: l[:1]),
                    "curve.csv has a header and no rows"),
    "empty": (lambda d: open(os.path.join(d, "curve.csv"), "w").close(), "curve.csv is empty"),
    "rows short of the summary": (lambda d: rewrite(os.path.join(d, "curve.csv"), lambda l: l[:-5]),
                                  "curve.csv has 45 rows (last episode 45), summary.json says episodes = 50"),
    "a row written twice": (lambda d: rewrite(os.path.join(d, "curve.csv"), lambda l: l[:30] + l[29:-1]),
                            "curve.csv episodes are not 1..50 (line 31 says 29)"),
    "a short row": (lambda d: rewrite(os.path.join(d, "curve.csv"),
                                      lambda l: l[:10] + ["11,100,5\n"] + l[11:]),
                    "curve.csv line 11 has 3 fields, the header 10"),
    "not a number": (lambda d: rewrite(os.path.join(d, "curve.csv"),
                                       lambda l: l[:5] + [l[5].replace(",0.05,", ",abc,")] + l[6:]),
                     "curve.csv: could not convert"),
    "no curve": (lambda d: os.remove(os.path.join(d, "curve.csv")), "no curve.csv"),
    "eval torn": (lambda d: cut(os.path.join(d, "eval.csv"), 3), "eval.csv ends mid-row"),
    "eval missing": (lambda d: os.remove(os.path.join(d, "eval.csv")),
                     "summary.json has a final evaluation, eval.csv has no rows"),
    "summary unreadable": (lambda d: cut(os.path.join(d, "summary.json"), 10),
                           "summary.json is not JSON"),
}


@pytest.mark.parametrize("case", sorted(CORRUPTIONS))
def test_runs_whose_files_disagree_are_excluded_loudly(sweep, case, capsys):
    corrupt, reason = CORRUPTIONS[case]
    corrupt(os.path.join(sweep, "cartpole", "mlp", "seed1"))
    runs = {(r.model, r.seed): r for r in cr.load_sweep(sweep)}
    bad = runs[("mlp", 1)]
    assert bad.excluded.startswith(reason), bad.excluded
    assert not bad.usable
    assert bad.status == ("unreadable" if case == "summary unreadable" else "completed")
    assert all(r.usable for k, r in runs.items() if k[0] == "mlp" and k != ("mlp", 1))
    if case not in ("torn mid-row", "rows short of the summary", "eval torn"):
        return   # the loader's verdict is what matters; three cases go through the whole report
        # (an unreadable summary.json: test_report_inputs.py)
    out = report.make_report(sweep, paper_path=PAPER, power_sims=2000)
    assert "EXCLUDED" in capsys.readouterr().err
    md = open(os.path.join(out, "report.md")).read()
    assert "## Excluded runs" in md and f"`cartpole/mlp/seed1`: {reason}" in md
    assert "1 excluded (files disagree with summary.json)" in md
    table = open(os.path.join(out, "table_cartpole.md")).read()
    assert f"mlp seed 1: **excluded**: {reason}" in table
    assert "| mlp | 4610 | 2/3 |" in table
    s = json.load(open(os.path.join(out, "stats.json")))
    assert s["cells"]["cartpole"]["mlp"]["n"] == 2
    assert s["excluded"]["cartpole/mlp/seed1"].startswith(reason)


# --------------------------------------------------------------------------------- report
def test_report_end_to_end(sweep):
    out = report.make_report(sweep, paper_path=PAPER, power_sims=2000)
    for name in ("report.md", "table_cartpole.md", "table_cartpole.tex", "curves_cartpole.png",
                 "curves_cartpole.pdf", "profile_cartpole.png", "metrics_cartpole.md",
                 "pairwise_cartpole.md", "pairwise_cartpole_last100.md", "table1.md", "table1.tex",
                 "table2.md", "paper_comparison.md", "verdicts_paper_performance.md",
                 "sensitivity_paper_performance.tex", "power.md", "stats.json"):
        assert os.path.exists(os.path.join(out, name)), name
    table = open(os.path.join(out, "table_cartpole.md")).read()
    assert "cheb4 seed 2: **diverged**" in table
    assert "cheb8 seed 1: **missing**" in table
    assert "| cheb4 | 5634 | 2/3 |" in table
    assert "n = 2: 0 per side" in table and "n = 3: 0 per side" in table
    s = json.load(open(os.path.join(out, "stats.json")))
    mlp = s["cells"]["cartpole"]["mlp"]
    assert mlp["n"] == 3
    assert math.isclose(mlp["metrics"]["last100"]["mean"],
                        np.mean([np.mean(np.linspace(10, l, 50)) for l in (100, 120, 140)]))
    assert mlp["metrics"]["greedy_final"]["values"] == [100, 120, 140]
    cheb4 = s["cells"]["cartpole"]["cheb4"]
    assert cheb4["vs_baseline"]["p_x_gt_y"] == 1.0       # both cheb4 runs beat every mlp run
    assert cheb4["vs_baseline"]["p"] == pytest.approx(0.2)   # 2 vs 3: 2 / C(5, 2)
    fam = s["families"]["paper_performance"]
    claim = fam["claims"]["cartpole_n4_beats_mlp"]
    assert claim["verdict"] == "inconclusive"             # 3 vs 3 runs can never reach 0.05
    # the claim's test counts the diverged cheb4 run as its worst score (docs/protocol.md,
    # Amendments): 3 vs 3, the two completed runs beat every mlp run, the diverged one none
    g = claim["metrics"]["greedy_final"]
    assert g["n"] == [3, 3] and g["p_x_gt_y"] == pytest.approx(6 / 9)
    assert g["p"] == pytest.approx(0.7)                   # 2 P(U >= 6) = 2 x 7/20
    assert "diverged (ranked worst): cheb4 1, mlp 0" in g["measured"]
    assert fam["family_size"] == 3                         # the three CartPole claims
    assert "mountaincar_cheb4_beats_mlp" in fam["not_run"]
    assert "ablation_controls" not in s["families"]
    pw = open(os.path.join(out, "pairwise_cartpole.md")).read()
    assert "| cheb4 | 1.00 [1.00, 1.00] | - |" in pw        # p = 0.2: no mark
    v = open(os.path.join(out, "verdicts_paper_performance.md")).read()
    assert "CartPole: Ch-DQN N=4 outperforms" in v and "**inconclusive**" in v
    sens = open(os.path.join(out, "sensitivity_paper_performance.md")).read()
    assert "greedy final (P) | last 100 (S) | best 100 (S) | last 50 | whole run | greedy AUC" in sens
    tex = open(os.path.join(out, "table_cartpole.tex")).read()
    assert "\\toprule" in tex and "\\bottomrule" in tex
    t1 = open(os.path.join(out, "table1.md")).read()
    assert "| learning rate | 0.00025 |" in t1
    t2 = open(os.path.join(out, "table2.md")).read()
    assert "| CartPole-v1 | mlp | 4610 | 4610 | matches |" in t2
    comp = open(os.path.join(out, "paper_comparison.md")).read()
    assert "alpha = 0.05, family-wise" in comp and "## Power" in comp


def test_report_regenerates_byte_identically(sweep, tmp_path):
    a = report.make_report(sweep, str(tmp_path / "a"), paper_path=PAPER, power_sims=2000)
    b = report.make_report(sweep, str(tmp_path / "b"), paper_path=PAPER, power_sims=2000)
    names = sorted(os.listdir(a))
    assert names == sorted(os.listdir(b)) and len(names) > 25
    match, mismatch, errors = filecmp.cmpfiles(a, b, names, shallow=False)
    assert not mismatch and not errors


def test_a_cell_without_completed_runs_gives_no_data(sweep):
    for seed in (0, 1, 2):
        path = os.path.join(sweep, "cartpole", "cheb4", f"seed{seed}", "summary.json")
        summary = json.load(open(path))
        summary["status"] = "interrupted"
        json.dump(summary, open(path, "w"))
    out = report.make_report(sweep, paper_path=PAPER, power_sims=2000)
    s = json.load(open(os.path.join(out, "stats.json")))
    claim = s["families"]["paper_performance"]["claims"]["cartpole_n4_beats_mlp"]
    assert claim["verdict"] == "no data" and claim["robust"] == "n/a"
    assert s["families"]["paper_performance"]["family_size"] == 1      # only mlp vs cheb8 left
    table = open(os.path.join(out, "table_cartpole.md")).read()
    assert "cheb4 seeds 0-2: **interrupted** (not in the statistics)" in table


def test_seed_ranges_collapse_consecutive_seeds():
    assert report_text.seed_ranges([3]) == "3"
    assert report_text.seed_ranges([10, 0, 1, 2, 3, 7, 9]) == "0-3, 7, 9-10"
    assert report_text.seed_ranges(list(range(30))) == "0-29"


def test_a_claims_file_without_numbers_still_shows_the_papers(sweep, tmp_path):
    claims = {k: v for k, v in report.cr.read_yaml_file(PAPER).items()
              if k in ("families", "margin")}
    path = tmp_path / "claims.yaml"
    path.write_text(json.dumps(claims))
    out = report.make_report(sweep, str(tmp_path / "r"), paper_path=str(path), power_sims=2000)
    table2 = open(os.path.join(out, "table2.md")).read()
    row = next(line for line in table2.splitlines() if line.startswith("| CartPole-v1 | mlp |"))
    assert row.split("|")[4].strip() == "4610"      # the paper's Table 2 column
    scores = open(os.path.join(out, "paper_scores.md")).read()
    assert "250.5" in scores and "347.9" in scores
    alone = report.make_report(sweep, str(tmp_path / "n"), paper_path=str(path), power_sims=2000,
                               numbers_path=None)
    assert "250.5" not in open(os.path.join(alone, "paper_scores.md")).read()


def test_report_on_an_empty_folder_fails_clearly(tmp_path):
    with pytest.raises(SystemExit, match="no run folders"):
        report.make_report(str(tmp_path))


def test_a_torn_plan_is_named_with_its_line_and_exits_2(sweep, monkeypatch, capsys):
    with open(os.path.join(sweep, "plan.tsv"), "w") as f:
        f.write("# sweep s x\njob\tstatus\tenv\tmodel\tseeds\trun_dirs\ncartpole/mlp\tdone\n")
    monkeypatch.setattr(sys, "argv", ["report.py", sweep])
    with pytest.raises(SystemExit) as e:
        report.main()
    assert e.value.code == 2
    assert "plan.tsv: line 3: 2 columns, the header has 6" in capsys.readouterr().err


def family_of(claim, measure="efficiency"):
    return {"f": {"title": "t", "measure": measure, "claims": {"c": dict(claim, text="claim")}}}


def solve_at(d, episode, window=10):
    """Makes the run folder `d` (make_run's) solve in training at `episode`, as chdqn would
    record it with a `window`-episode solve window: returns of 500 from episode
    episode - window + 1 on, the config's solve.window and the summary's numbers to match."""
    returns = [float(line.split(",")[2]) for line in open(os.path.join(d, "curve.csv")).readlines()[1:]]
    returns = [500.0 if i + 1 > episode - window else r for i, r in enumerate(returns)]

    def row(line, r):
        f = line.split(",")
        f[2] = f[3] = str(r)
        return ",".join(f)
    rewrite(os.path.join(d, "curve.csv"),
            lambda l: l[:1] + [row(x, r) for x, r in zip(l[1:], returns)])
    rewrite(os.path.join(d, "config.yaml"),
            lambda l: [x.replace("  window: 100", f"  window: {window}") for x in l])
    path = os.path.join(d, "summary.json")
    summary = json.load(open(path))
    means = np.convolve(returns, np.ones(window), "valid") / window
    summary.update(solve_window=window, solved_at_episode=episode, best_avg=float(means.max()),
                   final_score=float(np.mean(returns[-100:])))
    json.dump(summary, open(path, "w"))


def test_solve_faster_claim_checks_the_stated_size(tmp_path):
    root = str(tmp_path / "s")
    os.makedirs(root)
    for seed in range(6):
        make_run(root, "mlp", seed, 100 + seed)
        d = make_run(root, "cheb4", seed, 300 + seed)
        solve_at(d, 30 + seed if seed < 5 else 45)
        # cheb4's greedy evaluations reach the threshold at episode 20
        rewrite(os.path.join(d, "eval.csv"),
                lambda l: l[:2] + [l[2].replace(f",{300 + seed},0,{300 + seed},{300 + seed},",
                                                ",480,0,480,480,")] + l[3:])
    scores = report_tables.sweep_scores(cells.load(root).groups())
    claim = {"env": "cartpole", "kind": "better", "x": "cheb4", "y": "mlp"}
    j = report_claims.judge_families(family_of(claim), scores)["f"]["claims"]["c"]
    assert j["metrics"]["first_eval_solve"]["verdict"] == "reproduced"     # 6 vs 6 separated
    assert j["metrics"]["solve_episode"]["verdict"] == "reproduced"
    assert j["robust"] == "robust"
    j = report_claims.judge_families(family_of(dict(claim, x_within=50)), scores)["f"]["claims"]["c"]
    assert j["verdict"] == "reproduced" and j["metrics"]["solve_episode"]["verdict"] == "reproduced"
    j = report_claims.judge_families(family_of(dict(claim, x_within=40)), scores)["f"]["claims"]["c"]
    assert j["verdict"] == "reproduced"                                    # greedy: all at 20
    late = j["metrics"]["solve_episode"]
    assert late["verdict"] == "direction reproduced, size not"
    assert "1/6 cheb4 runs over 40" in late["measured"]
    assert j["robust"] == "not robust"
    j = report_claims.judge_families(family_of(dict(claim, kind="less_std")), scores)["f"]["claims"]["c"]
    assert set(j["metrics"]) == {"first_eval_solve", "solve_episode", "greedy_auc"}


def test_a_diverged_run_ranks_worst_in_every_test_and_breaks_a_stated_size():
    """docs/protocol.md, Amendments: a diverged run is its model's worst score, not dropped."""
    n = 8
    def cell(v):
        return {m: np.full(n, float(v)) for m in mt.METRICS}
    scores = {"cartpole": {"cheb4": cell(10), "mlp": cell(0)}}
    claim = {"env": "cartpole", "kind": "better", "x": "cheb4", "y": "mlp"}
    judge = lambda c, d, measure="performance": report_claims.judge_families(
        family_of(c, measure), scores, diverged=d)["f"]["claims"]["c"]
    assert judge(claim, {})["verdict"] == "reproduced"
    # half of X's runs diverged: P(X > Y) = 1/2 (8 wins, 8 losses), no longer reproduced
    j = judge(claim, {("cartpole", "cheb4"): n})
    first = j["metrics"][mt.MEASURES["performance"]["primary"]]
    assert first["n"] == [2 * n, n] and first["p_x_gt_y"] == 0.5
    assert j["verdict"] == "inconclusive"
    assert "diverged (ranked worst): cheb4 8, mlp 0" in first["measured"]
    # Y's diverged runs count against Y
    j = judge(dict(claim, x="mlp", y="cheb4"), {("cartpole", "cheb4"): n})
    assert j["metrics"][mt.MEASURES["performance"]["primary"]]["p_x_gt_y"] == 0.5
    # a stated size: one diverged X run means not every X run solved within it
    speed = dict(claim, x_within=100)
    scores["cartpole"] = {"cheb4": cell(5), "mlp": cell(50)}   # episodes: lower is better
    assert judge(speed, {}, "efficiency")["verdict"] == "reproduced"
    j = judge(speed, {("cartpole", "cheb4"): 1}, "efficiency")
    assert j["verdict"] == "direction reproduced, size not"
    assert "1/9 cheb4 runs over 100" in j["metrics"]["first_eval_solve"]["measured"]


def test_unknown_claim_kind_is_an_error(sweep):
    scores = report_tables.sweep_scores(cells.load(sweep).groups())
    with pytest.raises(SystemExit, match="claim kind 'greater'"):
        report_claims.judge_families(family_of({"env": "cartpole", "kind": "greater", "x": "cheb4",
                                         "y": "mlp"}, "performance"), scores)


def test_committed_claims_file_is_well_formed():
    paper = cr.read_yaml_file(PAPER)
    ids = []
    for fid, fam in paper["families"].items():
        assert fam["measure"] in ("performance", "efficiency") and fam["title"]
        for cid, c in fam["claims"].items():
            ids.append(cid)
            assert c["kind"] in report_claims.KINDS and c["env"] in cr.ENVS and c["x"] != c["y"]
            assert c["text"] and ("x_within" not in c or fam["measure"] == "efficiency")
    assert len(ids) == len(set(ids))


def test_each_sweep_is_judged_by_the_claims_declared_for_it(tmp_path):
    protocol = os.path.join(ROOT, "experiments", "protocol_v2.yaml")
    assert report.claims_file_for("results/v2") == os.path.normpath(protocol)
    assert report.claims_file_for("/some/where/v2_shaping/") == os.path.normpath(protocol)
    assert report.claims_file_for("results/paper10") == os.path.normpath(PAPER)
    index = report.cr.read_yaml_file(report.CLAIMS_INDEX)
    for name in [None] + list(index["sweeps"]):       # every entry names a file that is there
        path = report.claims_file_for(name or "results/not_listed")
        assert os.path.isfile(path), path
        assert "families" in report.cr.read_yaml_file(path)
    own = tmp_path / "claims.yaml"
    own.write_text("default: a.yaml\nsweeps: {mine: b.yaml}\n")
    assert report.claims_file_for("x/mine", str(own)) == str(tmp_path / "b.yaml")
    assert report.claims_file_for("x/other", str(own)) == str(tmp_path / "a.yaml")
