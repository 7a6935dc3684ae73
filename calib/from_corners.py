r"""Hand-eye calibration from board corners: PnP per view, an AX=XB start, the joint refinement.

:func:`calibrate_from_corners` is the whole path after detection (no OpenCV needed):

1. the corners' ideal pixels (:meth:`calib.camera.Intrinsics.undistort`) and each view's board pose
   :math:`{}^C_W T_i` (:func:`calib.pnp.planar_pnp`);
2. the diagnosis of the poses (:func:`calib.diagnosis.diagnose_motions`);
3. a start: every AX=XB method of :mod:`calib.axxb` (the checks of
   :func:`calib.axxb.calibrate_axxb` made once) on :math:`A = G_j^{-1}G_i`, :math:`B = T_j
   T_i^{-1}` (eye-to-hand: :math:`G_i^{-1}` in place of :math:`G_i`), each with its board pose
   :math:`Y` as the chordal mean of :math:`M_i^{-1} X T_i`; the one of least reprojection error
   wins;
4. the joint refinement of :math:`X` and :math:`Y` (:mod:`calib.joint_refinement`) with a robust
   loss; views whose RMS exceeds :data:`OUTLIER_FACTOR` times the median (and
   :data:`OUTLIER_MIN_PX`) are flagged and, with ``drop_outliers``, left out of the final fit;
5. the final fit: plain least squares when the corner noise explains the data; when the views show
   the robot's pose errors (:func:`calib.pose_errors.estimate_pose_errors`, from each view's PnP
   pose against the chain) the fit that also corrects each view's robot pose under a prior of
   the estimated size (:func:`calib.joint_refinement.fit_chain_with_pose_errors`), the
   maximum-likelihood estimate then. From the final fit come the covariance (in the pose-error
   model it holds the robot's errors too), each view's leverage and influence, and the jackknife.

Under robot pose errors of 0.5 mm and 0.05 degrees the plain refinement is five times less
accurate than the pose-error model (and worse than the linear AX=XB methods); ``armhand bench
handeye`` measures both.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armhand.core.arrays import BoolArray, FloatArray
from armhand.core.errors import InputError
from armhand.core.frames import chordal_mean, invert_transform
from armhand.core.status import CONVERGED, MAX_ITERATIONS
from armhand.core.validation import as_transform
from calib.axxb import AXXB_METHODS, ROTATION_ONLY
from calib.board import Board
from calib.camera import Intrinsics
from calib.detection import MIN_CORNERS, Detection
from calib.diagnosis import MotionDiagnosis, diagnose_motions
from calib.joint_refinement import (
    ChainData,
    ChainFit,
    chain_residuals,
    fit_chain,
    fit_chain_with_pose_errors,
)
from calib.motions import check_rotation_determined
from calib.pnp import PnPResult, planar_pnp
from calib.pose_errors import PoseErrors, estimate_pose_errors
from calib.poses import HandEyePoses
from calib.reprojection import pinhole

__all__ = [
    "ViewReport",
    "ImageCalibration",
    "calibrate_from_corners",
    "OUTLIER_FACTOR",
    "OUTLIER_MIN_PX",
    "CORNER_OUTLIER_FACTOR",
    "CORNER_OUTLIER_MIN_PX",
    "LOSSES",
]


#: A view is an outlier when its RMS exceeds this many times the median view RMS ...
OUTLIER_FACTOR = 3.0
#: ... and this (px).
OUTLIER_MIN_PX = 1.0
#: A corner is dropped when its PnP residual exceeds this many times its view's median ...
CORNER_OUTLIER_FACTOR = 6.0
#: ... and this (px): a detector that locked onto the wrong spot (OpenCV's classic detector does,
#: rarely, near the board's edge).
CORNER_OUTLIER_MIN_PX = 1.5
#: Floor of the corner noise (px) the pose-error test assumes (exact corners have none).
NOISE_FLOOR_PX = 1e-3
#: Rounds of the pose-error refinement (each re-estimates the errors at the new X and Y).
POSE_ERROR_ROUNDS = 2
#: Robust losses of ``scipy.optimize.least_squares`` accepted by ``loss``.
LOSSES = ("soft_l1", "huber", "cauchy", "arctan", "linear")


@dataclass(frozen=True)
class ViewReport:
    """One view's part in the calibration.

    Attributes:
        name: the image (or ``view i``).
        corners: corners used.
        corners_dropped: corners left out of the view for a PnP residual beyond
            :data:`CORNER_OUTLIER_FACTOR` times the view's median (a mis-detected corner).
        pnp_rms_px: reprojection RMS of its own board pose (PnP).
        rms_px: reprojection RMS through the calibrated chain ``X^-1 M_i Y``.
        leverage: its share of the 12 parameters' determination (sum over views = 12).
        influence_rotation_deg, influence_translation_mm: how much X moves when the view is
            left out (one Gauss-Newton step; 0 for views not used).
        outlier: its RMS is an outlier (:data:`OUTLIER_FACTOR`).
        used: in the final fit.
        pose_correction_deg, pose_correction_mm: the correction of its robot pose the refinement
            found (0 when the pose errors are not modelled).
        pose_score: its discrepancy against the modelled errors,
            :attr:`calib.pose_errors.PoseErrors.score` (about 6 for a typical view).
        target_in_camera: the board's pose in this view, from its own corners (PnP).
    """

    name: str
    corners: int
    corners_dropped: int
    pnp_rms_px: float
    rms_px: float
    leverage: float
    influence_rotation_deg: float
    influence_translation_mm: float
    outlier: bool
    used: bool
    pose_correction_deg: float = 0.0
    pose_correction_mm: float = 0.0
    pose_score: float = float("nan")
    target_in_camera: FloatArray = field(default_factory=lambda: np.eye(4), compare=False)

    def to_json(self) -> dict[str, Any]:
        """The fields as a dict (``target_in_camera`` as a 4x4 list)."""
        out = dict(self.__dict__)
        out["target_in_camera"] = np.asarray(self.target_in_camera).tolist()
        return out


@dataclass(frozen=True)
class ImageCalibration:
    """Hand-eye calibration from board views.

    Attributes:
        X: ``camera_in_gripper`` (eye-in-hand) or ``camera_in_base`` (eye-to-hand), 4x4.
        board_pose: ``target_in_base`` (eye-in-hand) or ``target_in_gripper`` (eye-to-hand).
        eye_to_hand: which setup.
        status: ``"converged"`` or ``"max_iterations"``.
        rms_px: reprojection RMS of the used views through the chain ``X^-1 M_i Y`` with the
            robot's poses as given.
        corrected_rms_px: the same with the robot poses corrected by the pose-error model (equal
            to :attr:`rms_px` when the errors are not modelled): about the corner noise.
        evaluations: function evaluations of the refinement (both passes).
        covariance: ``(12, 12)`` of ``(w_X, t_X, w_Y, t_Y)`` (rad, m; ``w`` in the frame of X or
            of the board).
        rotation_std_deg, translation_std_mm: per-axis standard deviations of X under
            independent corner noise (the covariance).
        rotation_std_views_deg, translation_std_views_mm: the same from the jackknife over
            views (the leave-one-view-out changes): it also holds errors shared by a view's
            corners, such as the robot's pose error, which the corner-noise model does not.
        views: per-view :class:`ViewReport`.
        diagnosis: the poses' :class:`MotionDiagnosis` (before solving).
        start: per AX=XB method ``{"X", "rms_px"}`` (or ``{"error"}``) and the chosen one.
        start_method: the method the refinement started from.
        pose_errors: ``{"modelled", "present", "tau_rotation_deg", "tau_translation_mm",
            "pnp_rotation_deg", "pnp_translation_mm"}``: the robot's pose errors the views show
            (per axis) beside the PnP noise, and whether the refinement modelled them.
        warnings: what the user should know (weak poses, outliers, views without a board).
        phases: phases' wall times (``detect``, ``pnp``, ``start``, ``refine``, ``total``);
            :attr:`time_s` is the total.
    """

    X: FloatArray
    board_pose: FloatArray
    eye_to_hand: bool
    status: str
    rms_px: float
    corrected_rms_px: float
    evaluations: int
    covariance: FloatArray
    rotation_std_deg: FloatArray
    translation_std_mm: FloatArray
    rotation_std_views_deg: FloatArray
    translation_std_views_mm: FloatArray
    views: list[ViewReport]
    diagnosis: MotionDiagnosis
    start: dict[str, Any]
    start_method: str
    pose_errors: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    phases: dict[str, float] = field(default_factory=dict)
    board: Board | None = None

    @property
    def time_s(self) -> float:
        """The calibration's wall time (s)."""
        return float(self.phases.get("total", math.nan))

    @property
    def x_name(self) -> str:
        """``"camera_in_base"`` or ``"camera_in_gripper"``."""
        return "camera_in_base" if self.eye_to_hand else "camera_in_gripper"

    @property
    def board_name(self) -> str:
        """``"target_in_gripper"`` or ``"target_in_base"``."""
        return "target_in_gripper" if self.eye_to_hand else "target_in_base"

    def to_json(self) -> dict[str, Any]:
        """The result as JSON-ready data (4x4 nested lists)."""
        return {
            self.x_name: self.X.tolist(),
            self.board_name: self.board_pose.tolist(),
            "setup": "eye_to_hand" if self.eye_to_hand else "eye_in_hand",
            "status": self.status,
            "rms_px": self.rms_px,
            "corrected_rms_px": self.corrected_rms_px,
            "evaluations": self.evaluations,
            "rotation_std_deg": self.rotation_std_deg.tolist(),
            "translation_std_mm": self.translation_std_mm.tolist(),
            "rotation_std_views_deg": self.rotation_std_views_deg.tolist(),
            "translation_std_views_mm": self.translation_std_views_mm.tolist(),
            "covariance": self.covariance.tolist(),
            "views": [v.to_json() for v in self.views],
            "diagnosis": self.diagnosis.to_json(),
            "start": self.start,
            "start_method": self.start_method,
            "pose_errors": dict(self.pose_errors),
            "warnings": list(self.warnings),
            "time_s": self.time_s,
            "phases": dict(self.phases),
            "board": None if self.board is None else self.board.to_json(),
        }


