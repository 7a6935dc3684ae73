"""Self-collision pairs: which geometry pairs an arm-hand model checks.

Like an SRDF's ``disable_collisions``, a pair is disabled when it can never matter:

* **adjacent**: both objects hang on the same joint, or on a joint and its parent joint;
* **always**: the pair is in contact in at least ``always_ratio`` of ``samples`` random
  configurations within the joint limits (e.g. capsules that share an elbow between two links);
* a robot's own **exclusions** (``exclude``, like an SRDF's hand-written entries), each with
  its reason: pairs whose primitive geometry overlaps where the real mechanism cannot touch
  (e.g. a finger's proximal capsule and the palm cylinder, two joints apart through the
  knuckle), measured per robot and stated where the robot is defined.

The sampling uses a fixed seed, so the same model always gets the same pairs.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from armhand.core.errors import InputError

__all__ = ["configure_self_collision", "copy_collision_pairs"]


def configure_self_collision(
    model: Any,
    geom_model: Any,
    samples: int = 200,
    always_ratio: float = 0.95,
    seed: int = 0,
    exclude: Sequence[tuple[str, str, str]] = (),
) -> list[tuple[str, str, str]]:
    """Activate all pairs, then remove the excluded, adjacent and always-colliding ones.

    Args:
        model: the Pinocchio model.
        geom_model: its collision geometry (its pairs are set here).
        samples: random configurations within the limits for the "always" test.
        always_ratio: fraction of those in contact that disables a pair as "always".
        seed: seed of the sampling.
        exclude: ``(name_a, name_b, reason)`` pairs to disable with their reason (either
            order of the names).

    Returns:
        The disabled pairs as ``(name_a, name_b, reason)`` with reason ``"adjacent"``,
        ``"always"`` or an exclusion's own.

    Raises:
        InputError: an exclusion names a geometry the model does not have.
    """
    import pinocchio as pin

    objs = geom_model.geometryObjects
    names = {str(o.name) for o in objs}
    excluded: dict[frozenset[str], str] = {}
    for k, (a_name, b_name, reason) in enumerate(exclude):
        for n in (a_name, b_name):
            if n not in names:
                raise InputError(f"exclude[{k}]", f"the collision model has no geometry '{n}'")
        excluded[frozenset((a_name, b_name))] = str(reason)
    disabled: list[tuple[str, str, str]] = []
    candidates: list[tuple[int, int]] = []
    for a in range(len(objs)):
        for b in range(a + 1, len(objs)):
            ja, jb = objs[a].parentJoint, objs[b].parentJoint
            why = excluded.get(frozenset((objs[a].name, objs[b].name)))
            if why is not None:
                disabled.append((objs[a].name, objs[b].name, why))
            elif ja == jb or model.parents[ja] == jb or model.parents[jb] == ja:
                disabled.append((objs[a].name, objs[b].name, "adjacent"))
            else:
                candidates.append((a, b))
    _set_pairs(geom_model, candidates)
    rng = np.random.default_rng(seed)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    data, gdata = model.createData(), pin.GeometryData(geom_model)
    hits = np.zeros(len(candidates))
    for _ in range(samples):
        q = rng.uniform(lo, hi)
        pin.computeCollisions(model, data, geom_model, gdata, q, False)
        hits += [gdata.collisionResults[k].isCollision() for k in range(len(candidates))]
    keep = []
    for k, (a, b) in enumerate(candidates):
        if hits[k] >= always_ratio * samples:
            disabled.append((objs[a].name, objs[b].name, "always"))
        else:
            keep.append((a, b))
    _set_pairs(geom_model, keep)
    return disabled


def _set_pairs(geom_model: Any, pairs: list[tuple[int, int]]) -> None:
    import pinocchio as pin

    geom_model.removeAllCollisionPairs()
    for a, b in pairs:
        geom_model.addCollisionPair(pin.CollisionPair(a, b))


def copy_collision_pairs(source: Any, target: Any) -> int:
    """Give ``target`` (a geometry model) exactly the active pairs of ``source``, matched by
    geometry name (e.g. the physical model's pairs onto the virtual model's geometry, whose
    object indices may differ). Returns the number of pairs set.

    Raises:
        ValueError: a geometry of an active pair of ``source`` is missing from ``target``.
    """
    objs = source.geometryObjects
    index = {o.name: k for k, o in enumerate(target.geometryObjects)}
    pairs = []
    for cp in source.collisionPairs:
        a, b = objs[cp.first].name, objs[cp.second].name
        if a not in index or b not in index:
            raise ValueError(f"geometry '{a if a not in index else b}' is not in the target model")
        pairs.append((index[a], index[b]))
    _set_pairs(target, pairs)
    return len(pairs)
