"""The parser of ``armhand`` and of every sub-command: :class:`ArmhandParser`.

Every parser is an :class:`ArmhandParser`, so the help of every sub-command is written the same
way without each command module repeating it: descriptions and epilogs are plain text (reST
markup such as roles and double backquotes is removed, paragraphs and lists are re-wrapped), a
sub-command without a description gets its one-line help, every option with a value shows its
default, and a missing sub-command prints the help and exits with status 2. A bad option value
is one line (:class:`BadOptionValue`). A sub-command's help opens with one usage line (its
``synopsis``: the required options, then ``[options]``) and one example
(``add_parser(name, synopsis=..., example=...)``), ``tests/test_cli_help.py`` runs each example's
parse.
"""

from __future__ import annotations

import argparse
import re
import sys
import textwrap
from collections.abc import Sequence
from typing import Any, NoReturn

__all__ = ["ArmhandParser", "BadOptionValue", "HelpFormatter", "join_negative_values", "plain_text"]

_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


def join_negative_values(argv: Sequence[str]) -> list[str]:
    """Turn ``--opt -0.5,1`` into ``--opt=-0.5,1`` so argparse does not read it as an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if (
            tok.startswith("--")
            and "=" not in tok
            and i + 1 < len(argv)
            and _NEGATIVE_VALUE.match(argv[i + 1])
        ):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


_ROLE = re.compile(r":(?:mod|func|class|meth|data|attr|obj|exc|ref|doc|term):`~?([^`]*)`")
_LIST_ITEM = re.compile(r"(?:[*-]|\d+\.)\s+")


def plain_text(text: str) -> str:
    """Docstring text without reST markup: roles (``:mod:`x```) and double backquotes go, a
    literal-block ``::`` becomes ``:``; indentation is normalised (:func:`inspect.cleandoc`)."""
    import inspect

    text = _ROLE.sub(lambda m: m.group(1), inspect.cleandoc(text))
    text = text.replace("``", "")
    return re.sub(r"(\S)::$", r"\1:", re.sub(r"^::$", "", text, flags=re.M), flags=re.M)


class HelpFormatter(argparse.HelpFormatter):
    """Re-wraps description paragraphs and list items (``*``, ``-``, ``1.``) to the terminal,
    keeps indented blocks as they are, and appends ``(default: X)`` to every option that takes a
    value and whose help does not state its default already."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        out = []
        for para in re.split(r"\n\s*\n", text.strip("\n")):
            lines = para.splitlines()
            if all(line.startswith("  ") for line in lines):  # a literal block
                out.append("\n".join(indent + line for line in lines))
                continue
            items: list[str] = []
            for line in lines:
                if not items or _LIST_ITEM.match(line.strip()):
                    items.append(line.strip())
                else:
                    items[-1] += " " + line.strip()
            wrapped = []
            for item in items:
                m = _LIST_ITEM.match(item)
                hang = indent + " " * (len(m.group(0)) if m else 0)
                wrapped.append(
                    textwrap.fill(
                        item,
                        width,
                        initial_indent=indent,
                        subsequent_indent=hang,
                        break_on_hyphens=False,  # keeps --update-docs, 20-30 whole
                    )
                )
            out.append("\n".join(wrapped))
        return "\n\n".join(out)

    def _split_lines(self, text: str, width: int) -> list[str]:
        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            action.option_strings
            and action.nargs != 0
            and not action.required
            and action.default not in (None, argparse.SUPPRESS)
            and "default" not in text.lower()
        ):
            text += " (default: %(default)s)"
        return text


class _SubParsersAction(argparse._SubParsersAction):  # type: ignore[type-arg]
    """Sub-commands whose parser description defaults to the sub-command's one-line help, and
    whose usage is one line and an example when they give them."""

    def add_parser(
        self, name: str, synopsis: str | None = None, example: str | None = None, **kwargs: Any
    ) -> argparse.ArgumentParser:
        """``synopsis``: the usage line after the command's name (e.g. ``"--object NAME|PATH
        --position X,Y [options]"``); ``example``: one command line that runs it."""
        if kwargs.get("description") is None and kwargs.get("help"):
            kwargs["description"] = kwargs["help"][0].upper() + kwargs["help"][1:] + "."
        if synopsis is not None:
            kwargs["usage"] = f"%(prog)s {synopsis}" + (f"\nexample: {example}" if example else "")
        parser = super().add_parser(name, **kwargs)
        parser.example = example  # type: ignore[attr-defined]  # read by tests/test_cli_help.py
        return parser  # type: ignore[no-any-return]


class BadOptionValue(SystemExit):
    """A bad option value caught at parse time (its one line printed): :func:`main` returns 2
    for it as for any other bad input."""


class ArmhandParser(argparse.ArgumentParser):
    """The parser class of ``armhand`` and of every sub-command (argparse makes sub-parsers of
    their parent's class): plain-text help (:func:`plain_text`, :class:`HelpFormatter`),
    required sub-commands, and the full help on a missing sub-command."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        if kwargs.get("formatter_class") in (None, argparse.RawDescriptionHelpFormatter):
            kwargs["formatter_class"] = HelpFormatter
        for key in ("description", "epilog"):
            if kwargs.get(key):
                kwargs[key] = plain_text(kwargs[key])
        super().__init__(*args, **kwargs)
        self.register("action", "parsers", _SubParsersAction)

    def add_subparsers(self, **kwargs: Any) -> Any:
        """Sub-commands are required (a missing one is a usage error, exit status 2); their
        ``prog`` is this parser's (not read off its usage, which may be a synopsis)."""
        kwargs.setdefault("required", True)
        kwargs.setdefault("prog", self.prog)
        return super().add_subparsers(**kwargs)

    def error(self, message: str) -> NoReturn:
        """On a missing sub-command print the full help (to stderr), then the error; a bad
        option value (argparse's ``argument --OPT: ...``) is one line without the usage;
        otherwise argparse's usage and error. Exit status 2."""
        subs = [a for a in self._actions if isinstance(a, argparse._SubParsersAction)]
        if subs and subs[0].metavar and f"required: {subs[0].metavar}" in message:
            self.print_help(sys.stderr)
            choices = ", ".join(subs[0].choices or ())
            self.exit(2, f"{self.prog}: error: missing {subs[0].metavar} (one of: {choices})\n")
        if message.startswith("argument "):  # "argument --OPT: ..." -> "armhand: error: --OPT: ..."
            one = " ".join(message.split())[len("argument ") :]
            root = self.prog.split()[0]
            print(f"{root}: error: {one} (see {self.prog} --help)", file=sys.stderr)
            raise BadOptionValue(2)
        super().error(message)
