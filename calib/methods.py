"""Point-set registration methods by name (the CLI's ``--method`` and the benchmark's rows)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from armhand.core.errors import InputError
from calib.cpd import cpd
from calib.gd_se3 import gd_se3
from calib.hi_so3r3 import hi_so3r3
from calib.icp import icp
from calib.kabsch import kabsch
from calib.result import Registration

__all__ = ["POINT_METHODS", "register_points"]

#: ``--method`` name -> solver: ``kabsch`` (closed form), ``hi`` (HI-SO(3)R3, Alg. 2.2), ``gd``
#: (GD-SE(3), Alg. 2.1), ``icp``, ``cpd``.
POINT_METHODS: dict[str, Callable[..., Registration]] = {
    "kabsch": kabsch,
    "hi": hi_so3r3,
    "gd": gd_se3,
    "icp": icp,
    "cpd": cpd,
}


def register_points(method: str, camera: Any, base: Any, **options: Any) -> Registration:
    """Run point-set method ``method`` (a key of :data:`POINT_METHODS`) on ``camera -> base``.

    ``options`` go to the solver (e.g. ``init``, ``tol``, ``rng``); ``kabsch`` takes only
    ``weights``.
    """
    if method not in POINT_METHODS:
        raise InputError("method", f"unknown '{method}'; expected one of {list(POINT_METHODS)}")
    return POINT_METHODS[method](camera, base, **options)
