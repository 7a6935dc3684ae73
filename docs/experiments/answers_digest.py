"""Digests of answers that a reshaping of the code must keep bit for bit (issue 20): the exact Q
of 61 grasps (box and ellipsoid, hard and soft, L-inf and L1, every engine, a pair not in force
closure), our plan of the built-in can with its approach motion, the thesis' pipeline on the box,
HI-SO(3)R3 from a random start and hand-eye from synthetic corners.

Run it against two checkouts and compare the outputs (a measurement script, not a test)::

    PYTHONPATH=/path/to/before python docs/experiments/answers_digest.py > before.json
    PYTHONPATH=/path/to/after python docs/experiments/answers_digest.py > after.json
    diff before.json after.json
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

import numpy as np


def digest(*arrays: Any) -> str:
    """The first 16 hex digits of the SHA-256 of the arrays' bytes."""
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(np.asarray(a, dtype=float)).tobytes())
    return h.hexdigest()[:16]


def exact_rows() -> list[Any]:
    from quality.exact import exact_quality
    from quality.grasp import Grasp
    from quality.shapes import Box, Ellipsoid, random_force_closure_grasps

    rows: list[Any] = []
    for contact in ("hard", "soft"):
        for metric in ("linf", "l1"):
            for engine in ("auto", "qhull", "epa"):
                gs = random_force_closure_grasps(
                    Box(0.05, 0.03, 0.02), 3, 3, np.random.default_rng(3), contact=contact
                )
                gs += random_force_closure_grasps(
                    Ellipsoid(0.05, 0.03, 0.02), 4, 2, np.random.default_rng(4), contact=contact
                )
                for g in gs:
                    r = exact_quality(g, metric=metric, engine=engine)
                    rows.append(
                        (
                            contact,
                            metric,
                            engine,
                            r.q,
                            r.lower,
                            r.upper,
                            str(r.status),
                            r.iterations,
                        )
                    )
    g = Grasp(np.array([[0.0, 0, 0], [0.01, 0, 0]]), np.array([[0, 0, 1.0], [0, 0, 1.0]]), mu=0.5)
    r = exact_quality(g)
    rows.append(("no force closure", r.q, r.lower, r.upper, str(r.status), r.iterations))
    return rows


def main() -> None:
    import robots
    from armhand.core.frames import rotation_about
    from armhand.core.objects import builtin_object
    from calib.detection import Detection
    from calib.from_corners import calibrate_from_corners
    from calib.hi_so3r3 import hi_so3r3
    from calib.synthetic_views import synthetic_views
    from planning.planner import plan_grasp
    from planning.thesis import plan_thesis

    out: dict[str, Any] = {}
    rows = exact_rows()
    out["exact"] = [len(rows), hashlib.sha256(repr(rows).encode()).hexdigest()[:16]]
    kb = robots.load("kuka_barrett")
    p = plan_grasp(
        kb, builtin_object("can").placed(0.6, 0.0), method="ours", seed=0, time_budget_s=30.0
    )
    a = p.approach
    out["plan"] = [p.success, str(p.status), digest(p.q)]
    out["approach"] = (
        None
        if a is None
        else [a.success, str(a.status), a.n_states_checked, a.pregrasp_index, digest(a.path)]
    )
    t = plan_thesis(kb, builtin_object("box").placed(0.6, 0.0), time_budget_s=60.0)
    out["thesis"] = [
        t.success,
        str(t.status),
        t.reason,
        None if t.q is None else digest(t.q),
        t.iterations,
        t.candidates,
    ]
    rng = np.random.default_rng(5)
    C = rng.normal(size=(40, 3)) * 0.1
    axis = np.array([0.3, 0.5, 0.8]) / np.linalg.norm([0.3, 0.5, 0.8])
    B = C @ rotation_about(axis, 0.7).T + [0.1, -0.2, 0.3] + rng.normal(size=C.shape) * 1e-3
    h = hi_so3r3(C, B, init="random", rng=3)
    out["hi_so3r3"] = [str(h.status), h.iterations, digest(h.rotation, h.translation)]
    sv = synthetic_views(8, 2)
    noise = np.random.default_rng(9)
    views = [Detection(np.arange(len(px)), px + noise.normal(0, 0.3, px.shape)) for px in sv.pixels]
    c = calibrate_from_corners(views, sv.gripper_in_base, sv.board, sv.intrinsics)
    out["corners"] = [str(c.status), c.evaluations, digest(c.X), [v.corners for v in c.views]]
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
