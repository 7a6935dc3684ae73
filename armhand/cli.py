"""The ``armhand`` command line: one entry point, one sub-command module per package.

Each package that offers commands has a ``cli`` module with a ``register(subparsers)`` function that
adds its sub-commands and sets ``func`` (a callable taking the parsed ``argparse.Namespace`` and
returning an exit code). Heavy imports (Pinocchio, meshcat) happen inside those callables, so
``armhand --help`` stays fast.

Errors raised on purpose (:class:`armhand.errors.ArmhandError`) are printed as one line,
``armhand: error: <field>: <problem>``, with exit status 2; nothing else is caught.
"""

from __future__ import annotations

import argparse
import importlib
import json
import re
import sys
from collections.abc import Sequence
from typing import Any

from armhand.errors import ArmhandError

__all__ = ["main", "build_parser", "emit", "parse_floats", "COMMAND_MODULES"]

#: Modules whose ``register(subparsers)`` adds sub-commands, in ``--help`` order.
COMMAND_MODULES: tuple[str, ...] = (
    "robots.cli",
    "quality.cli",
    "calib.cli",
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


def parse_floats(field: str, text: str, count: int | None = None) -> list[float]:
    """Parse ``"v1,v2,..."`` (commas and/or spaces) into floats, naming ``field`` on error.

    NaN and infinite values are rejected.
    """
    from armhand.errors import InputError

    parts = [p for p in re.split(r"[,\s]+", text.strip()) if p]
    values: list[float] = []
    for k, p in enumerate(parts):
        try:
            v = float(p)
        except ValueError:
            raise InputError(f"{field}[{k}]", f"'{p}' is not a number") from None
        if v != v or v in (float("inf"), float("-inf")):
            raise InputError(f"{field}[{k}]", f"'{p}' is not a finite number")
        values.append(v)
    if count is not None and len(values) != count:
        raise InputError(field, f"expected {count} values, got {len(values)}")
    return values


def emit(obj: Any, as_json: bool, text: str | None = None) -> None:
    """Print ``obj`` as JSON (``as_json``) or ``text`` (default: pretty JSON) to stdout."""
    if as_json or text is None:
        print(json.dumps(obj, indent=None if as_json else 2))
    else:
        print(text)


def build_parser() -> argparse.ArgumentParser:
    """The full parser with every package's sub-commands registered."""
    parser = argparse.ArgumentParser(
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
    """Run the command line; returns the exit status (0 success, 1 failure result, 2 bad input)."""
    args_list = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    parser = build_parser()
    args = parser.parse_args(args_list)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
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
