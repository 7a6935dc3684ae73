"""The ``armhand`` command line: one entry point, one sub-command module per package.

Each package that offers commands has a ``cli`` module with a ``register(subparsers)`` function that
adds its sub-commands and sets ``func`` (a callable taking the parsed ``argparse.Namespace`` and
returning an exit code). Heavy imports (Pinocchio, meshcat) happen inside those callables, so
``armhand --help`` stays fast.

Every parser is an :class:`ArmhandParser`, so the help of every sub-command is written the same
way without each package repeating it: descriptions and epilogs are plain text (reST markup such
as roles and double backquotes is removed, paragraphs and lists are re-wrapped), a sub-command
without a description gets its one-line help, every option with a value shows its default, and a
missing sub-command prints the help and exits with status 2.

File options (:data:`armhand.core.examples.FILE_OPTIONS`) are resolved before the command runs, so
each accepts a path or a packaged example name. Errors raised on purpose
(:class:`armhand.core.errors.ArmhandError`) are printed as one line, ``armhand: error: <field>:
<problem>``, with exit status 2; nothing else is caught.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
import textwrap
from collections.abc import Sequence
from typing import Any, NoReturn

from armhand.core.errors import ArmhandError

__all__ = [
    "main",
    "build_parser",
    "plain_text",
    "ArmhandParser",
    "COMMAND_MODULES",
]

#: Modules whose ``register(subparsers)`` adds sub-commands, in ``--help`` order.
COMMAND_MODULES: tuple[str, ...] = (
    "robots.cli",
    "armhand.view",
    "quality.cli",
    "calib.cli",
    "armhand.calib_command",
    "armhand.ik_command",
    "armhand.ik.cli",
    "armhand.plan_command",
    "armhand.bench",
    "armhand.demo",
)

_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


def _join_negative_values(argv: Sequence[str]) -> list[str]:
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
    """Sub-commands whose parser description defaults to the sub-command's one-line help."""

    def add_parser(self, name: str, **kwargs: Any) -> argparse.ArgumentParser:
        if kwargs.get("description") is None and kwargs.get("help"):
            kwargs["description"] = kwargs["help"][0].upper() + kwargs["help"][1:] + "."
        return super().add_parser(name, **kwargs)  # type: ignore[no-any-return]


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
        """Sub-commands are required (a missing one is a usage error, exit status 2)."""
        kwargs.setdefault("required", True)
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


def _cmd_examples(args: argparse.Namespace) -> int:
    from armhand.core.examples import EXAMPLES, FILE_OPTIONS
    from armhand.core.output import dumps

    rows = [
        {"name": e.name, "kind": e.kind, "path": str(e.path), "description": e.description}
        for e in EXAMPLES.values()
    ]
    if args.json:
        print(dumps({"examples": rows}))
        return 0
    options = {
        k: [f"--{d}" for d, kk in FILE_OPTIONS.items() if kk == k] for k in FILE_OPTIONS.values()
    }
    table = [(r["name"], "/".join(options[r["kind"]]), r["description"]) for r in rows]
    w0, w1 = (max(len(t[i]) for t in table) for i in (0, 1))
    print(f"{'name':{w0}s}  {'option':{w1}s}  description")
    for name, opt, text in table:
        print(f"{name:{w0}s}  {opt:{w1}s}  {text}")
    print(
        "a name stands for its packaged file wherever the option takes a file, e.g. "
        "`armhand quality --grasp box_grasp`; the built-in objects: `armhand objects`"
    )
    return 0


def _cmd_objects(args: argparse.Namespace) -> int:
    from armhand.core.objects import describe_objects
    from armhand.core.output import dumps

    rows = describe_objects()
    if args.json:
        print(dumps({"objects": rows}))
        return 0
    for r in rows:
        size = " x ".join(f"{1e3 * v:.0f}" for v in r["size_m"])
        print(f"{r['name']:22s} {r['kind']:8s} {size + ' mm':18s} {r['description']}")
    return 0


def _register_objects(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand objects``."""
    p = sub.add_parser(
        "objects",
        help="list the objects --object takes by name (built-in shapes, YCB scans)",
        description="The objects that plan --object (and view --object) take by name: the "
        "built-in shapes, and the YCB scans of $ARMHAND_SHARED/data/objects/ycb where the "
        "shared data is present (ycb:NAME where a built-in has the same name), each with its "
        "size (the extents of its bounding box in its model frame, z up).",
        epilog='--json prints {"objects": [{"name", "kind", "description", "size_m"}, ...]}',
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_objects)


def _register_examples(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand examples``."""
    p = sub.add_parser(
        "examples",
        help="list the packaged example files (names the file options accept)",
        description="The packaged example files. Every option that reads a file (--object, "
        "--camera, --base, --poses, --grasp, --targets) also takes the name of an example of "
        "its kind; an existing file of the same name wins.",
        epilog='--json prints {"examples": [{"name", "kind", "path", "description"}, ...]}',
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_examples)


def build_parser() -> argparse.ArgumentParser:
    """The full parser with every package's sub-commands registered."""
    parser = ArmhandParser(
        prog="armhand",
        description="Precision grasp planning for integrated arm-hand systems.",
        epilog="Negative numbers may follow an option directly (--q -0.5,0.3,...) or with '='.",
    )
    from armhand import __version__

    parser.add_argument("--version", action="version", version=f"armhand {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for mod_name in COMMAND_MODULES:
        importlib.import_module(mod_name).register(sub)
    _register_examples(sub)
    _register_objects(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 success, 1 failure result, 2 bad input,
    130 interrupted).

    Ctrl-C (a :class:`KeyboardInterrupt`) ends any command with one line on stderr,
    ``armhand: interrupted``, and status 130; a benchmark interrupted while its batches run
    has written the finished ones first, and the line says where
    (:func:`armhand.bench.run_benchmark`).
    """
    try:
        return _run(argv)
    except KeyboardInterrupt as exc:
        line = "armhand: interrupted"
        saved = getattr(exc, "saved_to", None)
        if saved:
            line += f"; {exc} before it, their records are in {saved}"
        print(line, file=sys.stderr)
        return 130


def _run(argv: Sequence[str] | None) -> int:
    args_list = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    parser = build_parser()
    try:
        args = parser.parse_args(args_list)
    except BadOptionValue:  # one line printed: status 2, as for any bad input
        return 2
    if not getattr(args, "func", None):  # pragma: no cover - sub-commands are required
        parser.error("the following arguments are required: COMMAND")
    try:
        from armhand.core.examples import resolve_file_options

        resolve_file_options(args)
        return int(args.func(args) or 0)
    except ArmhandError as exc:
        print(f"armhand: error: {exc}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"armhand: error: {exc.filename}: file not found", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `armhand urdf | head`
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
