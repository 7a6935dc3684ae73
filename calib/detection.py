"""Board corners in images (OpenCV): detection, sub-pixel refinement and a canonical corner order.

* **Chessboard**: ``cv2.findChessboardCorners`` (adaptive threshold, normalised image) then
  ``cv2.cornerSubPix`` (an 11 x 11 window, or smaller when the squares are small in the image,
  stopped at 1e-3 px or 40 iterations). OpenCV may return the grid from either end; the order is
  made canonical by the colour of the first square (between corners 0, 1, ``cols`` and ``cols +
  1``): dark, else the order is reversed (the half turn; :class:`calib.board.Board` refuses the
  boards where that turn keeps the colours).
* **ChArUco**: ``cv2.aruco.CharucoDetector`` (markers, then the chessboard corners between them,
  sub-pixel refined by OpenCV); any subset of corners with their ids.

OpenCV (``pip install 'armhand[images]'``, headless, < 5) is needed here only; the rest of
:mod:`calib` runs without it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armhand.core.arrays import FloatArray, IntArray
from armhand.core.errors import InputError
from calib.board import Board

__all__ = ["Detection", "detect_board", "load_image", "require_cv2", "MIN_CORNERS"]


#: Fewest corners a view needs for its pose (a homography needs 4; 6 guard against a line).
MIN_CORNERS = 6


def require_cv2() -> Any:
    """Import OpenCV or raise an :class:`InputError` saying how to install it."""
    try:
        import cv2
    except ImportError:  # pragma: no cover - exercised without the extra
        raise InputError(
            "images",
            "board detection needs OpenCV: pip install 'armhand[images]' "
            "(opencv-python-headless < 5)",
        ) from None
    return cv2


@dataclass(frozen=True)
class Detection:
    """The board corners found in one image.

    Attributes:
        ids: ``(k,)`` corner ids (rows of :meth:`Board.corners_in_target`).
        pixels: ``(k, 2)`` sub-pixel corner positions (distorted image pixels).
        image: the image's name ("" for arrays).
        time_s: detection time.
    """

    ids: IntArray
    pixels: FloatArray
    image: str = ""
    time_s: float = 0.0


def load_image(path: str | Path) -> NDArray[np.uint8]:
    """A grey-scale image (``uint8``) from a file OpenCV reads (PNG, JPEG, ...)."""
    cv2 = require_cv2()
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(2, "No such file", str(p))
    img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise InputError(f"image ({p.name})", "OpenCV cannot read it as an image")
    return np.asarray(img, dtype=np.uint8)


def _grey(image: Any) -> NDArray[np.uint8]:
    cv2 = require_cv2()
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if img.ndim != 2:
        raise InputError("image", f"expected a grey or colour image, got shape {img.shape}")
    if img.dtype != np.uint8:
        img = np.clip(img, 0, 255).astype(np.uint8)
    return img


def _first_square_dark(img: NDArray[np.uint8], px: FloatArray, cols: int) -> bool:
    """Whether the square between corners 0, 1, cols, cols+1 is darker than its row neighbour."""

    def mean_at(quad: FloatArray) -> float:
        c = quad.mean(axis=0)
        r = max(1.0, 0.15 * float(np.linalg.norm(quad[0] - quad[3])))
        x0, x1 = int(max(c[0] - r, 0)), int(min(c[0] + r + 1, img.shape[1]))
        y0, y1 = int(max(c[1] - r, 0)), int(min(c[1] + r + 1, img.shape[0]))
        return float(img[y0:y1, x0:x1].mean())

    first = px[[0, 1, cols + 1, cols]]
    second = px[[1, 2, cols + 2, cols + 1]]
    return mean_at(first) < mean_at(second)


def _chessboard(img: NDArray[np.uint8], board: Board) -> FloatArray | None:
    cv2 = require_cv2()
    cols, rows = board.corner_grid
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(img, (cols, rows), flags=flags)
    if not found or corners is None:
        return None
    px = corners.reshape(-1, 2).astype(np.float64)
    spacing = float(np.median(np.linalg.norm(np.diff(px.reshape(rows, cols, 2), axis=1), axis=2)))
    half = int(np.clip(spacing * 0.4, 2, 5))
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 1e-3)
    ref = cv2.cornerSubPix(
        img, px.astype(np.float32).reshape(-1, 1, 2), (half, half), (-1, -1), crit
    )
    px = ref.reshape(-1, 2).astype(np.float64)
    if not _first_square_dark(img, px, cols):
        px = px[::-1].copy()
    return px


def _charuco(img: NDArray[np.uint8], board: Board) -> tuple[IntArray, FloatArray] | None:
    cv2 = require_cv2()
    name = board.dictionary
    if not hasattr(cv2.aruco, name):
        raise InputError("--dictionary", f"OpenCV has no ArUco dictionary '{name}'")
    dic = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
    cb = cv2.aruco.CharucoBoard((board.cols, board.rows), board.square, board.marker, dic)
    det = cv2.aruco.CharucoDetector(cb)
    corners, ids, _, _ = det.detectBoard(img)
    if ids is None or corners is None:
        return None
    return ids.reshape(-1).astype(np.int64), corners.reshape(-1, 2).astype(np.float64)


def detect_board(image: Any, board: Board, name: str = "") -> Detection | None:
    """The board's corners in ``image`` (a path or an array), or ``None`` when not found (fewer
    than :data:`MIN_CORNERS`)."""
    t0 = time.perf_counter()
    if isinstance(image, (str, Path)):
        name = name or Path(image).name
        img = load_image(image)
    else:
        img = _grey(image)
    if board.kind == "chessboard":
        px = _chessboard(img, board)
        if px is None:
            return None
        ids = np.arange(board.n_corners, dtype=np.int64)
    else:
        got = _charuco(img, board)
        if got is None:
            return None
        ids, px = got
    if len(ids) < MIN_CORNERS:
        return None
    return Detection(ids, px, name, time.perf_counter() - t0)
