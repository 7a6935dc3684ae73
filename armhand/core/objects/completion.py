r"""Shape completion of a single-view cloud by symmetry: the hidden back of a tabletop object.

**Why.** A single view sees one side of an object: the seen surface's inward normals lie in a
half-space about the view direction, so no set of contacts on it alone is in force closure for
a box (every push has a component along the view axis and none against it) and almost none is
for a cylinder (only near-grazing pairs at the silhouette, whose normals are the least certain;
measured on the benchmark's clouds: 0 antipodal pairs of 10^6 on the cracker box, 1-150 on the
can, mug, bottles, apple and drill). Grasping from one view needs a model of the back.

**The model** (after Bohg et al. 2011, "Mind the gap - robotic grasping under incomplete
observation", ICRA): most household objects standing on a table (boxes at any yaw, cans, cups,
bowls, bottles) are invariant under a half turn about a vertical axis through their centre,
``S_c(p) = (2 c_x - p_x, 2 c_y - p_y, p_z)``, normals ``(-n_x, -n_y, n_z)``. The completion is
the seen cloud's image under ``S_c`` for the axis ``c`` that the view itself supports:

* **Visibility residuals.** Every seen point lies on its camera ray; the rays form an image
  (central projection from the viewpoint onto the plane at unit distance along the view axis,
  pixels of the cloud's own angular spacing, a z-buffer of the seen depths, its holes closed).
  A completed point ``q = S_c(p)`` at depth ``t_q`` is consistent only if it is hidden: its pixel
  saw the object at depth ``t_s <= t_q`` (behind the seen surface); it violates by
  ``e = t_s - t_q`` where it would lie in front of the seen surface, and by its lateral distance
  to the seen silhouette (``t_q`` times the angular distance to the nearest seen pixel) where its
  pixel saw the table (the seen free space). Points within :data:`TABLE_BAND_M` of the table are
  not scored (the table removal dropped their neighbours).
* **The axis** minimises ``mean(min(e, cap)^2) + lambda t_c`` (the robust mean violation
  :data:`CAP_M`, and a pull of the axis toward the camera: of the axes the view allows, the
  nearest; ``lambda`` :data:`PULL`; on the built-in box and can seen from the benchmark's
  cameras the axis lands 0.3-1.2 mm from the truth, ``tests/test_objects_completion.py``), by
  a grid search over the cloud's footprint (5 mm), refined on 1 mm and 0.25 mm grids.
* **Acceptance.** The completion is used only when the share of completed points violating by
  more than :data:`VIOLATION_M` is at most :data:`MAX_VIOLATING` and their mean violation at
  most :data:`MAX_MEAN_VIOLATION_M`: an object the half turn does not fit (a banana, a hammer,
  a spoon, a drill lying on the table: 14-34 % of its copy in the seen free space, 1.8 mm or
  more on average) is refused (``Completion.accepted`` False, the cloud stays as seen). Both
  limits were set on the benchmark's first placements of the YCB scans (a scanned cracker box's
  top bulges by 10 mm: 17-18 % of its copy lies a few mm in front of the seen top, 1.4-1.5 mm
  on average), so they are tuned there; ``armhand bench anywhere`` measures elsewhere too.

The completed points kept are the copies hidden behind the seen surface (those that land on it,
within :data:`VIOLATION_M`, add nothing; those in the seen free space are dropped). They carry
their source's normal uncertainty plus :data:`SYMMETRY_SIGMA` (the symmetry is an assumption).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Completion",
    "complete_by_symmetry",
    "half_turn",
    "ViewImage",
    "VIOLATION_M",
    "MAX_MEAN_VIOLATION_M",
    "MAX_VIOLATING",
    "SYMMETRY_SIGMA",
    "TABLE_BAND_M",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: A completed point this far in front of the seen surface or outside the silhouette violates (m).
VIOLATION_M = 0.004
#: The largest share of violating completed points of an accepted completion.
MAX_VIOLATING = 0.20
#: The largest mean violation of an accepted completion (m).
MAX_MEAN_VIOLATION_M = 0.0016
#: The violations' cap in the axis' cost (m): a few outliers (a mug's handle) do not dominate.
CAP_M = 0.01
#: The pull toward the camera (per m of the axis' depth, in m^2 of mean squared violation): of
#: the axes whose copy hides behind the seen surface, the nearest (moving the axis toward the
#: camera by ``delta`` brings the copies of the seen silhouette ``2 delta`` in front of it).
PULL = 3e-4
#: The extra normal uncertainty of a completed point (rad): the symmetry is an assumption.
SYMMETRY_SIGMA = float(np.deg2rad(5.0))
#: Completed points this close above the table are not scored (m).
TABLE_BAND_M = 0.006


@dataclass(frozen=True)
class ViewImage:
    """The seen cloud as a depth image from its viewpoint (module docstring).

    Attributes:
        viewpoint: the camera position (3,).
        axes: rows ``f, r, u``: the view axis and the image plane's axes (3, 3).
        pixel: the angular pixel size (image-plane units at unit distance).
        origin: the image coordinates of pixel (0, 0) (2,).
        depth: the seen depth per pixel ``(nx, ny)`` (``inf``: the table or nothing seen).
        gap: the distance of each pixel to the nearest seen pixel, less half a pixel (the true
            outline lies up to that beyond the outermost ray that hit; pixels, ``(nx, ny)``).
    """

    viewpoint: FloatArray
    axes: FloatArray
    pixel: float
    origin: FloatArray
    depth: FloatArray
    gap: FloatArray

    @classmethod
    def of(cls, points: FloatArray, viewpoint: FloatArray) -> ViewImage:
        """The image of ``points`` seen from ``viewpoint``."""
        from scipy.ndimage import binary_closing, distance_transform_edt, grey_erosion
        from scipy.spatial import cKDTree

        from armhand.core.objects.sensor import DepthCamera

        v = np.asarray(viewpoint, dtype=float)
        centre = (points.min(axis=0) + points.max(axis=0)) / 2
        axes = np.vstack(DepthCamera(v, centre).frame())  # the camera's f, r, u
        t, ab = _project(points, v, axes)
        d, _ = cKDTree(ab).query(ab, k=2)
        pixel = float(np.median(d[:, 1]))
        origin = ab.min(axis=0) - 3 * pixel
        ij = np.floor((ab - origin) / pixel).astype(np.int64)
        shape = tuple(ij.max(axis=0) + 4)
        depth = np.full(shape, np.inf)
        np.minimum.at(depth, (ij[:, 0], ij[:, 1]), t)
        seen = np.isfinite(depth)  # holes closed (a morphological closing), the outline kept
        holes = binary_closing(seen, structure=np.ones((3, 3)), border_value=0) & ~seen
        depth[holes] = grey_erosion(depth, size=(3, 3))[holes]
        gap = np.maximum(distance_transform_edt(~np.isfinite(depth)) - 0.5, 0.0)
        return cls(v, axes, pixel, origin, depth, np.asarray(gap, dtype=float))

    def seen_depth(self, q: FloatArray) -> FloatArray:
        """The seen depth at each point's pixel (``inf``: nothing seen there or off the image)."""
        _, ab = _project(q, self.viewpoint, self.axes)
        ij = np.floor((ab - self.origin) / self.pixel).astype(np.int64)
        nx, ny = self.depth.shape
        inside = (ij[:, 0] >= 0) & (ij[:, 0] < nx) & (ij[:, 1] >= 0) & (ij[:, 1] < ny)
        out = np.full(len(q), np.inf)
        out[inside] = self.depth[ij[inside, 0], ij[inside, 1]]
        return out

    def violations(self, q: FloatArray) -> FloatArray:
        """How far each point ``q`` (K, 3) lies in the seen free space (m, >= 0; module
        docstring): in front of the seen surface, or outside the silhouette."""
        return np.maximum(self.residuals(q), 0.0)

    def residuals(self, q: FloatArray) -> FloatArray:
        """:meth:`violations`, signed: where ``q`` is hidden, minus how far it lies behind the
        seen surface along the view axis (m)."""
        t, ab = _project(q, self.viewpoint, self.axes)
        ij = np.floor((ab - self.origin) / self.pixel).astype(np.int64)
        nx, ny = self.depth.shape
        inside = (ij[:, 0] >= 0) & (ij[:, 0] < nx) & (ij[:, 1] >= 0) & (ij[:, 1] < ny)
        out = np.empty(len(q))
        i, j = ij[inside, 0], ij[inside, 1]
        seen = self.depth[i, j]
        front = seen - t[inside]
        lateral = self.gap[i, j] * self.pixel * t[inside]
        out[inside] = np.where(np.isfinite(seen), front, lateral)
        # outside the image: at least its distance to the image's edge
        lo = self.origin
        hi = self.origin + self.pixel * np.array([nx, ny])
        edge = np.maximum(np.maximum(lo - ab[~inside], ab[~inside] - hi), 0.0).max(axis=1)
        out[~inside] = (edge + 3 * self.pixel) * t[~inside]
        return out


