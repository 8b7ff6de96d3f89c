"""The report's figure cache (scripts/report.py): a figure is drawn again only when what it is
drawn from changed. Its key (`figure_key`) hashes the figure's data with this code and
matplotlib's version; what a figure was drawn as (the sha256 of its .png and .pdf) is recorded
under that key in the statistics cache (<sweep>/.stats_cache.json, stats.memo_put); a report
whose previous report folder still holds those bytes links them instead of drawing
(`figure_current`, report_figures.new_figure). The per-cell run records and curve bands are
cached by scripts/cells.py, the bootstrap intervals and the power table by stats.memoised."""

import hashlib
import importlib.metadata
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import stats  # noqa: E402

# What a figure's pixels depend on besides its data: the code that draws and labels it.
FIGURE_SOURCES = ("report_figures.py", "report_cache.py", "report_text.py", "stats.py",
                  "metrics.py", "chdqn_results.py", "formats.py", "formats.json")


def _figure_code():
    h = hashlib.sha256(importlib.metadata.version("matplotlib").encode())
    here = os.path.dirname(os.path.abspath(__file__))
    for name in FIGURE_SOURCES:
        with open(os.path.join(here, name), "rb") as f:
            h.update(f.read())
    return h.hexdigest()


FIGURE_CODE = _figure_code()


def figure_key(kind, *parts):
    """A hash of everything a figure is drawn from: its data, this code, matplotlib's version."""
    h = hashlib.sha256(f"figure {kind} {FIGURE_CODE}".encode())
    for p in parts:
        h.update(np.asarray(p, dtype=float).tobytes() if isinstance(p, (list, np.ndarray))
                 else repr(p).encode())
        h.update(b"|")
    return h.hexdigest()


def _file_digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def figure_current(stem, key):
    """Whether stem.png and stem.pdf hold what the figure of `key` was drawn as (recorded in
    the statistics cache by `record`): then drawing it again would write the same bytes."""
    want = stats.memo_get(key)
    if not isinstance(want, dict) or not want:
        return False
    try:
        return all(_file_digest(f"{stem}.{ext}") == digest for ext, digest in want.items())
    except OSError:
        return False


def record(key, paths):
    """Records what the figure of `key` was drawn as: the digest of each of its files."""
    stats.memo_put(key, {p.rsplit(".", 1)[1]: _file_digest(p) for p in paths})
