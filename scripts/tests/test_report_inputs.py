"""The report against run folders that lie ([RUNS2] 18-20): numbers that disagree with their
summary.json, files that cannot be read, runs whose config.yaml names another place in the
sweep. Each run is either used with every one of its numbers, or left out by name with the
reason (excluded, or unreadable); nothing is silently dropped, moved or counted.

Run: /usr/bin/python3 -m pytest scripts/tests (ctest runs it as `scripts`).
"""

import json
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import cells  # noqa: E402
import chdqn_results as cr  # noqa: E402
import metrics as mt  # noqa: E402
import report  # noqa: E402
from test_report import PAPER, make_run, rewrite, solve_at, sweep, write_plan  # noqa: E402,F401

VICTIM = os.path.join("cartpole", "mlp", "seed1")


def edit_json(path, **changes):
    data = json.load(open(path))
    data.update(changes)
    json.dump(data, open(path, "w"))


def drop_key(path, key):
    data = json.load(open(path))
    del data[key]
    json.dump(data, open(path, "w"))


def set_field(path, line, field, value):
    """Sets field `field` (0-based) of line `line` (1-based, the header is line 1) of a CSV."""
    def fn(lines):
        f = lines[line - 1].rstrip("\n").split(",")
        f[field] = value
        return lines[:line - 1] + [",".join(f) + "\n"] + lines[line:]
    rewrite(path, fn)


def write_bytes(path, data):
    with open(path, "wb") as f:
        f.write(data)


def loaded(root):
    return {os.path.relpath(r.path, root): r for r in cr.load_sweep(root)}


def report_of(root, out=None):
    out = report.make_report(root, out, paper_path=PAPER, power_sims=500, jobs=1)
    md = open(os.path.join(out, "report.md"), encoding="utf-8").read()
    table = open(os.path.join(out, "table_cartpole.md"), encoding="utf-8").read()
    return out, md, table, json.load(open(os.path.join(out, "stats.json")))


def assert_n_is_what_is_used(stats_json):
    """Every n the report states is the number of values behind each metric's numbers."""
    for env, models in stats_json["cells"].items():
        for model, cell in models.items():
            for name, m in cell["metrics"].items():
                assert len(m["values"]) == cell["n"], (env, model, name, cell["n"], m["values"])


# ------------------------------------------------------------------ 18: numbers and summary.json
CURVE, EVAL, SUMMARY = "curve.csv", "eval.csv", "summary.json"
RETURN, EVAL_MEAN = 2, 2   # their columns in curve.csv and eval.csv

