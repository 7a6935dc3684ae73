"""Command-line sub-commands of ``calib`` (registered by :mod:`armhand.cli`)."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add this package's sub-commands (none yet)."""
