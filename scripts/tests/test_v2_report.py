"""The v2 study's report end to end, on synthetic sweeps shaped like experiments/sweeps/v2.yaml,
v2_shaping.yaml and v2_tune.yaml (scripts/synth_runs.py --shape v2 / v2_tune): every claim of
experiments/protocol_v2.yaml gets a verdict under every metric of its family's measure, at the
file's margin; grid points are never pooled and the report's choice is select_tuned.py's."""

import json
import os
import re
import shutil
import sys

import numpy as np
import pytest
from scipy import stats as sps

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
import aggregate  # noqa: E402
import chdqn_results as cr  # noqa: E402
import formats  # noqa: E402
import metrics as mt  # noqa: E402
import report  # noqa: E402
import report_claims  # noqa: E402
import report_figures  # noqa: E402
import report_tables  # noqa: E402
import select_tuned  # noqa: E402
import stats  # noqa: E402
import synth_runs  # noqa: E402

PROTOCOL = os.path.join(HERE, "..", "..", "experiments", "protocol_v2.yaml")
SEEDS = 10   # 30 in the study; 10 keep the test fast and the p-values exact


@pytest.fixture(scope="module")
def v2(tmp_path_factory):
    root = str(tmp_path_factory.mktemp("v2") / "v2")
    counts = synth_runs.generate_v2(root, SEEDS, jobs=1)
    assert set(counts) <= {"completed", "diverged"}
    report.make_report(root, paper_path=PROTOCOL, power_sims=500, jobs=1)
    with open(os.path.join(root, "report", "stats.json"), encoding="utf-8") as f:
        return root, json.load(f)


@pytest.fixture(scope="module")
def shaping(tmp_path_factory, v2):
    """v2_shaping.yaml's sweep: Acrobot mlp and cheb8 with potential-based shaping."""
    root = str(tmp_path_factory.mktemp("shaping") / "v2_shaping")
    for model in ("mlp", "cheb8"):
        shutil.copytree(os.path.join(v2[0], "acrobot", model), os.path.join(root, "acrobot", model))
    for dirpath, _, files in os.walk(root):
        for name in files:
            if name in ("config.yaml", "job.yaml"):
                path = os.path.join(dirpath, name)
                with open(path, encoding="utf-8") as f:
                    text = f.read()
                with open(path, "w", encoding="utf-8") as f:
                    f.write(text.replace("kind: height_bonus", "kind: potential"))
    report.make_report(root, paper_path=PROTOCOL, power_sims=500, jobs=1)
    with open(os.path.join(root, "report", "stats.json"), encoding="utf-8") as f:
        return root, json.load(f)


def protocol():
    return cr.read_yaml_file(PROTOCOL)


def test_every_claim_gets_a_verdict_under_every_metric_of_its_measure(v2, shaping):
    families = protocol()["families"]
    judged = {**v2[1]["families"], **shaping[1]["families"]}
    for fid, fam in families.items():
        where = shaping[1]["families"] if fid == "shaping" else v2[1]["families"]
        assert fid in where, f"family {fid} not judged"
        assert set(where[fid]["claims"]) == set(fam["claims"]), fid
        for cid, claim in judged[fid]["claims"].items():
            assert set(claim["metrics"]) == {m for m, _ in mt.measure_metrics(fam["measure"])}
            for metric, j in claim["metrics"].items():
                assert j["verdict"] in stats.VERDICTS, (fid, cid, metric, j["verdict"])
                assert j["n"][0] >= SEEDS - 1 and j["n"][1] >= SEEDS - 1
            assert claim["robust"] in ("robust", "not robust")
            if claim["kind"] == "matches_or_beats":
                assert claim["verdict"] in ("reproduced", "contradicted", "inconclusive")


def test_the_shaping_claims_only_on_potential_shaped_runs(v2, shaping):
    assert "shaping" not in v2[1]["families"]
    assert set(shaping[1]["families"]) == {"shaping"}   # the bonus claims are not judged there


