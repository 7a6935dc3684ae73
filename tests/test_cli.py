"""The command line as a user meets it: plain --help, defaults shown, exit status 2 without a
sub-command, one documented JSON shape per command, packaged examples behind every file option."""

from __future__ import annotations

import argparse
import json
import re
from typing import Any

import numpy as np
import pytest

from armhand.cli import build_parser, main, plain_text
from armhand.core.examples import EXAMPLES, FILE_OPTIONS


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            return dict(a.choices)
    return {}


def all_commands() -> dict[tuple[str, ...], argparse.ArgumentParser]:
    """Every (sub-)command's parser by its path, e.g. ``("calib", "points")``."""
    out: dict[tuple[str, ...], argparse.ArgumentParser] = {}
    todo: list[tuple[tuple[str, ...], argparse.ArgumentParser]] = [((), build_parser())]
    while todo:
        path, p = todo.pop()
        out[path] = p
        todo += [((*path, name), sub) for name, sub in _subparsers(p).items()]
    return out


COMMANDS = all_commands()
LEAVES = {path: p for path, p in COMMANDS.items() if path and not _subparsers(p)}


# ------------------------------------------------------------------------------- --help text
@pytest.mark.parametrize("path", sorted(COMMANDS), ids=" ".join)
def test_help_is_plain_text(path):
    text = COMMANDS[path].format_help()
    for markup in (":mod:", ":func:", ":class:", ":data:", "``"):
        assert markup not in text, f"armhand {' '.join(path)} --help shows {markup!r}"


def test_plain_text_removes_roles_and_literals():
    doc = "Runs :func:`armhand.cli.main` on ``x``::\n\n    armhand demo\n\nThen :mod:`y`.\n"
    assert plain_text(doc) == "Runs armhand.cli.main on x:\n\n    armhand demo\n\nThen y."


@pytest.mark.parametrize("path", sorted(LEAVES), ids=" ".join)
def test_every_command_has_a_description(path):
    assert (LEAVES[path].description or "").strip(), f"armhand {' '.join(path)} has none"


@pytest.mark.parametrize("path", sorted(LEAVES), ids=" ".join)
def test_every_option_has_help_and_shows_its_default(path):
    parser = LEAVES[path]
    fmt = parser._get_formatter()
    for a in parser._actions:
        if not a.option_strings or a.nargs == 0 or isinstance(a, argparse._HelpAction):
            continue
        assert a.help, f"{' '.join(path)} {a.option_strings[0]} has no help"
        if a.required:
            continue
        text = fmt._expand_help(a)
        assert "default" in text.lower(), f"{' '.join(path)} {a.option_strings[0]}: {text!r}"
        if a.default is not None:
            assert str(a.default) in text


