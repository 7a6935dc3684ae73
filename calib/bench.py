"""Benchmark of Chapter 2 (``armhand bench calib``): speed, synthetic experiment, Figs. 2.9-2.10.

* **Speed**: the closed form on 100 points, HI-SO(3)R3 from the SVD start and from random starts,
  GD-SE(3), ICP (targets: closed form <= 100 us, HI from SVD <= 2 ms, HI random <= 50 ms; thesis
  0.34 s / 0.001 s on MATLAB).
* **Table 2.2 analogue** on :func:`calib.synthetic.make_synthetic` (100 views, 70/30 split, random
  initial rotations, Table 2.1 parameters): training RAE, training time, validation RAE, RMCE, and
  the error of X against the known truth, for every method.
* **Table 2.4**: HI-SO(3)R3 and ICP from the SVD start (tolerance 1e-5).
* **Fig. 2.9**: HI-SO(3)R3 time and convergence over a grid of gain scales.
* **Fig. 2.10**: HI-SO(3)R3 and ICP versus tolerance and initial rotation / translation.
* **Real data** (when ``../shared`` is present): ReCoDE 50 points for kabsch, hi, gd, icp.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from armhand.core.frames import (
    chordal_mean,
    invert_transform,
    make_transform,
    random_rotation,
    so3_exp,
    so3_log,
    transform_points,
)
from calib.axxb import AXXB_METHODS, calibrate_axxb
from calib.axyb import AXYB_METHODS, calibrate_axyb
from calib.gd_se3 import gd_se3
from calib.hi_so3r3 import hi_gains, hi_so3r3
from calib.icp import icp
from calib.kabsch import kabsch, kabsch_rt
from calib.metrics import rae, rmce, transform_error
from calib.poses import HandEyePoses
from calib.result import Registration
from calib.synthetic import SyntheticData, SyntheticSetup, make_synthetic

__all__ = ["run", "render", "THESIS_TABLE_2_2", "THESIS_TABLE_2_4"]

#: Table 2.2 (Intel RealSense): method -> (train RAE mm, train time s, validation RAE mm, RMCE).
THESIS_TABLE_2_2: dict[str, tuple[float | None, float, float, float]] = {
    "hi": (0.9436, 0.3368, 4.2517, 1.1e-3),
    "gd": (0.9436, 121.29, 4.2516, 1.1e-3),
    "horaud": (None, 0.0083, 30.273, 1.1e-3),
    "park": (None, 0.0042, 30.273, 1.1e-3),
    "shah": (None, 0.0026, 134.06, 1.3e-3),
    "icp": (0.9436, 0.5711, 4.2517, 1.1e-3),
    "cpd": (102.97, 2.0650, 204.92, 6.9e-3),
}
#: Table 2.4: SVD initialisation, (training time s, average RAE mm).
THESIS_TABLE_2_4 = {"hi": (0.001044, 4.2517), "icp": (0.4724, 4.2517)}

_LABELS = {
    "kabsch": "Closed form (Kabsch), per view",
    "kabsch_pooled": "Closed form, pooled over views",
    "hi": "HI-SO(3)R3",
    "gd": "GD-SE(3)",
    "icp": "ICP (known correspondences)",
    "icp_nn": "ICP (nearest neighbour)",
    "cpd": "CPD",
    "tsai": "Tsai",
    "park": "Park",
    "horaud": "Horaud",
    "andreff": "Andreff",
    "daniilidis": "Daniilidis",
    "shah": "Shah (AX=YB)",
    "li": "Li (AX=YB)",
}


def _per_call(fn: Callable[[], Any], repeats: int) -> dict[str, float]:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times)}


def _speed(quick: bool) -> dict[str, Any]:
    rng = np.random.default_rng(0)
    C = rng.uniform(-0.15, 0.15, size=(100, 3)) + [0.0, 0.0, 0.5]
    T = make_transform(random_rotation(rng), [0.4, 0.1, 0.3])
    B = transform_points(T, C) + rng.normal(scale=1e-3, size=C.shape)
    reps = 200 if quick else 2000
    out: dict[str, Any] = {"n_points": 100}
    out["kabsch"] = _per_call(lambda: kabsch(C, B), reps)
    out["kabsch_unchecked"] = _per_call(lambda: kabsch_rt(C, B), reps)
    out["hi_svd"] = _per_call(lambda: hi_so3r3(C, B, init="svd", record_history=False), reps // 4)
    n_rand = 20 if quick else 200
    runs = [hi_so3r3(C, B, init="random", rng=s, record_history=False) for s in range(n_rand)]
    ts = [r.time_s for r in runs]
    out["hi_random"] = {
        "median_s": statistics.median(ts),
        "max_s": max(ts),
        "mean_iterations": float(np.mean([r.iterations for r in runs])),
        "converged": sum(r.converged for r in runs),
        "runs": n_rand,
        "max_rel_cost_gap": max((r.cost - runs[0].cost) / runs[0].cost for r in runs),
        "tol": 1e-5,
    }
    n_gd = 2 if quick else 5
    gd = [gd_se3(C, B, init="random", rng=s, record_history=False) for s in range(n_gd)]
    out["gd_random"] = {
        "median_s": statistics.median([r.time_s for r in gd]),
        "mean_iterations": float(np.mean([r.iterations for r in gd])),
        "converged": sum(r.converged for r in gd),
        "runs": n_gd,
        "tol": 1e-7,
    }
    out["icp_svd"] = _per_call(
        lambda: icp(C, B, correspondence="known", init="svd", tol=1e-5, record_history=False),
        reps // 4,
    )
    return out


def _val_metrics(d: SyntheticData, X: np.ndarray, A: list, Bm: list) -> dict[str, float]:
    v = [
        rae(transform_points(d.gripper_in_base[i] @ X, d.corners_in_camera[i]), d.corners_in_base)
        for i in d.val
    ]
    er, et = transform_error(X, d.camera_in_gripper)
    return {
        "val_rae_mm": float(np.mean(v)) * 1e3,
        "rmce": rmce(A, Bm, X),
        "x_rot_err_deg": float(np.degrees(er)),
        "x_trans_err_mm": et * 1e3,
    }


def _point_method(name: str, C: np.ndarray, B: np.ndarray, seed: int) -> Registration:
    if name == "kabsch":
        return kabsch(C, B)
    if name == "hi":
        return hi_so3r3(C, B, init="random", rng=seed, tol=1e-4, record_history=False)
    if name == "gd":
        return gd_se3(C, B, init="random", rng=seed, tol=1e-7, record_history=False)
    if name == "icp":
        return icp(C, B, correspondence="known", init="random", rng=seed, record_history=False)
    if name == "icp_nn":
        return icp(C, B, correspondence="nearest", init="random", rng=seed, record_history=False)
    from calib.cpd import cpd

    return cpd(C, B, init="random", rng=seed, record_history=False)


def _experiment(d: SyntheticData) -> dict[str, Any]:
    val = HandEyePoses.make(d.gripper_in_base, d.target_in_camera).subset(d.val)
    A, Bm = val.motions("all")
    train = HandEyePoses.make(d.gripper_in_base, d.target_in_camera).subset(d.train)
    rows: dict[str, Any] = {}
    names = ["hi", "gd", "icp", "icp_nn", "cpd", "kabsch"]
    for name in tqdm(names, desc="calib: point-set methods", leave=False):
        regs, Xs = [], []
        for k, i in enumerate(d.train):
            r = _point_method(name, d.corners_in_camera[i], d.corners_in_base, 1000 + k)
            regs.append(r)
            Xs.append(invert_transform(d.gripper_in_base[i]) @ r.transform)  # (2.7)
        X = chordal_mean(Xs)
        rows[name] = {
            "train_rae_mm": float(np.mean([r.rms for r in regs])) * 1e3,
            "train_time_s": float(sum(r.time_s for r in regs)),
            "converged": int(sum(r.converged for r in regs)),
            "views": len(regs),
            **_val_metrics(d, X, A, Bm),
        }
    t0 = time.perf_counter()
    cam = np.vstack([d.corners_in_camera[i] for i in d.train])
    grip = np.vstack(
        [
            transform_points(invert_transform(d.gripper_in_base[i]), d.corners_in_base)
            for i in d.train
        ]
    )
    R, t = kabsch_rt(cam, grip)
    X = make_transform(R, t)
    rows["kabsch_pooled"] = {
        "train_rae_mm": None,
        "train_time_s": time.perf_counter() - t0,
        **_val_metrics(d, X, A, Bm),
    }
    for name in [*AXXB_METHODS, *AXYB_METHODS]:
        t0 = time.perf_counter()
        res = (
            calibrate_axxb(train, method=name)
            if name in AXXB_METHODS
            else calibrate_axyb(train, method=name)
        )
        rows[name] = {
            "train_rae_mm": None,
            "train_time_s": time.perf_counter() - t0,
            **_val_metrics(d, res.X, A, Bm),
        }
    return rows


def _table_2_4(d: SyntheticData) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in ("hi", "icp"):
        regs, Xs = [], []
        for i in d.train:
            C = d.corners_in_camera[i]
            if name == "hi":
                r = hi_so3r3(C, d.corners_in_base, init="svd", tol=1e-5, record_history=False)
            else:
                r = icp(
                    C,
                    d.corners_in_base,
                    correspondence="known",
                    init="svd",
                    tol=1e-5,
                    record_history=False,
                )
            regs.append(r)
            Xs.append(invert_transform(d.gripper_in_base[i]) @ r.transform)
        X = chordal_mean(Xs)
        v = [
            rae(
                transform_points(d.gripper_in_base[i] @ X, d.corners_in_camera[i]),
                d.corners_in_base,
            )
            for i in d.val
        ]
        out[name] = {
            "train_time_s": float(sum(r.time_s for r in regs)),
            "mean_time_per_view_s": float(np.mean([r.time_s for r in regs])),
            "mean_iterations": float(np.mean([r.iterations for r in regs])),
            "val_rae_mm": float(np.mean(v)) * 1e3,
        }
    return out


def _fig_2_9(d: SyntheticData, n_views: int) -> dict[str, Any]:
    scales_R = [0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 4.5]
    scales_p = [0.3, 0.6, 0.9, 1.2, 1.5, 1.9, 2.1]
    views = d.train[:n_views]
    refs = {i: kabsch(d.corners_in_camera[i], d.corners_in_base).cost for i in views}
    grid = []
    for sR in tqdm(scales_R, desc="calib: Fig. 2.9 sweep", leave=False):
        for sp in scales_p:
            times, its, ok = [], [], 0
            for k, i in enumerate(views):
                aR, ap = hi_gains(d.corners_in_base, sR, sp)
                r = hi_so3r3(
                    d.corners_in_camera[i],
                    d.corners_in_base,
                    init="random",
                    rng=k,
                    alpha_R=aR,
                    alpha_p=ap,
                    tol=1e-5,
                    record_history=False,
                )
                good = r.converged and abs(r.cost - refs[i]) <= 1e-4 * refs[i]
                ok += int(good)
                if good:
                    times.append(r.time_s)
                    its.append(r.iterations)
            grid.append(
                {
                    "scale_R": sR,
                    "scale_p": sp,
                    "reached_optimum": ok,
                    "views": len(views),
                    "mean_time_s": float(np.mean(times)) if times else None,
                    "mean_iterations": float(np.mean(its)) if its else None,
                }
            )
    return {"scales_R": scales_R, "scales_p": scales_p, "grid": grid}


def _fig_2_10(d: SyntheticData, n_views: int) -> dict[str, Any]:
    tols = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7]
    angles = list(range(0, 360, 50))
    dists = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    views = d.train[:n_views]
    best = {i: kabsch(d.corners_in_camera[i], d.corners_in_base) for i in views}
    rows = []
    for method in tqdm(("hi", "icp"), desc="calib: Fig. 2.10", leave=False):
        for tol in tols:
            for kind, values in (("angle_deg", angles), ("distance_m", dists)):
                for v in values:
                    times, gaps = [], []
                    for i in views:
                        b = best[i]
                        if kind == "angle_deg":
                            w = so3_log(b.rotation)
                            R0 = so3_exp(w / np.linalg.norm(w) * np.radians(v))
                            p0 = np.zeros(3)
                        else:
                            R0 = np.eye(3)
                            p0 = b.translation / np.linalg.norm(b.translation) * v
                        C, B = d.corners_in_camera[i], d.corners_in_base
                        if method == "hi":
                            r = hi_so3r3(C, B, R0=R0, p0=p0, tol=tol, record_history=False)
                        else:
                            r = icp(
                                C,
                                B,
                                correspondence="known",
                                R0=R0,
                                p0=p0,
                                tol=tol,
                                record_history=False,
                            )
                        times.append(r.time_s)
                        gaps.append((r.rms - b.rms) * 1e3)
                    rows.append(
                        {
                            "method": method,
                            "tol": tol,
                            kind: v,
                            "mean_time_s": float(np.mean(times)),
                            "max_rms_gap_mm": float(np.max(gaps)),
                        }
                    )
    return {"tols": tols, "angles_deg": angles, "distances_m": dists, "rows": rows}


def _real() -> dict[str, Any] | None:
    d = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "handeye"
    rec = d / "recode_dvrk_eye_to_hand"
    if not rec.is_dir():
        return None
    C = np.loadtxt(rec / "points_in_camera.txt")
    B = np.loadtxt(rec / "points_in_base.txt")
    out: dict[str, Any] = {}
    runs = {
        "kabsch": lambda: kabsch(C, B),
        "hi_svd": lambda: hi_so3r3(C, B, init="svd", record_history=False),
        "hi_random": lambda: hi_so3r3(C, B, init="random", rng=0, tol=1e-10, record_history=False),
        "gd_random": lambda: gd_se3(
            C, B, init="random", rng=0, tol=1e-9, time_budget_s=120, record_history=False
        ),
        "icp_known": lambda: icp(
            C, B, correspondence="known", init="random", rng=0, record_history=False
        ),
    }
    for k, fn in runs.items():
        r = fn()
        out[k] = {
            "rms_mm": r.rms * 1e3,
            "iterations": r.iterations,
            "time_s": r.time_s,
            "converged": r.converged,
        }
    return out


def run(quick: bool = False) -> dict[str, Any]:
    """Run the benchmark (``quick``: 10 views and fewer repeats, < 30 s); JSON-serialisable."""
    setup = SyntheticSetup(n_views=10 if quick else 100)
    d = make_synthetic(setup, seed=2021)
    result: dict[str, Any] = {
        "setup": {k: getattr(setup, k) for k in setup.__dataclass_fields__},
        "speed": _speed(quick),
        "table_2_2": _experiment(d),
        "table_2_4": _table_2_4(d),
        "fig_2_9": _fig_2_9(d, 3 if quick else 10),
        "fig_2_10": _fig_2_10(d, 2 if quick else 5),
    }
    result["setup"]["distance_range_m"] = list(setup.distance_range_m)
    result["setup"]["train_views"] = len(d.train)
    result["setup"]["val_views"] = len(d.val)
    real = None if quick else _real()
    if real is not None:
        result["recode"] = real
    return result


def _f(x: Any, fmt: str = ".4g") -> str:
    return "—" if x is None else format(x, fmt)


def render(result: dict[str, Any]) -> str:
    """The Markdown section ``## Hand-eye calibration (Chapter 2)``."""
    L = ["## Hand-eye calibration (Chapter 2)", ""]
    L += _speed_lines(result["speed"])
    L += _table_2_2_lines(result)
    L += _table_2_4_lines(result["table_2_4"])
    L += _fig_2_9_lines(result["fig_2_9"])
    L += _fig_2_10_lines(result["fig_2_10"])
    if "recode" in result:
        L += _recode_lines(result["recode"])
    return "\n".join(L)


