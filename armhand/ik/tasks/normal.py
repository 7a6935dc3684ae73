r"""Contact normal alignment: finger ``i``'s normal ``n_i(q)`` along the desired ``n_id``.

Two rotational degrees of freedom are constrained; the rotation about the normal stays free (the
thumb's functional redundancy, Fig. 4.1).

**The thesis' error** (4.16)-(4.17), for the thesis' own solvers (:func:`thesis_normal_error`):

    e_io = phi_i (n_ic x n_id) / ||n_ic x n_id||,
    phi_i = 2 atan2(||U||, ||V||),
    U = ||n_id|| n_ic - ||n_ic|| n_id,   V = ||n_id|| n_ic + ||n_ic|| n_id,

the rotation vector (axis times angle) of the smallest rotation taking ``n_ic`` onto ``n_id``.
Its three rows have rank 2 (it is always perpendicular to both normals) and it has no defined
direction at ``phi = pi``.

**The error of :class:`ContactNormalTask`: the log map of the unit sphere at ``n_id``**, written
in an orthonormal basis ``B = [t_1, t_2]`` of the plane perpendicular to ``n_id`` (fixed by the
target, :func:`armhand.core.frames.orthonormal_frame`):

    e(q) = B^T Log_{n_id}(n_i),   Log_{n_d}(n) = phi (n - cos(phi) n_d) / sin(phi),

with ``phi = atan2(||B^T n||, n . n_d)`` the angle between the normals (the same angle as
(4.17)). It is the thesis' error turned by 90 degrees inside that plane,
``Log_{n_d}(n_c) = n_d x e_io`` (so ``||e|| = phi``, the quantity the 3 degree tolerance is
on), but with exactly two rows: why this form rather than the 3-row rotation vector or
``n_c x n_d``:

* two rows, full rank 2 for every ``phi < pi``: the log map is a diffeomorphism from the sphere
  without the antipode onto the open disc of radius ``pi``. ``n_c x n_d`` and the projection
  ``B^T n`` lose rank at ``phi = 90`` degrees (their Jacobian's range collapses to one
  direction there), and vanish again at ``phi = 180`` degrees (a false optimum); the 3-row
  forms have a permanently dependent row, which a strict hierarchy would have to detect by a
  rank cut-off at every step;
* ``||e|| = phi`` exactly, so a Gauss-Newton step on it removes the angle, not its sine.

Jacobian. With ``v = B^T n`` (``s = ||v|| = sin phi``), ``c = n . n_d = cos phi`` and
``e = (phi / s) v``:

    de/dn = (phi/s) B^T + v (d(phi/s)/dn),
    d(phi/s)/dn = (c/s^2 - phi/s^3) v^T B^T - n_d^T

(from ``dphi = c ds - s dc`` and ``ds = v^T B^T dn / s``)

and ``J = (de/dn) J_n,i`` with ``J_n,i = dn_i/dq = -[n_i]x J_w,i`` from the configuration. At
``s -> 0`` the limit is ``J = B^T J_n,i`` (``phi/s -> 1`` with zero derivative), used below
``s = 1e-7``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.frames import orthonormal_frame
from armhand.core.validation import as_unit_vector
from armhand.ik.tasks.task import FingerTask

if TYPE_CHECKING:
    from robots.configuration import Configuration

__all__ = [
    "ContactNormalTask",
    "normal_angle",
    "normal_angles",
    "thesis_normal_error",
    "sphere_log",
]


_SMALL = 1e-7


def normal_angle(n_current: ArrayLike, n_desired: ArrayLike) -> float:
    """The angle between two (not necessarily unit) vectors by (4.17): ``2 atan2(||U||, ||V||)``.

    Accurate near 0 and pi, where ``arccos`` of the dot product is not.
    """
    a = np.array(n_current, dtype=float).reshape(1, 3)  # copies: one compiled signature
    b = np.array(n_desired, dtype=float).reshape(1, 3)
    return float(normal_angles(a, b)[0])


@njit(cache=True)
def normal_angles(Nc, Nd):  # type: ignore[no-untyped-def]
    """Row-wise :func:`normal_angle` of two ``(k, 3)`` arrays (the one home of (4.17))."""
    k = Nc.shape[0]
    out = np.empty(k)
    for i in range(k):
        na = np.sqrt(Nc[i, 0] ** 2 + Nc[i, 1] ** 2 + Nc[i, 2] ** 2)
        nb = np.sqrt(Nd[i, 0] ** 2 + Nd[i, 1] ** 2 + Nd[i, 2] ** 2)
        u = 0.0
        v = 0.0
        for j in range(3):
            uj = nb * Nc[i, j] - na * Nd[i, j]
            vj = nb * Nc[i, j] + na * Nd[i, j]
            u += uj * uj
            v += vj * vj
        out[i] = 2.0 * np.arctan2(np.sqrt(u), np.sqrt(v))
    return out


def thesis_normal_error(n_current: ArrayLike, n_desired: ArrayLike) -> FloatArray:
    """The thesis' normal error (4.16)-(4.17): ``phi (n_c x n_d) / ||n_c x n_d||`` (3,).

    The rotation vector of the smallest rotation taking ``n_current`` onto ``n_desired``; zero
    when they are parallel. At ``phi = pi`` (antiparallel) the axis is undefined; any axis
    perpendicular to ``n_current`` is then used (deterministically).
    """
    a = np.asarray(n_current, dtype=float)
    b = np.asarray(n_desired, dtype=float)
    phi = normal_angle(a, b)
    w = np.cross(a, b)
    nw = float(np.linalg.norm(w))
    if nw < 1e-12:
        if phi < 1.0:
            return np.zeros(3)
        w, nw = orthonormal_frame(a)[:, 0], 1.0
    return np.asarray(phi * w / nw)


def sphere_log(n: ArrayLike, n_desired: ArrayLike, basis: ArrayLike | None = None) -> FloatArray:
    """``B^T Log_{n_d}(n)`` (2,), the error of :class:`ContactNormalTask` (module docstring).

    Args:
        n: the current unit normal.
        n_desired: the desired unit normal ``n_d``.
        basis: ``B`` (3 x 2), an orthonormal basis of the plane perpendicular to ``n_d``
            (default: the first two columns of ``orthonormal_frame(n_d)``).
    """
    nd = np.ascontiguousarray(n_desired, dtype=float)
    B = orthonormal_frame(nd)[:, :2] if basis is None else np.asarray(basis, dtype=float)
    nn = np.ascontiguousarray(n, dtype=float)
    return _log_map(nn, np.ascontiguousarray(B), nd)


@njit(cache=True)
def _log_map(n, B, nd):  # type: ignore[no-untyped-def]
    """``B^T Log_{n_d}(n)`` (module docstring; the one home of the formula)."""
    v0 = B[0, 0] * n[0] + B[1, 0] * n[1] + B[2, 0] * n[2]
    v1 = B[0, 1] * n[0] + B[1, 1] * n[1] + B[2, 1] * n[2]
    s = np.sqrt(v0 * v0 + v1 * v1)
    c = n[0] * nd[0] + n[1] * nd[1] + n[2] * nd[2]
    out = np.empty(2)
    if s < _SMALL:
        if c > 0:
            out[0], out[1] = v0, v1
        else:
            out[0], out[1] = np.pi, 0.0
        return out
    r = np.arctan2(s, c) / s
    out[0], out[1] = r * v0, r * v1
    return out


@njit(cache=True)
def _log_map_jacobian(n, Jn, B, nd):  # type: ignore[no-untyped-def]
    """``(de/dn) J_n`` (2 x nv; module docstring), ``Jn`` the normal's Jacobian."""
    v0 = B[0, 0] * n[0] + B[1, 0] * n[1] + B[2, 0] * n[2]
    v1 = B[0, 1] * n[0] + B[1, 1] * n[1] + B[2, 1] * n[2]
    s = np.sqrt(v0 * v0 + v1 * v1)
    D = np.empty((2, 3))  # de/dn
    if s < _SMALL:
        for i in range(3):
            D[0, i], D[1, i] = B[i, 0], B[i, 1]
    else:
        c = n[0] * nd[0] + n[1] * nd[1] + n[2] * nd[2]
        phi = np.arctan2(s, c)
        r = phi / s
        f = c / (s * s) - phi / (s * s * s)
        for i in range(3):
            dr = f * (v0 * B[i, 0] + v1 * B[i, 1]) - nd[i]  # d(phi/s)/dn
            D[0, i] = r * B[i, 0] + v0 * dr
            D[1, i] = r * B[i, 1] + v1 * dr
    nv = Jn.shape[1]
    J = np.zeros((2, nv))
    for a in range(2):
        for i in range(3):
            d = D[a, i]
            for k in range(nv):
                J[a, k] += d * Jn[i, k]
    return J


