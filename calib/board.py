"""Calibration boards: a chessboard of inner corners, or a ChArUco board, and their corners.

The target frame has its origin at the first inner corner, x along a row of corners (``cols``), y
down the columns (``rows``) and z into the board (away from a camera that sees its printed face),
so ``corners_in_target[i] = (square * (i % cols), square * (i // cols), 0)``: OpenCV's order for
``findChessboardCorners`` and ChArUco's corner ids.

* **Chessboard** ``cols x rows`` *inner* corners (the ViSP data: 9 x 6, 23.6 mm). A chessboard
  looks the same turned by a half turn when ``cols`` and ``rows`` have the same parity; then the
  order of the detected corners, hence the board's pose, is ambiguous between views, so such boards
  are refused (OpenCV's documentation asks for the same asymmetry).
* **ChArUco** ``cols x rows`` *squares* (``cols - 1`` by ``rows - 1`` inner corners), the marker
  side and an ArUco dictionary name (OpenCV's, e.g. ``DICT_4X4_50``): views may show part of it;
  each corner carries its id.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_choice, as_positive

__all__ = ["Board", "BOARD_KINDS", "parse_board_size"]


BOARD_KINDS = ("chessboard", "charuco")


def parse_board_size(text: str, field: str = "--board") -> tuple[int, int]:
    """``"9x6"`` -> ``(9, 6)`` (columns by rows, each >= 2)."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX*]\s*(\d+)\s*", str(text))
    if m is None:
        raise InputError(field, f"expected COLSxROWS, e.g. 9x6, got '{text}'")
    cols, rows = int(m.group(1)), int(m.group(2))
    if cols < 2 or rows < 2:
        raise InputError(field, f"expected at least 2 x 2, got {cols}x{rows}")
    return cols, rows


@dataclass(frozen=True)
class Board:
    """A planar calibration target (see the module docstring).

    Attributes:
        cols, rows: inner corners per row and per column (chessboard), or squares (ChArUco).
        square: side of a square, metres.
        kind: ``"chessboard"`` or ``"charuco"``.
        marker: ChArUco marker side, metres (0 for a chessboard).
        dictionary: ChArUco's ArUco dictionary, an OpenCV name such as ``"DICT_4X4_50"``.
    """

    cols: int
    rows: int
    square: float
    kind: str = "chessboard"
    marker: float = 0.0
    dictionary: str = "DICT_4X4_50"

    @classmethod
    def make(
        cls,
        size: str | tuple[int, int],
        square: Any,
        kind: str = "chessboard",
        marker: Any = None,
        dictionary: str = "DICT_4X4_50",
    ) -> Board:
        """Validated board: ``size`` ``"9x6"`` or ``(9, 6)``, ``square`` in metres.

        Raises:
            InputError: a malformed size, a non-positive square, a symmetric chessboard (equal
                parities), or a ChArUco marker not smaller than its square.
        """
        kind = as_choice("board kind", kind, list(BOARD_KINDS))
        cols, rows = (
            parse_board_size(size) if isinstance(size, str) else (int(size[0]), int(size[1]))
        )
        if cols < 2 or rows < 2:
            raise InputError("--board", f"expected at least 2 x 2, got {cols}x{rows}")
        sq = as_positive("--square", square)
        if kind == "chessboard":
            if cols % 2 == rows % 2:
                raise InputError(
                    "--board",
                    f"a {cols}x{rows} chessboard looks the same turned by 180 degrees, so its "
                    "corner order (and pose) is ambiguous; use inner-corner counts of different "
                    "parity, e.g. 9x6",
                )
            return cls(cols, rows, sq, kind)
        mk = as_positive("--marker", sq * 0.75 if marker is None else marker)
        if mk >= sq:
            raise InputError("--marker", f"expected less than the square ({sq} m), got {mk} m")
        if cols < 3 or rows < 3:
            raise InputError(
                "--board", f"a ChArUco board needs at least 3x3 squares, got {cols}x{rows}"
            )
        return cls(cols, rows, sq, kind, mk, dictionary)

    @property
    def corner_grid(self) -> tuple[int, int]:
        """Inner corners ``(per row, per column)``."""
        if self.kind == "chessboard":
            return self.cols, self.rows
        return self.cols - 1, self.rows - 1

    @property
    def n_corners(self) -> int:
        """Number of inner corners."""
        c, r = self.corner_grid
        return c * r

    def corners_in_target(self) -> FloatArray:
        """``(n_corners, 3)`` corner coordinates in the target frame (metres), in id order."""
        c, r = self.corner_grid
        i = np.arange(c * r)
        return np.column_stack([self.square * (i % c), self.square * (i // c), np.zeros(c * r)])

    def label(self) -> str:
        """``"chessboard 9x6, 23.6 mm"``-style description."""
        text = f"{self.kind} {self.cols}x{self.rows}, {self.square * 1e3:g} mm"
        if self.kind == "charuco":
            text += f" (markers {self.marker * 1e3:g} mm, {self.dictionary})"
        return text

    def to_json(self) -> dict[str, Any]:
        """``{"kind", "cols", "rows", "square_m", "marker_m", "dictionary"}``."""
        out: dict[str, Any] = {
            "kind": self.kind,
            "cols": self.cols,
            "rows": self.rows,
            "square_m": self.square,
        }
        if self.kind == "charuco":
            out.update(marker_m=self.marker, dictionary=self.dictionary)
        return out
