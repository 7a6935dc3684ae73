"""The share of a single-view cloud's points that the sensor crease screen marks
(:func:`planning.screens.near_crease`), with and without the thin-wall bound
(:data:`planning.screens.WALL_ANGLE`), on ``armhand bench anywhere``'s clouds of one object
(a measurement script, not a test; needs the shared data)::

    python docs/experiments/crease_share.py --object ycb:blue_cup --track side --k 0
"""

from __future__ import annotations

import argparse

import numpy as np


def main() -> None:
    import robots
    from armhand.core.objects.catalogue import resolve_object
    from planning.bench_anywhere import _given, problems
    from planning.candidates import contact_point_analysis
    from planning.screens import near_crease, pad_radius

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--object", default="ycb:blue_cup")
    ap.add_argument("--track", default="side", choices=["side", "top"])
    ap.add_argument("--k", type=int, default=0, help="the placement's index")
    args = ap.parse_args()
    p = problems(args.k + 1, [args.track], objects=[args.object])[0][args.k]
    cloud = _given(p, resolve_object(p.object).placed(p.x, p.y, p.yaw))
    c = contact_point_analysis(cloud, seed=0)
    radius = pad_radius(robots.load("kuka_barrett")) + 0.005  # a pad and the IK's tolerance
    for wall in (None, "WALL_ANGLE"):
        flags = near_crease(
            c.cloud, c.cloud_normals, radius, **({"wall": None} if wall is None else {})
        )
        print(
            f"{p.object} {p.track} k={p.k}, wall bound {wall}: {np.mean(flags):.1%} of "
            f"{len(flags)} points near a crease"
        )


if __name__ == "__main__":
    main()
