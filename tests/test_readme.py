"""Every command and snippet of the README runs as printed, from an empty directory.

Shell blocks (```bash) run line by line in a fresh temporary directory, with ``armhand`` and
``python`` resolving to this interpreter (``sys.executable -m armhand``); Python blocks run in
this process from a fresh directory; text blocks (```text) show output and are checked by the
test of their command. Blocks are skipped only when the README marks them with
``<!-- tests/test_readme.py does not run this block: WHY -->``, and the test pins which those
are: the two opening commands (CI runs them itself) and the notebook regeneration (a long job that
rewrites tracked files).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # README examples: one process per command

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TEXT = README.read_text(encoding="utf-8")
SKIP_MARK = "<!-- tests/test_readme.py does not run this block:"
_BLOCK = re.compile(
    r"(?P<mark><!-- tests/test_readme\.py[^\n]*-->\n)?```(?P<lang>\w*)\n(?P<body>.*?)```", re.S
)
BLOCKS = [(m["lang"], m["body"], bool(m["mark"])) for m in _BLOCK.finditer(TEXT)]

OPENING = [
    "python3 -m venv .venv && . .venv/bin/activate && pip install -e "
    '".[dev,peers]" && armhand demo',
    ". .venv/bin/activate && python -m pytest",
]


def _lines(body: str) -> list[str]:
    """The commands of a shell block: continuation lines joined, blank lines dropped."""
    return [c.strip() for c in body.replace("\\\n", " ").splitlines() if c.strip()]


def test_readme_opens_with_the_two_commands():
    lang, body, skipped = BLOCKS[0]
    assert lang == "bash" and skipped and _lines(body) == OPENING


def test_only_the_opening_commands_and_the_notebook_rebuild_are_skipped():
    assert all(lang in ("bash", "python", "text") for lang, _, _ in BLOCKS), "a block's language"
    # text blocks show output, each checked where its command is tested: the demo's report
    # (tests/test_demo.py compares it with the demo's own lines)
    shown = [body for lang, body, _ in BLOCKS if lang == "text"]
    assert len(shown) == 1 and shown[0].startswith("armhand demo: the toolkit end to end")
    skipped = [_lines(body) for _, body, s in BLOCKS if s]
    assert skipped == [OPENING, [". .venv/bin/activate && .ci/notebooks"]]
    assert TEXT.count(SKIP_MARK) == 2


def test_ci_runs_the_opening_commands_from_the_readme():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "readme_line 1" in ci and "readme_line 2" in ci
    assert "pip install" not in ci.replace("pip install -q --upgrade pip", "")


@pytest.fixture()
def shell_env(tmp_path: Path) -> dict[str, str]:
    """PATH with ``armhand`` and ``python`` shims running this interpreter; PYTHONPATH the tree."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name, args in (("armhand", " -m armhand"), ("python", "")):
        shim = bin_dir / name
        shim.write_text(f'#!/bin/sh\nexec "{sys.executable}"{args} "$@"\n')
        shim.chmod(0o755)
    env = dict(os.environ)
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    return env


SHELL = [i for i, (lang, _, s) in enumerate(BLOCKS) if lang == "bash" and not s]
PYTHON = [i for i, (lang, _, s) in enumerate(BLOCKS) if lang == "python" and not s]


@pytest.mark.parametrize("index", SHELL)
def test_readme_shell_block_runs(index, tmp_path, shell_env):
    work = tmp_path / "work"
    work.mkdir()
    for line in _lines(BLOCKS[index][1]):
        r = subprocess.run(["bash", "-eo", "pipefail", "-c", line], cwd=work, env=shell_env,
                           capture_output=True, text=True, timeout=300)  # fmt: skip
        assert r.returncode == 0, f"README: `{line}` exited {r.returncode}:\n{r.stderr[-2000:]}"
        assert "Traceback" not in r.stderr, f"README: `{line}`:\n{r.stderr[-2000:]}"


@pytest.mark.parametrize("index", PYTHON)
def test_readme_python_block_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(BLOCKS[index][1], f"README block {index}", "exec"), {})


def _shapes() -> dict[str, str]:
    """Each command's documented ``--json`` shape (from its --help epilog)."""
    from armhand.cli import build_parser

    out = {}
    todo = [("armhand", build_parser())]
    while todo:
        name, p = todo.pop()
        subs = [a for a in p._actions if a.__class__.__name__.endswith("SubParsersAction")]
        if subs:
            todo += [(f"{name} {n}", sp) for n, sp in subs[0].choices.items()]
            continue
        epilog = " ".join((p.epilog or "").split())
        if "--json prints {" in epilog:
            text = epilog[epilog.index("--json prints {") + len("--json prints ") :]
            depth = 0
            for k, ch in enumerate(text):
                depth += {"{": 1, "}": -1}.get(ch, 0)
                if depth == 0:
                    out[name] = text[: k + 1]
                    break
    return out


def test_readme_documents_each_commands_json_shape():
    shapes = _shapes()
    assert len(shapes) >= 8
    flat = " ".join(TEXT.split())
    for name, shape in shapes.items():
        assert f"| `{name}` | `{shape}`" in flat, f"README: {name}'s JSON shape differs from --help"


def test_readme_shows_every_command():
    shown = "\n".join(body for lang, body, _ in BLOCKS if lang == "bash")
    for name in _shapes() | {"armhand urdf": "", "armhand view": ""}:
        assert re.search(rf"^{name}\b", shown, re.M) or f"&& {name}" in shown, name
