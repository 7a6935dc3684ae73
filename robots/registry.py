"""The registry of arm-hand systems: :func:`available` and :func:`load`."""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from armhand.core.errors import InputError
from robots.arm_hand import ArmHand

__all__ = ["available", "load", "describe", "urdf", "SYSTEMS"]


@dataclass(frozen=True)
class _Entry:
    module: str
    summary: str


#: name -> (module with ``load() -> ArmHand`` and ``urdf() -> str``, one-line summary).
SYSTEMS: dict[str, _Entry] = {
    "kuka_barrett": _Entry(
        "robots.kuka_barrett", "KUKA LWR 4+ + Barrett BH8-282, 14 DoF, from the thesis' DH tables"
    ),
    "panda_allegro": _Entry(
        "robots.panda_allegro",
        "Franka Panda + Allegro right hand (example-robot-data, pinocchio.appendModel), 23 DoF",
    ),
}


def available() -> list[str]:
    """Names of the arm-hand systems that :func:`load` accepts."""
    return list(SYSTEMS)


def describe() -> dict[str, str]:
    """``{name: summary}`` of every system (without loading any)."""
    return {k: v.summary for k, v in SYSTEMS.items()}


def _module(name: str) -> Any:
    if name not in SYSTEMS:
        raise InputError("robot", f"unknown robot '{name}'; expected one of {', '.join(SYSTEMS)}")
    return importlib.import_module(SYSTEMS[name].module)


def load(name: str) -> ArmHand:
    """Build the arm-hand system ``name`` (see :func:`available`)."""
    robot: ArmHand = _module(name).load()
    return robot


def urdf(name: str) -> str:
    """The URDF text of system ``name`` (generated, or the composed systems' merged URDFs)."""
    text: str = _module(name).urdf()
    return text
