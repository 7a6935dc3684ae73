"""The compiled kernels' first load: announced once on stderr, the exact Q's compiled in a
second process while the IK's compile (issue 21 item 1). The real cold compiles are measured
in ``planning.kernels``' docstring; here the logic, with numba's cache index stubbed."""

from __future__ import annotations

import subprocess
import sys
from typing import Any

import pytest

from armhand.core import compiled
from quality import kernel


def test_announced_says_nothing_when_cached_and_one_line_when_not(monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    ticks = iter([10.0, 22.5])
    monkeypatch.setattr(compiled, "all_cached", lambda kernels: True)
    with compiled.announced("IK kernels", [(None, ())]) as rec:
        pass
    assert capsys.readouterr().err == "" and rec["cached"] is True
    monkeypatch.setattr(compiled, "all_cached", lambda kernels: False)
    with compiled.announced("IK kernels", [(None, ())], clock=lambda: next(ticks)) as rec:
        pass
    err = capsys.readouterr().err
    assert err.startswith("armhand: compiling the IK kernels (once; cached in no cache) ...")
    assert err.endswith(" done in 12.5 s\n") and err.count("\n") == 1
    assert rec == {"cached": False, "seconds": 12.5, "cache_dir": ""}


def test_all_cached_is_false_if_any_is_and_unknown_if_any_is_unknown(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    answers: dict[str, bool | None] = {"a": True, "b": None, "c": False}
    monkeypatch.setattr(compiled, "is_cached", lambda d, args: answers[d])
    assert compiled.all_cached([("a", ()), ("b", ()), ("c", ())]) is False
    assert compiled.all_cached([("a", ()), ("b", ())]) is None
    assert compiled.all_cached([("a", ())]) is True


def test_the_ik_kernels_list_every_kernel_a_solve_compiles() -> None:
    # every entry is a numba dispatcher whose listed arguments give a specialisation it has
    # (a wrong argument type would compile a second one inside a solve's clock)
    from armhand.ik.thumb_first import _prepare, kernel_calls

    _prepare()
    for dispatcher, args in kernel_calls():
        from numba import typeof

        assert tuple(typeof(a) for a in args) in dispatcher.signatures, dispatcher


def _fake_background(monkeypatch, code: str) -> list[Any]:  # type: ignore[no-untyped-def]
    """Stub the kernel as uncached until a (real, trivial) second process has run ``code``."""
    state: list[Any] = []
    real = subprocess.Popen

    def popen(cmd: list[str], **kw: Any) -> Any:
        assert cmd[0] == sys.executable and "warm_up(verbose=False)" in cmd[2]
        state.append(real([sys.executable, "-c", code], **kw))
        return state[-1]

    monkeypatch.setattr(kernel, "_LOADED", None)
    monkeypatch.setattr(kernel, "is_cached", lambda: bool(state) and state[0].poll() == 0)
    monkeypatch.setattr(subprocess, "Popen", popen)
    return state


def test_a_cold_kernel_compiles_in_a_second_process_and_is_waited_for(monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    state = _fake_background(monkeypatch, "pass")
    bg = kernel.compile_in_background()
    assert bg is not None and len(state) == 1
    assert bg.wait() is True
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("armhand: compiling the exact-Q kernel in a second process")
    assert err[1].startswith("armhand: waiting for the exact-Q kernel's compile ... done (")
    monkeypatch.setattr(kernel, "is_cached", lambda: True)
    assert kernel.compile_in_background() is None  # cached: nothing to start


def test_a_failed_second_process_is_reported_and_left_to_this_one(monkeypatch, capsys) -> None:  # type: ignore[no-untyped-def]
    _fake_background(monkeypatch, "raise SystemExit(3)")
    bg = kernel.compile_in_background()
    assert bg is not None and bg.wait() is False
    assert "compile ... failed (" in capsys.readouterr().err


def test_no_second_process_on_one_core(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    import os

    state = _fake_background(monkeypatch, "pass")
    monkeypatch.setattr(os, "cpu_count", lambda: 1)
    assert kernel.compile_in_background() is None and not state


@pytest.mark.parametrize("cores", [1, 2])
def test_prepare_kernels_waits_for_the_background_before_loading(monkeypatch, cores) -> None:  # type: ignore[no-untyped-def]
    import os

    from planning import kernels

    calls: list[str] = []

    class Bg:
        def wait(self) -> bool:
            calls.append("wait")
            return True

    monkeypatch.setattr(os, "cpu_count", lambda: cores)
    monkeypatch.setattr(kernel, "compile_in_background", lambda: Bg() if cores > 1 else None)
    monkeypatch.setattr(kernel, "ensure_loaded", lambda: calls.append("load") or 0.0)
    kernels.prepare_kernels()
    assert calls == (["wait", "load"] if cores > 1 else ["load"])
