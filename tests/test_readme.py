"""Every command and snippet of the README runs as printed, from an empty directory, and prints
what the README says it prints.

Shell blocks (```bash) run line by line in a fresh temporary directory, with ``armhand`` and
``python`` resolving to this interpreter (``sys.executable -m armhand``); Python blocks run in
this process from a fresh directory; text blocks (```text) show output and are checked by the
test of their command. Blocks are skipped only when the README marks them with
``<!-- tests/test_readme.py does not run this block: WHY -->``, and the test pins which those
are: the two opening commands (CI runs them itself) and the notebook regeneration (a long job that
rewrites tracked files).

Shown output is checked: in a Python block every ``# -> LINE`` (a line of its own or a trailing
comment) is the next line the block prints, and the block prints exactly those lines; every
Python block shows what it prints. In a shell block, ``# -> LINE`` lines right after a command
are that command's whole standard output (they are not run). In a shown line, ``...`` stands for
any text (what changes from run to run: times); everything else must match character for
character.
"""

from __future__ import annotations

import ast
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


_SHOWN = re.compile(r"# ->(?: (?P<line>.*))?$")


def _lines(body: str) -> list[str]:
    """The commands of a shell block: continuation lines joined, blank lines dropped."""
    return [c.strip() for c in body.replace("\\\n", " ").splitlines() if c.strip()]


def _commands(body: str) -> list[tuple[str, list[str] | None]]:
    """A shell block's commands, each with the output shown beneath it (None where none is)."""
    out: list[tuple[str, list[str] | None]] = []
    for line in _lines(body):
        shown = _SHOWN.match(line)
        if shown is None:
            out.append((line, None))
            continue
        assert out, f"README: shown output {line!r} before any command"
        command, lines = out[-1]
        out[-1] = (command, [*(lines or []), shown["line"] or ""])
    return out


def _shown_output(body: str) -> list[str]:
    """The output lines a Python block shows: each ``# -> LINE`` comment, in order."""
    return [m["line"] or "" for m in map(_SHOWN.search, body.splitlines()) if m]


def _matches(shown: str, printed: str) -> bool:
    """A printed line is the shown one, each ``...`` of the shown line standing for any text."""
    pattern = ".*".join(re.escape(part) for part in shown.rstrip().split("..."))
    return re.fullmatch(pattern, printed.rstrip()) is not None


def _check_output(where: str, shown: list[str], printed: str) -> None:
    lines = printed.rstrip("\n").split("\n") if printed.strip() else []
    diff = "\n".join(f"  shown:   {a!r}\n  printed: {b!r}" for a, b in zip(shown, lines)
                     if not _matches(a, b))  # fmt: skip
    assert len(shown) == len(lines) and not diff, (
        f"README: {where}: the shown output differs from what it printed\n{diff}\n"
        f"printed:\n{printed}"
    )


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
    for line, shown in _commands(BLOCKS[index][1]):
        r = subprocess.run(["bash", "-eo", "pipefail", "-c", line], cwd=work, env=shell_env,
                           capture_output=True, text=True, timeout=300)  # fmt: skip
        assert r.returncode == 0, f"README: `{line}` exited {r.returncode}:\n{r.stderr[-2000:]}"
        assert "Traceback" not in r.stderr, f"README: `{line}`:\n{r.stderr[-2000:]}"
        if shown is not None:
            _check_output(f"`{line}`", shown, r.stdout)


@pytest.mark.parametrize("index", PYTHON)
def test_readme_python_block_runs(index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    body = BLOCKS[index][1]
    shown = _shown_output(body)
    assert shown, f"README block {index}: a Python example shows what it prints (# -> LINE)"
    capsys.readouterr()
    exec(compile(body, f"README block {index}", "exec"), {})
    _check_output(f"Python block {index}", shown, capsys.readouterr().out)


def test_readme_python_blocks_show_by_printing():
    """A bare expression (``r.success, r.q``) shows nothing when the block runs as a script."""
    for index in PYTHON:
        tree = ast.parse(BLOCKS[index][1])
        bare = [n.lineno for n in ast.walk(tree)
                if isinstance(n, ast.Expr) and not isinstance(n.value, ast.Call)]  # fmt: skip
        assert not bare, f"README block {index}: bare expressions on lines {bare}: print them"


def test_shown_output_is_checked():
    """The checks above fail on an altered line, a missing or an extra one."""
    block = "armhand x\n# -> a 1.5 b\n# -> time ... s\nls\n"
    assert _commands(block) == [("armhand x", ["a 1.5 b", "time ... s"]), ("ls", None)]
    assert _shown_output("print(1)  # -> 1\n# -> \nx = 2\n# ->\n") == ["1", "", ""]
    _check_output("ok", ["a 1.5 b", "time ... s"], "a 1.5 b\ntime 2.71 s\n")
    for printed in ("a 1.6 b\ntime 2.71 s\n", "a 1.5 b\n", "a 1.5 b\ntime 2 s\nmore\n",
                    "a 1.5 b\ntime 2.71 ms\n"):  # fmt: skip
        with pytest.raises(AssertionError, match="shown output differs"):
            _check_output("altered", ["a 1.5 b", "time ... s"], printed)


def _shapes() -> dict[str, str]:
    """Each command's documented ``--json`` shape (from its --help epilog)."""
    from armhand.cli import build_parser

    out = {}
    todo = [("armhand", build_parser())]
    while todo:
        name, p = todo.pop()
        subs = [a for a in p._actions if a.__class__.__name__.endswith("SubParsersAction")]
        if subs:
            choices = subs[0].choices
            assert isinstance(choices, dict)  # sub-command name -> its parser
            todo += [(f"{name} {n}", sp) for n, sp in choices.items()]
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