def _pose_error_json(e: PoseErrors, modelled: bool) -> dict[str, Any]:
    return {
        "modelled": bool(modelled and e.active),
        "present": e.active,
        "tau_rotation_deg": float(np.degrees(e.tau_rad)),
        "tau_translation_mm": 1e3 * e.tau_m,
        "pnp_rotation_deg": float(np.degrees(e.pnp_rad)),
        "pnp_translation_mm": 1e3 * e.pnp_m,
    }


def _rms(r: FloatArray) -> float:
    return float(np.sqrt(np.mean(np.sum(r * r, axis=1)))) if len(r) else float("nan")


def _start(
    d: ChainData, M: Sequence[FloatArray], T: Sequence[FloatArray]
) -> tuple[FloatArray, FloatArray, str, dict[str, Any]]:
    poses = HandEyePoses.make([invert_transform(m) for m in M], list(T))
    A, B = poses.motions("all")
    poses.check_motions(A)  # raises when X is undetermined
    try:
        check_rotation_determined(A, "the AX=XB start")
        refused = None
    except InputError as exc:
        refused = exc
    table: dict[str, Any] = {}
    best: tuple[float, FloatArray, FloatArray, str] | None = None
    errors = []
    for name, method in AXXB_METHODS.items():
        try:
            if refused is not None and name in ROTATION_ONLY:
                raise refused
            X = method(A, B)
        except InputError as exc:
            table[name] = {"error": exc.problem}
            errors.append(exc)
            continue
        Y = chordal_mean([invert_transform(m) @ X @ t for m, t in zip(M, T)])
        r = chain_residuals(d, X[:3, :3], Y[:3, :3], np.r_[0, 0, 0, X[:3, 3], 0, 0, 0, Y[:3, 3]])
        rms = _rms(r.reshape(-1, 2))
        table[name] = {"X": X.tolist(), "rms_px": rms}
        if np.isfinite(rms) and (best is None or rms < best[0]):
            best = (rms, X, Y, name)
    if best is None:
        raise errors[0]
    return best[1], best[2], best[3], table


