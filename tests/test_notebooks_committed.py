"""The notebooks are committed executed (issue 10 item 12), so that someone browsing them sees the
plots and scenes; ``.ci/notebooks`` regenerates them, and CI still runs them fresh (nbmake)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_committed_with_its_outputs(path):
    nb = json.loads(path.read_text(encoding="utf-8"))
    code = [c for c in nb["cells"] if c["cell_type"] == "code" and "".join(c["source"]).strip()]
    assert code, f"{path.name} has no code"
    counts = [c.get("execution_count") for c in code]
    assert all(isinstance(n, int) for n in counts), f"{path.name}: cells not executed: {counts}"
    assert counts == sorted(counts), f"{path.name}: cells not run top to bottom: {counts}"
    kinds = {k for c in code for o in c.get("outputs", []) for k in o.get("data", {})}
    assert kinds & {"image/png", "text/html"}, f"{path.name}: no plot or scene in the outputs"
    errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, f"{path.name}: committed with an error output"
