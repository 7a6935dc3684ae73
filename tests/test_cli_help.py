"""Every sub-command's help leads with one usage line and an example that parses, and every
option that takes a value names it with a chosen metavar (its unit or its kind), not argparse's
upper-cased option name (issue 21 item 4)."""

from __future__ import annotations

import argparse
import shlex

import pytest

from armhand.cli import build_parser
from armhand.cli.parser import join_negative_values


def _commands(
    parser: argparse.ArgumentParser, path: tuple[str, ...] = ()
) -> list[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out.append(((*path, name), sub))
                out.extend(_commands(sub, (*path, name)))
    return out


COMMANDS = _commands(build_parser())


def test_every_command_is_walked() -> None:
    names = {" ".join(p) for p, _ in COMMANDS}
    assert {"plan", "ik", "quality", "calib images", "bench", "demo", "objects"} <= names


@pytest.mark.parametrize(("path", "parser"), COMMANDS, ids=[" ".join(p) for p, _ in COMMANDS])
def test_help_leads_with_one_usage_line_and_an_example(path, parser) -> None:
    lines = parser.format_help().splitlines()
    prog = "armhand " + " ".join(path)
    assert lines[0].startswith(f"usage: {prog} ") and len(lines[0]) <= 110, lines[0]
    assert lines[1].startswith(f"example: {prog}"), lines[1]
    assert lines[2] == ""


@pytest.mark.parametrize(("path", "parser"), COMMANDS, ids=[" ".join(p) for p, _ in COMMANDS])
def test_the_example_parses_to_its_command(path, parser) -> None:
    words = shlex.split(parser.example)
    words = words[: words.index(">")] if ">" in words else words
    assert words[: 1 + len(path)] == ["armhand", *path]
    args = build_parser().parse_args(join_negative_values(words[1:]))
    if any(isinstance(a, argparse._SubParsersAction) for a in parser._actions):
        return  # a group (calib): its example runs one of its commands
    assert args.func is parser.get_default("func")


@pytest.mark.parametrize(("path", "parser"), COMMANDS, ids=[" ".join(p) for p, _ in COMMANDS])
def test_every_value_option_has_a_chosen_metavar(path, parser) -> None:
    for action in parser._actions:
        if not action.option_strings or action.nargs == 0 or action.help == argparse.SUPPRESS:
            continue
        if action.choices is not None:
            continue  # argparse lists the choices
        assert action.metavar is not None, f"{' '.join(path)} {action.option_strings[0]}"
