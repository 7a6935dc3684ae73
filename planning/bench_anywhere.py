r"""The benchmark of planning anywhere on the table (``armhand bench anywhere``, issue 19 item 3):
seeded random placements and yaws, meshes and single-view sensor clouds, both robots, every
plan verified on the TRUE mesh.

Protocol:

1. **Objects**: the YCB scans of the shared data (``<shared>/data/objects/ycb/*.ply``), or, when
   none is found, the built-ins :data:`STANDIN_OBJECTS` (the result's ``objects_note`` says so).
2. **Placements** (:func:`placement`): per object ``n`` (default :data:`N_PLACEMENTS`), each
   drawn by ``numpy.random.default_rng([seed, crc32(name), k])``: ``x ~ U(0.45, 0.70)``,
   ``y ~ U(-0.30, 0.30)`` (m, base frame), ``yaw ~ U(0, 2 pi)``, upright on the table
   (:meth:`~armhand.core.objects.ObjectModel.placed`); a placement is a function of its seed,
   its object's name and its index alone (it reproduces bit for bit, in any order).
3. **Tracks** (:data:`TRACKS`): ``mesh`` (the KUKA-Barrett given the placed mesh),
   ``side`` and ``top`` (the KUKA-Barrett given only the single-view cloud of the placed mesh
   from :data:`armhand.core.objects.sensor.SIDE_CAMERA` or ``TOP_CAMERA``: 2 mm rays, 1.5 mm
   noise along each ray, the table removed, :func:`armhand.core.objects.sensor.render_cloud`
   with ``rng([seed, crc32(name), k, camera])``, planned as a sensor cloud in the base frame,
   :meth:`~armhand.core.objects.ObjectModel.from_sensor`), ``panda`` (the Panda-Allegro given
   the placed mesh).
4. **Planning**: :func:`planning.planner.plan_ours` from ``robot.q_home``, seed 0, budget
   :data:`BUDGET_S`, with the approach motion.
5. **Verification**: every returned ``q`` is judged on the TRUE mesh at its placement
   (:func:`planning.verdict.judge_grasp`, the planner's pad cone, Table 5.1's ``mu`` and
   ``t_Q``, no normal uncertainty), twice: as planned (``verified``: every pad within 1 mm of
   the true surface), and after the hand closes its fingers on the true mesh from there, the
   arm still (:func:`planning.closing.close_fingers`, then the same verdict: ``closed_held``;
   what a real hand does, and what a grasp planned on a cloud's inferred back needs: that
   surface is 1-5 mm off). ``held``: it holds as planned or after closing. A plan reported as
   a success that is not ``held`` is a **wrong answer** (counted on its own); one held but not
   verified as planned is counted as ``not_as_planned``, one verified as planned whose closing
   drifts past a limit (a pad's angle from 34.7 to 36.6 deg, say) as ``closing_drift``
   (not a wrong answer: every pad already touched the true surface as planned).
   ``not_as_planned``. On the mesh tracks the planner ran the as-planned verdict itself
   (stage 7); on the sensor tracks the true mesh is new to it (the sensor clouds are planned
   with their hidden back completed, :mod:`armhand.core.objects.completion`, where the view
   supports it).
6. **Figures** per track (:func:`figures`): success, verified, held and wrong-answer rates; median
   and p95 time to the grasp (``time_s`` less the approach's phase) and with the approach,
   over every problem (a failure is charged its time) and over the verified ones; the approach's
   success share; per object: verified of ``n`` and the median time to the grasp.

Work ships in batches of :data:`BATCH` problems to a process pool (every core by default); each
worker loads the compiled kernels before its first timed plan
(:func:`planning.kernels.prepare_kernels`). Progress: a tqdm bar on stderr.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from armhand.core.batches import run_with_progress
from armhand.core.errors import InputError
from armhand.core.validation import as_count

__all__ = ["TRACKS", "N_PLACEMENTS", "BUDGET_S", "SEED", "Problem", "placement", "problems",
           "plan_problem", "figures", "run", "render", "TARGETS"]  # fmt: skip

#: track -> (robot, what the planner is given: "mesh" or a camera name)
TRACKS: dict[str, tuple[str, str]] = {
    "mesh": ("kuka_barrett", "mesh"),
    "side": ("kuka_barrett", "side"),
    "top": ("kuka_barrett", "top"),
    "panda": ("panda_allegro", "mesh"),
}
N_PLACEMENTS = 10
BUDGET_S = 20.0
SEED = 0
BATCH = 2
X_RANGE, Y_RANGE = (0.45, 0.70), (-0.30, 0.30)
STANDIN_OBJECTS = ("can", "box", "mug", "bottle")
#: issue 19's targets: track -> verified share
TARGETS = {"mesh": 0.95, "side": 0.85, "top": 0.85, "panda": 0.90}
_CAMERAS = {"side": 0, "top": 1}


@dataclass(frozen=True)
class Problem:
    """One problem: a track, an object (a name :func:`armhand.core.objects.resolve_object`
    takes) and its ``k``-th placement, drawn with ``seed``."""

    track: str
    object: str
    k: int
    x: float
    y: float
    yaw: float
    seed: int = SEED


def placement(name: str, k: int, seed: int = SEED) -> tuple[float, float, float]:
    """The ``k``-th placement ``(x, y, yaw)`` of object ``name`` (module docstring, step 2)."""
    rng = np.random.default_rng([int(seed), zlib.crc32(name.encode()), int(k)])
    x = float(rng.uniform(*X_RANGE))
    y = float(rng.uniform(*Y_RANGE))
    return x, y, float(rng.uniform(0.0, 2 * np.pi))


def _objects(shared: str | None) -> tuple[list[str], str]:
    from armhand.core.objects.catalogue import YCB_PREFIX, ycb_dir

    folder = ycb_dir(shared)
    scans = sorted(p.stem for p in folder.glob("*.ply")) if folder.is_dir() else []
    if scans:
        note = f"{len(scans)} YCB scans of the shared data (data/objects/ycb)"
        return [f"{YCB_PREFIX}{s}" for s in scans], note
    return list(STANDIN_OBJECTS), (
        "no YCB scans in the shared data (set ARMHAND_SHARED); the built-ins "
        f"{', '.join(STANDIN_OBJECTS)} stand in for them"
    )


def problems(
    n: int = N_PLACEMENTS, tracks: Sequence[str] = tuple(TRACKS), shared: str | None = None,
    objects: Sequence[str] | None = None, seed: int = SEED,
) -> tuple[list[Problem], str]:  # fmt: skip
    """Every track's problems (module docstring) and the objects' note; ``seed`` draws the
    placements and the clouds' noise."""
    n = as_count("n", n)
    for t in tracks:
        if t not in TRACKS:
            raise InputError("tracks", f"'{t}' is not one of {', '.join(TRACKS)}")
    names, note = _objects(shared) if objects is None else (list(objects), "as given")
    out = [Problem(t, name, k, *placement(name, k, seed), seed=seed) for t in tracks
           for name in names for k in range(n)]  # fmt: skip
    return out, note


