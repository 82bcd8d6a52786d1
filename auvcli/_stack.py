"""Run a call on a deep CPython frame data stack (numba's first compile: ~3 s less system time).

CPython 3.11+ keeps the frames of Python calls on a per-thread *data stack* made of chunks: a
call that does not fit in the current chunk allocates a new one (``push_chunk``, 16 KiB, an
``mmap``), and returning from the first frame of a chunk frees it again (``munmap``). numba's
type inference and lowering recurse deeply through Python; each time the recursion crosses a
chunk boundary back and forth, a chunk is mapped and unmapped. Measured on the first
``auvcli simulate --speed 0.75 --json`` after install (fresh numba cache, Python 3.11, quiet
2-core machine): ~500 000 ``mmap``/``munmap`` pairs, 3.3 s of *system* CPU next to 5.6 s of user
CPU (wall 8.8 s).

:func:`with_deep_stack` calls a function from a frame whose code object declares a huge value
stack (:data:`DEEP_STACK_SLOTS` slots): CPython then allocates one large chunk up front (2 MiB,
the frame itself takes ~1.1 MiB of it and never touches its value stack, so the pages stay
unmapped), and the nested calls run in the rest (~0.9 MiB, ~120 000 slots, far deeper than
numba's recursion) without mapping any chunk. Measured on the same command: system CPU
3.31 -> 0.15 s, wall 8.79 -> 5.60 s; a call that does not recurse deeply costs one map and
unmap of the chunk (microseconds). ``benchmarks/bench_deep_stack.py`` measures the ratio (first
runs in pairs, with and without: CPU 1.29-1.35x, system CPU 1.9-2.0 -> 0.15 s, 2026-12-24, loaded
2-core machine).

Used by the CLI entry (:func:`auvcli.cli.main`) and, for library users, by every compile of a
jitted function of ``auvcli`` (:mod:`auvcli.jitcache` wraps numba's ``_compile_for_args``), which
may happen on another thread (each thread has its own data stack). Other Python implementations
and versions without the chunked data stack simply call the function.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")

#: Value-stack slots declared by the calling frame (8 bytes each): 140 000 slots make CPython map one
#: 2 MiB chunk of which ~0.9 MiB stays free for the nested calls.
DEEP_STACK_SLOTS = 140_000


def _call(fn: Callable[..., T], args: tuple, kwargs: dict) -> T:
    return fn(*args, **kwargs)


def _deepen(func: Callable) -> bool:
    """Give ``func``'s code object :data:`DEEP_STACK_SLOTS` value-stack slots (CPython >= 3.11 only)."""
    if sys.implementation.name != "cpython" or sys.version_info < (3, 11):
        return False
    try:
        func.__code__ = func.__code__.replace(co_stacksize=DEEP_STACK_SLOTS)
    except (AttributeError, TypeError, ValueError):  # pragma: no cover - an interpreter without it
        return False
    return True


#: Whether :func:`with_deep_stack` runs its calls on a deep data stack: true on CPython >= 3.11 (a
#: benchmark sets it false before the first call to time the same calls without).
DEEP = _deepen(_call)


def with_deep_stack(fn: Callable[..., T], /, *args: Any, **kwargs: Any) -> T:
    """``fn(*args, **kwargs)``, called from a frame that reserves a large CPython data-stack chunk.

    The result and any exception are ``fn``'s own; only the memory the interpreter keeps its
    frames in differs (see the module docstring for why and the measured effect).

    Parameters
    ----------
    fn : callable
        The function to call.
    *args, **kwargs
        Its arguments.

    Returns
    -------
    object
        What ``fn`` returns.
    """
    if not DEEP:
        return fn(*args, **kwargs)
    return _call(fn, args, kwargs)