def _covariance(fit: ChainFit, sigma2: float | None = None) -> FloatArray:
    """``sigma2 (J^T J)^-1`` over all the fit's parameters; ``sigma2`` by default from the
    corners' residuals (the plain model)."""
    J, r = fit.jacobian, fit.residuals.ravel()
    if sigma2 is None:
        sigma2 = float(r @ r) / max(len(r) - 12, 1)
    return np.asarray(sigma2 * np.linalg.pinv(J.T @ J), dtype=float)


def _left_out(fit: ChainFit, view: NDArray[np.int64]) -> FloatArray:
    r"""``(n, p)``: the parameters' change when each view's corners are left out (one
    Gauss-Newton step, :math:`(J^\top J - J_v^\top J_v)^{-1} J_v^\top r_v`)."""
    J, r = fit.jacobian, fit.all_residuals
    H = J.T @ J
    out = []
    for v in range(int(view.max()) + 1):
        rows = np.zeros(len(J), dtype=bool)
        rows[: 2 * len(view)] = np.repeat(view == v, 2)
        Jv = J[rows]
        out.append(np.linalg.lstsq(H - Jv.T @ Jv, Jv.T @ r[rows], rcond=None)[0])
    return np.asarray(out, dtype=float)


def _leverages(fit: ChainFit, view: NDArray[np.int64]) -> FloatArray:
    """Each view's leverage on X and Y: ``tr(I_v I^-1)``, ``I_v`` its information on the 12
    parameters (with its own pose correction, if any, eliminated: the Schur complement) and ``I``
    their sum, so the leverages sum to 12."""
    J = fit.jacobian
    n, n_rows = int(view.max()) + 1, 2 * len(view)
    infos = []
    for v in range(n):
        rows = np.zeros(len(J), dtype=bool)
        rows[:n_rows] = np.repeat(view == v, 2)
        A = J[rows, :12]
        Iv = A.T @ A
        if J.shape[1] > 12:  # eliminate the view's correction (its prior rows join it)
            cols = slice(12 + 6 * v, 18 + 6 * v)
            rows[n_rows + 6 * v : n_rows + 6 * v + 6] = True
            A, B = J[rows, :12], J[rows, cols]
            Iv = A.T @ A - A.T @ B @ np.linalg.solve(B.T @ B, B.T @ A)
        infos.append(Iv)
    inv = np.linalg.pinv(sum(infos))
    return np.array([float(np.trace(Iv @ inv)) for Iv in infos])


