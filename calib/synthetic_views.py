"""Synthetic board views with a known X: the geometry, rendered images, and a dataset on disk.

:func:`synthetic_views` places a camera looking at the board's centre from a seeded random
direction within :attr:`ViewSetup.tilt_deg` of the board's normal, at a distance in
:attr:`ViewSetup.distance_m`, rolled about its axis, with every corner at least
:attr:`ViewSetup.margin_px` inside the image; the gripper poses follow from the chain
``target_in_camera = X^-1 M_i Y`` (:mod:`calib.joint_refinement`) with the true ``X`` and board
pose.
:func:`render_view` draws the board as the camera sees it (OpenCV's ``remap`` of a supersampled
texture, through the lens distortion, then blur and grey-level noise), and :func:`write_views`
writes a dataset in ViSP's layout (``image-K.png``, ``pose_rPe_K.yaml``, ``camera.xml``) with
``truth.json``: what ``armhand calib render`` writes and ``armhand calib images`` reads.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armhand.core.arrays import FloatArray
from armhand.core.frames import invert_transform, make_transform, so3_exp, so3_log
from calib.board import Board
from calib.camera import Intrinsics

__all__ = [
    "ViewSetup",
    "SyntheticViews",
    "synthetic_views",
    "render_view",
    "write_views",
    "DEFAULT_INTRINSICS",
    "DEFAULT_BOARD",
    "TRUE_X",
]


#: A 640 x 480 camera like the ViSP data's.
DEFAULT_INTRINSICS = Intrinsics.make(607.6, 607.6, 323.5, 243.3, None, 640, 480, "synthetic")
#: The ViSP data's chessboard: 9 x 6 inner corners, 23.6 mm squares.
DEFAULT_BOARD = Board.make("9x6", 0.0236)
#: The true camera_in_gripper of the synthetic views (a camera 8 cm ahead of the flange, tilted).
TRUE_X = make_transform(so3_exp([0.05, -0.1, 1.5]), [0.04, -0.03, 0.08])


@dataclass(frozen=True)
class ViewSetup:
    """Where the synthetic camera goes."""

    distance_m: tuple[float, float] = (0.28, 0.42)
    tilt_deg: float = 45.0
    roll_deg: float = 60.0
    margin_px: float = 15.0


@dataclass(frozen=True)
class SyntheticViews:
    """Views of a board with a known hand-eye transform.

    Attributes:
        X, board_pose: the truth (``camera_in_gripper`` and ``target_in_base`` for eye-in-hand,
            ``camera_in_base`` and ``target_in_gripper`` for eye-to-hand).
        gripper_in_base: the gripper poses.
        target_in_camera: the board in each view.
        pixels: each view's exact (distorted) corner pixels, ``(n_corners, 2)``.
    """

    X: FloatArray
    board_pose: FloatArray
    gripper_in_base: list[FloatArray]
    target_in_camera: list[FloatArray]
    pixels: list[FloatArray]
    board: Board = DEFAULT_BOARD
    intrinsics: Intrinsics = DEFAULT_INTRINSICS
    eye_to_hand: bool = False
    extra: dict[str, Any] = field(default_factory=dict)


def _camera_pose(board: Board, setup: ViewSetup, rng: np.random.Generator) -> FloatArray:
    c, r = board.corner_grid
    centre = np.array([(c - 1) * board.square / 2, (r - 1) * board.square / 2, 0.0])
    tilt = np.radians(setup.tilt_deg) * np.sqrt(rng.uniform())
    az = rng.uniform(0, 2 * np.pi)
    direction = np.array([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), -np.cos(tilt)])
    pos = centre + rng.uniform(*setup.distance_m) * direction
    z = (centre - pos) / np.linalg.norm(centre - pos)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    R = R @ so3_exp([0.0, 0.0, np.radians(setup.roll_deg) * rng.uniform(-1, 1)])
    return invert_transform(make_transform(R, pos))  # target_in_camera


def synthetic_views(
    n_views: int = 10,
    seed: int = 0,
    board: Board = DEFAULT_BOARD,
    intrinsics: Intrinsics = DEFAULT_INTRINSICS,
    eye_to_hand: bool = False,
    setup: ViewSetup | None = None,
    X: FloatArray | None = None,
) -> SyntheticViews:
    """``n_views`` seeded views of ``board`` (module docstring)."""
    setup = setup or ViewSetup()
    rng = np.random.default_rng(seed)
    X = TRUE_X if X is None else X
    if eye_to_hand:  # a camera 1.2 m from the base looking at the workspace, board on the flange
        X = make_transform(so3_exp([2.2, 0.0, 0.3]), [0.9, 0.5, 0.9])
        Y = make_transform(so3_exp([0.0, np.pi, 0.1]), [-0.1, -0.06, 0.05])
    else:  # the board on the table, printed face up (its z into the table), cameras above it
        Y = make_transform(so3_exp([np.pi, 0.0, 0.0]) @ so3_exp([0.0, 0.0, 0.4]), [0.5, -0.1, 0.0])
    obj = board.corners_in_target()
    G: list[FloatArray] = []
    T: list[FloatArray] = []
    P: list[FloatArray] = []
    w, h = intrinsics.width or 640, intrinsics.height or 480
    while len(T) < n_views:
        Ti = _camera_pose(board, setup, rng)
        pc = obj @ Ti[:3, :3].T + Ti[:3, 3]
        px = intrinsics.project(pc)
        m = setup.margin_px
        if np.any(px < m) or np.any(px[:, 0] > w - m) or np.any(px[:, 1] > h - m):
            continue
        Mi = X @ Ti @ invert_transform(Y)  # X T = M Y  =>  M = X T Y^-1
        G.append(Mi if eye_to_hand else invert_transform(Mi))
        T.append(Ti)
        P.append(px)
    return SyntheticViews(X, Y, G, T, P, board, intrinsics, eye_to_hand)


def _texture(board: Board, ppm: float) -> tuple[NDArray[np.uint8], float]:
    """A chessboard's printed face (ChArUco's: :func:`_charuco_texture`), ``ppm`` pixels per metre,
    and the metres of its pixel 0."""
    s = board.square
    origin = -2.0 * s  # one square of squares beyond the corners, then one of white margin
    c, r = board.corner_grid
    wpx = int(np.ceil((c + 3) * s * ppm))
    hpx = int(np.ceil((r + 3) * s * ppm))
    u = origin + (np.arange(wpx) + 0.5) / ppm
    v = origin + (np.arange(hpx) + 0.5) / ppm
    i = np.floor(u / s).astype(int) + 1
    j = np.floor(v / s).astype(int) + 1
    inside_u = (i >= 0) & (i <= c)
    inside_v = (j >= 0) & (j <= r)
    dark = ((i[None, :] + j[:, None]) % 2 == 0) & inside_u[None, :] & inside_v[:, None]
    tex = np.where(dark, 20, 235).astype(np.uint8)
    return tex, origin


def _charuco_texture(board: Board, ppm: float) -> tuple[NDArray[np.uint8], float]:
    from calib.detection import require_cv2

    cv2 = require_cv2()
    dic = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, board.dictionary))
    cb = cv2.aruco.CharucoBoard((board.cols, board.rows), board.square, board.marker, dic)
    s = board.square
    size = (int(round(board.cols * s * ppm)), int(round(board.rows * s * ppm)))
    img = cb.generateImage(size, marginSize=0, borderBits=1)
    pad = int(round(s * ppm))
    tex = np.pad(np.asarray(img, dtype=np.uint8), pad, constant_values=255)
    return tex, -2.0 * s  # the first inner corner is one square in from the board's edge


def render_view(
    views: SyntheticViews, k: int, noise_grey: float = 2.0, blur_px: float = 0.6, seed: int = 0
) -> NDArray[np.uint8]:
    """The grey image of view ``k`` (module docstring); needs OpenCV."""
    from calib.detection import require_cv2

    cv2 = require_cv2()
    cam, board, T = views.intrinsics, views.board, views.target_in_camera[k]
    ss = 2  # supersampling
    w, h = cam.width or 640, cam.height or 480
    gu, gv = np.meshgrid((np.arange(w * ss) + 0.5) / ss - 0.5, (np.arange(h * ss) + 0.5) / ss - 0.5)
    ideal = cam.undistort(np.column_stack([gu.ravel(), gv.ravel()]))
    m = np.column_stack([(ideal[:, 0] - cam.cx) / cam.fx, (ideal[:, 1] - cam.cy) / cam.fy,
                         np.ones(len(ideal))])  # fmt: skip
    # the ray's hit on the board plane z = 0 (target frame)
    R, t = T[:3, :3], T[:3, 3]
    o = -R.T @ t
    dirs = m @ R  # R^T m per row
    lam = -o[2] / dirs[:, 2]
    hit = o + lam[:, None] * dirs
    ppm = 2.0 * ss * cam.fx / max(float(t[2]), 0.1)
    tex, origin = (_charuco_texture if board.kind == "charuco" else _texture)(board, ppm)
    mx = ((hit[:, 0] - origin) * ppm - 0.5).reshape(h * ss, w * ss).astype(np.float32)
    my = ((hit[:, 1] - origin) * ppm - 0.5).reshape(h * ss, w * ss).astype(np.float32)
    big = cv2.remap(tex, mx, my, cv2.INTER_LINEAR,
                    borderMode=cv2.BORDER_CONSTANT, borderValue=150)  # fmt: skip
    img = cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA).astype(np.float64)
    if blur_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_px)
    rng = np.random.default_rng(seed * 1000 + k)
    img = img + rng.normal(0.0, noise_grey, img.shape)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def _visp_pose_yaml(G: FloatArray) -> str:
    v = np.concatenate([G[:3, 3], so3_log(G[:3, :3])])
    return "rows: 6\ncols: 1\ndata: \n" + "".join(f"  - [{x:.9g}]\n" for x in v)


def _visp_camera_xml(cam: Intrinsics) -> str:
    return f"""<?xml version="1.0"?>
