"""The compiled form of a block: the protocol between a block and the fused loop.

A block that flies compiled has a method ``kernel(kctx) -> Kernel | None`` (None: not this
configuration; the loop then runs in NumPy). It packs its typed parameter record ``data`` (a
tuple of arrays with the run axis first, and scalars) and names numba functions (compiled with
``auvcli.simulate.blocks.kernels._jit.kernel``, numba's ``njit`` works too) that the loop of
:mod:`auvcli.simulate.compiled` calls per run ``i`` and sample, in loop order. The kernels are the
block's only equations: the NumPy loop runs them too, over the rows (:mod:`auvcli.simulate.adapter`,
with ``ln = i`` and ``L = B``). Per-run state
(an integrator, a waypoint index, metric accumulators) is an array of ``data`` with row ``i``.
The signatures by the block's place in the :class:`~auvcli.simulate.loop.ClosedLoop`
(``S[ln]`` is run ``i``'s state (12,), ``refs`` and ``sig`` the reference and signal values by
slot, ``U3`` rows ``ln``, ``L + ln``, ``2 L + ln`` the actuator positions at t, t + h/2, t + h):

Each kernel receives the fields of its ``data`` tuple first, then the loop's arguments (``S[ln]``
is run ``i``'s state (12,), ``V`` the reference and signal values by slot, ``io`` (3, 3) the
inputs at t: command, actual position, saturated (1.0 / 0.0), per slot; ``U3`` rows ``ln``,
``L + ln``, ``2 L + ln`` the actuator positions at t, t + h/2, t + h):

sensor
    ``step(*data, i, t, S, ln, CW, M, MC)``: after the plant's ``at`` (``CW[ln]`` the true current at
    t, ``S[ln]`` the true state), writes its columns of the measured state ``M[ln]`` (12,) and, for
    a velocity log, the measured current ``MC[ln]`` (3,) (before the sensors run, ``M[ln]`` and
    ``MC[ln]`` are copies of ``S[ln]`` and ``CW[ln]``: a column no sensor writes stays true). With
    sensors, references and channels receive ``M`` in the place of ``S`` and ``MC`` in the place of
    ``CW`` (their signatures are unchanged; observers keep the true ``S``); a sensor's ``kernel``
    sets ``kctx.measured``, so a channel knows its ``CW`` is measured. Without sensors the loop is
    the one below, unchanged.
reference
    ``step(*data, i, t, S, ln, V)``: writes its slots of ``V``.
channel
    ``step(*data, i, t, S, ln, V, io, CW)``: writes its slot of the command ``io[0]`` and its
    signals; ``CW[ln]`` is the plant's current at t (the measured current with sensors).
actuator
    ``step(*data, i, io, U3, ln, h)``: the positions at the three stage times from ``io[0]`` (and
    ``io[1]``, ``io[2]``); ``advance(*data, i, U3, ln)`` after the RK4 step.
observer
    ``step(*data, i, k, t, S, ln, V, io, F)`` (``F[ln]`` the disturbance force at t);
    ``Kernel.finish(data) -> dict`` gives its output after the run.
plant
    ``step(*data, i, t, CW, F, row)``: the current and disturbance at time t into row ``row``;
    ``advance(*advance_data, g0, nl, S, sg, U3, CW, F)``: RK4 stage ``sg`` of runs g0 .. g0 + nl - 1
    (see :func:`auvcli.simulate.blocks.kernels.plant.sixdof_deriv`).

The fields are unpacked once, before the time loop, and passed as arguments (numba passes them
borrowed: no reference counting per sample).

Slots are handed out by :class:`KernelContext` in the order the blocks ask (the NumPy loop's
dict order), so a channel finds the reference it tracks and an observer the signal it reads.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

#: What ``kernel(kctx)`` returns when the user chose the block's NumPy form for this run (e.g. a
#: plant with ``backend="numpy"``): the NumPy loop flies, without a notice (None: with one).
NOT_COMPILED = "not compiled (the NumPy form was chosen)"


@dataclasses.dataclass
class KernelContext:
    """What a block's ``kernel`` may know when it packs: the run and the slots so far.

    Attributes
    ----------
    B, dt, n_steps, state_names, current_ned
        As :class:`~auvcli.simulate.loop.LoopContext`.
    x0 : ndarray, (B, nx)
        Initial states.
    u_hold : ndarray, (B, 3)
        Trim inputs.
    names : list of str
        Reference and signal names by slot of ``V`` (the references first: every reference block
        packs before the channels).
    force : bool
        The plant applies a disturbance force (``F`` is written).
    series : object or None
        The plant's time-varying current (``CW`` follows it).
    measured : bool
        A sensor stage runs: channels and references receive the measured state and current.
    lanes_contiguous : bool
        The plant's stage runs the SoA rows across the group: the work arrays of the states, inputs
        and currents (``S``, ``U3``, ``CW``) are Fortran-ordered, the lanes of a block contiguous; else
        C-ordered, each vehicle's row contiguous (what the per-vehicle blocks and the RK4 sums read).
    """

    B: int
    dt: float
    n_steps: int
    state_names: tuple[str, ...]
    current_ned: np.ndarray | None
    x0: np.ndarray
    u_hold: np.ndarray
    names: list = dataclasses.field(default_factory=list)
    force: bool = False
    series: object | None = None
    measured: bool = False
    lanes_contiguous: bool = False

    def index(self, name: str) -> int:
        """Column of state ``name`` (KeyError: the plant has no such state)."""
        if name not in self.state_names:
            raise KeyError(f"state {name!r} not in the plant's states {self.state_names}")
        return self.state_names.index(name)

    def loop_context(self) -> object:
        """The :class:`~auvcli.simulate.loop.LoopContext` of the run (a block's ``start``)."""
        from auvcli.simulate.loop import LoopContext

        return LoopContext(self.B, self.dt, self.n_steps, self.state_names, self.current_ned)

    def write_ref(self, name: str) -> int:
        """Slot of reference ``name`` for a block that writes it (a new one at the end)."""
        return self._slot(name)

    def read_ref(self, name: str) -> int:
        """Slot of reference or signal ``name`` written by an earlier block.

        Raises
        ------
        UsageError
            No earlier block writes it (one line: the name and what is written).
        """
        if name not in self.names:
            from auvcli.errors import UsageError

            raise UsageError(f"closed loop: a block reads {name!r}, which no earlier block writes "
                             f"(written: {', '.join(self.names) or 'nothing'}; references come first, then "
                             "the channels' signals <channel>.error and <channel>.sigma)")
        return self.names.index(name)

    def write_signal(self, name: str) -> int:
        """Slot of signal ``name`` for a channel that writes it (the last writer wins, as a dict)."""
        return self._slot(name)

    read_signal = read_ref

    def _slot(self, name: str) -> int:
        if name not in self.names:
            self.names.append(name)
        return self.names.index(name)


@dataclasses.dataclass(frozen=True)
class Kernel:
    """The compiled form of one block in one run (see the module docstring).

    Attributes
    ----------
    data : tuple
        Typed parameter record and per-run state (arrays, run axis first; scalars).
    step : numba function or None
        Per-sample kernel (the plant's ``at``).
    advance : numba function or None
        Actuator: after the RK4 step; plant: the stage derivative.
    finish : callable or None
        Observers: ``finish(data) -> dict``.
    advance_data : tuple or None
        The fields ``advance`` takes (default: ``data``).
    """

    data: tuple
    step: Callable | None = None
    advance: Callable | None = None
    finish: Callable | None = None
    advance_data: tuple | None = None


def block_kernel(fn: Callable) -> Callable:
    """Decorator: compile ``fn`` as a block kernel (numba, cached on disk and stamped with the sources
    it imports, without reference counting: a kernel writes into the arrays it is given and
    allocates none).

    Parameters
    ----------
    fn : function
        Scalar math on its fields and the loop's arguments (see the module docstring).

    Returns
    -------
    numba dispatcher
    """
    from auvcli.simulate.blocks.kernels._jit import kernel

    return kernel(fn)


def rows(a, B: int, shape=()) -> np.ndarray:
    """``a`` as a C-contiguous, writeable float array of shape ``(B, *shape)`` (broadcast; a copy
    only when ``a`` is not already one).

    Parameters
    ----------
    a : array_like
    B : int
    shape : tuple of int
    """
    a = np.asarray(a, float)
    sh = (B, *shape)
    if a.shape == sh and a.flags.c_contiguous and a.flags.writeable:
        return a
    out = np.empty(sh)
    out[...] = a
    return out

