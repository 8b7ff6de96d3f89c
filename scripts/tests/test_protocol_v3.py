"""experiments/protocol_v3.yaml is consistent with itself and with docs/protocol_v3.md: every
claim reads a unit that exists and agrees with it, every unit is read, the seed sets are
disjoint, every env has at least 20 greedy points, MountainCar's budget gives every run 2,000
episodes, and the tables docs/protocol_v3.md copies from the generated files are still there."""

import os
import re

import pytest
import yaml

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))
PROTOCOL = os.path.join(ROOT, "experiments", "protocol_v3.yaml")
DOC = os.path.join(ROOT, "docs", "protocol_v3.md")
MARKER = re.compile(r"<!-- copied from ((?:experiments/\S+ )+)-->")


@pytest.fixture(scope="module")
def p():
    with open(PROTOCOL, encoding="utf-8") as f:
        return yaml.safe_load(f)


def claims(p, confirmatory=True):
    return {cid: c for f in p["families"].values() if bool(f.get("confirmatory")) == confirmatory
            for cid, c in f["claims"].items()}


def envs_of(p, spec):
    e = spec.get("envs", spec.get("env"))
    return list(p["design"]["envs"]) if e == "all" else (e if isinstance(e, list) else [e])


def test_every_claim_reads_a_unit_that_agrees_with_it(p):
    for cid, c in claims(p).items():
        u = p["units"][c["unit"]]
        assert sorted([c["x"], c["y"]]) == sorted(u["pair"]), cid
        assert envs_of(p, c) == envs_of(p, u), cid
        if u["test"] == "spread":
            assert c["kind"] == "less_spread", cid
        else:
            assert c["kind"] in ("better", "no_difference", "matches_or_beats"), cid


def test_every_unit_is_read_and_ids_are_unique(p):
    read = {c["unit"] for c in claims(p).values()}
    assert read == set(p["units"])
    ids = [cid for f in p["families"].values() for cid in f["claims"]]
    assert len(ids) == len(set(ids))


def test_the_counts_the_doc_gives(p):
    units = p["units"]
    hyps = sum(1 if u["test"] == "spread" else 2 for u in units.values())
    assert (len(units), hyps, len(claims(p))) == (34, 64, 43)
    with open(DOC, encoding="utf-8") as f:
        doc = f.read()
    assert "34 units" in doc and "64 hypotheses" in doc and "43 confirmatory claims" in doc


def test_models_of_units_run_where_the_unit_tests_them(p):
    models = p["design"]["models"]
    for uid, u in p["units"].items():
        for m in u["pair"]:
            if m == "cheb_ref":
                continue
            assert m in models, (uid, m)
            where = models[m].get("envs")
            if where:
                assert set(envs_of(p, u)) <= set(where), (uid, m)


def seeds(r):
    return set(range(r[0], r[1] + 1))


def test_seed_sets(p):
    s = p["design"]["seeds"]
    ev = s["evaluation"]
    evaluation = seeds(ev["tier1"]) | seeds(ev["tier2"])
    for r in ev.get("tier1_by_env", {}).values():
        evaluation |= seeds(r)
    assert not seeds(s["tuning"]) & evaluation
    assert not seeds(s["timing"]) & (evaluation | seeds(s["tuning"]))
    assert len(seeds(s["tuning"])) == 10
    # the winner's-curse reruns use seeds every cell also runs at its point #1
    assert seeds(s["winners_curse"]) <= seeds(ev["tier2"]) <= seeds(ev["tier1"])


def test_budgets_and_greedy_points(p):
    for env, e in p["design"]["envs"].items():
        assert e["budget_steps"] // e["eval_every_steps"] >= 20, env
        assert e["budget_steps"] % e["eval_every_steps"] == 0, env
        assert len(e["decay_steps"]) == 2
    assert p["design"]["envs"]["mountaincar"]["budget_steps"] >= 200 * 2000
    assert p["design"]["fixed"]["evaluation.episodes"] == p["design"]["eval_episodes"]


def test_reference_models_and_margin(p):
    assert p["design"]["reference_model"] == {
        e: f"cheb{v['reference_degree']}" for e, v in p["design"]["envs"].items()}
    assert p["margin"] == [0.36, 0.64] and p["alpha"] == 0.05 and p["procedure"] == "holm"


def copied_tables():
    with open(DOC, encoding="utf-8") as f:
        lines = f.read().splitlines()
    out = []
    for i, line in enumerate(lines):
        m = MARKER.search(line)
        if m:
            rows = []
            for row in lines[i + 1:]:
                if not row.startswith("|"):
                    break
                rows.append(row)
            out.append((m.group(1).split(), rows))
    return out


def test_the_doc_copies_tables():
    assert len(copied_tables()) >= 3


@pytest.mark.parametrize("sources, rows", copied_tables())
def test_copied_tables_are_in_their_files(sources, rows):
    assert rows, f"no table after the marker for {sources}"
    have = set()
    for s in sources:
        with open(os.path.join(ROOT, s), encoding="utf-8") as f:
            have |= {r for r in f.read().splitlines() if r.startswith("|")}
    for row in rows:
        assert row in have, f"{row!r} is not in {sources}: copy the table again"