def _pnp_variance(pnp: Sequence[PnPResult], counts: Sequence[int]) -> float:
    """The corner noise's variance per coordinate (px^2), pooled over the views' PnP fits."""
    ss = sum(p.rms_px**2 * k for p, k in zip(pnp, counts))  # rms^2 = mean |e|^2 per corner
    return max(float(ss / max(sum(2 * k - 6 for k in counts), 1)), NOISE_FLOOR_PX**2)


def _final_fit(
    du: ChainData, T: Sequence[FloatArray], X: FloatArray, Y: FloatArray, sigma2: float,
    model_pose_errors: bool,
) -> tuple[ChainFit, PoseErrors, FloatArray]:  # fmt: skip
    """The plain least-squares fit, then, when the robot's pose errors show
    (:func:`calib.pose_errors.estimate_pose_errors`), the fit that models them (twice, the
    errors re-estimated at the new X and Y); returns the fit, the errors and the covariance."""
    fit = fit_chain(du, X, Y, loss="linear")
    errors = estimate_pose_errors(du, T, fit.X, fit.Y, sigma2)
    if not (model_pose_errors and errors.active):
        return fit, errors, _covariance(fit)
    plain = fit
    for _ in range(POSE_ERROR_ROUNDS):
        floor_w, floor_v = 1e-3 * errors.pnp_rad, 1e-3 * errors.pnp_m
        fit = fit_chain_with_pose_errors(
            du, plain.X, plain.Y, np.sqrt(sigma2), max(errors.tau_rad, floor_w),
            max(errors.tau_m, floor_v),
        )  # fmt: skip
        again = estimate_pose_errors(du, T, fit.X, fit.Y, sigma2)
        if not again.active:
            break
        errors = again
    return fit, errors, _covariance(fit, sigma2)


