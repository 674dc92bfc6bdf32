"""The examples of the docs run: every python block of docs/api.md and docs/plots.md, in a fresh folder."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"


def _blocks(page: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", (DOCS / page).read_text(encoding="utf-8"), flags=re.S)


def test_the_api_page_has_examples():
    assert len(_blocks("api.md")) >= 4


PAGES = ("api.md", "plots.md")


@pytest.mark.parametrize("page, index", [(p, i) for p in PAGES for i in range(len(_blocks(p)))])
def test_example_runs(page, index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    exec(compile(_blocks(page)[index], f"docs/{page} block {index + 1}", "exec"), {})
