r"""Contact re-targeting (our addition to Alg. 5.5): after a neighbour solve that fell short,
slide the other fingers' contacts to nearby cloud points whose normals the fingers already
nearly match (:func:`retarget_contacts`)."""

from __future__ import annotations

import numpy as np

from planning.candidates import ContactSet

__all__ = ["retarget_contacts"]


def retarget_contacts(
    contacts: ContactSet,
    tips: np.ndarray,
    tip_normals: np.ndarray,
    radius: float,
    tol_position: float,
    tol_normal: float,
    pad_radii: np.ndarray | None = None,
    pad_cone: float = 0.0,
    allowed: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """New contacts for fingers that fell short of theirs: for each fingertip, the cloud point
    within ``radius`` minimising ``e_p / tol_position + e_n / tol_normal``, the errors the
    finger would have there as it stands (point contacts: ``|p - tip|`` and
    ``angle(n_p, n_tip)``; pad contacts of ``pad_radii`` and ``pad_cone``: the pad centre's
    distance from ``p - r n_p`` and the angle beyond the cone, :class:`armhand.ik.contact.
    PadContact`), with its inward normal: the nearby point whose surface normal the finger
    already nearly matches, so the next solve starts almost within tolerance (among the cloud
    points ``allowed``, a boolean mask, when given). Our addition to
    the thesis: its neighbour grasps are fixed points of the 20 mm grid; these slide on the
    full cloud."""
    tree = contacts.cloud_tree
    P, N = [], []
    for i, (tip, n) in enumerate(zip(tips, tip_normals)):
        r = 0.0 if pad_radii is None else float(pad_radii[i])
        centre = tip - r * n
        idx = np.asarray(tree.query_ball_point(tip, radius), dtype=np.int64)
        if allowed is not None:
            idx = idx[allowed[idx]]
        if idx.size == 0:
            idx = np.array([int(tree.query(tip)[1])])
        Nc = contacts.cloud_normals[idx]
        ang = np.arccos(np.clip(Nc @ n, -1.0, 1.0))
        cost = (
            np.linalg.norm(contacts.cloud[idx] - r * Nc - centre, axis=1) / tol_position
            + np.maximum(ang - pad_cone, 0.0) / tol_normal
        )
        j = int(idx[int(np.argmin(cost))])
        P.append(contacts.cloud[j])
        N.append(contacts.cloud_normals[j])
    return np.array(P), np.array(N)
