"""The docs where a claim can drift without anyone noticing: every relative link and section
anchor in README.md and docs/*.md resolves; every 'docs/X.md, "Section"' pointer in the
experiments' YAML comments and the docs names a section that exists; the numbers the docs quote
from summary.json are what the committed runs say."""

import glob
import json
import os
import re

import pytest

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))
DOCS = [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))
LINK = re.compile(r"\]\(([^)\s]+)\)")
HEADING = re.compile(r"^#{1,6} +(.+?) *$", re.M)
POINTER = re.compile(r"(docs/[a-z_]+\.md), \"([^\"]+)\"")


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def slug(heading):
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"`|\*\*|\*", "", heading).strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def headings(path):
    text = re.sub(r"```.*?```", "", read(path), flags=re.S)  # no headings inside code blocks
    return [h for h in HEADING.findall(text)]


def links():
    out = []
    for doc in DOCS:
        text = re.sub(r"```.*?```", "", read(doc), flags=re.S)
        for target in LINK.findall(text):
            if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
                continue
            out.append((os.path.relpath(doc, ROOT), target))
    return out


def test_there_are_links_to_check():
    assert len(links()) >= 10


@pytest.mark.parametrize("doc, target", links())
def test_relative_links_and_anchors_resolve(doc, target):
    path, _, anchor = target.partition("#")
    file = os.path.normpath(os.path.join(ROOT, os.path.dirname(doc), path)) if path else \
        os.path.join(ROOT, doc)
    assert os.path.exists(file), f"{doc}: link to {target!r}: no such file"
    if anchor:
        assert file.endswith(".md"), f"{doc}: anchor into a non-Markdown file: {target!r}"
        slugs = {slug(h) for h in headings(file)}
        assert anchor in slugs, f"{doc}: no section #{anchor} in {path or doc}"


def pointers():
    sources = DOCS + sorted(glob.glob(os.path.join(ROOT, "experiments", "**", "*.yaml"),
                                      recursive=True))
    sources += sorted(glob.glob(os.path.join(ROOT, "scripts", "*.py")))
    out = []
    for src in sources:
        text = re.sub(r"\n\s*#\s*", " ", read(src))  # a pointer may wrap onto a comment line
        for doc, section in POINTER.findall(text):
            out.append((os.path.relpath(src, ROOT), doc, section))
    return out


def test_there_are_section_pointers_to_check():
    assert len(pointers()) >= 5


@pytest.mark.parametrize("src, doc, section", pointers())
def test_section_pointers_name_a_section(src, doc, section):
    path = os.path.join(ROOT, doc)
    assert os.path.exists(path), f"{src}: points at {doc}, which does not exist"
    names = [re.sub(r"`", "", h) for h in headings(path)]
    assert any(n == section or n.startswith(section + " ") for n in names), \
        f"{src}: {doc} has no section {section!r} (it has: {names})"


def summary(run):
    return json.loads(read(os.path.join(ROOT, "results", run, "summary.json")))


# (doc, the text it quotes, the committed run whose summary.json it quotes, the key)
QUOTED = [
    ("docs/performance.md", "`replay_bytes` 8,650,000", "paper10/cartpole/cheb4/seed0", "replay_bytes"),
    ("docs/performance.md", "`replay_bytes`\n22,250,000", "paper10/acrobot/cheb8/seed0", "replay_bytes"),
]


@pytest.mark.parametrize("doc, quoted, run, key", QUOTED)
def test_numbers_quoted_from_summaries(doc, quoted, run, key):
    text = read(os.path.join(ROOT, doc))
    assert quoted in text, f"{doc} no longer quotes {quoted!r}: update this test with the doc"
    number = int(re.sub(r"\D", "", quoted))
    assert summary(run)[key] == number, f"{doc} says {key} {number}; {run} says {summary(run)[key]}"