def _speed_lines(s: dict[str, Any]) -> list[str]:
    """The speed table: our solvers' times beside the targets and the thesis' (Tables 2.2,
    2.4)."""
    return [
        "### Speed (100 corresponding points, 1 mm noise)",
        "",
        "| solver | ours (median) | target | thesis (MATLAB, i5-6400) |",
        "|---|---|---|---|",
        f"| closed form `kabsch` (validated input) | {s['kabsch']['median_s'] * 1e6:.1f} us | "
        "<= 100 us | — |",
        f"| closed form, unchecked `kabsch_rt` | {s['kabsch_unchecked']['median_s'] * 1e6:.1f} us "
        "| — | — |",
        f"| HI-SO(3)R3 from the SVD start | {s['hi_svd']['median_s'] * 1e3:.3f} ms | <= 2 ms | "
        "0.001044 s (Table 2.4) |",
        f"| HI-SO(3)R3 from random starts (tol 1e-5; {s['hi_random']['runs']} runs, "
        f"{s['hi_random']['mean_iterations']:.0f} iterations on average, "
        f"{s['hi_random']['converged']} converged) | {s['hi_random']['median_s'] * 1e3:.2f} ms "
        f"(max {s['hi_random']['max_s'] * 1e3:.2f} ms) | <= 50 ms | 0.3368 s (Table 2.2) |",
        f"| GD-SE(3) from random starts (tol 1e-7; {s['gd_random']['runs']} runs, "
        f"{s['gd_random']['mean_iterations']:.0f} iterations) | "
        f"{s['gd_random']['median_s']:.2f} s | — | 121.29 s (Table 2.2) |",
        f"| ICP, known correspondences, SVD start | {s['icp_svd']['median_s'] * 1e3:.3f} ms | — | "
        "0.4724 s (Table 2.4) |",
        "",
    ]


