"""The plant derivative of the closed-loop engine and its backend: NumPy reference or numba kernel.

The loop (:func:`auvcli.simulate.loop.run`) integrates
``x_dot = f(x, u, current) + [M^-1 (0, Y_d, 0, 0, 0, N_d), 0]``: the 6-DOF derivative plus the
acceleration of the sway/yaw disturbance. :func:`plant_derivative` returns that right-hand side
for one of two backends, evaluating exactly the same equations:

``numpy``
    :meth:`auvcli.vehicle.dynamics.Model.derivative` (the reference; always available).
``numba``
    :class:`auvcli.vehicle.dynamics_numba.CompiledDerivative` plus a compiled loop adding the
    disturbance (no temporaries). Error if numba is not installed.
``auto``
    ``numba`` when it is installed and the batch has at least :data:`AUTO_MIN_BATCH` runs, else
    ``numpy``. The kernel is faster at every batch size (measured: 4.8e3 vs 1.0e3
    vehicle-steps/s at B = 1, ~30x at B = 4), so the threshold is 1; the first call in a fresh
    install pays the one-off JIT compilation (~3 s, then cached on disk).

Threads: the numba kernel runs ``prange`` over the batch with numba's current thread count.
On a shared (busy) 2-core machine two threads that wait for a busy core are much slower than
one (measured: 8 ms instead of 0.03 ms per call at B = 256), so the kernel runs on
:data:`DEFAULT_THREADS` thread(s) unless the caller chose a count with :func:`numba_threads`
(``auvcli montecarlo --threads``, ``auvcli bench --threads``). The result does not depend on the
thread count (one vehicle per iteration, no reduction).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

import numpy as np

from auvcli.errors import UsageError
from auvcli.vehicle.dynamics import Model

BACKENDS = ("auto", "numpy", "numba")
#: Smallest batch for which ``auto`` picks the compiled kernel.
AUTO_MIN_BATCH = 1
#: Kernel threads when no :func:`numba_threads` block chose a count.
DEFAULT_THREADS = 1
_chosen: list[int] = []  # stack of counts set by numba_threads (innermost last)

PlantFn = Callable[[np.ndarray, np.ndarray, "np.ndarray | None", "np.ndarray | None"], np.ndarray]


def numba_available() -> bool:
    """True when the compiled kernel can be used (numba importable)."""
    try:
        from auvcli.vehicle.dynamics_numba import HAVE_NUMBA
    except ImportError:  # pragma: no cover
        return False
    return bool(HAVE_NUMBA)


def resolve_backend(backend: str, batch_size: int) -> str:
    """The concrete backend (``numpy`` or ``numba``) for ``backend`` at ``batch_size`` runs.

    Raises
    ------
    UsageError
        Unknown backend, or ``numba`` asked for without numba installed.
    """
    if backend not in BACKENDS:
        raise UsageError(f"backend: value {backend!r} not allowed: choose one of {', '.join(BACKENDS)}")
    if backend == "numba":
        if not numba_available():
            raise UsageError("backend: numba is not installed (pip install numba), use backend numpy")
        return "numba"
    if backend == "auto":
        return "numba" if batch_size >= AUTO_MIN_BATCH and numba_available() else "numpy"
    return "numpy"


def _force_map(Mc: np.ndarray, j: int, rows: int) -> np.ndarray:
    """Column ``j`` of the disturbance map as a contiguous ``(rows, 6)`` array."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(Mc)[..., :, j], (rows, 6)))


class _NumpyPlant:
    name = "numpy"

    def __init__(self, model: Model, Mc: np.ndarray | None) -> None:
        self._deriv = model.derivative
        self._m0 = None if Mc is None else Mc[..., :, 0]
        self._m1 = None if Mc is None else Mc[..., :, 1]

    def __call__(self, x, u, current=None, force=None):
        out = self._deriv(x, u, current)
        if force is not None:
            out[:, :6] += force[:, 0, None] * self._m0 + force[:, 1, None] * self._m1
        return out


_ADD_FORCE = None


