"""The robot's self distances by Pinocchio's ``computeDistance`` (:func:`robots.self_distance.
self_distances`) against ``coal.distance`` called from Python with a new request per pair
(the way they were computed before): the same distances bit for bit, and the time of the
approach's self check of a state (the pairs within 1 mm, its bound) on 300 random
configurations of each robot, best of three. A measurement script, not a test:
``python docs/experiments/self_distance_calls.py``.

docs/benchmark_notes.md, "The Panda's link meshes", quotes it (2-core AMD EPYC).
"""

from __future__ import annotations

import time

import coal
import numpy as np

import robots
from robots.configuration import Configuration
from robots.self_distance import DEFAULT_TOLERANCE, _cached, self_distances, sphere_centres


def _by_coal(c: Configuration, max_distance: float) -> list[tuple[int, float]]:
    """``(pair, distance)`` of the pairs the broad phase keeps, each by ``coal.distance``."""
    gm, cache = c.collision_model, _cached(c.collision_model)
    placements, objs = c.geometry_data.oMg, gm.geometryObjects
    centres = sphere_centres(c.geometry_transforms, cache.centres)
    bound = (np.linalg.norm(centres[cache.first] - centres[cache.second], axis=1)
             - cache.radii[cache.first] - cache.radii[cache.second])  # fmt: skip
    out = []
    for k in np.flatnonzero(bound <= max_distance):
        ia, ib = cache.pairs[k]
        req = coal.DistanceRequest()
        req.gjk_tolerance = req.epa_tolerance = DEFAULT_TOLERANCE
        req.gjk_max_iterations = req.epa_max_iterations = 1000
        Ma, Mb = placements[ia], placements[ib]
        d = coal.distance(objs[ia].geometry, coal.Transform3s(Ma.rotation, Ma.translation),
                          objs[ib].geometry, coal.Transform3s(Mb.rotation, Mb.translation),
                          req, coal.DistanceResult())  # fmt: skip
        if d <= max_distance:
            out.append((int(k), float(d)))
    return out


def main() -> None:
    for name in ("panda_allegro", "kuka_barrett"):
        robot = robots.load(name)
        rng = np.random.default_rng(0)
        qs = [robot.random_configuration(rng) for _ in range(300)]
        c = Configuration(robot, qs[0])
        same = total = 0
        for q in qs:
            c.update(q)
            ours = [e.distance for e in self_distances(c, np.inf, jacobians=False)]
            ref = [d for _, d in _by_coal(c, np.inf)]
            same += sum(a == b for a, b in zip(ours, ref))
            total += len(ref)
        best = {"computeDistance": np.inf, "coal.distance": np.inf}
        for _ in range(3):
            for label in best:
                t = time.perf_counter()
                for q in qs:
                    c.update(q)
                    if label == "computeDistance":
                        self_distances(c, 0.001, jacobians=False)
                    else:
                        _by_coal(c, 0.001)
                best[label] = min(best[label], (time.perf_counter() - t) / len(qs))
        print(f"{name}: {same} of {total} pair distances bit for bit the same; the self check "
              f"of a state {1e3 * best['computeDistance']:.3f} ms against "
              f"{1e3 * best['coal.distance']:.3f} ms")  # fmt: skip


if __name__ == "__main__":
    main()