def test_the_margin_is_the_claims_files(v2):
    assert protocol()["margin"] == [0.29, 0.71]
    for fam in v2[1]["families"].values():
        assert fam["margin"] == [0.29, 0.71]
    assert v2[1]["rule"] == stats.verdict_rule((0.29, 0.71), stats.CLAIM_TYPES)
    with open(os.path.join(v2[0], "report", "report.md"), encoding="utf-8") as f:
        text = f.read()
    assert "margin [0.29, 0.71]" in text and "[0.36, 0.64]" not in text
    assert 'For "X matches or beats Y"' in text


def test_pendulum_is_reported_apart_as_out_of_sample(v2):
    with open(os.path.join(v2[0], "report", "report.md"), encoding="utf-8") as f:
        text = f.read()
    heads = re.findall(r"^## (.*)$", text, re.M)
    envs = [h for h in heads if h.split(" ")[0] in cr.ENVS.values()]
    assert envs[-1] == "Pendulum-v1 (out of sample: not used to form hypotheses)"
    assert heads.index("Out-of-sample environments (not used to form hypotheses)") < heads.index(envs[-1])
    assert "Out of sample (not used to form hypotheses)" in heads
    fams = v2[1]["families"]
    assert fams["out_of_sample"].get("out_of_sample") and not fams["controls"].get("out_of_sample")
    oos = text.index("## Out of sample (not used to form hypotheses)")
    assert text.index("### Out of sample: Pendulum-v1") > oos > text.index("### Controls")


def test_greedy_evaluation_figures_and_table1_per_model(v2):
    out = os.path.join(v2[0], "report")
    for env in synth_runs.V2_SPECS:
        assert os.path.exists(os.path.join(out, f"evals_{env}.png"))
        assert f"![greedy evaluation](evals_{env}.png)" in open(os.path.join(out, "report.md")).read()
        assert os.path.exists(os.path.join(out, f"solves_{env}.png"))
        assert f"![sample efficiency](solves_{env}.png)" in open(os.path.join(out, "report.md")).read()
    with open(os.path.join(out, "table1_models.md"), encoding="utf-8") as f:
        rows = [r.split(" | ") for r in f.read().splitlines() if r.startswith("| ") and "---" not in r][1:]
    seen = {(r[0].lstrip("| "), r[1]): r[2] for r in rows}
    assert len(seen) == 31
    for env, spec_env in ((e, cr.env_title(e)) for e in synth_runs.V2_SPECS):
        for model in synth_runs.V2_MODELS:
            if (env, model) in synth_runs.V2_SKIP:
                continue
            lr = float(synth_runs.tuned(env, model)["dqn.learning_rate"])
            assert float(seen[(spec_env, model)]) == lr


def test_the_eval_band_is_the_iqm_at_each_point(v2):
    sweep = report.cells.load(v2[0], jobs=1)
    runs = sweep.groups()["pendulum"]["cheb4"]
    band = report_figures.eval_band(runs)
    assert band["steps"] == list(range(10_000, 100_001, 10_000)) and band["runs"] == SEEDS
    last = [r.evals[-1][1] for r in runs if r.usable]
    assert band["iqm"][-1] == pytest.approx(stats.iqm(np.array(last)))
    assert band["lo"][-1] <= band["iqm"][-1] <= band["hi"][-1]


@pytest.fixture(scope="module")
def tune(tmp_path_factory):
    root = str(tmp_path_factory.mktemp("tune") / "v2_tune")
    synth_runs.generate_v2(root, 3, envs=("cartpole", "mountaincar"), models=("mlp", "cheb4"),
                           tune=True)
    report.make_report(root, paper_path=PROTOCOL, power_sims=500, jobs=1)
    return root