def _given(p: Problem, true_obj: Any) -> Any:
    """What the planner is given: the placed mesh, or its single-view cloud (module docs)."""
    from armhand.core.objects.sensor import SIDE_CAMERA, TOP_CAMERA, camera_looking_at, render_cloud

    kind = TRACKS[p.track][1]
    if kind == "mesh":
        return true_obj
    position = SIDE_CAMERA if kind == "side" else TOP_CAMERA
    rng = np.random.default_rng([p.seed, zlib.crc32(p.object.encode()), p.k, _CAMERAS[kind]])
    cloud = render_cloud(true_obj, camera_looking_at(position, true_obj), rng)
    return cloud.to_object(name=f"{true_obj.name} ({kind} camera)")


def plan_problem(p: Problem, robot: Any, shared: str | None = None) -> dict[str, Any]:
    """Plan one problem and verify it on the true mesh (module docstring); its record."""
    from armhand.core.objects.catalogue import resolve_object
    from planning.planner import plan_ours
    from planning.verdict import judge_grasp

    true_obj = resolve_object(p.object, shared).placed(p.x, p.y, p.yaw)
    rec: dict[str, Any] = {"track": p.track, "object": p.object, "k": p.k, "x": p.x,
                           "y": p.y, "yaw": p.yaw}  # fmt: skip
    try:
        given = _given(p, true_obj)
        res = plan_ours(robot, given, seed=SEED, time_budget_s=BUDGET_S, approach=True)
    except InputError as exc:  # e.g. a cloud with too few points seen
        rec.update(success=False, status="invalid_input", reason=str(exc), time_s=0.0,
                   grasp_time_s=0.0, verified=False, verdict=None, approach_success=None,
                   points=None)  # fmt: skip
        return rec
    verdict = closed = closure = None
    if res.success and res.q is not None:
        verdict = judge_grasp(robot, res.q, true_obj, pad_cone=res.pad_cone_rad)
        closure, closed = _closed_verdict(robot, res, true_obj)
    approach_s = res.phases.get("approach", 0.0)
    rec.update(
        success=bool(res.success), status=res.status, reason=res.reason,
        time_s=float(res.time_s), grasp_time_s=float(res.time_s - approach_s),
        verified=bool(verdict is not None and verdict.success),
        verdict=None if verdict is None else verdict.to_json(),
        held=bool(verdict is not None and (verdict.success or bool(closed and closed.success))),
        closed_held=bool(closed is not None and closed.success),
        closed_verdict=None if closed is None else closed.to_json(),
        closing=None if closure is None else {"travel_m": list(closure.travel_m),
                                              "status": list(closure.status)},
        completion=getattr(given, "completion_note", ""),
        approach_success=None if res.approach is None else bool(res.approach.success),
        points=None if given is true_obj else int(len(given.points)),
        rejections={k: int(v) for k, v in res.rejections.items()},
    )  # fmt: skip
    return rec


