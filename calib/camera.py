r"""Camera intrinsics: the pinhole model with OpenCV's radial-tangential distortion; readers.

A point :math:`p = (x, y, z)` in the camera frame (z forward, x right, y down) projects to the
normalised point :math:`m = (x/z, y/z)`, is distorted (Brown-Conrady, OpenCV's first five
coefficients :math:`k_1, k_2, p_1, p_2, k_3`, :math:`r^2 = m_x^2 + m_y^2`)

.. math::
    m_d = m (1 + k_1 r^2 + k_2 r^4 + k_3 r^6)
          + (2 p_1 m_x m_y + p_2 (r^2 + 2 m_x^2),\; p_1 (r^2 + 2 m_y^2) + 2 p_2 m_x m_y)

and lands at the pixel :math:`u = f_x m_{d,x} + c_x`, :math:`v = f_y m_{d,y} + c_y`. ViSP's
``perspectiveProjWithDistortion`` model is the radial term alone with :math:`k_1 =` ``kud``.

The hand-eye refinement works on *ideal* pixels :math:`f m + c` (:meth:`Intrinsics.undistort`
applied once to every detected corner), so its residuals are pinhole projections with an analytic
Jacobian; near the image centre an ideal pixel is a distorted one to first order.

Readers (:func:`load_intrinsics`, by suffix): ViSP's camera XML (``franka_camera.xml`` of the shared
data), OpenCV's ``FileStorage`` YAML/XML (``camera_matrix``, ``distortion_coefficients``; needs
OpenCV) and our JSON ``{"fx", "fy", "cx", "cy", "distortion": [k1, k2, p1, p2, k3]?, "width"?,
"height"?}``.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armhand.core.arrays import FloatArray
from armhand.core.errors import InputError
from armhand.core.validation import as_array, as_positive

__all__ = ["Intrinsics", "load_intrinsics", "UNDISTORT_ITERATIONS"]


#: Fixed-point iterations of :meth:`Intrinsics.undistort` (OpenCV's ``undistortPoints`` default
#: is 5; 20 reach 1e-6 px for the distortions of ordinary lenses).
UNDISTORT_ITERATIONS = 20


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics with OpenCV's distortion (see the module docstring).

    Attributes:
        fx, fy: focal lengths (px).
        cx, cy: principal point (px).
        distortion: ``(k1, k2, p1, p2, k3)``; zeros for none.
        width, height: image size (px), 0 when unknown.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    width: int = 0
    height: int = 0
    source: str = field(default="", compare=False)

    @classmethod
    def make(
        cls,
        fx: Any,
        fy: Any,
        cx: Any,
        cy: Any,
        distortion: Any = None,
        width: Any = 0,
        height: Any = 0,
        source: str = "",
    ) -> Intrinsics:
        """Validated intrinsics: positive focal lengths, finite principal point, at most five
        distortion coefficients (fewer are padded with zeros)."""
        d = np.zeros(5)
        if distortion is not None:
            dv = as_array("intrinsics.distortion", distortion).reshape(-1)
            if dv.size > 5:
                if np.any(dv[5:] != 0.0):
                    raise InputError(
                        "intrinsics.distortion",
                        f"expected at most 5 coefficients (k1, k2, p1, p2, k3), got {dv.size} "
                        "with the rational or thin-prism terms non-zero",
                    )
                dv = dv[:5]
            d[: dv.size] = dv
        c = as_array("intrinsics.principal_point", [cx, cy]).reshape(2)
        return cls(
            as_positive("intrinsics.fx", fx),
            as_positive("intrinsics.fy", fy),
            float(c[0]),
            float(c[1]),
            (float(d[0]), float(d[1]), float(d[2]), float(d[3]), float(d[4])),
            int(width),
            int(height),
            source,
        )

    @property
    def matrix(self) -> FloatArray:
        """The 3x3 camera matrix ``K``."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def distorted(self) -> bool:
        """Whether any distortion coefficient is non-zero."""
        return any(v != 0.0 for v in self.distortion)

    def _distort(self, m: FloatArray) -> FloatArray:
        k1, k2, p1, p2, k3 = self.distortion
        x, y = m[:, 0], m[:, 1]
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        return np.column_stack([x * radial + dx, y * radial + dy])

    def project(self, points: Any) -> FloatArray:
        """Pixels ``(N, 2)`` of camera-frame points ``(N, 3)`` (with distortion)."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        m = self._distort(p[:, :2] / p[:, 2:3])
        return np.column_stack([self.fx * m[:, 0] + self.cx, self.fy * m[:, 1] + self.cy])

    def undistort(self, pixels: Any) -> FloatArray:
        """Ideal (undistorted) pixels ``f m + c`` of distorted pixels ``(N, 2)``.

        Inverts the distortion by the fixed-point iteration ``m <- (m_d - tangential(m)) /
        radial(m)`` (:data:`UNDISTORT_ITERATIONS` times), as OpenCV's ``undistortPoints``.
        """
        px = np.asarray(pixels, dtype=float).reshape(-1, 2)
        if not self.distorted:
            return px.copy()
        k1, k2, p1, p2, k3 = self.distortion
        md = np.column_stack([(px[:, 0] - self.cx) / self.fx, (px[:, 1] - self.cy) / self.fy])
        m = md.copy()
        for _ in range(UNDISTORT_ITERATIONS):
            x, y = m[:, 0], m[:, 1]
            r2 = x * x + y * y
            radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
            dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
            dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
            m = np.column_stack([(md[:, 0] - dx) / radial, (md[:, 1] - dy) / radial])
        return np.column_stack([self.fx * m[:, 0] + self.cx, self.fy * m[:, 1] + self.cy])

    def to_json(self) -> dict[str, Any]:
        """``{"fx", "fy", "cx", "cy", "distortion", "width", "height"}`` (our JSON format)."""
        return {
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
            "distortion": list(self.distortion),
            "width": self.width,
            "height": self.height,
        }


def _visp_xml(root: ET.Element, label: str) -> Intrinsics:
    cam = root.find("camera")
    if cam is None:
        raise InputError(label, "no <camera> element (expected ViSP's camera XML)")
    models = cam.findall("model")
    if not models:
        raise InputError(label, "no <camera><model> element")
    # prefer the model with distortion when both are stored (ViSP writes one or both)
    pick = next(
        (
            m
            for m in models
            if (m.findtext("type") or "").strip() == "perspectiveProjWithDistortion"
        ),
        models[0],
    )

    def num(tag: str, default: float | None = None) -> float:
        text = pick.findtext(tag)
        if text is None:
            if default is None:
                raise InputError(f"{label} <{tag}>", "missing")
            return default
        try:
            return float(text)
        except ValueError:
            raise InputError(f"{label} <{tag}>", f"not a number: '{text.strip()}'") from None

    kud = num("kud", 0.0)
    return Intrinsics.make(
        num("px"),
        num("py"),
        num("u0"),
        num("v0"),
        [kud],
        int(float(cam.findtext("image_width") or 0)),
        int(float(cam.findtext("image_height") or 0)),
        source=label,
    )


def _opencv_storage(path: Path, label: str) -> Intrinsics:
    try:
        import cv2
    except ImportError:  # pragma: no cover - exercised without the extra
        raise InputError(
            label, "reading OpenCV FileStorage files needs OpenCV: pip install 'armhand[images]'"
        ) from None
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    try:
        if not fs.isOpened():
            raise InputError(label, "cannot open as an OpenCV FileStorage file")
        K = fs.getNode("camera_matrix").mat()
        if K is None:
            raise InputError(f"{label} camera_matrix", "missing (expected a 3x3 matrix)")
        K = as_array(f"{label} camera_matrix", K, (3, 3))
        D = fs.getNode("distortion_coefficients").mat()
        w = fs.getNode("image_width").real() or 0
        h = fs.getNode("image_height").real() or 0
    finally:
        fs.release()
    return Intrinsics.make(
        K[0, 0], K[1, 1], K[0, 2], K[1, 2], None if D is None else D.reshape(-1), w, h, label
    )


def _json(path: Path, label: str) -> Intrinsics:
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(label, f"not valid JSON ({exc})") from None
    if not isinstance(d, dict):
        raise InputError(label, 'expected an object {"fx", "fy", "cx", "cy", ...}')
    for key in ("fx", "fy", "cx", "cy"):
        if key not in d:
            raise InputError(f"{label}.{key}", "missing")
    return Intrinsics.make(
        d["fx"], d["fy"], d["cx"], d["cy"], d.get("distortion"),
        d.get("width", 0), d.get("height", 0), label,
    )  # fmt: skip


def load_intrinsics(path: str | Path) -> Intrinsics:
    """Read intrinsics: ViSP camera XML, OpenCV FileStorage (``.yaml``, ``.yml``, or ``.xml`` with
    ``camera_matrix``) or our JSON (see the module docstring).

    Raises:
        FileNotFoundError: no such file.
        InputError: naming the file and the missing or malformed field.
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(2, "No such file", str(p))
    label = f"intrinsics ({p.name})"
    suffix = p.suffix.lower()
    if suffix == ".json":
        return _json(p, label)
    if suffix in (".yaml", ".yml"):
        return _opencv_storage(p, label)
    if suffix == ".xml":
        try:
            root = ET.fromstring(p.read_text(encoding="utf-8"))
        except (OSError, ET.ParseError) as exc:
            raise InputError(label, f"not valid XML ({exc})") from None
        if root.find("camera") is not None:
            return _visp_xml(root, label)
        return _opencv_storage(p, label)
    raise InputError(label, "expected a .xml (ViSP or OpenCV), .yaml/.yml (OpenCV) or .json file")