def test_grid_points_are_cells_of_their_own_and_the_choice_is_select_tuneds(tune, tmp_path):
    sweep = report.cells.load(tune, jobs=1)
    groups = sweep.groups()
    assert len(groups["mountaincar"]) == 2 * 12 and len(groups["cartpole"]) == 2 * 3
    for env, cells_ in groups.items():
        for label, runs in cells_.items():
            model, point = cr.split_label(label)
            assert point and len(runs) == 3
            assert {cr.grid_point(r.rel) for r in runs} == {point}
    out = str(tmp_path / "tuned.yaml")
    assert select_tuned.main.__module__ == "select_tuned"
    sys.argv = ["select_tuned.py", tune, "--out", out]
    assert select_tuned.main() == 0
    chosen = select_tuned.select(tune)
    for env in ("cartpole", "mountaincar"):
        with open(os.path.join(tune, "report", f"grid_{env}.md"), encoding="utf-8") as f:
            text = f.read()
        for model in ("mlp", "cheb4"):
            row = next(r for r in text.splitlines() if r.startswith(f"| {model} |"))
            cells_ = row.strip("|").split(" | ")[1:]
            header = next(r for r in text.splitlines() if r.startswith("| model |"))
            points = header.strip("|").split(" | ")[1:]
            bold = [p.strip() for p, c in zip(points, cells_) if c.strip().startswith("**")]
            assert bold == [chosen[(env, model)]["choice"]]
            with open(out, encoding="utf-8") as f:
                written = f.read()
            body = ", ".join(f"{k}: {v}" for k, v in select_tuned.parse_point(bold[0]))
            assert f"{env}/{model}: {{{body}}}" in written


def test_a_tuning_report_judges_nothing_and_marks_no_choice_before_every_run_finished(tune, tmp_path):
    with open(os.path.join(tune, "report", "report.md"), encoding="utf-8") as f:
        text = f.read()
    assert "## Claims\n\nNone judged: this is a tuning sweep" in text
    assert "## Verdicts" not in text and "paper's numbers" not in text
    assert not os.path.exists(os.path.join(tune, "report", "paper_comparison.md"))
    partial = str(tmp_path / "v2_tune")
    shutil.copytree(tune, partial)
    victim = next(d for d, _, files in sorted(os.walk(os.path.join(partial, "cartpole", "cheb4")))
                  if "summary.json" in files)
    os.remove(os.path.join(victim, "summary.json"))   # one run of cheb4 still running
    report.make_report(partial, paper_path=PROTOCOL, power_sims=200, jobs=1, cache=False)
    with open(os.path.join(partial, "report", "grid_cartpole.md"), encoding="utf-8") as f:
        grid = f.read()
    rows = {r.split(" | ")[0].lstrip("| "): r for r in grid.splitlines() if r.startswith("| ")}
    assert "**" not in rows["cheb4"] and "**" in rows["mlp"]
    assert rows["cheb4"].count("not finished (2/3)") == 1
    assert "No choice yet for cheb4: not every run of this model has finished" in grid


def test_the_tuning_report_from_aggregates_is_the_same(tune, tmp_path):
    sweep = report.cells.load(tune, jobs=1)
    aggregate.write(sweep, os.path.join(tune, "aggregate"))
    out = str(tmp_path / "from-agg")
    report.make_report(tune, out, paper_path=PROTOCOL, power_sims=500, jobs=1, cache=False,
                       from_aggregates=True)
    for name in ("report.md", "stats.json", "grid_mountaincar.md", "table1_models.md"):
        with open(os.path.join(tune, "report", name), "rb") as a, open(os.path.join(out, name), "rb") as b:
            assert a.read() == b.read(), name