NUMBERS = {   # case: (how the victim's files are changed, the reason it is excluded with)
    "a NaN return": (lambda d: set_field(os.path.join(d, CURVE), 12, RETURN, "nan"),
                     "curve.csv line 12: return is nan"),
    "an empty return": (lambda d: set_field(os.path.join(d, CURVE), 12, RETURN, ""),
                        "curve.csv line 12: return is nan"),
    "an infinite return": (lambda d: set_field(os.path.join(d, CURVE), 30, RETURN, "inf"),
                           "curve.csv line 30: return is inf"),
    "a return past float range": (lambda d: set_field(os.path.join(d, CURVE), 30, RETURN, "1e999"),
                                  "curve.csv line 30: return is inf"),
    "a return of 1e308": (lambda d: set_field(os.path.join(d, CURVE), 30, RETURN, "1e308"),
                          "summary.json's final_score is 65.0, the mean of curve.csv's last 100 "
                          "returns 2e+306"),
    "final_score edited": (lambda d: edit_json(os.path.join(d, SUMMARY), final_score=99.5),
                           "summary.json's final_score is 99.5"),
    "best_avg without a full window": (lambda d: edit_json(os.path.join(d, SUMMARY), best_avg=70.0),
                                       "summary.json's best_avg is 70.0, curve.csv's best 100-episode "
                                       "mean None"),
    "solved without reaching the threshold": (
        lambda d: edit_json(os.path.join(d, SUMMARY), solved_at_episode=40),
        "summary.json's solved_at_episode is 40"),
    "solved later than the curve says": (
        lambda d: (solve_at(d, 30), edit_json(os.path.join(d, SUMMARY), solved_at_episode=35)),
        "summary.json's solved_at_episode is 35, curve.csv's 10-episode mean first reaches 475 at "
        "episode 30"),
    "never solved, though the curve says so": (
        lambda d: (solve_at(d, 30), edit_json(os.path.join(d, SUMMARY), solved_at_episode=None)),
        "summary.json's solved_at_episode is None"),
    "a threshold the config does not have": (
        lambda d: edit_json(os.path.join(d, SUMMARY), solve_threshold=195.0),
        "summary.json's solve_threshold is 195, config.yaml's solve.threshold 475"),
    "a NaN greedy mean": (lambda d: set_field(os.path.join(d, EVAL), 3, EVAL_MEAN, "nan"),
                          "eval.csv line 3: eval_mean is nan"),
    "an empty greedy mean": (lambda d: set_field(os.path.join(d, EVAL), 3, EVAL_MEAN, ""),
                             "eval.csv line 3: eval_mean is nan"),
    "a greedy mean of 1e308": (lambda d: set_field(os.path.join(d, EVAL), 3, EVAL_MEAN, "1e308"),
                               "eval.csv line 3: eval_mean 1e+308 outside its eval_min 120"),
    "final_eval edited": (lambda d: edit_json(os.path.join(d, SUMMARY), final_eval=119.0),
                          "summary.json's final_eval is 119.0, eval.csv's last eval_mean 120"),
    "final_eval null beside evaluations": (lambda d: edit_json(os.path.join(d, SUMMARY), final_eval=None),
                                           "summary.json's final_eval is null, eval.csv has 5 rows"),
    "an evaluation written twice": (lambda d: rewrite(os.path.join(d, EVAL), lambda l: l[:3] + l[2:-1]),
                                    "eval.csv line 4: env step"),
    "completed without evaluations": (
        lambda d: (rewrite(os.path.join(d, EVAL), lambda l: l[:1]),
                   edit_json(os.path.join(d, SUMMARY), final_eval=None)),
        "completed, but eval.csv has no rows"),
    "completed short of its budget": (
        lambda d: (rewrite(os.path.join(d, CURVE), lambda l: l[:-5]),
                   rewrite(os.path.join(d, EVAL), lambda l: l[:-1]),
                   edit_json(os.path.join(d, SUMMARY), episodes=45, final_eval=120.0,
                             final_score=sum(10 + i * 110 / 49 for i in range(45)) / 45)),
        "completed with 45 episodes, config.yaml's budget.episodes is 50"),
}


@pytest.mark.parametrize("case", sorted(NUMBERS))
def test_numbers_that_disagree_with_the_summary_exclude_the_run(sweep, case):
    change, reason = NUMBERS[case]
    change(os.path.join(sweep, VICTIM))
    runs = loaded(sweep)
    bad = runs[VICTIM]
    assert bad.excluded.startswith(reason), bad.excluded
    assert bad.status == "completed" and not bad.usable
    assert [r for rel, r in runs.items() if r.excluded] == [bad]


def test_a_nan_return_is_named_and_n_counts_the_values_used(sweep, capsys):
    """[RUNS2] 18: the NaN run used to vanish from last 100 while the table said n = 3/3."""
    NUMBERS["a NaN return"][0](os.path.join(sweep, VICTIM))
    out, md, table, s = report_of(sweep)
    assert f"EXCLUDED {os.path.join(sweep, VICTIM)}: curve.csv line 12: return is nan" in capsys.readouterr().err
    assert f"- `{VICTIM}`: curve.csv line 12: return is nan" in md
    assert "| mlp | 4610 | 2/3 |" in table
    assert "mlp seed 1: **excluded**: curve.csv line 12: return is nan" in table
    mlp = s["cells"]["cartpole"]["mlp"]
    assert mlp["n"] == 2 and len(mlp["metrics"]["last100"]["values"]) == 2
    assert_n_is_what_is_used(s)


