"""The README's Python snippets run as written (from the repository root, as a user of a clone runs them)."""

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SNIPPETS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.DOTALL)


def test_the_readme_has_snippets():
    assert len(SNIPPETS) >= 3  # usage, and the two ways of loading a shipped agent


@pytest.mark.parametrize("code", SNIPPETS, ids=[f"snippet-{i}" for i in range(len(SNIPPETS))])
def test_readme_snippet_runs(code, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)  # the snippets name agents/... relative to the clone
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102  (the repository's own README)
    assert os.getcwd() == str(ROOT)