def _table_2_2_lines(result: dict[str, Any]) -> list[str]:
    """The Table 2.2 analogue: every method on the synthetic eye-in-hand experiment, beside the
    thesis' Table 2.2."""
    st = result["setup"]
    L = [
        "### Table 2.2 analogue: synthetic eye-in-hand experiment",
        "",
        f"{st['n_views']} views ({st['train_views']} training / {st['val_views']} validation), "
        f"{st['cols']}x{st['rows']} board, stereo camera f = {st['focal_px']} px, baseline "
        f"{st['baseline_m']} m, {st['pixel_noise']} px noise (depth noise grows with z^2), "
        f"touch noise {st['touch_noise_m'] * 1e3} mm, random initial rotations, Table 2.1 "
        "parameters. Point-set methods: per-view registration, X averaged over the training views "
        "(as the thesis); training time is the sum over views. Validation RAE (2.36) is against "
        "the touched corners; RMCE (2.37) over all validation motion pairs; the last two columns "
        "are the error of X against the known truth. Thesis columns: Table 2.2 (Intel RealSense, "
        "real data, not the same experiment).",
        "",
        "| method | train RAE (mm) | train time (s) | val RAE (mm) | RMCE | X rot err (deg) | "
        "X trans err (mm) | thesis: train RAE / time (s) / val RAE / RMCE |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, row in result["table_2_2"].items():
        th = THESIS_TABLE_2_2.get(k)
        ths = f"{_f(th[0])} / {_f(th[1])} / {_f(th[2])} / {_f(th[3], '.2g')}" if th else "—"
        L.append(
            f"| {_LABELS.get(k, k)} | {_f(row['train_rae_mm'])} | {row['train_time_s']:.4g} | "
            f"{row['val_rae_mm']:.4g} | {row['rmce']:.2g} | {row['x_rot_err_deg']:.3g} | "
            f"{row['x_trans_err_mm']:.3g} | {ths} |"
        )
    return L


def _table_2_4_lines(t4: dict[str, Any]) -> list[str]:
    """Table 2.4: HI-SO(3)R3 and ICP from the SVD initialisation."""
    return [
        "",
        "### Table 2.4: SVD initialisation (tolerance 1e-5)",
        "",
        "| | HI-SO(3)R3 | ICP | thesis HI-SO(3)R3 | thesis ICP |",
        "|---|---|---|---|---|",
        f"| training time, all views (s) | {t4['hi']['train_time_s']:.4g} | "
        f"{t4['icp']['train_time_s']:.4g} | 0.001044 | 0.4724 |",
        f"| mean iterations per view | {t4['hi']['mean_iterations']:.2f} | "
        f"{t4['icp']['mean_iterations']:.2f} | — | — |",
        f"| validation RAE (mm) | {t4['hi']['val_rae_mm']:.4g} | {t4['icp']['val_rae_mm']:.4g} | "
        "4.2517 | 4.2517 |",
        "",
    ]


def _fig_2_9_lines(f9: dict[str, Any]) -> list[str]:
    """Fig. 2.9: HI-SO(3)R3's mean time over the grid of gain scales (s_R, s_p)."""
    L = [
        "### Fig. 2.9: HI-SO(3)R3 mean time (ms) by gain scale",
        "",
        "alpha_R = s_R / (tr M - lambda_min), alpha_p = s_p / n (Table 2.1: s_R = 1.5, s_p = 0.9; "
        "the sufficient bounds (2.30)/(2.35) are s_R, s_p < 1). 'inf' = did not reach the optimum "
        "(cost within 1e-4 relative) on every view (x/y views reached).",
        "",
        "| s_R \\ s_p | " + " | ".join(str(p) for p in f9["scales_p"]) + " |",
        "|---|" + "---|" * len(f9["scales_p"]),
    ]
    cells = {(g["scale_R"], g["scale_p"]): g for g in f9["grid"]}
    for sR in f9["scales_R"]:
        row = []
        for sp in f9["scales_p"]:
            g = cells[(sR, sp)]
            if g["reached_optimum"] == g["views"] and g["mean_time_s"] is not None:
                row.append(f"{g['mean_time_s'] * 1e3:.2f}")
            else:
                row.append(f"inf ({g['reached_optimum']}/{g['views']})")
        L.append(f"| {sR} | " + " | ".join(row) + " |")
    return L


def _fig_2_10_lines(f10: dict[str, Any]) -> list[str]:
    """Fig. 2.10: mean time and worst RMS excess by tolerance and initial guess (rotation angle,
    translation distance)."""
    L = [
        "",
        "### Fig. 2.10: tolerance and initial guess (mean time ms / worst RMS excess over the "
        "optimum, mm)",
        "",
        "Initial rotation: angle about the optimum's axis (p_0 = 0); initial translation: "
        "distance along the optimum's translation (R_0 = I).",
        "",
    ]
    for kind, values, unit in (
        ("angle_deg", f10["angles_deg"], "deg"),
        ("distance_m", f10["distances_m"], "m"),
    ):
        L += [
            "| method | tol | " + " | ".join(f"{v} {unit}" for v in values) + " |",
            "|---|---|" + "---|" * len(values),
        ]
        for method in ("hi", "icp"):
            for tol in f10["tols"]:
                rs = [
                    r
                    for r in f10["rows"]
                    if r["method"] == method and r["tol"] == tol and kind in r
                ]
                L.append(
                    f"| {method} | {tol:g} | "
                    + " | ".join(
                        f"{r['mean_time_s'] * 1e3:.2f} / {r['max_rms_gap_mm']:.2g}" for r in rs
                    )
                    + " |"
                )
        L.append("")
    return L


def _recode_lines(recode: dict[str, Any]) -> list[str]:
    """The real-data table: the ReCoDE dVRK eye-to-hand runs."""
    L = [
        "### Real data: ReCoDE dVRK eye-to-hand, 50 points (closed-form optimum 0.802 mm)",
        "",
        "| run | RMS (mm) | iterations | time | converged |",
        "|---|---|---|---|---|",
    ]
    for k, r in recode.items():
        L.append(
            f"| {k} | {r['rms_mm']:.4f} | {r['iterations']} | {r['time_s'] * 1e3:.3f} ms | "
            f"{r['converged']} |"
        )
    L.append("")
    return L
