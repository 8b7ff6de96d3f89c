"""docs/reproduction.md and docs/history.md (and docs/performance.md's copied tables) against
the regenerated reports: the verdict rules are quoted verbatim, copied tables are still what the
reports say, composed tables use only the reports' numbers, verdict words given to a claim id
are the report's (and so are the metric-agreement counts written beside them), every figure and
report file they point to exists, and the main result is on reproduction.md's first screen."""

import json
import os
import re
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import stats  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
DOC = os.path.join(ROOT, "docs", "reproduction.md")
HISTORY = os.path.join(ROOT, "docs", "history.md")   # the 3- and 10-seed studies, moved out of DOC
MARKER = re.compile(r"<!-- (copied|numbers) from ((?:results/\S+ )+)-->")
NUMBER = re.compile(r"\d+(?:\.\d+)?(?:e-?\d+)?")


def doc_text():
    """reproduction.md and history.md, one after the other."""
    texts = []
    for path in (DOC, HISTORY):
        with open(path, encoding="utf-8") as f:
            texts.append(f.read())
    return "\n".join(texts)


def read(path):
    with open(os.path.join(ROOT, path), encoding="utf-8") as f:
        return f.read()


def quoted_words(text):
    """Text as words, the doc's '> ' quote marks and line breaks dropped."""
    return " ".join(text.replace("\n>", "\n").split())


def marked_tables():
    """[(kind, [source paths], [table rows])] for every marker in the docs (and in
    docs/performance.md, which copies the studies' measured compute)."""
    with open(os.path.join(ROOT, "docs", "performance.md"), encoding="utf-8") as f:
        lines = (doc_text() + "\n" + f.read()).splitlines()
    out = []
    for i, line in enumerate(lines):
        m = MARKER.search(line)
        if not m:
            continue
        rows = []
        for row in lines[i + 1:]:
            if not row.startswith("|"):
                break
            rows.append(row)
        out.append((m.group(1), m.group(2).split(), rows))
    return out


def test_the_doc_quotes_the_verdict_rule():
    """The rule the committed 10-seed report applied (its stats.json), which is stats.verdict_rule
    for its margin and claim kinds (a report quotes the clauses of the kinds it judges)."""
    rule = json.loads(read("results/paper10/report/stats.json"))["rule"]
    assert rule == stats.verdict_rule(stats.MARGIN, ("better", "equal"))
    assert quoted_words(rule) in quoted_words(doc_text())


V2_REPORTS = ["results/v2/report/stats.json", "results/v2_shaping/report/stats.json"]
CLAIM_REF = re.compile(r"`([a-z0-9_]+)`:\s+\*\*([^*]+)\*\*")


def v2_verdicts():
    """{claim id: (verdict, robust)} of every claim the v2 reports judged (a claim with no
    data in one sweep, such as the shaping claim in results/v2, is taken from the other)."""
    out = {}
    for path in V2_REPORTS:
        families = json.loads(read(path))["families"]
        for fam in families.values():
            for cid, c in fam["claims"].items():
                if c["verdict"] in ("no data", "not run"):
                    continue
                assert cid not in out, f"{cid} judged in two v2 reports"
                out[cid] = (c["verdict"], c["robust"])
    return out


def test_the_doc_quotes_the_v2_rule():
    """The rule the v2 report applied, at protocol_v2.yaml's margin, verbatim."""
    rule = json.loads(read(V2_REPORTS[0]))["rule"]
    assert quoted_words(rule) in quoted_words(doc_text())


def test_verdict_words_the_doc_names_are_the_reports():
    """Prose that names a claim by its id, `claim_id`: **verdict** (or **verdict, robust**),
    says what the v2 report says."""
    verdicts = v2_verdicts()
    named = [(cid, said) for cid, said in CLAIM_REF.findall(doc_text()) if cid in verdicts]
    assert len(named) >= 10
    for cid, said in named:
        verdict, robust = verdicts[cid]
        said = " ".join(said.split())        # the doc's line breaks
        assert said in (verdict, f"{verdict}, {robust}"), \
            f"the doc says {cid} is {said!r}; the report: {verdict!r}, {robust!r}"


