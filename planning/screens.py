r"""The planner's screens of single contacts (stage 2 of :func:`planning.planner.plan_ours`):
cheap tests that drop a candidate before any IK solve.

A fingertip pad of radius ``r`` touching a point ``p`` with inward normal ``n`` has its centre
at ``p - r n`` (:class:`armhand.ik.contact.PadContact`). A candidate is kept when

* **table** (:func:`screen_points`): a pad fits above the table, ``p_z >= h + 1.5 r``
  (``d_min`` ``None``: room for the finger above a pad touching a side), or (``d_min``
  given) a pad within ``reach`` of the touching one clears the table by ``d_min``:
  ``p_z - r n_z + reach >= h + r + d_min``; and the push is not from below (the inward
  ``n_z <= 0.9``: the underside is unreachable);
* **access** (:func:`accessible`): the line the fingertip comes in along, ``p - s n`` for
  ``s`` from a pad diameter to 6 cm, is free of the cloud by a pad radius (a cup's inner wall
  is not);
* **hull depth** (:meth:`armhand.core.objects.ObjectModel.hull_depths`, applied by
  :class:`planning.search.Scene`): no deeper inside the object's convex hull than a pad can
  reach, the IK's distance rows seeing a mesh or a cloud as that hull;
* **crease** (:func:`near_crease`, a sensor cloud's only): no cloud point within a pad's reach
  (its radius and the IK's position tolerance) has a normal more than :data:`CREASE_ANGLE`
  from the contact's: a pad placed there may touch the other side of an edge, where the
  estimated normals smooth the true ones over (the YCB can's lid rim seen from above: the
  cloud's normal 11 deg from the push, the true one 37 deg, a wrong answer of ``armhand bench
  anywhere``). A point whose normal is more than :data:`WALL_ANGLE` from the contact's faces
  away from it, the other side of a thin wall (a cup's inner wall behind its outer one, or the
  outer back a half-turn completion infers where the inner back wall was seen): a pad touching
  one side cannot feel the other, so such a pair is no crease.

:class:`Touchable` holds the cloud points that pass the table screen (among those within a
pad's reach of the hull): where the initial grasp puts the other fingers and the
re-targeting slides them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from planning.candidates import ContactSet

if TYPE_CHECKING:
    from robots.arm_hand import ArmHand

__all__ = [
    "screen_points",
    "accessible",
    "screen_contacts",
    "pad_radius",
    "near_crease",
    "Touchable",
    "CREASE_ANGLE",
    "WALL_ANGLE",
]

#: A sensor cloud's point lies near a crease when a cloud point within a pad's reach of it has
#: a normal more than this far from its own (rad; :func:`near_crease`).
CREASE_ANGLE = float(np.deg2rad(45.0))

#: Two cloud points whose normals are more than this far apart face away from each other: the
#: two sides of a thin wall, not a crease (rad; :func:`near_crease`). Without it, single-view
#: clouds of the YCB blue cup were all crease (97 % of the side camera's points at k = 0, 42 %
#: with the bound, ``docs/experiments/crease_share.py``: its seen inner back wall lies 2 mm
#: from the outer back its completion infers) and none planned;
#: ``armhand bench anywhere``'s sensor tracks (``--n 3``): 0, 0 of 3 on the blue cup, 24 and 23
#: of 48 held in all, before; 2, 1 and 25, 24 after, no wrong answer either way.
WALL_ANGLE = float(np.deg2rad(150.0))


def screen_points(
    points: np.ndarray,
    normals: np.ndarray,
    pad_radius: float,
    table_height: float,
    d_min: float | None = None,
    reach: float = 0.0,
) -> np.ndarray:
    """The table screen of ``points`` (K, 3) with inward ``normals`` (module docstring): a
    boolean mask of the contacts kept."""
    if d_min is None:
        above = points[:, 2] >= table_height + 1.5 * pad_radius
    else:
        centre_z = points[:, 2] - pad_radius * normals[:, 2]
        above = centre_z + reach >= table_height + pad_radius + d_min
    not_under = normals[:, 2] <= 0.9
    return np.asarray(above & not_under)


def accessible(contacts: ContactSet, pad_radius: float, length: float = 0.06) -> np.ndarray:
    """The access screen of every candidate (module docstring): no cloud point within a pad
    radius of the line ``p - s n``, ``s`` from a pad diameter to ``length`` in steps of half a
    radius."""
    tree = contacts.cloud_tree
    s = np.arange(2.0 * pad_radius, length + 1e-12, pad_radius / 2)
    probes = contacts.points[:, None, :] - s[None, :, None] * contacts.normals[:, None, :]
    hits = tree.query_ball_point(probes.reshape(-1, 3), pad_radius, return_length=True)
    return np.asarray(hits.reshape(len(contacts), -1).sum(axis=1) == 0)


def screen_contacts(
    contacts: ContactSet,
    pad_radius: float,
    table_height: float,
    d_min: float | None = None,
    reach: float = 0.0,
) -> np.ndarray:
    """:func:`screen_points` and :func:`accessible` of every candidate."""
    return screen_points(
        contacts.points, contacts.normals, pad_radius, table_height, d_min, reach
    ) & accessible(contacts, pad_radius)


def pad_radius(robot: ArmHand) -> float:
    """The largest fingertip pad radius (:attr:`robots.arm_hand.Finger.pad_radius`; 10 mm for
    a robot whose fingers have none)."""
    return max((f.pad_radius for f in robot.fingers), default=0.0) or 0.01


def near_crease(cloud: np.ndarray, normals: np.ndarray, radius: float,
                angle: float = CREASE_ANGLE,
                wall: float | None = WALL_ANGLE) -> np.ndarray:  # fmt: skip
    """``(N,)`` whether each point of ``cloud`` (with unit ``normals``) has another within
    ``radius`` whose normal lies more than ``angle`` and less than ``wall`` (``None``: no bound)
    from its own (module docstring)."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(cloud).query_pairs(float(radius), output_type="ndarray")
    out = np.zeros(len(cloud), dtype=bool)
    if len(pairs):
        cos = np.einsum("ij,ij->i", normals[pairs[:, 0]], normals[pairs[:, 1]])
        sharp = cos < np.cos(angle)
        if wall is not None:
            sharp &= cos > np.cos(wall)
        out[pairs[sharp, 0]] = True
        out[pairs[sharp, 1]] = True
    return out


class Touchable:
    """The cloud points a pad can touch (:func:`screen_points`, among those ``within`` keeps:
    within a pad's reach of the hull), with their own KD-tree."""

    def __init__(
        self,
        contacts: ContactSet,
        pad_radius: float,
        table_height: float,
        within: np.ndarray,
        d_min: float | None = None,
        reach: float = 0.0,
    ) -> None:
        from scipy.spatial import cKDTree

        self.mask = within & screen_points(contacts.cloud, contacts.cloud_normals, pad_radius,
                                           table_height, d_min, reach)  # fmt: skip
        self.index = np.flatnonzero(self.mask)
        self.tree = cKDTree(contacts.cloud[self.index]) if self.index.size else None

    def nearest(self, points: np.ndarray) -> np.ndarray:
        """Cloud indices of the touchable points nearest to ``points`` (k, 3)."""
        assert self.tree is not None
        _, j = self.tree.query(points)
        return np.asarray(self.index[np.asarray(j)])