def _add_force_kernel():
    global _ADD_FORCE
    if _ADD_FORCE is None:
        from auvcli.vehicle.dynamics_numba import cached_njit

        @cached_njit(fastmath=False)
        def add_force(out, force, m0, m1):  # out[i, :6] += f_i0 m0[j] + f_i1 m1[j] (same order as NumPy)
            sj = 1 if m0.shape[0] > 1 else 0
            for i in range(out.shape[0]):
                j = i * sj
                f0 = force[i, 0]
                f1 = force[i, 1]
                for k in range(6):
                    out[i, k] += f0 * m0[j, k] + f1 * m1[j, k]

        _ADD_FORCE = add_force
    return _ADD_FORCE


class _NumbaPlant:
    name = "numba"

    def __init__(self, model: Model, Mc: np.ndarray | None) -> None:
        from auvcli.vehicle.models import for_model

        self._kernel = for_model(model).compiled(model)  # the model's kernel (CompiledDerivative for the NPS AUV II)
        rows = 1 if Mc is None or np.ndim(Mc) == 2 else np.shape(Mc)[0]
        self._m0 = None if Mc is None else _force_map(Mc, 0, rows)
        self._m1 = None if Mc is None else _force_map(Mc, 1, rows)
        self._add = _add_force_kernel() if Mc is not None else None
        self._threads = None if _chosen else DEFAULT_THREADS
        from auvcli.vehicle.dynamics_numba import PARALLEL_MIN_BATCH

        self._parallel_min = int(PARALLEL_MIN_BATCH)
        if self._threads is not None:
            import numba

            self._threads = min(self._threads, numba.config.NUMBA_NUM_THREADS)
            self._get, self._set = numba.get_num_threads, numba.set_num_threads

    def __call__(self, x, u, current=None, force=None):
        if self._threads is None or len(x) < self._parallel_min:
            # below the parallel kernel's batch the thread count does not matter: setting and
            # restoring it costs more than a small batch's derivative
            out = self._kernel(x, u, current)
        else:
            old = self._get()
            self._set(self._threads)
            try:
                out = self._kernel(x, u, current)
            finally:
                self._set(old)
        if force is not None:
            self._add(out, np.ascontiguousarray(force, dtype=float), self._m0, self._m1)
        return out


def plant_derivative(model: Model, batch_size: int, backend: str = "auto",
                     disturbance_map: np.ndarray | None = None) -> PlantFn:
    """The engine's plant right-hand side ``rhs(x, u, current, force) -> x_dot`` (N, 12).

    Parameters
    ----------
    model : Model
        Compiled model (single or batched parameters, batch ``(batch_size,)``).
    batch_size : int
        Number of runs B (chooses the backend under ``auto``).
    backend : {"auto", "numpy", "numba"}
    disturbance_map : ndarray, (6, 2) or (B, 6, 2), optional
        Columns v and r of M^-1: body acceleration per unit sway force / yaw moment. Needed when
        ``force`` is passed.

    Returns
    -------
    callable
        ``rhs(x (B, 12), u (B, 3), current (B, 3) or None, force (B, 2) or None)``; its ``name``
        attribute is the concrete backend.
    """
    name = resolve_backend(backend, batch_size)
    return _NumbaPlant(model, disturbance_map) if name == "numba" else _NumpyPlant(model, disturbance_map)


@contextlib.contextmanager
def numba_threads(n: int | None) -> Iterator[int | None]:
    """Run the block with numba's thread count set to ``n`` (``None``: leave it), then restore it.

    Yields the thread count in effect (``None`` without numba).
    """
    if not numba_available():
        yield None
        return
    import numba

    old = numba.get_num_threads()
    if n is None:
        yield old
        return
    if not 1 <= int(n) <= numba.config.NUMBA_NUM_THREADS:
        raise UsageError(f"--threads: value {n!r} not allowed: must be 1 .. {numba.config.NUMBA_NUM_THREADS}")
    numba.set_num_threads(int(n))
    _chosen.append(int(n))
    try:
        yield int(n)
    finally:
        _chosen.pop()
        numba.set_num_threads(old)
