"""Printing results and parsing number lists: what the command modules (:mod:`armhand.cli`) and
the benchmarks share.

Every ``--json`` output and every JSON file armhand writes goes through :func:`dumps`: strict JSON
(RFC 8259), where a non-finite float (NaN, +-inf, e.g. the clearance of a failed plan) is
``null`` and numpy scalars and arrays are plain numbers and lists.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable
from typing import Any

from armhand.core.errors import InputError
from armhand.core.validation import (
    as_count,
    as_float,
    as_int,
    as_nonnegative,
    as_positive,
    as_seed,
)

__all__ = [
    "emit",
    "dumps",
    "finite_json",
    "parse_floats",
    "option_type",
    "SEED",
    "COUNT",
    "NONNEGATIVE_INT",
    "POSITIVE",
    "NONNEGATIVE",
    "FINITE",
]


def option_type(check: Callable[[str, str], Any], name: str) -> Callable[[str], Any]:
    """An argparse ``type=`` from a validation helper ``check(field, text)``
    (:mod:`armhand.core.validation`): the option's text is checked when the command line is
    parsed, and a refusal is one line, ``armhand CMD: error: argument --OPT: <problem>``
    (:class:`armhand.cli.ArmhandParser` prints no usage for it), exit status 2."""

    def convert(text: str) -> Any:
        try:
            return check(name, text)
        except InputError as exc:
            problem = exc.problem
            if problem.startswith("expected numbers"):  # as_array's, for arrays
                problem = f"expected a number, got {text!r}"
            elif "NaN or infinite" in problem:
                problem = f"expected a finite number, got {text!r}"
            elif "got" not in problem:
                problem = f"{problem}, got {text!r}"
            raise argparse.ArgumentTypeError(problem) from None

    convert.__name__ = name
    return convert


#: ``type=`` of the options: a seed (integer >= 0), a count (>= 1), an integer >= 0, a finite
#: number > 0, >= 0, any finite number.
SEED = option_type(as_seed, "seed")
COUNT = option_type(as_count, "count")
NONNEGATIVE_INT = option_type(lambda n, v: as_int(n, v, 0), "non-negative integer")
POSITIVE = option_type(as_positive, "positive number")
NONNEGATIVE = option_type(as_nonnegative, "non-negative number")
FINITE = option_type(as_float, "finite number")


def parse_floats(field: str, text: str, count: int | None = None) -> list[float]:
    """Parse ``"v1,v2,..."`` (commas and/or spaces) into floats, naming ``field`` on error.

    NaN and infinite values are rejected.
    """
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


def finite_json(obj: Any) -> Any:
    """``obj`` with every non-finite float (NaN, +-inf) replaced by ``None``, numpy scalars and
    arrays turned into Python numbers and lists, tuples into lists (dict keys are kept)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_json(v) for v in obj]
    np = sys.modules.get("numpy")  # no numpy objects unless numpy is loaded (--help stays light)
    if np is None:
        return obj
    if isinstance(obj, np.ndarray):
        return finite_json(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return finite_json(float(obj))
    return obj


def dumps(obj: Any, indent: int | None = None, default: Callable[[Any], Any] | None = None) -> str:
    """``obj`` as strict JSON text (:func:`finite_json`: non-finite floats are ``null``);
    ``default`` as :func:`json.dumps`'s."""
    return json.dumps(finite_json(obj), indent=indent, allow_nan=False, default=default)


def emit(obj: Any, as_json: bool, text: str | None = None) -> None:
    """Print ``obj`` as strict JSON (``as_json``; :func:`dumps`) or ``text`` (default: pretty
    JSON) to stdout."""
    if as_json or text is None:
        print(dumps(obj, indent=None if as_json else 2))
    else:
        print(text)
