"""The examples of the docs run: every python block of docs/api.md and docs/plots.md, in a fresh folder.

In the fast tier the blocks run with the figures built but not rasterized
(test_docs_commands.unrasterized: the package makes every figure from the table and summary,
matplotlib's drawing of it into pixels or PDF is left out, 3 to 5 s of CPU a set), and the blocks
that convert the big finishing sample (125,806 rows) convert the circle instead (the same calls:
a sink, a digest fed chunk by chunk, its figures); the slow twin runs those blocks as they are,
every figure drawn."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from test_docs_commands import unrasterized

DOCS = Path(__file__).resolve().parent.parent / "docs"


def _blocks(page: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", (DOCS / page).read_text(encoding="utf-8"), flags=re.S)


def test_the_api_page_has_examples():
    assert len(_blocks("api.md")) >= 4


PAGES = ("api.md", "plots.md")
BLOCKS = [(p, i) for p in PAGES for i in range(len(_blocks(p)))]


BIG, SMALL = 'oc.sample("finishing_5axis.ngc")', 'oc.sample("paper_circle.ngc")'


def _run(page, index, *, small=False):
    text = _blocks(page)[index]
    exec(compile(text.replace(BIG, SMALL) if small else text, f"docs/{page} block {index + 1}", "exec"), {})


@pytest.mark.parametrize("page, index", BLOCKS)
def test_example_runs(page, index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with unrasterized(monkeypatch):
        _run(page, index, small=True)


#: The blocks that draw figures or convert the finishing sample (the others are the same in both tiers).
AS_THEY_ARE = [(p, i) for p, i in BLOCKS
               if BIG in _blocks(p)[i] or re.search(r"\b(plot|plot_table|write_plots)\(", _blocks(p)[i])]


def test_the_blocks_that_differ_are_found():
    assert {("plots.md", 0), ("plots.md", 1), ("api.md", 0)} <= set(AS_THEY_ARE) and len(AS_THEY_ARE) < len(BLOCKS)
    assert any(BIG in _blocks(p)[i] for p, i in AS_THEY_ARE)


@pytest.mark.slow  # every figure drawn, the finishing sample converted: about 15 s
@pytest.mark.parametrize("page, index", AS_THEY_ARE)
def test_example_runs_with_its_figures_drawn(page, index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _run(page, index)
    drawn = sorted(tmp_path.rglob("*.png")) + sorted(tmp_path.rglob("*.pdf"))
    assert all(p.stat().st_size > 10_000 for p in drawn)
