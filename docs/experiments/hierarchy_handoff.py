"""The IK hierarchy's levels handed to Clarabel through qpsolvers
(``Hierarchy(solver="clarabel", solver_options=...)``) against our ProxSuite stack, on random
stacks with two inequality rows, for the tolerances given (a measurement script, not a test)::

    python docs/experiments/hierarchy_handoff.py --tol 1e-10
    python docs/experiments/hierarchy_handoff.py --tol 0   # Clarabel's own defaults
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np


def _stack(rng: np.random.Generator, n: int) -> list:  # type: ignore[type-arg]
    from armhand.ik.hierarchy import Level

    return [Level(rng.normal(size=(int(m), n)), rng.normal(size=int(m)))
            for m in rng.integers(1, 4, size=rng.integers(2, 4))]  # fmt: skip


def main() -> None:
    from armhand.ik.hierarchy import Hierarchy

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--tol", type=float, default=1e-10, help="Clarabel's tolerances (0: its own)")
    ap.add_argument("--seeds", type=int, default=60)
    args = ap.parse_args()
    options = (
        {} if args.tol == 0 else {k: args.tol for k in ("tol_gap_abs", "tol_gap_rel", "tol_feas")}
    )
    warnings.simplefilter("ignore")
    used = failed = 0
    worst = 0.0
    for seed in range(args.seeds):
        for n in (3, 4, 6, 8):
            rng = np.random.default_rng(seed)
            levels = _stack(rng, n)
            lower, upper = -rng.uniform(0.05, 1.0, size=n), rng.uniform(0.05, 1.0, size=n)
            C = rng.normal(size=(2, n))
            lo, hi = np.array([-0.3, -np.inf]), np.array([np.inf, 0.2])
            ours = Hierarchy(n, damping=1e-10, keep_problems=True)
            a = ours.solve(levels, lower, upper, C, lo, hi)
            if not ours.problems:  # no row binds: no QP posed
                continue
            used += 1
            other = Hierarchy(n, damping=1e-10, solver="clarabel", solver_options=options)
            b = other.solve(levels, lower, upper, C, lo, hi)
            if not b.solved:
                failed += 1
                continue
            worst = max(worst, max(float(np.max(np.abs(lv.A @ (b.x - a.x)))) for lv in levels))
    print(
        f"{used} stacks with QPs: Clarabel stopped short on {failed}; on the others its levels' "
        f"values within {worst:.2g} of ours"
    )


if __name__ == "__main__":
    main()