def _jackknife(steps: FloatArray) -> FloatArray:
    """The jackknife covariance ``(n - 1)/n sum (d_v - mean)(d_v - mean)^T`` of the
    leave-one-view-out changes ``d_v`` (``(n, 12)``)."""
    n = len(steps)
    dev = steps - steps.mean(axis=0)
    return np.asarray((n - 1) / n * dev.T @ dev, dtype=float)


def _view_pose(
    obj: FloatArray, ideal: FloatArray, f: FloatArray, c: FloatArray
) -> tuple[FloatArray, FloatArray, PnPResult, int]:
    """PnP, then again without the corners whose residual is an outlier; returns the kept corners,
    their pixels, the pose and the number dropped."""
    res = planar_pnp(obj, ideal, f, c)
    T = res.target_in_camera
    e = np.linalg.norm(ideal - pinhole(f, c, obj @ T[:3, :3].T + T[:3, 3]), axis=1)
    bad = e > max(CORNER_OUTLIER_FACTOR * float(np.median(e)), CORNER_OUTLIER_MIN_PX)
    if not np.any(bad) or np.count_nonzero(~bad) < MIN_CORNERS:
        return obj, ideal, res, 0
    return obj[~bad], ideal[~bad], planar_pnp(obj[~bad], ideal[~bad], f, c), int(bad.sum())


def _check_inputs(
    views: Sequence[Detection], gripper_in_base: Sequence[Any], board: Board
) -> list[FloatArray]:
    if len(views) != len(gripper_in_base):
        raise InputError(
            "gripper_in_base", f"has {len(gripper_in_base)} poses but there are {len(views)} views"
        )
    G = [as_transform(f"gripper_in_base[{i}]", g, tol=1e-5) for i, g in enumerate(gripper_in_base)]
    for i, v in enumerate(views):
        if len(v.ids) < MIN_CORNERS or len(v.pixels) != len(v.ids):
            raise InputError(f"views[{i}]", f"expected >= {MIN_CORNERS} corners with their ids")
        if not np.all(np.isfinite(v.pixels)):
            raise InputError(f"views[{i}].pixels", "not finite")
        if v.ids.min() < 0 or v.ids.max() >= board.n_corners:
            raise InputError(f"views[{i}].ids", f"expected ids in [0, {board.n_corners})")
    if len(views) < 3:
        raise InputError("views", f"expected at least 3 views with the board, got {len(views)}")
    return G