<root>
  <camera>
    <name>Camera</name>
    <image_width>{cam.width}</image_width>
    <image_height>{cam.height}</image_height>
    <model>
      <type>perspectiveProjWithDistortion</type>
      <px>{cam.fx!r}</px>
      <py>{cam.fy!r}</py>
      <u0>{cam.cx!r}</u0>
      <v0>{cam.cy!r}</v0>
      <kud>{cam.distortion[0]!r}</kud>
      <kdu>0</kdu>
    </model>
  </camera>
</root>
"""


def write_views(
    views: SyntheticViews, out: str | Path, noise_grey: float = 2.0, seed: int = 0
) -> Path:
    """Write ``image-K.png``, ``pose_rPe_K.yaml`` (K = 1..n), ``camera.xml`` (ViSP's formats;
    ``camera.json`` when the distortion has more than ViSP's one radial term) and ``truth.json``
    into ``out``; returns ``out``. Needs OpenCV for the images."""
    from calib.detection import require_cv2

    cv2 = require_cv2()
    d = Path(out)
    d.mkdir(parents=True, exist_ok=True)
    for k in range(len(views.target_in_camera)):
        cv2.imwrite(str(d / f"image-{k + 1}.png"), render_view(views, k, noise_grey, seed=seed))
        (d / f"pose_rPe_{k + 1}.yaml").write_text(_visp_pose_yaml(views.gripper_in_base[k]))
    cam = views.intrinsics
    if any(cam.distortion[1:]):
        (d / "camera.json").write_text(json.dumps(cam.to_json(), indent=1) + "\n")
    else:
        (d / "camera.xml").write_text(_visp_camera_xml(cam))
    x_name = "camera_in_base" if views.eye_to_hand else "camera_in_gripper"
    b_name = "target_in_gripper" if views.eye_to_hand else "target_in_base"
    truth = {
        x_name: views.X.tolist(),
        b_name: views.board_pose.tolist(),
        "setup": "eye_to_hand" if views.eye_to_hand else "eye_in_hand",
        "board": views.board.to_json(),
    }
    (d / "truth.json").write_text(json.dumps(truth, indent=1) + "\n")
    return d