def test_every_committed_run_agrees_with_its_summary():
    """The cross-checks hold for what chdqn really wrote (2,141 runs), so they exclude only
    runs whose files were changed after the fact."""
    root = os.path.join(os.path.dirname(__file__), "..", "..", "results")
    for sweep_name in ("paper", "v2_shaping"):
        runs = cr.load_sweep(os.path.join(root, sweep_name))
        assert len(runs) >= 36
        assert [(r.path, r.excluded) for r in runs if not r.usable] == []


# ---------------------------------------------------------------- 19: files that cannot be read
BINARY = bytes(range(256)) * 4

UNREADABLE = {   # case: (change, status, reason)
    "a binary curve.csv": (lambda d: write_bytes(os.path.join(d, CURVE), BINARY), "completed",
                           "curve.csv is not UTF-8 text (byte 0x80 at offset 128)"),
    "non-UTF-8 bytes in eval.csv": (
        lambda d: write_bytes(os.path.join(d, EVAL), open(os.path.join(d, EVAL), "rb").read()
                              .replace(b",5,1.0\n", b",5,1\xe9\n", 1)),
        "completed", "eval.csv is not UTF-8 text (byte 0xe9 at offset"),
    "curve.csv that cannot be opened": (
        lambda d: (os.remove(os.path.join(d, CURVE)), os.symlink(CURVE, os.path.join(d, CURVE))),
        "completed", "curve.csv cannot be read (Too many levels of symbolic links)"),
    "a config.yaml that is not YAML": (
        lambda d: rewrite(os.path.join(d, "config.yaml"), lambda l: l + ["network: [unclosed\n"]),
        "unreadable", "config.yaml is not YAML ("),
    "a config.yaml that is a list": (
        lambda d: write_bytes(os.path.join(d, "config.yaml"), b"- env: CartPole-v1\n- seed: 1\n"),
        "unreadable", "config.yaml is a list, not a mapping"),
    "a binary config.yaml": (lambda d: write_bytes(os.path.join(d, "config.yaml"), BINARY),
                             "unreadable", "config.yaml is not UTF-8 text (byte 0x80 at offset 128)"),
    "a config.yaml seed that is text": (
        lambda d: rewrite(os.path.join(d, "config.yaml"),
                          lambda l: [x.replace("seed: 1\n", "seed: one\n") for x in l]),
        "unreadable", "config.yaml's seed is 'one', not a seed"),
    "a config.yaml budget that is text": (
        lambda d: rewrite(os.path.join(d, "config.yaml"),
                          lambda l: [x.replace("  episodes: 50\n", "  episodes: fifty\n") for x in l]),
        "unreadable", "config.yaml's budget.episodes is 'fifty', not an integer"),
    "a config.yaml degree that is text": (
        lambda d: rewrite(os.path.join(d, "config.yaml"),
                          lambda l: [x.replace("  degree: 4\n", "  degree: four\n") for x in l]),
        "unreadable", "config.yaml's network.degree is 'four', not an integer"),
    "a config.yaml reward_shaping that is text": (
        lambda d: rewrite(os.path.join(d, "config.yaml"),
                          lambda l: [x.replace("reward_shaping:\n", "reward_shaping: none\n")
                                     .replace("  kind: none\n", "").replace("  coef: 0\n", "")
                                     for x in l]),
        "unreadable", "config.yaml's reward_shaping is text, not a mapping"),
    "no config.yaml": (lambda d: os.remove(os.path.join(d, "config.yaml")), "unreadable",
                       "no config.yaml"),
    "a summary.json that is a list": (lambda d: write_bytes(os.path.join(d, SUMMARY), b"[1, 2]\n"),
                                      "unreadable", "summary.json is a list, not an object"),
    "a binary summary.json": (lambda d: write_bytes(os.path.join(d, SUMMARY), BINARY), "unreadable",
                              "summary.json is not UTF-8 text (byte 0x80 at offset 128)"),
    "an empty summary.json": (lambda d: write_bytes(os.path.join(d, SUMMARY), b""), "unreadable",
                              "summary.json is not JSON (Expecting value"),
    "text episodes": (lambda d: edit_json(os.path.join(d, SUMMARY), episodes="50"), "unreadable",
                      "summary.json's episodes is '50', not an integer"),
    "negative episodes": (lambda d: edit_json(os.path.join(d, SUMMARY), episodes=-50), "unreadable",
                          "summary.json's episodes is -50, below 0"),
    "fractional episodes": (lambda d: edit_json(os.path.join(d, SUMMARY), episodes=50.5), "unreadable",
                            "summary.json's episodes is 50.5, not an integer"),
    "boolean seed": (lambda d: edit_json(os.path.join(d, SUMMARY), seed=True), "unreadable",
                     "summary.json's seed is True, not an integer"),
    "a NaN final score": (lambda d: edit_json(os.path.join(d, SUMMARY), final_score=float("nan")),
                          "unreadable", "summary.json's final_score is nan, not a finite number or null"),
    "text wall time": (lambda d: edit_json(os.path.join(d, SUMMARY), wall_s="12 s"), "unreadable",
                       "summary.json's wall_s is '12 s', not a finite number"),
    "no final_score": (lambda d: drop_key(os.path.join(d, SUMMARY), "final_score"), "unreadable",
                       "summary.json has no 'final_score'"),
    "no status": (lambda d: drop_key(os.path.join(d, SUMMARY), "status"), "unreadable",
                  "summary.json has no 'status'"),
    "a status chdqn never writes": (lambda d: edit_json(os.path.join(d, SUMMARY), status="done"),
                                    "unreadable", "summary.json's status 'done' is not one chdqn "
                                    "writes (completed, diverged, interrupted, failed)"),
    "a status of a folder": (lambda d: edit_json(os.path.join(d, SUMMARY), status="partial"),
                             "unreadable", "summary.json's status 'partial' is not one chdqn writes"),
}


