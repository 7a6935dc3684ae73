"""One vocabulary (issue 20 item 3): every status a result carries comes from
:class:`armhand.core.status.Status`; no module writes a status as a string literal."""

from __future__ import annotations

import ast
import json
from pathlib import Path

from armhand.core.status import CONVERGED, MAX_TIME, STATUSES, Status, check_status

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("armhand", "robots", "quality", "calib", "planning")
#: names that are also field or option names (a dict key, an option's field name)
FIELD_CALLS = {"as_count", "as_int", "as_positive", "as_nonnegative"}


def status_literals(source: str) -> list[tuple[int, str]]:
    """``(line, text)`` of each string constant of ``source`` that is a status name, other than
    a docstring, a dict key, a subscript or a field name given to an input check."""
    tree = ast.parse(source)
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            skip |= {id(k) for k in node.keys if k is not None}
        elif isinstance(node, ast.Subscript):
            skip.add(id(node.slice))
        elif isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            skip.add(id(node.value))  # docstrings and bare strings
        elif isinstance(node, ast.Call):
            name = getattr(node.func, "id", getattr(node.func, "attr", ""))
            if name in FIELD_CALLS and node.args:
                skip.add(id(node.args[0]))
    return [
        (n.lineno, n.value)
        for n in ast.walk(tree)
        if isinstance(n, ast.Constant) and isinstance(n.value, str)
        and n.value in STATUSES and id(n) not in skip
    ]  # fmt: skip


def test_no_module_writes_a_status_as_a_literal():
    bad = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            if path == ROOT / "armhand" / "core" / "status.py":
                continue
            for line, text in status_literals(path.read_text(encoding="utf-8")):
                bad.append(f"{path.relative_to(ROOT)}:{line} {text!r}")
    assert not bad, "use armhand.core.status.Status:\n" + "\n".join(bad)


def test_the_check_finds_a_literal_and_passes_a_key():
    assert status_literals('status = "converged"') == [(1, "converged")]
    assert status_literals('if s != "max_time":\n    pass') == [(1, "max_time")]
    assert status_literals('d = {"converged": 1}; x = d["max_time"]') == []
    assert status_literals('"""converged"""') == []


def test_a_status_is_its_text():
    assert CONVERGED == "converged" and f"{MAX_TIME}" == "max_time" and str(MAX_TIME) == "max_time"
    assert json.dumps({"status": CONVERGED}) == '{"status": "converged"}'
    assert set(STATUSES) == {s.value for s in Status}
    assert check_status("max_time") == MAX_TIME
