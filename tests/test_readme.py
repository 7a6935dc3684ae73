"""The README's Python examples run as written (those that need no user files)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)


@pytest.mark.parametrize("index", [i for i, b in enumerate(BLOCKS) if "cam.txt" not in b])
def test_readme_example_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(BLOCKS[index], f"README block {index}", "exec"), {})


def test_readme_opens_with_the_two_commands():
    text = README.read_text(encoding="utf-8")
    first = re.search(r"```bash\n(.*?)```", text, re.S)
    assert first is not None
    lines = first.group(1).strip().splitlines()
    assert len(lines) == 2 and "pip install" in lines[0] and "armhand demo" in lines[0]
    assert lines[1].strip() == "python -m pytest"