@pytest.mark.parametrize("case", sorted(UNREADABLE))
def test_a_file_that_cannot_be_read_names_the_run_and_the_file(sweep, case):
    change, status, reason = UNREADABLE[case]
    change(os.path.join(sweep, VICTIM))
    runs = loaded(sweep)
    bad = runs[VICTIM]
    assert bad.excluded.startswith(reason), bad.excluded
    assert bad.status == status and not bad.usable
    assert (bad.env, bad.model, bad.seed) == ("cartpole", "mlp", 1)   # named by its folder
    assert [r for r in runs.values() if r.excluded] == [bad]


def test_a_report_over_malformed_files_lists_each_run_and_file_and_goes_on(sweep, monkeypatch, capsys):
    """[RUNS2] 19: one malformed file used to end the whole report with a traceback."""
    d = lambda seed, model="mlp": os.path.join(sweep, "cartpole", model, f"seed{seed}")
    write_bytes(os.path.join(d(0), CURVE), BINARY)                         # excluded
    write_bytes(os.path.join(d(1), SUMMARY), b"[1, 2]\n")                  # unreadable
    edit_json(os.path.join(d(0, "cheb4"), SUMMARY), episodes="fifty")      # unreadable
    write_bytes(os.path.join(d(0, "cheb8"), "config.yaml"), b"env: [\n")  # unreadable
    monkeypatch.setattr(sys, "argv", ["report.py", sweep, "--paper", PAPER])
    report.main()                                                          # exit 0, no traceback
    err = capsys.readouterr().err
    assert f"EXCLUDED {d(0)}: curve.csv is not UTF-8 text" in err
    assert f"UNREADABLE {d(1)}: summary.json is a list, not an object" in err
    md = open(os.path.join(sweep, "report", "report.md"), encoding="utf-8").read()
    assert ("1 excluded (files disagree with summary.json), 3 unreadable (a config.yaml or "
            "summary.json that cannot be read), 1 missing or unfinished") in md
    assert "## Unreadable runs" in md
    assert "- `cartpole/cheb4/seed0`: summary.json's episodes is 'fifty', not an integer" in md
    assert "- `cartpole/cheb8/seed0`: config.yaml is not YAML (" in md
    table = open(os.path.join(sweep, "report", "table_cartpole.md"), encoding="utf-8").read()
    assert "mlp seed 1: **unreadable**: summary.json is a list, not an object" in table
    assert "mlp seed 0: **excluded**: curve.csv is not UTF-8 text" in table
    assert "| mlp | 4610 | 1/3 |" in table and "| cheb8 | - | 0/2 |" in table
    s = json.load(open(os.path.join(sweep, "report", "stats.json")))
    assert s["unreadable"]["cartpole/mlp/seed1"] == "summary.json is a list, not an object"
    assert list(s["excluded"]) == ["cartpole/mlp/seed0"]
    assert_n_is_what_is_used(s)


