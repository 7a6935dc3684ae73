"""Command-line sub-commands of ``robots``: ``armhand robots``, ``fk``, ``urdf``, ``view``."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add this package's sub-commands (filled in by the foundation issue)."""