def calibrate_from_corners(
    views: Sequence[Detection],
    gripper_in_base: Sequence[Any],
    board: Board,
    intrinsics: Intrinsics,
    eye_to_hand: bool = False,
    loss: str = "soft_l1",
    drop_outliers: bool = True,
    model_pose_errors: bool = True,
) -> ImageCalibration:
    """Calibrate from detected corners and the gripper poses (module docstring).

    Args:
        views: per view the corner ids and (distorted) pixels, e.g. from
            :func:`calib.detection.detect_board`.
        gripper_in_base: the gripper pose of each view (4x4).
        board: the board's geometry.
        intrinsics: the camera's intrinsics.
        eye_to_hand: the camera is fixed and the board rides on the gripper.
        loss: the refinement's robust loss (:data:`LOSSES`).
        drop_outliers: leave outlier views out of the final fit.
        model_pose_errors: model the robot's pose errors when the views show them
            (:mod:`calib.pose_errors`); ``False``: the plain refinement always.

    Raises:
        InputError: mismatched counts, fewer than 3 views, malformed corners, or poses that leave
            X undetermined (the message says which motion to add).
    """
    t0 = time.perf_counter()
    if loss not in LOSSES:
        raise InputError("loss", f"expected one of {', '.join(LOSSES)}, got '{loss}'")
    G = _check_inputs(views, gripper_in_base, board)
    obj = board.corners_in_target()
    f, c = np.array([intrinsics.fx, intrinsics.fy]), np.array([intrinsics.cx, intrinsics.cy])
    points, ideal, pnp, dropped = _pnp_views(views, obj, intrinsics, f, c)
    t_pnp = time.perf_counter()
    M = [g if eye_to_hand else invert_transform(g) for g in G]
    frame = "base" if eye_to_hand else "gripper"
    diag = diagnose_motions(M, frame)
    d = ChainData.make(M, points, ideal, f, c)
    try:
        X0, Y0, method, table = _start(d, M, [p.target_in_camera for p in pnp])
    except InputError as exc:
        hint = f"; {diag.warning}" if diag.warning else ""
        raise InputError(exc.field, exc.problem + hint) from None
    t_start = time.perf_counter()
    fit = fit_chain(d, X0, Y0, loss=loss)
    evals = fit.evaluations
    rms_v, med, outlier, used = _used_views(fit, d.view, len(views), drop_outliers)
    du = d.subset(used)
    sigma2 = _pnp_variance([pnp[i] for i in used], [len(points[i]) for i in used])
    T_used = [pnp[i].target_in_camera for i in used]
    final, errors, cov = _final_fit(du, T_used, fit.X, fit.Y, sigma2, model_pose_errors)
    evals += final.evaluations
    t_refine = time.perf_counter()
    lev = _leverages(final, du.view)
    corr = final.corrections if len(final.corrections) else np.zeros((len(used), 6))
    x = np.r_[0, 0, 0, final.X[:3, 3], 0, 0, 0, final.Y[:3, 3]]
    r_all = chain_residuals(d, final.X[:3, :3], final.Y[:3, :3], x).reshape(-1, 2)
    steps = _left_out(final, du.view)
    jack = np.sqrt(np.diag(_jackknife(steps)))
    per_view = (points, dropped, pnp, r_all, d.view)
    reports = _view_reports(views, used, steps, corr, lev, outlier, errors.score, per_view)
    warnings = _warnings(diag, reports, outlier, used, rms_v, med, errors, model_pose_errors)
    status = CONVERGED if final.status > 0 and fit.status > 0 else MAX_ITERATIONS
    t1 = time.perf_counter()
    return ImageCalibration(
        final.X, final.Y, eye_to_hand, status, _rms(r_all[np.isin(d.view, used)]),
        _rms(final.residuals), evals, cov,
        np.degrees(np.sqrt(np.diag(cov)[0:3])), 1e3 * np.sqrt(np.diag(cov)[3:6]),
        np.degrees(jack[0:3]), 1e3 * jack[3:6], reports, diag, table, method,
        _pose_error_json(errors, model_pose_errors), warnings,
        {"pnp": t_pnp - t0, "start": t_start - t_pnp, "refine": t_refine - t_start,
         "total": t1 - t0},
        board,
    )  # fmt: skip