def test_a_malformed_plan_or_claims_file_stops_with_exit_2_naming_it(sweep, tmp_path, monkeypatch, capsys):
    plan = os.path.join(sweep, "plan.tsv")
    good = open(plan, "rb").read()
    claims = tmp_path / "claims.yaml"
    claims.write_text("families: [unclosed\n")
    for args, data, message in (
            ([], good.replace(b"cartpole/mlp\tpending", b"cartpole/mlp\t\xff"), "plan.tsv: not UTF-8 text (byte 0xff"),
            ([], good.replace(b"\t0,1,2\t", b"\t0,one,2\t", 1), "plan.tsv: line 3: seeds '0,one,2' are not one seed"),
            (["--paper", str(claims)], good, f"{claims}: not YAML (")):
        write_bytes(plan, data)
        monkeypatch.setattr(sys, "argv", ["report.py", sweep] + args)
        with pytest.raises(SystemExit) as e:
            report.main()
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err, err


def test_a_damaged_statistics_cache_is_ignored(sweep):
    with open(os.path.join(sweep, ".stats_cache.json"), "w") as f:
        f.write("[1, 2]")
    out, md, table, s = report_of(sweep)
    assert "| mlp | 4610 | 3/3 |" in table


def test_a_damaged_aggregate_stops_with_exit_2_naming_it(sweep, monkeypatch, capsys):
    import aggregate
    aggregate.write(cells.load(sweep), os.path.join(sweep, "aggregate"))
    path = os.path.join(sweep, "aggregate", "cartpole", "mlp.csv")
    lines = open(path, encoding="utf-8").read().splitlines(keepends=True)
    row = next(i for i, x in enumerate(lines) if x.startswith("cartpole/mlp/seed1,"))
    for value, why in (("abc", "could not convert string to float: 'abc'"),
                       ("nan", f"line {row + 1}: a usable run without greedy_final")):
        f = lines[row].split(",")
        f[columns_index("greedy_final")] = value
        write_bytes(path, "".join(lines[:row] + [",".join(f)] + lines[row + 1:]).encode())
        monkeypatch.setattr(sys, "argv", ["report.py", sweep, "--from-aggregates", "--paper", PAPER])
        with pytest.raises(SystemExit) as e:
            report.main()
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert f"report.py: aggregate: {path}: unreadable" in err and why in err, err


def columns_index(name):
    import aggregate
    return aggregate.columns().index(name)


def test_a_damaged_cell_cache_is_read_again(sweep):
    first = cells.load(sweep)
    cache = os.path.join(sweep, "cartpole", "mlp", cells.CACHE)
    header = open(cache, encoding="utf-8").readline()
    with open(cache, "w", encoding="utf-8") as f:
        f.write(header + "[not the payload")
    again = cells.load(sweep)
    assert again.read == 1
    as_text = lambda sweep: [(r.rel, r.status, r.excluded, json.dumps(r.values)) for r in sweep.records]
    assert as_text(again) == as_text(first)


