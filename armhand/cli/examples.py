"""``armhand examples`` and ``armhand objects``: the packaged files and objects, by name."""

from __future__ import annotations

import argparse
from collections.abc import Callable

__all__ = ["register"]


def _cmd_examples(args: argparse.Namespace) -> int:
    from armhand.core.examples import EXAMPLES, FILE_OPTIONS
    from armhand.core.output import dumps

    rows = [
        {"name": e.name, "kind": e.kind, "path": str(e.path), "description": e.description}
        for e in EXAMPLES.values()
    ]
    if args.json:
        print(dumps({"examples": rows}))
        return 0
    options = {
        k: [f"--{d}" for d, kk in FILE_OPTIONS.items() if kk == k] for k in FILE_OPTIONS.values()
    }
    table = [(r["name"], "/".join(options[r["kind"]]), r["description"]) for r in rows]
    w0, w1 = (max(len(t[i]) for t in table) for i in (0, 1))
    print(f"{'name':{w0}s}  {'option':{w1}s}  description")
    for name, opt, text in table:
        print(f"{name:{w0}s}  {opt:{w1}s}  {text}")
    print(
        "a name stands for its packaged file wherever the option takes a file, e.g. "
        "`armhand quality --grasp box_grasp`; the built-in objects: `armhand objects`"
    )
    return 0


def _cmd_objects(args: argparse.Namespace) -> int:
    from armhand.core.objects import describe_objects
    from armhand.core.output import dumps

    rows = describe_objects()
    if args.json:
        print(dumps({"objects": rows}))
        return 0
    for r in rows:
        size = " x ".join(f"{1e3 * v:.0f}" for v in r["size_m"])
        print(f"{r['name']:22s} {r['kind']:8s} {size + ' mm':18s} {r['description']}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``examples`` and ``objects``."""
    _add_listing(
        sub, "examples", _cmd_examples,
        "list the packaged example files (names the file options accept)",
        "The packaged example files. Every option that reads a file (--object, "
        "--camera, --base, --poses, --grasp, --targets) also takes the name of an example of "
        "its kind; an existing file of the same name wins.",
        '--json prints {"examples": [{"name", "kind", "path", "description"}, ...]}',
    )  # fmt: skip
    _add_listing(
        sub, "objects", _cmd_objects,
        "list the objects --object takes by name (built-in shapes, YCB scans)",
        "The objects that plan --object (and view --object) take by name: the "
        "built-in shapes, and the YCB scans of $ARMHAND_SHARED/data/objects/ycb where the "
        "shared data is present (ycb:NAME where a built-in has the same name), each with its "
        "size (the extents of its bounding box in its model frame, z up).",
        '--json prints {"objects": [{"name", "kind", "description", "size_m"}, ...]}',
    )  # fmt: skip


def _add_listing(
    sub: argparse._SubParsersAction,  # type: ignore[type-arg]
    name: str,
    func: Callable[[argparse.Namespace], int],
    help_text: str,
    description: str,
    epilog: str,
) -> None:
    """Add ``armhand NAME``, a listing run by ``func`` whose one option is ``--json``:
    ``help_text`` its line in ``armhand --help``, ``description`` and ``epilog`` its own
    ``--help``'s."""
    p = sub.add_parser(name, synopsis="[--json]", example=f"armhand {name} --json", help=help_text,
                       description=description, epilog=epilog)  # fmt: skip
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=func)
