r"""The damped least-squares step and the null-space projector of the thesis' solvers (Chapter 4).

Every "Inverse Kinematics(e_m, J_m)" of Alg. 4.1, 4.3 and 4.4, the Original DLS baseline and
EDLM is one step of the same weighted, damped least-squares problem

    dq = argmin (J dq - e)^T W_E (J dq - e) + dq^T W_N dq
       = (J^T W_E J + W_N)^-1 J^T W_E e                                   (normal equations)

with, per method (Section 4.7):

* the classic DLS [34] (Original DLS, the tasks of HIK-ArmHand and of IK-TFCC's serial chain):
  ``W_E = I``, ``W_N = lambda^2 I``, ``lambda = 1``; equivalently
  ``dq = J^T (J J^T + lambda^2 I)^-1 e``;
* the weighted DLS of Chan and Dubey [4] (IK-TFCC's arm-thumb closed chain, Section 4.6.6):
  ``W_E = I``, ``W_N = lambda^2 W`` with the joint weights ``W = diag(10, 1, 1, 1)`` (the
  virtual joint weighted 10) and ``lambda = 150``; a heavier weight means a smaller motion of
  that joint;
* Sugihara's error-damped Levenberg-Marquardt [3] (EDLM): ``W_N = E I + W_N_bar`` with
  ``E = e^T W_E e / 2`` and ``W_N_bar = 10 I``, ``W_E`` diagonal (Section 4.7's values).

:func:`null_space_projector` is ``N = I - J^+ J`` (Section 4.2.1), computed from the SVD as
``I - V_r V_r^T`` over the singular values above ``rcond`` times the largest (a symmetric
idempotent matrix whatever the conditioning of ``J``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError

__all__ = ["damped_step", "edlm_step", "null_space_projector"]


def _weights(name: str, value: ArrayLike | None, n: int) -> FloatArray:
    """A weight given as None (identity), a scalar, ``n`` diagonal entries or an ``n x n``
    symmetric matrix, as an ``n x n`` matrix."""
    if value is None:
        return np.eye(n)
    W = np.asarray(value, dtype=float)
    if W.ndim == 0:
        W = float(W) * np.eye(n)
    elif W.ndim == 1:
        if W.shape[0] != n:
            raise InputError(name, f"expected {n} diagonal entries, got {W.shape[0]}")
        W = np.diag(W)
    elif W.shape != (n, n):
        raise InputError(name, f"expected a {n} x {n} matrix, got shape {W.shape}")
    if not np.all(np.isfinite(W)):
        raise InputError(name, "must be finite")
    return W


def damped_step(
    J: ArrayLike,
    e: ArrayLike,
    damping: float = 1.0,
    joint_weights: ArrayLike | None = None,
    error_weights: ArrayLike | None = None,
    extra: ArrayLike | None = None,
) -> FloatArray:
    """``argmin (J dq - e)^T W_E (J dq - e) + dq^T W_N dq`` (module docstring).

    Args:
        J: ``m x n`` task Jacobian.
        e: ``(m,)`` task error in the thesis' sign (desired minus current: the step achieves
            ``J dq ~ e``).
        damping: ``lambda`` (``W_N = lambda^2 W``).
        joint_weights: ``W`` (None: identity; a scalar, ``n`` entries or ``n x n``).
        error_weights: ``W_E`` (None: identity; a scalar, ``m`` entries or ``m x m``).
        extra: added to ``W_N`` as given (EDLM's ``E I + W_N_bar``; ``n`` entries or ``n x n``).

    Returns:
        ``dq`` (``(n,)``).
    """
    A = np.asarray(J, dtype=float)
    if A.ndim != 2:
        raise InputError("J", f"expected a matrix, got shape {A.shape}")
    m, n = A.shape
    b = np.asarray(e, dtype=float).reshape(-1)
    if b.shape[0] != m:
        raise InputError("e", f"expected {m} rows (one per row of J), got {b.shape[0]}")
    W_E = _weights("error_weights", error_weights, m)
    W_N = float(damping) ** 2 * _weights("joint_weights", joint_weights, n)
    if extra is not None:
        W_N = W_N + _weights("extra", extra, n)
    AtW = A.T @ W_E
    return np.asarray(np.linalg.solve(AtW @ A + W_N, AtW @ b))


def edlm_step(
    J: ArrayLike,
    e: ArrayLike,
    bias: float,
    joint_weights: ArrayLike | None = None,
    error_weights: ArrayLike | None = None,
) -> FloatArray:
    """Sugihara's EDLM step [3]: :func:`damped_step` with ``W_N = (E + b) W``,
    ``E = e^T W_E e / 2``.

    ``b`` is the bias (the diagonal of ``W_N_bar``, Table 5.1: 1e-6 in Thumb Reaching, 2e5 on
    the closed chain) and ``W`` the joint weights (identity, or ``diag(10, 1, 1, 1)`` with the
    virtual joint weighted 10, Table 5.1). A joint weight enters as the change of variables
    ``dq = W^-1/2 dx`` of the weighted least-norm step [4] (``dq^T W dq = dx^T dx``), so it scales
    the whole damping ``E I + W_N_bar``; with ``W = I`` this is the unweighted EDLM.
    """
    A = np.asarray(J, dtype=float)
    b = np.asarray(e, dtype=float).reshape(-1)
    if error_weights is None:
        E = 0.5 * float(b @ b)
    elif np.ndim(error_weights) <= 1:  # a scalar or the diagonal
        E = 0.5 * float(b @ (np.asarray(error_weights, dtype=float) * b))
    else:
        E = 0.5 * float(b @ (_weights("error_weights", error_weights, b.shape[0]) @ b))
    W = _weights("joint_weights", joint_weights, A.shape[1] if A.ndim == 2 else 0)
    return damped_step(A, b, damping=0.0, error_weights=error_weights, extra=(E + float(bias)) * W)


def null_space_projector(J: ArrayLike, n: int | None = None, rcond: float = 1e-10) -> FloatArray:
    """``N = I - J^+ J`` (``n x n``; an empty ``J`` gives the identity)."""
    A = np.asarray(J, dtype=float)
    cols = int(A.shape[1]) if A.ndim == 2 else int(n or 0)
    if A.size == 0:
        return np.eye(cols if n is None else n)
    _, s, Vt = np.linalg.svd(A, full_matrices=False)
    r = int(np.sum(s > rcond * s[0])) if s.size and s[0] > 0 else 0
    V = Vt[:r].T
    return np.asarray(np.eye(A.shape[1]) - V @ V.T)