def kernel_calls() -> list[tuple[Any, tuple[Any, ...]]]:
    """The compiled helpers with arguments of the types the tasks give them (numba compiles
    per type: a configuration's arrays are read-only, a task's own are not)."""
    ro1, ro2 = np.zeros(3), np.zeros((3, 1))
    ro1.setflags(write=False)
    ro2.setflags(write=False)
    B, nd = np.zeros((3, 2)), np.array([0.0, 0.0, 1.0])
    N, Nro = np.zeros((1, 3)), np.zeros((1, 3))
    Nro.setflags(write=False)
    return [(_log_map, (ro1, B, nd)), (_log_map_jacobian, (ro1, ro2, B, nd)),
            (normal_angles, (N, N)), (normal_angles, (Nro, np.zeros((1, 3))))]  # fmt: skip


def warm_up() -> None:
    """Load the compiled helpers (:func:`kernel_calls`)."""
    for kernel, args in kernel_calls():
        kernel(*args)


class ContactNormalTask(FingerTask):
    """Finger ``finger``'s contact normal along ``target`` (2 rows; module docstring).

    Args:
        finger: finger index, thumb = 0.
        target: desired unit contact normal (the push direction: the inward object normal).
        weight, gain, name: see :class:`armhand.ik.tasks.task.Task` (the error is in radians).
    """

    dimension = 2
    label = "normal"

    def _set_target(self, target: ArrayLike) -> None:
        self.target = as_unit_vector("target", target).copy()
        self.basis: FloatArray = np.ascontiguousarray(orthonormal_frame(self.target)[:, :2])

    def angle(self, configuration: Configuration) -> float:
        """The angle between the current and the desired normal (rad), ``||error||``."""
        return normal_angle(configuration.normals[self.finger], self.target)

    def error(self, configuration: Configuration) -> FloatArray:
        """``B^T Log_{n_d}(n_i(q))`` (2,)."""
        return np.asarray(_log_map(configuration.normals[self.finger], self.basis, self.target))

    def jacobian(self, configuration: Configuration) -> FloatArray:
        """``(de/dn) J_n,i`` (2 x nv; module docstring)."""
        n = configuration.normals[self.finger]
        Jn = configuration.normal_jacobians[self.finger]
        return np.asarray(_log_map_jacobian(n, Jn, self.basis, self.target))
