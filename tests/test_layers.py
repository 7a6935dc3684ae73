"""The house reads bottom-up: imports only go down the floors of docs/ARCHITECTURE.md.

0. ``armhand.core``: the shared base; imports no sibling package.
1. ``robots``, ``quality``, ``calib``: each imports the base (and itself), not each other.
2. ``armhand.ik``, ``planning``: the base and layer 1 (``planning`` may use ``armhand.ik``).
3. the shell (``armhand.cli``, ``bench``, ``demo``, ``viewer``, the scenes): anything below.

Every ``import`` counts, also those inside functions and under ``TYPE_CHECKING``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("armhand", "robots", "quality", "calib", "planning")

#: (module prefix, layer), most specific first.
UNITS: tuple[tuple[str, int], ...] = (
    ("armhand.core", 0),
    ("robots", 1),
    ("quality", 1),
    ("calib", 1),
    ("armhand.ik", 2),
    ("planning", 2),
    ("armhand", 3),
)
#: Imports across units of one layer that are allowed (importer, imported).
SIDEWAYS = {("planning", "armhand.ik")}


def unit_of(module: str) -> tuple[str, int] | None:
    for prefix, layer in UNITS:
        if module == prefix or module.startswith(prefix + "."):
            return prefix, layer
    return None


def imported_modules(source: str, module: str, is_package: bool) -> list[tuple[int, str]]:
    """``(line, absolute module name)`` of every import in ``source`` (of module ``module``)."""
    out: list[tuple[int, str]] = []
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.append((node.lineno, name))
            # `from armhand import cli` imports armhand.cli
            out += [(node.lineno, f"{name}.{a.name}") for a in node.names]
    return out


def violations(source: str, module: str, is_package: bool = False) -> list[str]:
    """The imports of ``module`` that go up or sideways."""
    src = unit_of(module)
    assert src is not None, module
    bad = []
    for line, name in imported_modules(source, module, is_package):
        dst = unit_of(name)
        if dst is None or dst[0] == src[0]:
            continue
        if dst[1] < src[1] or (src[0], dst[0]) in SIDEWAYS:
            continue
        if name == "armhand" and src[0].startswith("armhand"):
            continue  # the (empty) top-level package itself, a parent of every armhand module
        bad.append(f"{module}:{line} imports {name} (layer {dst[1]} from layer {src[1]})")
    return bad


def _modules() -> list[tuple[str, Path]]:
    mods = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            mods.append((name, path))
    return mods


def test_imports_only_go_down_the_layers():
    bad = []
    for name, path in _modules():
        bad += violations(path.read_text(encoding="utf-8"), name, path.name == "__init__.py")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize(
    ("module", "source"),
    [
        ("robots.arm_hand", "from armhand.cli.kit import load_robot"),  # a package: the shell
        ("robots.arm_hand", "def f():\n    from armhand.viewer import Scene"),
        ("armhand.core.frames", "import robots"),  # the base importing a package
        ("quality.grasp", "from calib import kabsch"),  # sideways in layer 1
        ("robots.arm_hand", "from armhand.ik.tasks import Task"),  # up to layer 2
        ("armhand.ik.solve", "from planning import plan"),  # ik may not use planning
        ("armhand.core.errors", "from .. import cli"),  # relative, to the shell
    ],
)
def test_the_check_finds_an_upward_import(module, source):
    assert violations(source, module)


@pytest.mark.parametrize(
    ("module", "source"),
    [
        ("robots.arm_hand", "from armhand.core.output import emit"),
        ("armhand.cli.view", "from armhand.cli.kit import Q_HELP"),
        ("armhand.cli.plan", "from armhand.plan_scene import plan_scene"),
        ("planning.planner", "from armhand.ik import solve_ik"),
        ("armhand.ik.solve", "from robots.configuration import Configuration"),
        ("quality.exact", "from .epa import run_epa"),
    ],
)
def test_the_check_allows_downward_imports(module, source):
    assert not violations(source, module)


def test_every_module_belongs_to_a_layer():
    assert all(unit_of(name) is not None for name, _ in _modules())


def test_the_architecture_document_draws_these_floors():
    """docs/ARCHITECTURE.md's table names every unit with the floor this test checks."""
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0].isdigit():
            for unit in cells[1].split(","):
                rows[unit.strip().strip("`")] = int(cells[0])
    for prefix, layer in UNITS:
        assert rows.get(prefix) == layer, (prefix, layer, rows)


def test_the_packages_hold_no_argparse_code():
    """Every sub-command's parsing is the shell's (armhand/cli/): below it, no module imports
    argparse, except the base's one resolver of file options and its option types."""
    allowed = {"armhand.core.examples", "armhand.core.output"}
    bad = []
    for name, path in _modules():
        unit = unit_of(name)
        if unit is None or unit[1] == 3 or name in allowed:
            continue
        src = path.read_text(encoding="utf-8")
        is_pkg = path.name == "__init__.py"
        found = imported_modules(src, name, is_pkg)
        bad += [f"{name}:{line}" for line, mod in found if mod == "argparse"]
    assert not bad, bad
    assert imported_modules("import argparse", "robots.x", False) == [(1, "argparse")]