def test_a_familys_own_margin_overrides_the_files_and_the_default_applies_without_one(v2, tmp_path):
    import yaml
    claims = protocol()
    claims["families"] = {k: claims["families"][k] for k in ("equivalences", "paper_area")}
    claims["families"]["equivalences"]["margin"] = [0.4, 0.6]
    path = tmp_path / "claims.yaml"
    path.write_text(yaml.safe_dump(claims))
    out = str(tmp_path / "report")
    report.make_report(v2[0], out, paper_path=str(path), power_sims=200, jobs=1)
    with open(os.path.join(out, "stats.json"), encoding="utf-8") as f:
        fams = json.load(f)["families"]
    assert fams["equivalences"]["margin"] == [0.4, 0.6] and fams["paper_area"]["margin"] == [0.29, 0.71]
    for cid, c in fams["equivalences"]["claims"].items():
        x, y = (report_tables.sweep_scores(report.cells.load(v2[0], jobs=1).groups())[c["env"]][m]["greedy_final"]
                for m in (c["x"], c["y"]))
        assert c["metrics"]["greedy_final"]["tost_p"] == pytest.approx(stats.tost(x, y, (0.4, 0.6)))
    with open(os.path.join(out, "verdicts_equivalences.md"), encoding="utf-8") as f:
        assert "This family's TOST margin: [0.4, 0.6] (the claims file's: [0.29, 0.71])" in f.read()
    del claims["margin"]
    path.write_text(yaml.safe_dump(claims))
    report.make_report(v2[0], out, paper_path=str(path), power_sims=200, jobs=1)
    with open(os.path.join(out, "stats.json"), encoding="utf-8") as f:
        data = json.load(f)
    assert "margin" not in data["families"]["paper_area"]          # the default, [0.36, 0.64]
    assert "[0.36, 0.64]" in data["rule"]


def test_the_solve_band_counts_runs_at_the_threshold_by_each_point(v2):
    sweep = report.cells.load(v2[0], jobs=1)
    for env in synth_runs.V2_SPECS:
        runs = [r for r in sweep.groups()[env]["mlp"] if r.usable]
        band = report_figures.eval_band(runs)
        threshold = runs[0].config["solve"]["threshold"]
        assert band["threshold"] == threshold
        for i, step in enumerate(band["steps"]):
            # reached by this point: some evaluation at or before it is at the threshold
            expect = sum(any(v >= threshold for s, v in r.evals if s <= step) for r in runs)
            assert band["solved"][i] == expect
            assert band["solved_lo"][i] <= expect / len(runs) <= band["solved_hi"][i]
        assert list(np.maximum.accumulate(band["solved"])) == band["solved"]


def test_the_wilson_interval_is_scipys():
    # k = 0 and k = n have one-sided intervals; 7 of 10: Wilson's textbook value
    assert stats.proportion_ci(0, 10)[0] == 0.0 and stats.proportion_ci(10, 10)[1] == pytest.approx(1.0)
    lo, hi = stats.proportion_ci(7, 10)
    assert (round(lo, 4), round(hi, 4)) == (0.3968, 0.8922)
    assert all(map(lambda v: v != v, stats.proportion_ci(0, 0)))


# ------------------------------------------- metric agreement, secondary spread (not verdicts)
def test_the_agreement_table_counts_each_claims_words_under_every_metric(v2):
    st = v2[1]
    assert set(st["metric_agreement"]) == set(st["families"])
    lines = open(os.path.join(v2[0], "report", "metric_agreement.md"), encoding="utf-8").read()
    for fid, fam in st["families"].items():
        for cid, c in fam["claims"].items():
            a = st["metric_agreement"][fid][cid]
            words = {m: j["verdict"] for m, j in c["metrics"].items()}
            assert a["of"] == len(words) == len(mt.measure_metrics(fam["measure"]))
            assert a["of"] == {"performance": 6, "efficiency": 3, "area": 3}[fam["measure"]]
            assert a["agree"] == sum(w == c["verdict"] for w in words.values()) >= 1
            assert a["others"] == {m: w for m, w in words.items() if w != c["verdict"]}
            assert (a["verdict"], a["robust"]) == (c["verdict"], c["robust"])
            assert f"| `{fid}` | `{cid}` | **{c['verdict']}** | {c['robust']} | {a['agree']} of {a['of']} |" in lines
    assert report_claims.ROBUST_TEXT in lines
    text = open(os.path.join(v2[0], "report", "report.md"), encoding="utf-8").read()
    assert "## How many metrics agree with each verdict" in text


