"""``auvcli._stack.with_deep_stack``: the call's result and exceptions are the function's own (no timing here:
benchmarks/bench_deep_stack.py measures the first-run effect)."""

from __future__ import annotations

import sys

import pytest

from auvcli import _stack
from auvcli._stack import DEEP_STACK_SLOTS, with_deep_stack


def test_returns_the_functions_value_with_its_arguments():
    # analytic: the wrapper passes positional and keyword arguments through and returns fn's value
    assert with_deep_stack(divmod, 17, 5) == (3, 2)
    assert with_deep_stack(lambda a, *, b: (a, b), 1, b=[2]) == (1, [2])
    assert with_deep_stack(dict, fn=1) == {"fn": 1}  # a keyword named like the wrapper's own parameter


def test_propagates_the_functions_exception_unchanged():
    err = ValueError("boom")

    def fail():
        raise err

    with pytest.raises(ValueError) as info:
        with_deep_stack(fail)
    assert info.value is err  # analytic: the same object, not a wrapped one
    with pytest.raises(KeyboardInterrupt):  # BaseExceptions too (Ctrl-C while compiling)
        with_deep_stack(lambda: (_ for _ in ()).throw(KeyboardInterrupt()))


def test_deep_recursion_inside_works():
    # analytic: a recursion of 5000 Python frames (deeper than the chunk numba needs) returns normally
    def depth(n):
        return 0 if n == 0 else 1 + depth(n - 1)

    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 6000))
    try:
        assert with_deep_stack(depth, 5000) == 5000
    finally:
        sys.setrecursionlimit(old)


@pytest.mark.skipif(sys.implementation.name != "cpython" or sys.version_info < (3, 11),
                    reason="the chunked frame data stack is CPython >= 3.11")
def test_the_calling_frame_declares_the_deep_stack():
    # analytic: the frame that calls fn has a code object with DEEP_STACK_SLOTS value-stack slots
    assert _stack.DEEP
    assert _stack._call.__code__.co_stacksize == DEEP_STACK_SLOTS


def test_switched_off_it_is_a_plain_call(monkeypatch):
    monkeypatch.setattr(_stack, "DEEP", False)
    seen = []
    monkeypatch.setattr(_stack, "_call", lambda *a: seen.append(a))
    assert with_deep_stack(divmod, 7, 2) == (3, 1)
    assert seen == []  # analytic: DEEP false never enters the deep frame


def test_a_tracked_functions_first_compile_runs_on_the_deep_stack(monkeypatch):
    """analytic: the first call of a function decorated through cached_njit compiles inside with_deep_stack
    (numba's dispatcher looks up _compile_for_args, which auvcli.jitcache wraps); a second call does not
    compile, and a plain numba function is compiled by numba's own method."""
    numba = pytest.importorskip("numba")
    from auvcli.vehicle.dynamics_numba import cached_njit

    def tracked(x):
        return x + 1.5

    fast = cached_njit()(tracked)
    plain = numba.njit(lambda x: x * 2.0)
    calls = []
    real = _stack.with_deep_stack
    monkeypatch.setattr(_stack, "with_deep_stack", lambda fn, *a, **k: (calls.append(fn), real(fn, *a, **k))[1])
    assert fast(1.0) == 2.5
    assert len(calls) == 1
    assert fast(2.0) == 3.5
    assert plain(2.0) == 4.0
    assert len(calls) == 1