def _closed_verdict(robot: Any, res: Any, true_obj: Any) -> tuple[Any, Any]:
    """The fingers closed on the true mesh from the plan (:func:`planning.closing.
    close_fingers`) and the verdict there (module docstring, step 5)."""
    from planning.closing import close_fingers
    from planning.verdict import judge_grasp

    radii = np.zeros(len(robot.fingers)) if res.pad_radii_m is None else res.pad_radii_m
    closure = close_fingers(robot, res.q, true_obj, radii)
    return closure, judge_grasp(robot, closure.q, true_obj, pad_cone=res.pad_cone_rad)


Batch = tuple[str, list[Problem], str | None]


def _plan_batch(batch: Batch) -> list[dict[str, Any]]:
    """A worker's batch: the kernels and the robot loaded first, then each problem."""
    import robots
    from planning.kernels import prepare_kernels

    robot_name, items, shared = batch
    prepare_kernels()
    robot = robots.load(robot_name)
    return [plan_problem(p, robot, shared) for p in items]


def _median(x: list[float]) -> float | None:
    return float(np.median(x)) if x else None


def _p95(x: list[float]) -> float | None:
    return float(np.percentile(x, 95)) if x else None


def figures(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One track's figures (module docstring, step 6)."""
    n = len(records)
    ok = [r for r in records if r["verified"]]
    held = [r for r in records if r.get("held")]
    wrong = [r for r in records if r["success"] and not r.get("held")]
    missed = [r for r in records if r["success"] and not r["verified"]]
    drift = [r for r in records if r["verified"] and not r.get("closed_held", True)]
    approach = [r["approach_success"] for r in records if r["approach_success"] is not None]
    return {
        "n": n,
        "success_rate": sum(r["success"] for r in records) / n if n else None,
        "verified_rate": len(ok) / n if n else None,
        "held_rate": len(held) / n if n else None,
        "wrong_answers": len(wrong),
        "not_as_planned": len(missed),
        "closing_drift": len(drift),
        "grasp_time_median_s": _median([r["grasp_time_s"] for r in records]),
        "grasp_time_p95_s": _p95([r["grasp_time_s"] for r in records]),
        "time_median_s": _median([r["time_s"] for r in records]),
        "verified_grasp_time_median_s": _median([r["grasp_time_s"] for r in ok]),
        "verified_time_median_s": _median([r["time_s"] for r in ok]),
        "approach_success_rate": sum(approach) / len(approach) if approach else None,
        "wrong": [
            {"object": r["object"], "k": r["k"], "verdict": r["closed_verdict"]} for r in wrong
        ],  # fmt: skip
    }


def run(
    quick: bool = False, n: int | None = None, workers: int | None = None,
    tracks: str | None = None, shared: str | None = None, seed: int = SEED,
) -> dict[str, Any]:  # fmt: skip
    """``armhand bench anywhere``: every track's problems, planned and verified (module
    docstring); ``quick``: one placement of two objects per track (a smoke run); ``seed``:
    the placements' and clouds' seed (the planner's own seed stays 0)."""
    chosen = tuple(TRACKS) if tracks is None else tuple(t.strip() for t in tracks.split(","))
    count = (1 if quick else N_PLACEMENTS) if n is None else as_count("--n", n)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError("--seed", f"expected a non-negative integer, got {seed!r}")
    probs, note = problems(count, chosen, shared, seed=int(seed))
    if quick:
        names = sorted({p.object for p in probs})[:2]
        probs = [p for p in probs if p.object in names]
    batches: list[Batch] = []
    for t in chosen:
        mine = [p for p in probs if p.track == t]
        batches += [(TRACKS[t][0], mine[i : i + BATCH], shared) for i in range(0, len(mine), BATCH)]
    done = run_with_progress(_plan_batch, batches, len(probs), "bench anywhere", "plan", workers)
    records = [r for batch in done for r in batch]
    return summarise({
        "seed": int(seed), "n_placements": count, "budget_s": BUDGET_S, "tracks": list(chosen),
        "robots": {t: TRACKS[t][0] for t in chosen}, "objects_note": note,
        "workers": workers, "records": records, "targets": TARGETS,
    })  # fmt: skip


def summarise(result: dict[str, Any]) -> dict[str, Any]:
    """``result`` with its ``figures`` per track and ``per_object`` table derived from its
    ``records`` (:func:`figures`; :func:`render` derives them again, so a report follows its
    records)."""
    records = result["records"]
    by_track = {t: [r for r in records if r["track"] == t] for t in result["tracks"]}
    return {**result, "figures": {t: figures(r) for t, r in by_track.items()},
            "per_object": per_object(by_track)}  # fmt: skip


def per_object(by_track: dict[str, list[dict[str, Any]]]) -> dict[str, dict[str, Any]]:
    """Per object and track: n, verified, held, wrong answers, median time to the grasp."""
    per_object: dict[str, dict[str, Any]] = {}
    for t, recs in by_track.items():
        for r in recs:
            row = per_object.setdefault(r["object"], {})
            e = row.setdefault(t, {"n": 0, "verified": 0, "held": 0, "wrong": 0, "times": []})
            e["n"] += 1
            e["verified"] += bool(r["verified"])
            e["held"] += bool(r["held"])
            e["wrong"] += bool(r["success"] and not r["held"])
            e["times"].append(r["grasp_time_s"])
    for tracks_ in per_object.values():
        for e in tracks_.values():
            e["grasp_time_median_s"] = _median(e.pop("times"))
    return per_object


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def _s(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


_LABELS = {
    "mesh": "KUKA-Barrett, mesh",
    "side": "KUKA-Barrett, side camera cloud",
    "top": "KUKA-Barrett, top camera cloud",
    "panda": "Panda-Allegro, mesh",
}


def render(result: dict[str, Any]) -> str:
    """Markdown: per track the figures beside issue 19's targets, then per object (both derived
    from the records, :func:`summarise`, where the result has them)."""
    if "records" in result:
        result = summarise(result)
    lines = [
        "## Planning anywhere on the table, verified on the true mesh (issue 19)",
        "",
        f"{result['n_placements']} seeded random placement(s) per object (seed "
        f"{result.get('seed', SEED)}; x 0.45-0.70 m, "
        f"y +-0.30 m, yaw 0-360 deg), {result['objects_note']}; our planner from q_home, "
        f"budget {result['budget_s']:g} s with the approach motion; every returned q judged on "
        "the TRUE mesh at its placement (`planning.verdict.judge_grasp`), as planned (every "
        "pad within 1 mm of the true surface) and after the fingers close on it "
        "(`planning.closing.close_fingers`, the arm still, then the same verdict); *held*: "
        "as planned or after closing; *closing drift*: verified as planned, but the closed "
        "fingers fail a test (a pad's angle past the cone by a degree or two). Sensor "
        "tracks: the planner sees only the single-view cloud (2 mm rays, 1.5 mm noise along "
        "each ray), its hidden back completed by symmetry where the view supports it "
        "(`armhand.core.objects.completion`). A *wrong answer* is a reported success that "
        "does not hold on the true mesh, as planned nor after the fingers close. Times: to the "
        "grasp (the approach's phase left out) and with the approach, medians over all problems "
        "(a failure charged its time).",
        "",
        "| track | n | success | verified as planned (target) | held | wrong answers | "
        "closing drift | median to grasp (s) | p95 to grasp (s) | median with approach (s) | "
        "approach ok |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for t, f in result["figures"].items():
        target = result["targets"].get(t)
        lines.append(
            f"| {_LABELS.get(t, t)} | {f['n']} | {_pct(f['success_rate'])} | "
            f"{_pct(f['verified_rate'])} ({_pct(target)}) | {_pct(f.get('held_rate'))} | "
            f"{f['wrong_answers']} | {f.get('closing_drift', '-')} | "
            f"{_s(f['grasp_time_median_s'])} | {_s(f['grasp_time_p95_s'])} | "
            f"{_s(f['time_median_s'])} | {_pct(f['approach_success_rate'])} |"
        )
    tracks = result["tracks"]
    lines += ["", "Per object: verified as planned / held, of n (wrong answers), "
              "median time to the grasp (s).", "",
              "| object | " + " | ".join(_LABELS.get(t, t) for t in tracks) + " |",
              "|---|" + "---|" * len(tracks)]  # fmt: skip
    for name, row in result["per_object"].items():
        cells = []
        for t in tracks:
            e = row.get(t)
            cells.append("-" if e is None else f"{e['verified']}/{e.get('held', '-')} of "
                         f"{e['n']} ({e['wrong']}), {_s(e['grasp_time_median_s'])}")  # fmt: skip
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
