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
* **The axis** minimises ``mean(min(e, cap)^2) + w mean(min(l, cap_l)^2) + lambda t_c``: the
  robust mean violation (:data:`CAP_M`); on a surface of revolution (a can, an apple, a cup, a
  bowl) the robust mean squared distance ``l`` of the axis from the seen points' horizontal
  normal lines (:class:`NormalLines`: each normal of such a surface meets its axis; ``w``
  :data:`LINE_WEIGHT`, ``cap_l`` :data:`LINE_CAP_M`; used only where the lines meet near one
  point, within :data:`LINE_FIT_M` RMS, which a box's or an oval bottle's do not); and a pull
  of the axis toward the camera (of the axes the view allows, the nearest; ``lambda``
  :data:`PULL`). The visibility term alone barely fixes the axis' depth: the copy of the seen
  silhouette moves along its own rays, tangent to the surface (on the benchmark's YCB can seen
  from the side its inferred back lay 3.5-4.7 mm behind the truth; 0.7-1.0 mm with the normal
  lines). By a grid search over the cloud's footprint (5 mm), refined on 1 mm and 0.25 mm
  grids.
* **Acceptance.** The completion is used only when the share of completed points violating by
  more than :data:`VIOLATION_M` is at most :data:`MAX_VIOLATING` and their mean violation at
  most :data:`MAX_MEAN_VIOLATION_M`: an object the half turn does not fit (a banana, a hammer,
  a spoon, a power drill: 14-34 % of its copy in the seen free space, 1.8 mm or
  more on average) is refused (``Completion.accepted`` False, the cloud stays as seen). Both
  limits were set on the benchmark's first placements of the YCB scans (a scanned cracker box's
  top bulges by 10 mm: 17-18 % of its copy lies a few mm in front of the seen top, 1.4-1.5 mm
  on average), so they are tuned there; ``armhand bench anywhere`` measures elsewhere too.

The completed points kept are the copies hidden behind the seen surface (those that land on it,
within :data:`VIOLATION_M`, add nothing; those in the seen free space are dropped). They carry
their source's normal uncertainty plus :data:`SYMMETRY_SIGMA` (the symmetry is an assumption), or
:data:`REVOLUTION_SIGMA` where the seen normal lines meet (the view shows the symmetry).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armhand.core.arrays import BoolArray, FloatArray

__all__ = [
    "Completion",
    "complete_by_symmetry",
    "half_turn",
    "ViewImage",
    "VIOLATION_M",
    "MAX_MEAN_VIOLATION_M",
    "MAX_VIOLATING",
    "SYMMETRY_SIGMA",
    "REVOLUTION_SIGMA",
    "TABLE_BAND_M",
    "on_the_body",
]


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
#: The weight of the normal-line term in the axis' cost (module docstring, The axis).
LINE_WEIGHT = 1.0
#: The cap on a normal line's distance from the axis in that term (m): edge normals, a handle.
LINE_CAP_M = 0.01
#: The lines meet (a surface of revolution) when their RMS distance from one point is at most
#: this (m): the normals' own noise, ``r sin(5 deg)`` on a 35 mm radius, gives 3 mm.
LINE_FIT_M = 0.004
#: Seen points whose normal is at least this horizontal (``|n_xy|``) give a normal line.
LINE_MIN_HORIZONTAL = 0.6
#: The extra normal uncertainty of a completed point (rad): the symmetry is an assumption. On
#: the benchmark's YCB boxes and bottles (placements 0-2, both cameras; per object the mean
#: ``beyond_2_sigma`` of ``python docs/experiments/completion_runs.py --symmetry-sigma 5``,
#: then ``8``)
#: 8-28 % of the inferred normals lay more than two uncertainties from the true mesh's with
#: 5 deg, 6-18 % with 8 deg.
SYMMETRY_SIGMA = float(np.deg2rad(8.0))
#: The same where the seen normal lines meet (:meth:`NormalLines.meet`): the view itself shows
#: a surface of revolution, whose copy's normals are as good as the seen ones (the benchmark's
#: YCB cans: inferred normals 2.8-3.2 deg off the true mesh's, seen ones 3.6).
REVOLUTION_SIGMA = float(np.deg2rad(2.0))
#: Completed points this close above the table are not scored (m).
TABLE_BAND_M = 0.006
#: A seen point of a surface of revolution is on its body (and copied) when its radius is at
#: most this much beyond the median radius at its height (m; :func:`on_the_body`).
BODY_MARGIN_M = 0.004
#: The height bins of :func:`on_the_body` (m).
BODY_BIN_M = 0.005
#: A bin with fewer points keeps them all (no profile to judge by).
BODY_MIN_POINTS = 8
#: The share of points near their height's median radius that makes a body of revolution.
BODY_SHARE = 0.7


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