@pytest.mark.parametrize("argv", [[], ["calib"]], ids=["armhand", "armhand calib"])
def test_missing_sub_command_prints_help_and_exits_2(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert "usage:" in err and "positional arguments" in err and "error: missing" in err


# --------------------------------------------------------------------------------- JSON shapes
_TOKEN = re.compile(r'"[^"]*"|\.\.\.|[{}\[\]:,]|[^\s{}\[\]:,"]+')


def parse_shape(text: str) -> Any:
    """The shape after ``--json prints`` in an epilog: ``{"a", "b": {...}, "c": [{"d"}, ...]}``.

    A dict is ``("dict", {key: shape or None}, open)`` (open: it lists ``...``; key ``NAME``
    stands for any key), a list ``("list", shape)``; anything else is ``None``.
    """
    tokens = _TOKEN.findall(text[text.index("--json prints ") + len("--json prints ") :])
    pos = 0

    def value() -> Any:
        nonlocal pos
        tok = tokens[pos]
        if tok == "{":
            pos += 1
            keys: dict[str, Any] = {}
            is_open = False
            while tokens[pos] != "}":
                if tokens[pos] == "...":
                    is_open, pos = True, pos + 1
                else:
                    key = tokens[pos].strip('"')
                    pos += 1
                    keys[key] = None
                    if tokens[pos] == ":":
                        pos += 1
                        keys[key] = value()
                if tokens[pos] == ",":
                    pos += 1
            pos += 1
            return ("dict", keys, is_open)
        if tok == "[":
            pos += 1
            inner = value()
            while tokens[pos] != "]":
                pos += 1
            pos += 1
            return ("list", inner)
        pos += 1
        return None

    return value()


def check_shape(obj: Any, shape: Any, where: str = "$") -> None:
    if shape is None:
        return
    if shape[0] == "list":
        assert isinstance(obj, list), f"{where}: expected a list"
        for i, item in enumerate(obj):
            check_shape(item, shape[1], f"{where}[{i}]")
        return
    _, keys, is_open = shape
    assert isinstance(obj, dict), f"{where}: expected an object"
    if "NAME" in keys:
        for k, v in obj.items():
            check_shape(v, keys["NAME"], f"{where}.{k}")
        return
    missing = set(keys) - set(obj)
    extra = set() if is_open else set(obj) - set(keys)
    assert not missing and not extra, f"{where}: undocumented {extra}, missing {missing}"
    for k, sub in keys.items():
        if obj[k] is not None:
            check_shape(obj[k], sub, f"{where}.{k}")


def test_shape_checker_can_fail():
    shape = parse_shape('--json prints {"a", "b": [{"c"}, ...], "d": {"NAME": {"e"}}}')
    check_shape({"a": 1, "b": [{"c": 2}], "d": {"x": {"e": 1}}}, shape)
    for bad in (
        {"a": 1, "b": [{"c": 2}]},
        {"a": 1, "b": [{"c": 2, "z": 0}], "d": {}},
        {"a": 1, "b": [{"c": 2}], "d": {"x": {}}},
        {"a": 1, "b": {"c": 2}, "d": {}},
    ):
        with pytest.raises(AssertionError):
            check_shape(bad, shape)


#: One run of each command that prints JSON, on packaged examples (demo and bench: see below).
JSON_RUNS = {
    ("robots",): ["robots", "--json"],
    ("fk",): ["fk", "--json"],
    ("quality",): ["quality", "--grasp", "box_grasp", "--json"],
    ("calib", "points"): [
        "calib",
        "points",
        "--camera",
        "camera_points",
        "--base",
        "base_points",
        "--method",
        "hi",
        "--json",
    ],  # fmt: skip
    ("calib", "axxb"): ["calib", "axxb", "--poses", "poses", "--json"],
    ("calib", "diagnose"): ["calib", "diagnose", "--poses", "{tmp}/pose_rPe_*.yaml", "--json"],
    # its views are rendered first (PREPARE)
    ("calib", "images"): [
        "calib",
        "images",
        "--images",
        "{tmp}/image-*.png",
        "--poses",
        "{tmp}/pose_rPe_*.yaml",
        "--board",
        "9x6",
        "--square",
        "0.0236",
        "--intrinsics",
        "{tmp}/camera.xml",
        "--json",
    ],  # fmt: skip
    ("examples",): ["examples", "--json"],
    ("objects",): ["objects", "--json"],
    ("ik",): ["ik", "--targets", "kuka_barrett_targets", "--json"],
    ("aperture",): ["aperture", "--starts", "1", "--json"],
    ("plan",): [
        "plan",
        "--object",
        "can",
        "--position",
        "0.6,0",
        "--method",
        "thesis",
        "--time-budget",
        "10",
        "--json",
    ],  # fmt: skip
    ("demo",): ["demo", "--html", "", "--json"],
    ("bench",): ["bench", "robots", "--quick", "--out", "{tmp}", "--json"],
}


#: Commands run before a JSON run, e.g. to write its input.
PREPARE = {
    ("calib", "images"): ["calib", "render", "--out", "{tmp}", "--views", "4"],
    ("calib", "diagnose"): ["calib", "render", "--out", "{tmp}", "--views", "4"],
}


def test_every_json_command_has_a_run():
    with_json = {p for p, parser in LEAVES.items() if "--json" in parser._option_string_actions}
    assert with_json == set(JSON_RUNS)


@pytest.mark.parametrize(
    "path",
    [pytest.param(p, marks=pytest.mark.slow) if p == ("demo",) else p for p in sorted(JSON_RUNS)],
    ids=" ".join,
)
def test_json_output_has_the_documented_shape(path, capsys, tmp_path):
    epilog = LEAVES[path].epilog or ""
    assert "--json prints {" in epilog, f"armhand {' '.join(path)} --help documents no JSON"
    argv = [a.replace("{tmp}", str(tmp_path / "out")) for a in JSON_RUNS[path]]
    if path in PREPARE:
        assert main([a.replace("{tmp}", str(tmp_path / "out")) for a in PREPARE[path]]) == 0
        capsys.readouterr()
    assert main(argv) == 0
    check_shape(json.loads(capsys.readouterr().out), parse_shape(epilog))


def test_axxb_json_has_one_shape_for_every_method(capsys):
    keys = set()
    for method in ("park", "shah"):
        assert main(["calib", "axxb", "--poses", "poses", "--method", method, "--json"]) == 0
        keys.add(tuple(sorted(json.loads(capsys.readouterr().out))))
    assert len(keys) == 1


def test_objects_lists_every_name_plan_takes(capsys):
    from armhand.core.objects import BUILTIN_OBJECTS, resolve_object

    assert main(["objects", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["objects"]
    assert [r["name"] for r in listed][: len(BUILTIN_OBJECTS)] == list(BUILTIN_OBJECTS)
    for r in listed[: len(BUILTIN_OBJECTS)]:  # each resolves, at the listed size
        lo, hi = resolve_object(r["name"]).bounds
        np.testing.assert_allclose(r["size_m"], hi - lo)
    assert main(["objects"]) == 0
    text = capsys.readouterr().out.splitlines()
    assert len(text) == len(listed) and text[0].split()[0] == listed[0]["name"]


# ------------------------------------------------------------------------ packaged examples
def test_file_options_are_the_resolved_ones():
    dests = {
        a.dest: a.help or ""
        for p in LEAVES.values()
        for a in p._actions
        if a.option_strings and a.nargs != 0
    }
    assert set(FILE_OPTIONS) <= set(dests)
    reads_file = {d for d, h in dests.items() if re.search(r"\bfile\b(?!'s)", h)}
    assert reads_file <= set(FILE_OPTIONS) | OBJECT_OPTIONS, "an option reads a file unresolved"


#: Options read by armhand.core.objects.resolve_object (a built-in, a YCB name or a file) rather
#: than the file resolver: ``armhand plan --object``.
OBJECT_OPTIONS = {"object_text"}


def test_object_options_take_the_packaged_objects():
    """resolve_object takes every packaged object example by name (the resolver's promise)."""
    from armhand.core.objects import resolve_object

    for e in EXAMPLES.values():
        if e.kind == "object":
            assert len(resolve_object(e.name).points) > 0


def test_example_table_lists_every_packaged_file():
    for e in EXAMPLES.values():
        assert e.path.is_file(), e
    folders = {e.path.parent for e in EXAMPLES.values()}
    on_disk = {f for d in folders for f in d.iterdir() if f.is_file() and f.suffix != ".py"}
    assert on_disk == {e.path for e in EXAMPLES.values()}


@pytest.mark.parametrize(
    "argv, field, listed",
    [
        (["quality", "--grasp", "box"], "--grasp", "box_grasp"),
        (["view", "--object", "cupp", "--html", "x.html"], "--object", "mug"),
        (
            ["calib", "points", "--camera", "cam.txt", "--base", "base_points"],
            "--camera",
            "camera_points, base_points",
        ),  # fmt: skip
        (["calib", "axxb", "--poses", "poses.json"], "--poses", "poses"),
    ],
)
def test_unknown_file_names_list_the_examples(argv, field, listed, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"armhand: error: {field}: ") and f"; packaged: {listed})" in err
    assert len(err.splitlines()) == 1


def test_missing_folder_is_named(capsys, tmp_path):
    assert main(["quality", "--grasp", str(tmp_path / "nope" / "g.json")]) == 2
    assert f"the folder '{tmp_path / 'nope'}' does not exist" in capsys.readouterr().err


def test_an_existing_file_wins_over_an_example(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "poses").write_text("{}")
    assert main(["calib", "axxb", "--poses", "poses"]) == 2  # the local (empty) file is read
    assert "poses" in capsys.readouterr().err
