"""``armhand bench NAME``: run a benchmark and write its JSON and report (:mod:`armhand.bench`)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from armhand.bench import BENCHMARKS, checkout_docs, fresh_out_dir, render_markdown, run_benchmark
from armhand.core.errors import InputError
from armhand.core.output import COUNT, dumps

__all__ = ["register"]


def _cmd_bench(args: argparse.Namespace) -> int:
    names = list(BENCHMARKS) if args.name == "all" else [args.name]
    if args.update_docs:
        if args.out is not None:
            raise InputError("--out", "give either --out DIR or --update-docs, not both")
        if args.quick:
            raise InputError("--update-docs", "the docs hold full runs; drop --quick")
        docs = checkout_docs()
        out_dir, markdown = docs / "bench", docs / "benchmarks.md"
    elif args.render_only:
        if args.out is None:
            raise InputError("--render-only", "give the folder to re-render: --out DIR")
        out_dir = Path(args.out)
        if not out_dir.is_dir():
            raise InputError("--out", f"'{out_dir}' is not a folder")
        markdown = out_dir / "benchmarks.md"
    else:
        out_dir = Path(args.out) if args.out is not None else fresh_out_dir()
        markdown = out_dir / "benchmarks.md"
    flags = (" --quick" if args.quick else "") + (" --update-docs" if args.update_docs else "")
    options = {"scheduler": args.scheduler, "workers": args.workers, "n": args.n,
               "tracks": args.tracks, "seed": args.seed}  # fmt: skip
    given = {k: v for k, v in options.items() if v is not None}
    if given and args.name == "all":
        raise InputError(f"--{next(iter(given))}", "applies to one benchmark's run (not all)")
    flags += "".join(f" --{k} {v}" for k, v in given.items())
    if not args.render_only:
        for name in names:
            run_benchmark(
                name, out_dir, args.quick, command=f"armhand bench {name}{flags}", options=given
            )
    how = "--update-docs" if args.update_docs else "--out DIR"
    text = render_markdown(out_dir, f"armhand bench NAME {how}")
    out_dir.mkdir(parents=True, exist_ok=True)
    markdown.write_text(text, encoding="utf-8")
    wrote = [] if args.render_only else [str(out_dir / f"{n}.json") for n in names]
    print(f"armhand: wrote {', '.join([*wrote, str(markdown)])}", file=sys.stderr)
    if args.json:
        results = {}
        for name in names:
            p = out_dir / f"{name}.json"
            if p.exists():
                results[name] = json.loads(p.read_text(encoding="utf-8"))
        print(dumps({"out_dir": str(out_dir), "markdown": str(markdown), "results": results}))
    else:
        print(text)
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``armhand bench``."""
    p = sub.add_parser(
        "bench",
        synopsis="NAME [--quick] [--out DIR] [options]",
        example="armhand bench robots --quick --out bench-robots",
        help="run a benchmark; results go to --out DIR (docs/ only with --update-docs)",
        description="Run a benchmark (robots, quality, calib, handeye, ik, plan, anywhere, "
        "profile, or all) and "
        "write NAME.json and a Markdown report benchmarks.md (the tables beside the thesis' "
        "numbers, "
        "with the machine) into --out DIR, by default a fresh folder "
        "armhand-bench-YYYYMMDD-HHMMSS in the working directory. Tracked files are only written "
        "with --update-docs, which regenerates the source checkout's docs/bench/NAME.json and "
        "docs/benchmarks.md. Timings are measured in this process; speed claims are ratios "
        "against a baseline run in the same call. Full runs take minutes (plan: up to 72 "
        "minutes on 2 cores; all: the longest); --quick is a smoke test.",
        epilog='--json prints {"out_dir", "markdown", "results": {"NAME": {..., "_meta": '
        '{"benchmark", "command", "quick", "wall_s", "machine"}}}}',
    )
    p.add_argument("name", choices=[*BENCHMARKS, "all"], help="which benchmark")
    p.add_argument("--quick", action="store_true", help="a small run (smoke test of the benchmark)")
    p.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="folder for NAME.json and benchmarks.md (default: a new "
        "./armhand-bench-YYYYMMDD-HHMMSS)",
    )
    p.add_argument(
        "--update-docs",
        action="store_true",
        help="write the checkout's docs/bench/NAME.json and docs/benchmarks.md instead "
        "(full runs only; fails outside a source checkout)",
    )
    p.add_argument(
        "--render-only",
        action="store_true",
        help="run nothing; re-render benchmarks.md from the JSON in --out DIR (or the docs)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="ik, plan: run the work on the Dask distributed scheduler at ADDRESS, e.g. "
        "tcp://host:8786 (pip install 'armhand[scale]'; default: a local process pool)",
    )
    p.add_argument(
        "--workers",
        type=COUNT,
        default=None,
        metavar="N",
        help="ik, plan: processes of the local pool (default: one per core)",
    )
    p.add_argument(
        "--n",
        type=COUNT,
        default=None,
        metavar="N",
        help="ik: arm configurations per hand configuration (default: 15, --quick 1; the "
        "thesis: 10,000); anywhere: random placements per object (default 10, --quick 1)",
    )
    p.add_argument(
        "--tracks",
        metavar="T1,T2",
        default=None,
        help="anywhere: which tracks (mesh, side, top, panda; default all)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        metavar="SEED",
        help="anywhere: the seed of the placements and the sensor clouds' noise (default 0, "
        "the docs' run; any other draws fresh placements the planner was not tuned on)",
    )
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.set_defaults(func=_cmd_bench)
