"""The calibration step of ``armhand demo``: the built-in examples in ``calib/examples``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["demo_step"]

EXAMPLES = Path(__file__).parent / "examples"


def demo_step() -> dict[str, Any]:
    """Closed form and HI-SO(3)R3 (seeded random start), and AX=XB (Park, noisy poses) on the
    examples."""
    from calib import calibrate_axxb, load_points, load_poses, register_points, transform_error

    cam = load_points(EXAMPLES / "camera_points.txt", "camera")
    base = load_points(EXAMPLES / "base_points.txt", "base")
    out: dict[str, Any] = {}
    for method, opts in (("kabsch", {}), ("hi", {"init": "random", "rng": 0})):
        r = register_points(method, cam, base, **opts)  # hi: from a random start, seeded
        out[f"points_{method}_rms_mm"] = round(1e3 * r.rms, 4)
        out[f"points_{method}_iterations"] = r.iterations
    poses = load_poses(EXAMPLES / "poses.json")
    truth = np.asarray(json.loads((EXAMPLES / "poses.json").read_text())["camera_in_gripper_true"])
    X = calibrate_axxb(poses, method="park").X
    er, et = transform_error(X, truth)
    out["axxb_park_error_deg_mm"] = [round(float(np.degrees(er)), 5), round(1e3 * et, 4)]
    return out
