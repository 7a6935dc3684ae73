"""The half-turn completion of single-view clouds judged on the true mesh: for each YCB scan,
placement (``armhand bench anywhere``'s, :func:`planning.bench_anywhere.placement`) and camera,
the median and 90th percentile distance of the inferred points from the true mesh, the median
angle of their normals to the mesh's (and of the seen points'), the share of inferred normals
farther from the mesh's than two of their uncertainties, and whether the completion used the
seen normal lines (a surface of revolution) or was refused (a measurement script, not a test:
``python docs/experiments/completion_runs.py --help``; needs the shared data, ``ARMHAND_SHARED``).

The figures on the inferred back in docs/benchmark_notes.md were measured with it:
``python docs/experiments/completion_runs.py --k 0,1,2`` (``--no-lines``: the visibility term
alone, as before the normal lines). So were ``SYMMETRY_SIGMA``'s shares beyond two uncertainties:
``--objects ycb:cracker_box,ycb:sugar_box,ycb:mustard_bottle,ycb:bleach_cleanser,
ycb:shampoo_bottle`` with ``--symmetry-sigma 5`` and ``8``. ``--by-height`` adds, per 4 cm
band of height, the median angle of the inferred normals to the mesh's (benchmark_notes.md,
"Per-contact cones": ``--objects ycb:bleach_cleanser --k 2 --by-height``).
"""

from __future__ import annotations

import argparse
import json
import zlib

import numpy as np

import armhand.core.objects.completion as completion
from armhand.core.objects.catalogue import resolve_object
from armhand.core.objects.sensor import SIDE_CAMERA, TOP_CAMERA, camera_looking_at, render_cloud
from planning.bench_anywhere import _CAMERAS, SEED, _objects, placement
from planning.true_surface import nearest_surface

#: the height bands of ``--by-height`` (m)
BAND_M = 0.04


def measure(name: str, k: int, camera: str, by_height: bool = False) -> dict[str, object]:
    """One cloud's completion against its true mesh (``by_height``: per :data:`BAND_M` band of
    height too)."""
    x, y, yaw = placement(name, k)
    truth = resolve_object(name).placed(x, y, yaw)
    rng = np.random.default_rng([SEED, zlib.crc32(name.encode()), k, _CAMERAS[camera]])
    position = SIDE_CAMERA if camera == "side" else TOP_CAMERA
    obj = render_cloud(truth, camera_looking_at(position, truth), rng).to_object(name="cloud")
    row: dict[str, object] = {"object": name, "k": k, "camera": camera,
                              "note": obj.completion_note[:60]}  # fmt: skip
    inferred = obj.points[obj.n_seen :]
    if len(inferred) == 0:
        return row
    surf = nearest_surface(truth, inferred)
    d = np.abs(surf.signed_distances) * 1e3
    cos = np.einsum("ij,ij->i", obj.outward_normals[obj.n_seen :], -surf.normals)
    err = np.arccos(np.clip(cos, -1.0, 1.0))
    row["median_mm"] = round(float(np.median(d)), 2)
    row["p90_mm"] = round(float(np.percentile(d, 90)), 2)
    row["normal_deg"] = round(float(np.degrees(np.median(err))), 1)
    # the share of inferred normals farther from the mesh's than two of their uncertainties
    row["beyond_2_sigma"] = round(float(np.mean(err > 2 * obj.normal_uncertainty[obj.n_seen :])), 3)
    if by_height:
        band = np.floor(inferred[:, 2] / BAND_M).astype(int)
        medians = {b: float(np.degrees(np.median(err[band == b]))) for b in np.unique(band)
                   if (band == b).sum() > 5}  # fmt: skip
        row["normal_deg_by_height"] = {
            f"{b * BAND_M:.2f}-{(b + 1) * BAND_M:.2f}": round(m, 1) for b, m in medians.items()
        }
    seen = nearest_surface(truth, obj.points[: obj.n_seen])
    cos = np.einsum("ij,ij->i", obj.outward_normals[: obj.n_seen], -seen.normals)
    row["seen_normal_deg"] = round(float(np.degrees(np.median(np.arccos(np.clip(cos, -1, 1))))), 1)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", default=None, help="comma-separated (default: every YCB scan)")
    ap.add_argument("--k", default="0,1,2", help="placements, comma-separated")
    ap.add_argument("--no-lines", action="store_true", help="the visibility term alone")
    ap.add_argument("--by-height", action="store_true", help="normal errors per 4 cm of height")
    ap.add_argument(
        "--symmetry-sigma",
        type=float,
        default=None,
        metavar="DEG",
        help="the half-turn copy's extra normal uncertainty (default: the package's)",
    )
    args = ap.parse_args()
    if args.no_lines:
        completion.LINE_WEIGHT = 0.0
    if args.symmetry_sigma is not None:
        completion.SYMMETRY_SIGMA = float(np.deg2rad(args.symmetry_sigma))
    names = args.objects.split(",") if args.objects else _objects(None)[0]
    for name in names:
        for k in (int(v) for v in args.k.split(",")):
            for camera in ("side", "top"):
                print(json.dumps(measure(name, k, camera, args.by_height)), flush=True)


if __name__ == "__main__":
    main()