def test_the_secondary_spread_table_is_brown_forsythe_and_fisher_on_the_primary(v2, shaping):
    st = v2[1]
    sp = st["secondary_spread"]
    assert set(sp) == set(synth_runs.V2_SPECS)
    for env, models in sp.items():
        y = np.array(st["cells"][env]["mlp"]["metrics"]["greedy_final"]["values"])
        assert set(models) == set(st["cells"][env]) - {"mlp"}
        for m, s in models.items():
            x = np.array(st["cells"][env][m]["metrics"]["greedy_final"]["values"])
            assert s["bf_p"] == pytest.approx(sps.levene(x, y, center="median").pvalue)
            assert s["sd_ratio"] == pytest.approx(np.std(x, ddof=1) / np.std(y, ddof=1))
            if env not in report_claims.SCORE_BOUNDS:
                assert s["bound"] is None and s["at_bound"] is None and s["fisher_p"] is None
                continue
            kind, b = report_claims.SCORE_BOUNDS[env]
            k = [int(np.sum(x == b)), int(np.sum(y == b))]
            assert (s["bound_kind"], s["bound"], s["at_bound"]) == (kind, b, k)
            assert s["fisher_p"] == pytest.approx(
                sps.fisher_exact([[k[0], x.size - k[0]], [k[1], y.size - k[1]]])[1])
    assert "pendulum" not in report_claims.SCORE_BOUNDS
    # in no family, no verdict: the families are the protocol's, and the table says so
    assert set(st["families"]) == set(protocol()["families"]) - {"shaping"}
    md = open(os.path.join(v2[0], "report", "spread_secondary.md"), encoding="utf-8").read()
    assert md.startswith("**Secondary (not pre-registered)")
    assert "SECONDARY, not pre-registered: this table decides no verdict and is in no Holm family" in md
    assert "| Pendulum-v1 | cheb4 |" in md and "no bound (not applied)" in md
    assert "`mountaincar_cheb4_more_stable`: " + st["families"]["paper_stability"]["claims"][
        "mountaincar_cheb4_more_stable"]["verdict"] in md
    text = open(os.path.join(v2[0], "report", "report.md"), encoding="utf-8").read()
    assert "## Secondary (not pre-registered): spread and floors" in text
    assert set(shaping[1]["secondary_spread"]) == {"acrobot"}
    assert set(shaping[1]["secondary_spread"]["acrobot"]) == {"cheb8"}


def test_the_score_bounds_are_the_time_limits_of_the_cpp_envs():
    """CartPole +1 per step, MountainCar and Acrobot -1 per step, up to max_episode_steps (as
    chdqn formats gives them: scripts/formats.json)."""
    limits = {e["short_name"]: e["max_episode_steps"] for e in formats.FORMATS["envs"]}
    assert report_claims.SCORE_BOUNDS == {"cartpole": ("ceiling", +1.0 * limits["cartpole"]),
                                          "mountaincar": ("floor", -1.0 * limits["mountaincar"]),
                                          "acrobot": ("floor", -1.0 * limits["acrobot"])}


def test_reports_without_a_protocol_get_neither_table(v2, tune, tmp_path):
    root = str(tmp_path / "paperlike")
    for model in ("mlp", "cheb4"):
        shutil.copytree(os.path.join(v2[0], "mountaincar", model), os.path.join(root, "mountaincar", model))
    claims = {k: v for k, v in protocol().items() if k != "protocol"}
    path = str(tmp_path / "claims.yaml")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(claims, f)   # JSON is YAML
    out = report.make_report(root, paper_path=path, power_sims=200, jobs=1)
    for o in (out, os.path.join(tune, "report")):
        assert not os.path.exists(os.path.join(o, "metric_agreement.md"))
        assert not os.path.exists(os.path.join(o, "spread_secondary.md"))
        s = json.load(open(os.path.join(o, "stats.json"), encoding="utf-8"))
        assert "metric_agreement" not in s and "secondary_spread" not in s
