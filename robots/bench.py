"""Benchmark of the robot models: FK, Jacobians and self-collision queries per call.

The baseline is a plain numpy product of the DH matrices of Tables B.1-B.4 (the way the thesis
evaluates its symbolic FK), run in the same process; speed claims are ratios against it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["run", "render"]


def _median_time(fn: Callable[[], Any], repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def _numpy_dh_fk(q: np.ndarray) -> np.ndarray:
    from robots.dh import chain_transform
    from robots.kuka_barrett import ARM_DH, FINGER1_DH, FINGER2_DH, FINGER3_DH, JOINT_NAMES

    values = dict(zip(JOINT_NAMES, q))
    values["ab_f3"] = values["ab"]
    palm = chain_transform(ARM_DH, values)
    return np.array([(palm @ chain_transform(f, values))[:3, 3]
                     for f in (FINGER1_DH, FINGER2_DH, FINGER3_DH)])  # fmt: skip


def _time_system(r: Any, q: np.ndarray, repeats: int) -> dict[str, Any]:
    row: dict[str, Any] = {
        "nq": r.nq,
        "fk_us": 1e6 * _median_time(lambda: r.forward_kinematics(q), repeats),
        "fingertip_jacobians_us": 1e6 * _median_time(lambda: r.fingertip_jacobians(q), repeats),
        "normal_jacobians_us": 1e6 * _median_time(lambda: r.normal_jacobians(q), repeats),
        "self_collision_us": 1e6
        * _median_time(lambda: r.self_collisions(q), max(10, repeats // 10)),
        "collision_pairs": len(r.collision_model.collisionPairs),
    }
    if r.name == "kuka_barrett":
        row["numpy_dh_fk_us"] = 1e6 * _median_time(lambda: _numpy_dh_fk(q), repeats)
        row["fk_speedup_vs_numpy_dh"] = row["numpy_dh_fk_us"] / row["fk_us"]
    return row


def run(quick: bool = False) -> dict[str, Any]:
    """Time FK, fingertip/normal Jacobians and self-collision for every system."""
    import robots

    repeats = 50 if quick else 2000
    rng = np.random.default_rng(0)
    out: dict[str, Any] = {"repeats": repeats, "systems": {}}
    for name in robots.available():
        t0 = time.perf_counter()
        r = robots.load(name)
        load_s = time.perf_counter() - t0
        row = _time_system(r, r.random_configuration(rng), repeats)
        row["load_s"] = load_s
        out["systems"][name] = row
    return out


def render(result: dict[str, Any]) -> str:
    """Markdown section for docs/benchmarks.md."""
    lines = [
        "## Robot models (Appendix B)",
        "",
        "Median time per call (microseconds) of the `ArmHand` API; FK returns the palm pose and",
        "all fingertip positions and normals. The thesis evaluates symbolic MATLAB expressions and",
        "reports no FK timing; the baseline here is a numpy product of the DH matrices of",
        "Tables B.1-B.4 in the same process.",
        "",
        "| system | nq | load (s) | FK | tip Jacobians | normal Jacobians | self-collision "
        "(pairs) | numpy DH FK |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in result["systems"].items():
        dh = f"{r['numpy_dh_fk_us']:.1f} (ours {r['fk_speedup_vs_numpy_dh']:.1f}x faster)" if (
            "numpy_dh_fk_us" in r) else "-"  # fmt: skip
        lines.append(
            f"| {name} | {r['nq']} | {r['load_s']:.2f} | {r['fk_us']:.1f} | "
            f"{r['fingertip_jacobians_us']:.1f} | {r['normal_jacobians_us']:.1f} | "
            f"{r['self_collision_us']:.0f} ({r['collision_pairs']}) | {dh} |"
        )
    return "\n".join(lines) + "\n"
