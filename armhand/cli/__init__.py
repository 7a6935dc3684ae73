"""The ``armhand`` command line: one entry point, one module per sub-command.

Every sub-command lives in its own module of this package, with a ``register(subparsers)``
function that adds it and sets ``func`` (a callable taking the parsed ``argparse.Namespace`` and
returning an exit code). The packages below (``robots``, ``quality``, ``calib``, ``armhand.ik``,
``planning``) hold no argparse code: a command module parses, calls their functions and prints.
Heavy imports (Pinocchio, meshcat) happen inside those callables, so ``armhand --help`` stays
fast. The parser class shared by all, :class:`armhand.cli.parser.ArmhandParser`, writes every
help text the same way.

File options (:data:`armhand.core.examples.FILE_OPTIONS`) are resolved before the command runs, so
each accepts a path or a packaged example name. Errors raised on purpose
(:class:`armhand.core.errors.ArmhandError`) are printed as one line, ``armhand: error: <field>:
<problem>``, with exit status 2; nothing else is caught.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from armhand.cli.parser import ArmhandParser, BadOptionValue, join_negative_values, plain_text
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
    "armhand.cli.robots",
    "armhand.cli.view",
    "armhand.cli.quality",
    "armhand.cli.calib",
    "armhand.cli.ik",
    "armhand.cli.aperture",
    "armhand.cli.plan",
    "armhand.cli.bench",
    "armhand.cli.demo",
    "armhand.cli.examples",
)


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
    args_list = join_negative_values(list(sys.argv[1:] if argv is None else argv))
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
