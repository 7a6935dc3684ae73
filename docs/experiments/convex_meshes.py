"""The Panda's link meshes as coal BVH models against coal.Convex
(:func:`robots.composed.convex_collision_meshes`): each mesh's volume against its hull's, one
link's distance to a box both ways, and all of the Panda-Allegro's self pairs at ``q_home``
with the links as example-robot-data gives them and as ``compose`` loads them. A measurement
script, not a test: ``python docs/experiments/convex_meshes.py``.

docs/benchmark_notes.md, "The Panda's link meshes", quotes it (2-core AMD EPYC).
"""

from __future__ import annotations

import time
from typing import Any

import coal
import numpy as np
from scipy.spatial import ConvexHull

import robots
from armhand.core.objects.meshing import coal_mesh_arrays
from armhand.core.objects.model import ObjectModel
from robots.configuration import Configuration
from robots.self_distance import self_distances


def _per_call_us(fn: Any, n: int) -> float:
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return 1e6 * (time.perf_counter() - t) / n


def main() -> None:
    import example_robot_data as erd

    raw = erd.load("panda").collision_model
    for g in raw.geometryObjects:
        if isinstance(g.geometry, coal.BVHModelBase):
            V, T = coal_mesh_arrays(g.geometry)
            volume = ObjectModel(str(g.name), V, faces=T).volume
            print(f"{g.name}: {len(V)} vertices, volume {volume / ConvexHull(V).volume:.5f} of "
                  f"its hull's")  # fmt: skip
    link = raw.geometryObjects[raw.getGeometryId("panda_link4_0")].geometry
    link.buildConvexHull(True, "Qt")
    box, far = coal.Box(0.02, 0.02, 0.02), coal.Transform3s(np.eye(3), np.array([0.15, 0, 0]))
    for name, geometry in (("BVH", link), ("Convex", link.convex)):
        us = _per_call_us(
            lambda g=geometry: coal.distance(
                g, coal.Transform3s(), box, far, coal.DistanceRequest(), coal.DistanceResult()
            ),
            5000,
        )
        print(f"panda_link4 to a box, {name}: {us:.1f} us")  # fmt: skip
    pa, pa_meshes = robots.load("panda_allegro"), robots.load("panda_allegro")
    raw = erd.load("panda").collision_model
    names = {str(h.name) for h in raw.geometryObjects}
    for g in pa_meshes.collision_model.geometryObjects:  # example-robot-data's meshes back
        if isinstance(g.geometry, coal.Convex) and g.name in names:
            g.geometry = raw.geometryObjects[raw.getGeometryId(g.name)].geometry
    convex = Configuration(pa, pa.q_home)
    meshes = Configuration(pa_meshes, pa_meshes.q_home)
    for name, c in (("BVH", meshes), ("Convex", convex)):
        ms = 1e-3 * _per_call_us(lambda c=c: self_distances(c, np.inf, jacobians=False), 50)
        n = len(self_distances(c, np.inf, jacobians=False))
        print(f"Panda-Allegro at q_home, all {n} self pairs, links as {name}: {ms:.1f} ms")


if __name__ == "__main__":
    main()