def test_the_doc_has_marked_tables():
    kinds = [k for k, _, rows in marked_tables() if rows]
    assert kinds.count("copied") >= 5 and kinds.count("numbers") >= 3


@pytest.mark.parametrize("kind, sources, rows", marked_tables())
def test_marked_tables_match_their_reports(kind, sources, rows):
    assert rows, f"no table after the marker for {sources}"
    texts = [read(s) for s in sources]
    if kind == "copied":
        source_rows = {r for t in texts for r in t.splitlines() if r.startswith("|")}
        for row in rows:
            assert row in source_rows, f"{row!r} is not in {sources}: regenerate the doc's table"
        return
    numbers = {n for t in texts for n in NUMBER.findall(t)}
    for row in rows[2:]:
        for n in NUMBER.findall(row.replace("−", "-")):
            assert n in numbers, f"{n} in {row!r} is not in {sources}"


def test_paths_the_doc_names_exist():
    text = doc_text()
    paths = set(re.findall(r"\(\.\./(results/[^)\s]+)\)", text))
    paths |= set(re.findall(r"`(results/[^`\s<]+\.(?:md|png|json))`", text))
    assert len(paths) > 10
    for p in sorted(paths):
        assert os.path.exists(os.path.join(ROOT, p)), p


AGREE_REF = re.compile(r"`([a-z0-9_]+)`:\s+\*\*([^*]+)\*\*\s+\((\d+) of (\d+) metrics")


def v2_agreement():
    """{claim id: (agree, of)} of the v2 reports' metric_agreement tables."""
    out = {}
    for path in V2_REPORTS:
        for claims in json.loads(read(path))["metric_agreement"].values():
            for cid, a in claims.items():
                if a["verdict"] not in ("no data", "not run"):
                    out[cid] = (a["agree"], a["of"])
    return out


def test_agreement_counts_the_doc_gives_are_the_reports():
    """`claim_id`: **verdict** (k of n metrics): k and n are the report's metric_agreement."""
    agreement = v2_agreement()
    named = AGREE_REF.findall(doc_text())
    assert len(named) >= 5
    for cid, _, k, n in named:
        assert cid in agreement, f"{cid}: no such v2 claim"
        assert (int(k), int(n)) == agreement[cid], \
            f"the doc says {cid}: {k} of {n} metrics; the report: {agreement[cid]}"


def test_the_main_result_is_on_the_first_screen_and_history_is_apart():
    """reproduction.md: a contents list, then the main result within the first 50 lines, naming
    verdicts by claim id (checked above); the 3- and 10-seed studies live in history.md, linked."""
    with open(DOC, encoding="utf-8") as f:
        lines = f.read().splitlines()
    head = "\n".join(lines[:50])
    assert "**Contents**" in "\n".join(lines[:5])
    assert "## The main result" in head
    start = head.index("## The main result")
    assert len(CLAIM_REF.findall(head[start:])) >= 6
    assert "(history.md)" in head
    text = "\n".join(lines)
    assert "## History" not in text and "results/paper10/report/sensitivity" not in text
    with open(HISTORY, encoding="utf-8") as f:
        history = f.read()
    assert "results/paper10/report/sensitivity_paper_performance.md" in history
    assert "(reproduction.md)" in history


def test_extending_guide_shows_the_files_the_tests_build():
    """docs/extending.md's code blocks marked `<!-- file: PATH -->` are those files, byte for
    byte (tests/extending/: the guide's worked basis and environment, which
    tests/test_extending.cpp compiles and trains): the guide cannot drift from working code."""
    guide = read("docs/extending.md")
    blocks = re.findall(r"<!-- file: (\S+) -->\n```cpp\n(.*?)```\n", guide, re.S)
    assert {path for path, _ in blocks} == {
        "tests/extending/monomial.h", "tests/extending/monomial.cpp",
        "tests/extending/line_walk.h", "tests/extending/line_walk.cpp"}
    for path, code in blocks:
        assert code == read(path), f"docs/extending.md's block for {path} is not the file"