def _used_views(
    fit: ChainFit, view: NDArray[np.int64], n_views: int, drop_outliers: bool
) -> tuple[FloatArray, float, BoolArray, list[int]]:
    """Each view's RMS residual (px) in the first fit and their median, the outlier views (over
    :data:`OUTLIER_FACTOR` times the median and :data:`OUTLIER_MIN_PX`), and the views of the
    final fit: all but the outliers with ``drop_outliers`` (all where fewer than 3 would be
    left)."""
    rms_v = np.array([_rms(fit.residuals[view == i]) for i in range(n_views)])
    med = float(np.median(rms_v))
    outlier = (rms_v > OUTLIER_FACTOR * med) & (rms_v > OUTLIER_MIN_PX)
    used = [i for i in range(n_views) if not (drop_outliers and outlier[i])]
    if len(used) < 3:
        used = list(range(n_views))
    return rms_v, med, outlier, used


def _pnp_views(
    views: Sequence[Detection], obj: FloatArray, intrinsics: Intrinsics, f: FloatArray,
    c: FloatArray,
) -> tuple[list[FloatArray], list[FloatArray], list[Any], list[int]]:  # fmt: skip
    """Per view its corners' board points, ideal pixels, PnP pose and corners dropped
    (:func:`_view_pose`)."""
    points, ideal, pnp, dropped = [], [], [], []
    for v in views:
        p, u, res, k = _view_pose(obj[v.ids], intrinsics.undistort(v.pixels), f, c)
        points.append(p)
        ideal.append(u)
        pnp.append(res)
        dropped.append(k)
    return points, ideal, pnp, dropped


def _view_reports(
    views: Sequence[Detection], used: list[int], steps: Any, corr: FloatArray,
    lev: FloatArray, outlier: NDArray[np.bool_], score: FloatArray, per_view: tuple[Any, ...],
) -> list[ViewReport]:  # fmt: skip
    """One :class:`ViewReport` per view (a view left out has no leverage, leave-one-out step,
    correction or score)."""
    points, dropped, pnp, r_all, view_of = per_view
    reports = []
    for i, v in enumerate(views):
        k = used.index(i) if i in used else -1
        dw, dt = (steps[k][0:3], steps[k][3:6]) if k >= 0 else (np.zeros(3), np.zeros(3))
        cw, cv = (corr[k][:3], corr[k][3:]) if k >= 0 else (np.zeros(3), np.zeros(3))
        reports.append(
            ViewReport(
                v.image or f"view {i}",
                len(points[i]),
                dropped[i],
                pnp[i].rms_px,
                _rms(r_all[view_of == i]),
                float(lev[k]) if k >= 0 else 0.0,
                float(np.degrees(np.linalg.norm(dw))),
                float(1e3 * np.linalg.norm(dt)),
                bool(outlier[i]),
                k >= 0,
                float(np.degrees(np.linalg.norm(cw))),
                float(1e3 * np.linalg.norm(cv)),
                float(score[k]) if k >= 0 else float("nan"),
                pnp[i].target_in_camera,
            )
        )
    return reports


def _warnings(
    diag: Any, reports: list[ViewReport], outlier: NDArray[np.bool_], used: list[int],
    rms_v: FloatArray, med: float, errors: Any, model_pose_errors: bool,
) -> list[str]:  # fmt: skip
    """The calibration's warnings: weak poses, mis-detected corners, outlier views, robot pose
    errors not modelled (``med``: the views' median RMS)."""
    warnings = [diag.warning] if diag.warning else []
    warnings += [
        f"{r.name}: {r.corners_dropped} mis-detected corner(s) left out (PnP residual beyond "
        f"{CORNER_OUTLIER_FACTOR:g} times the view's median and {CORNER_OUTLIER_MIN_PX} px)"
        for r in reports
        if r.corners_dropped
    ]
    for i in map(int, np.flatnonzero(outlier)):
        what = "left out" if i not in used else "kept (too few views to drop it)"
        warnings.append(
            f"{reports[i].name}: reprojection RMS {rms_v[i]:.2f} px is an outlier (median "
            f"{med:.2f} px); {what}"
        )
    if errors.active and not model_pose_errors:
        warnings.append(
            f"the views show robot pose errors of about {np.degrees(errors.tau_rad):.3f} deg and "
            f"{errors.tau_m * 1e3:.2f} mm per axis, not modelled (model_pose_errors=False)"
        )
    return warnings