# ------------------------------------------------------ 20: a run's place, config and summary
IDENTITY = {   # case: (change, reason)
    "config.yaml's env edited": (
        lambda d: rewrite(os.path.join(d, "config.yaml"),
                          lambda l: [x.replace("env: CartPole-v1", "env: Acrobot-v1") for x in l]),
        "summary.json is CartPole-v1 mlp seed 1, its config.yaml Acrobot-v1 mlp seed 1"),
    "config.yaml and summary.json's env edited": (
        lambda d: (rewrite(os.path.join(d, "config.yaml"),
                           lambda l: [x.replace("env: CartPole-v1", "env: Acrobot-v1") for x in l]),
                   edit_json(os.path.join(d, SUMMARY), env="Acrobot-v1")),
        "its folder says cartpole/mlp/seed1, its config.yaml acrobot/mlp/seed1 (left in its "
        "folder's cell, not moved)"),
    "config.yaml and summary.json's model edited": (
        lambda d: (rewrite(os.path.join(d, "config.yaml"),
                           lambda l: [x.replace("  model: mlp", "  model: cheb4") for x in l]),
                   edit_json(os.path.join(d, SUMMARY), model="cheb4")),
        "its folder says cartpole/mlp/seed1, its config.yaml cartpole/cheb4/seed1"),
    "config.yaml and summary.json's seed edited": (
        lambda d: (rewrite(os.path.join(d, "config.yaml"),
                           lambda l: [x.replace("seed: 1\n", "seed: 2\n") for x in l]),
                   edit_json(os.path.join(d, SUMMARY), seed=2)),
        "its folder says cartpole/mlp/seed1, its config.yaml cartpole/mlp/seed2"),
    "summary.json's model edited": (lambda d: edit_json(os.path.join(d, SUMMARY), model="cheb8"),
                                    "summary.json is CartPole-v1 cheb8 seed 1, its config.yaml "
                                    "CartPole-v1 mlp seed 1"),
}


@pytest.mark.parametrize("case", sorted(IDENTITY))
def test_a_run_whose_files_name_another_place_is_excluded_there_not_moved(sweep, case):
    change, reason = IDENTITY[case]
    change(os.path.join(sweep, VICTIM))
    runs = loaded(sweep)
    bad = runs[VICTIM]
    assert bad.excluded.startswith(reason), bad.excluded
    assert (bad.env, bad.model, bad.seed) == ("cartpole", "mlp", 1) and not bad.usable
    assert {(r.env, r.model) for r in runs.values()} == {("cartpole", m) for m in ("mlp", "cheb4", "cheb8")}


def test_an_edited_env_stays_in_its_folders_section(sweep, capsys):
    """[RUNS2] 20: a run whose config.yaml env was edited used to move to that env's section."""
    IDENTITY["config.yaml and summary.json's env edited"][0](os.path.join(sweep, VICTIM))
    out, md, table, s = report_of(sweep)
    assert "Acrobot" not in md and set(s["cells"]) == {"cartpole"}
    assert not os.path.exists(os.path.join(out, "table_acrobot.md"))
    assert ("mlp seed 1: **excluded**: its folder says cartpole/mlp/seed1, its config.yaml "
            "acrobot/mlp/seed1") in table
    assert "| mlp | 4610 | 2/3 |" in table
    assert_n_is_what_is_used(s)


def test_a_run_in_no_place_of_the_sweep_tree_is_excluded(sweep):
    d = os.path.join(sweep, "cartpole", "mlp", "seed1")
    os.rename(d, d + ".old")                          # a copy set aside, then the run redone
    make_run(sweep, "mlp", 1, 120)
    runs = loaded(sweep)
    assert runs[VICTIM].usable
    old = runs[VICTIM + ".old"]
    assert old.excluded.startswith("its folder is not <env>/<model>/[<point>/]seed<k>")
    assert sum(r.usable for r in runs.values() if r.model == "mlp") == 3


def test_a_tuning_run_whose_config_left_its_grid_point_is_excluded(tmp_path):
    root = str(tmp_path / "tune")
    point = "dqn.learning_rate=2.5e-4"
    for seed in (100, 101):
        d = make_run(root, "mlp", seed, 100 + seed)
        cell = os.path.join(root, "cartpole", "mlp", point)
        os.makedirs(cell, exist_ok=True)
        os.rename(d, os.path.join(cell, f"seed{seed}"))
    rewrite(os.path.join(cell, "seed101", "config.yaml"),
            lambda l: [x.replace("learning_rate: 0.00025", "learning_rate: 0.001") for x in l])
    runs = {os.path.basename(r.path): r for r in cr.load_sweep(root)}
    assert runs["seed100"].usable
    assert runs["seed101"].excluded == ("its folder's grid point says dqn.learning_rate=2.5e-4 "
                                        "(config.yaml: 0.001)")
    records = {r.seed: r for r in cells.load(root).records}
    assert records[101].model == f"mlp@{point}" and not records[101].usable