@dataclass(frozen=True)
class NormalLines:
    """The horizontal normal lines of seen points: through ``origins`` (L, 2) along their
    normals, ``across`` (L, 2) the unit vectors perpendicular to them (module docstring)."""

    origins: FloatArray
    across: FloatArray

    @classmethod
    def of(cls, points: FloatArray, normals: FloatArray) -> NormalLines:
        """The lines of the points whose normal is at least :data:`LINE_MIN_HORIZONTAL`
        horizontal."""
        h = np.asarray(normals, dtype=float)[:, :2]
        size = np.linalg.norm(h, axis=1)
        keep = size >= LINE_MIN_HORIZONTAL
        u = h[keep] / size[keep, None]
        return cls(np.asarray(points, dtype=float)[keep, :2], np.column_stack([-u[:, 1], u[:, 0]]))

    def meeting_point(self) -> FloatArray | None:
        """The point nearest all lines in least squares, ``(sum a a^T) c = sum a a^T p``
        (``a`` the lines' ``across``), ``None`` where the lines do not fix one (parallel)."""
        if len(self.origins) < 3:
            return None
        A = self.across.T @ self.across
        if np.linalg.eigvalsh(A)[0] < 0.05 * len(self.origins):
            return None
        b = np.einsum("ld,le,le->d", self.across, self.across, self.origins)
        return np.asarray(np.linalg.solve(A, b))

    def meet(self) -> bool:
        """Whether the lines meet near one point: the RMS distance of the lines from their
        meeting point at most :data:`LINE_FIT_M` (a surface of revolution)."""
        c = self.meeting_point()
        return c is not None and float(np.sqrt(self.costs(c[None])[0])) <= LINE_FIT_M

    def costs(self, C: FloatArray) -> FloatArray:
        """``mean(min(dist(c, line), cap)^2)`` of each candidate axis in ``C`` (G, 2); zeros
        without lines."""
        if len(self.origins) == 0:
            return np.zeros(len(C))
        dist = np.abs(np.einsum("gld,ld->gl", C[:, None, :] - self.origins[None], self.across))
        return np.asarray(np.mean(np.minimum(dist, LINE_CAP_M) ** 2, axis=1))


def _costs(image: ViewImage, lines: NormalLines, P: FloatArray, C: FloatArray) -> FloatArray:
    """The axis cost (module docstring) of each candidate axis in ``C`` (G, 2)."""
    Q = np.repeat(P[None], len(C), axis=0)
    Q[:, :, :2] = 2 * C[:, None, :] - Q[:, :, :2]
    e = np.minimum(image.violations(Q.reshape(-1, 3)), CAP_M).reshape(len(C), len(P))
    depth = (C - image.viewpoint[:2]) @ image.axes[0][:2]
    return np.asarray(np.mean(e**2, axis=1) + LINE_WEIGHT * lines.costs(C) + PULL * depth)


def _search(
    image: ViewImage, lines: NormalLines, P: FloatArray, centre: FloatArray, half: float,
    step: float,
) -> FloatArray:  # fmt: skip
    """The best axis on a square grid of ``step`` within ``half`` of ``centre``."""
    g = np.arange(-half, half + step / 2, step)
    C = centre + np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    batch = max(1, 400_000 // len(P))
    cost = np.concatenate([_costs(image, lines, P, C[i : i + batch])
                           for i in range(0, len(C), batch)])  # fmt: skip
    return np.asarray(C[int(np.argmin(cost))])


def on_the_body(points: FloatArray, axis: FloatArray) -> BoolArray | None:
    """Which points lie on a body of revolution about the vertical ``axis`` (2,), or ``None``
    where the points do not outline one.

    Per height bin (:data:`BODY_BIN_M`; bins of at least :data:`BODY_MIN_POINTS` points) the
    median radius from the axis is the body's profile. The points outline a body of revolution
    when at least :data:`BODY_SHARE` of them lie within :data:`BODY_MARGIN_M` of their bin's
    median (a can, a cup, a mug with its handle; a box's corners stand 41 % beyond its faces);
    then a point is on the body unless its radius exceeds the median by more than the margin.
    A cup's or a mug's handle stands out of its body's profile and its half-turned copy is not
    there (``armhand bench anywhere --seed 1``, the YCB blue cup from the top camera: a contact
    on the copy of its handle lay 22 mm off the true cup), so the completion leaves such points
    out. The inside of a cup (a smaller radius) stays on the body."""
    P = np.asarray(points, dtype=float)
    radius = np.linalg.norm(P[:, :2] - np.asarray(axis, dtype=float)[:2], axis=1)
    bins = np.floor((P[:, 2] - P[:, 2].min()) / BODY_BIN_M).astype(np.int64)
    keep = np.ones(len(P), dtype=bool)
    near = np.zeros(len(P), dtype=bool)
    judged = np.zeros(len(P), dtype=bool)
    for b in np.unique(bins):
        here = bins == b
        if here.sum() >= BODY_MIN_POINTS:
            median = np.median(radius[here])
            keep[here] = radius[here] <= median + BODY_MARGIN_M
            near[here] = np.abs(radius[here] - median) <= BODY_MARGIN_M
            judged[here] = True
    if not judged.any() or near[judged].mean() < BODY_SHARE:
        return None
    return keep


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
    N = np.asarray(normals, dtype=float)
    pick = rng.choice(len(P), min(len(P), 1500), replace=False) if len(P) > 1500 else slice(None)
    lines = NormalLines.of(P[pick], N[pick])
    revolution = lines.meet()
    if not revolution:  # not a surface of revolution: the visibility term alone
        lines = NormalLines(np.zeros((0, 2)), np.zeros((0, 2)))
    c = _search(image, lines, scored[::3], (lo + hi) / 2, half, 0.005)
    c = _search(image, lines, scored, c, 0.005, 0.001)
    c = _search(image, lines, scored, c, 0.001, 0.00025)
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
    body = on_the_body(P, c)  # a handle's copy would be a phantom handle: not copied
    if body is not None:
        keep &= body
    Nq = np.column_stack([-N[:, 0], -N[:, 1], N[:, 2]])
    extra = REVOLUTION_SIGMA if revolution else SYMMETRY_SIGMA
    return Completion(True, c, Q[keep], Nq[keep], np.asarray(sigma)[keep] + extra, share)