def _project(q: FloatArray, v: FloatArray, axes: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Depth along the view axis and image-plane coordinates of points ``q``."""
    d = q - v
    t = d @ axes[0]
    return t, np.column_stack([d @ axes[1], d @ axes[2]]) / t[:, None]


def half_turn(points: FloatArray, c: FloatArray) -> FloatArray:
    """``S_c``: the half turn about the vertical axis through ``c`` (2,) (module docstring)."""
    out = np.array(points, dtype=float)
    out[:, :2] = 2 * np.asarray(c)[:2] - out[:, :2]
    return out


@dataclass(frozen=True)
class Completion:
    """A completion (:func:`complete_by_symmetry`).

    Attributes:
        accepted: whether the half turn fits the view (module docstring, Acceptance).
        axis: the axis ``c`` (2,) (base frame, m).
        points: the completed points ``(K, 3)`` (empty when not accepted).
        normals: their outward normals ``(K, 3)``.
        sigma: their normal uncertainty (rad, ``(K,)``).
        violating: the share of completed points violating by more than :data:`VIOLATION_M`.
        reason: why it was refused ("" when accepted).
    """

    accepted: bool
    axis: FloatArray
    points: FloatArray
    normals: FloatArray
    sigma: FloatArray
    violating: float
    reason: str = ""


def _costs(image: ViewImage, P: FloatArray, C: FloatArray) -> FloatArray:
    """The axis cost (module docstring) of each candidate axis in ``C`` (G, 2)."""
    Q = np.repeat(P[None], len(C), axis=0)
    Q[:, :, :2] = 2 * C[:, None, :] - Q[:, :, :2]
    e = np.minimum(image.violations(Q.reshape(-1, 3)), CAP_M).reshape(len(C), len(P))
    depth = (C - image.viewpoint[:2]) @ image.axes[0][:2]
    return np.asarray(np.mean(e**2, axis=1) + PULL * depth)


def _search(
    image: ViewImage, P: FloatArray, centre: FloatArray, half: float, step: float
) -> FloatArray:
    """The best axis on a square grid of ``step`` within ``half`` of ``centre``."""
    g = np.arange(-half, half + step / 2, step)
    C = centre + np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    batch = max(1, 400_000 // len(P))
    cost = np.concatenate([_costs(image, P, C[i : i + batch]) for i in range(0, len(C), batch)])
    return np.asarray(C[int(np.argmin(cost))])


def complete_by_symmetry(
    points: FloatArray,
    normals: FloatArray,
    sigma: FloatArray,
    viewpoint: FloatArray,
    table_height: float = 0.0,
    rng: np.random.Generator | None = None,
) -> Completion:
    """The half-turn completion of a seen cloud (module docstring).

    Args:
        points: the seen points ``(N, 3)`` (base frame, the table removed).
        normals: their outward normals ``(N, 3)`` (oriented toward the viewpoint).
        sigma: their normal uncertainty (rad, ``(N,)``).
        viewpoint: the camera position (3,).
        table_height: the table plane's ``z``.
        rng: subsamples the scored points to at most 1500 (default: seeded 0).
    """
    P = np.asarray(points, dtype=float)
    image = ViewImage.of(P, np.asarray(viewpoint, dtype=float))
    rng = np.random.default_rng(0) if rng is None else rng
    scored = P[P[:, 2] > table_height + TABLE_BAND_M]
    if len(scored) > 1500:
        scored = scored[rng.choice(len(scored), 1500, replace=False)]
    lo, hi = P[:, :2].min(axis=0), P[:, :2].max(axis=0)
    half = float(np.max(hi - lo))
    c = _search(image, scored[::3], (lo + hi) / 2, half, 0.005)
    c = _search(image, scored, c, 0.005, 0.001)
    c = _search(image, scored, c, 0.001, 0.00025)
    Q = half_turn(P, c)
    viol = image.violations(Q)
    scored_q = Q[:, 2] > table_height + TABLE_BAND_M
    share = float(np.mean(viol[scored_q] > VIOLATION_M)) if scored_q.any() else 1.0
    mean = float(np.mean(viol[scored_q])) if scored_q.any() else np.inf
    if share > MAX_VIOLATING or mean > MAX_MEAN_VIOLATION_M:
        empty = np.zeros((0, 3))
        why = (
            f"{share:.0%} of the half-turned points lie in the seen free space (mean "
            f"{mean * 1e3:.1f} mm; at most {MAX_VIOLATING:.0%} and "
            f"{MAX_MEAN_VIOLATION_M * 1e3:.1f} mm): the object is not half-turn symmetric"
        )
        return Completion(False, c, empty, empty, np.zeros(0), share, why)
    # kept: the copies hidden behind the seen surface (new surface), not those on it or refused
    t, _ = _project(Q, image.viewpoint, image.axes)
    on_seen = np.abs(image.seen_depth(Q) - t) <= VIOLATION_M
    keep = (viol <= VIOLATION_M) & ~on_seen
    Nq = np.column_stack([-normals[:, 0], -normals[:, 1], normals[:, 2]])
    return Completion(True, c, Q[keep], Nq[keep], np.asarray(sigma)[keep] + SYMMETRY_SIGMA, share)
