"""What every package's command-line module shares: printing results and parsing number lists.

The sub-command modules of the packages (``robots.cli``, ``quality.cli``, ``calib.cli``) use these
instead of importing the shell (:mod:`armhand.cli`), so the layers only import downwards.
"""

from __future__ import annotations

import json
import re
from typing import Any

from armhand.core.errors import InputError

__all__ = ["emit", "parse_floats"]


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


def emit(obj: Any, as_json: bool, text: str | None = None) -> None:
    """Print ``obj`` as JSON (``as_json``) or ``text`` (default: pretty JSON) to stdout."""
    if as_json or text is None:
        print(json.dumps(obj, indent=None if as_json else 2))
    else:
        print(text)
