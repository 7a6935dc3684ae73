"""The robots step of ``armhand demo``."""

from __future__ import annotations

from typing import Any

import numpy as np

from armhand.core.differences import central_jacobian

__all__ = ["demo_step"]


def demo_step() -> dict[str, Any]:
    """FK, Jacobian check and self-collision at home for every system."""
    import robots

    out: dict[str, Any] = {}
    for name in robots.available():
        r = robots.load(name)
        fk = r.forward_kinematics(r.q_home)
        q = r.q_home
        fd = central_jacobian(r.fingertip_positions, q)
        out[name] = {
            "dof": r.nq,
            "thumb_tip_m": np.round(fk.positions[0], 4).tolist(),
            "thumb_normal": np.round(fk.normals[0], 4).tolist(),
            "jacobian_vs_finite_difference": float(np.abs(r.fingertip_jacobians(q) - fd).max()),
            "home_self_collisions": len(r.self_collisions(q)),
        }
    return out
