"""A user's law (:mod:`auvcli.control.user_laws`) as the channel of its plane: compiled, or on the NumPy loop.

:func:`with_user_law` replaces the channel of the law's plane (``yaw`` or ``depth``) of a
:class:`~auvcli.simulate.loop.ClosedLoop` with the user's law around that channel's sliding-mode
base (its states, trim, tracked reference, water-relative velocities: the law's ``e``, ``ref`` and
``u_trim``). The law's equations are the user's function, once:

- compiled (:class:`UserLawChannel`): a small module written from a template (as the fused loop, into
  the cache folder, named by the law file's digest) compiles the law with numba and its channel kernel
  ``step`` = :func:`~.kernels.user_law.user_begin`, the law on run i's scalars, :func:`~.kernels.user_law.user_end`;
- on the NumPy loop when numba cannot compile it (one notice line): :class:`UserLawInputs` (a kernel:
  the same inputs of every run, through the adapter) then :class:`UserLawNumpy`, which calls the law
  once per sample on every run at once (``x`` (12, B), ``e`` (n, B), ``p`` (k, B), ``m`` (memory, B)).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auvcli.control.user_laws import UserLaw, probe, probe_args, quiet_stdout
from auvcli.errors import UsageError
from auvcli.simulate.blocks.control import SlidingModeChannel
from auvcli.simulate.kernel import NOT_COMPILED, Kernel

#: Backend names in a run's JSON (``law_backend``).
COMPILED, NUMPY = "numba-compiled-loop", "numpy-loop"

_STEP = '''"""The channel kernel of the user law {spec} (written by auvcli.simulate.blocks.user_law; do not edit)."""
# law file digest: {digest}
import math

import numba

from auvcli.simulate.blocks.kernels._jit import kernel
from auvcli.simulate.blocks.kernels.user_law import CALL, VALUE, LawNotFinite, state_row, user_begin, user_end
from {base_module} import {base_name} as _base
from {module} import {name} as _user

# m[k] out of range raises; compiled as the fused loop compiles its callees (no reference counting: numba's
# scalar np.where, a dict allocate, and fail here, in the probe, as they would in the loop); not cached on its
# own (its cache, named by the law's file, would outlive these flags): step and probe are, with its code
law = numba.njit(fastmath=False, boundscheck=True, _nrt=False)(getattr(_user, "law", _user))


@kernel
def step({fields}, E, UR, P, M, X, i, t, S, ln, V, io, CW):
    if UR[i, 3] == 0.0:  # a run of the channel's own law
        _base({fields}, i, t, S, ln, V, io, CW)
        return
    utr, ref = user_begin(d0, d1, d2, d3, E, 0, UR, i, S, ln, V, CW)
    UR[i, CALL] = t  # the sample in progress: a raise in the law names it
    state_row(X, i, S, ln)  # x: a C-contiguous row in every loop (the probe's types)
    u = law(t, d1[0], X[i], E[i], ref, utr, P[i], M[i])
    if not math.isfinite(u):
        UR[i, VALUE] = u
        raise LawNotFinite()
    UR[i, CALL] = -1.0
    user_end(d0, d2, UR, i, V, io, u)


@kernel
def probe(t, dt, x, e, ref, utr, p, m, out):
    """The law compiled as ``step`` compiles it (the kernel's flags, the loop's argument types)."""
    out[0] = law(t, dt, x, e, ref, utr, p, m)
'''

_FORMS: dict[tuple, tuple] = {}
_NOTICED: set = set()


def compiled_form(law: UserLaw, n_errors: int, base_step=None, n_fields: int = 5) -> tuple[object | None, str]:
    """The law's channel kernel ``step`` (numba), or ``(None, why)`` when numba cannot compile the law.

    Parameters
    ----------
    law : UserLaw
    n_errors : int
        Length of ``e`` (the plane's states).
    base_step : numba function, optional
        The kernel of the channel the law replaces (its runs where the law is off; default the
        sliding-mode channel's ``law_step``).
    n_fields : int
        The number of its fields (the first four are the sliding-mode record).
    """
    from auvcli.simulate import fused
    from auvcli.vehicle.plant import numba_available

    if base_step is None:
        from auvcli.simulate.blocks.kernels.laws import law_step as base_step
    bm, bn = fused._where(base_step)
    key = (law.module, law.name, law.digest, n_errors, bm, bn, n_fields)
    if key in _FORMS:
        return _FORMS[key]
    if not numba_available():
        return None, "numba is not installed"
    src = _STEP.format(spec=law.spec.replace('"', "'"), digest=law.digest, module=law.module, name=law.name,
                       base_module=bm, base_name=bn, fields=", ".join(f"d{q}" for q in range(n_fields)))
    mod = fused.compiled(src, attr=None)
    try:
        with quiet_stdout():  # numba's print writes to sys.stdout: to stderr, as the law's other prints
            mod.probe(*probe_args(law, n_errors), np.zeros(1))
    except Exception as exc:  # noqa: BLE001 - numba's typing errors run to pages: the first line
        lines = [s.strip() for s in str(exc).splitlines() if s.strip() and not s.lstrip().startswith(("\x1b", "-"))
                 and not s.startswith(("Failed in", "During:", "File "))]
        if len(lines) > 1 and lines[0].endswith(":"):  # "No implementation of ... for signature:" and it
            lines[0] = f"{lines[0]} {lines[1].lstrip('> ')}"
        _FORMS[key] = None, (lines[0] if lines else type(exc).__name__)[:160]
    else:
        _FORMS[key] = mod.step, ""
    return _FORMS[key]


def backend_of(law: UserLaw, n_errors: int) -> str:
    """The loop that flies ``law`` on a plane of ``n_errors`` states: :data:`COMPILED` or :data:`NUMPY`."""
    return COMPILED if compiled_form(law, n_errors)[0] is not None else NUMPY


def loop_backend(loop, flown: str) -> str:
    """The loop that flies ``loop`` with a user's law ``flown`` (:func:`with_user_law`): :data:`NUMPY` also
    for a compiled law when another block (e.g. the linear plant) keeps the whole loop on the NumPy loop."""
    from auvcli.simulate.fused import without_kernel
    from auvcli.vehicle.plant import numba_available

    return flown if flown == NUMPY or (numba_available() and without_kernel(loop) is None) else NUMPY


class _OnPlane:
    """What the blocks of a user law tell of their plane: the base channel's name, modes and eta (the
    metrics' bounds, the result's switching column)."""

    base: SlidingModeChannel

    @property
    def name(self) -> str:
        """Prefix of the signals (the base's)."""
        return self.base.name

    @property
    def mode(self) -> np.ndarray:
        """The base's switching function per run."""
        return self.base.mode

    @property
    def eta(self) -> np.ndarray:
        """The base's reaching-law gain per run."""
        return self.base.eta


@dataclasses.dataclass(frozen=True)
class UserLawChannel(_OnPlane):
    """A user's law on a plane, compiled (module docstring).

    Attributes
    ----------
    channel : object
        The plane's channel as built (a SlidingModeChannel or SlidingLawChannel): it flies the runs where
        ``on`` is False.
    base : SlidingModeChannel
        Its sliding-mode channel: states, trim, tracked reference, water-relative velocities, slot, name.
    law : UserLaw
    on : ndarray of bool, (B,)
        Runs flown by the law.
    """

    channel: object
    base: SlidingModeChannel
    law: UserLaw
    on: np.ndarray
    shared: dict = dataclasses.field(default_factory=dict, compare=False, hash=False, repr=False)

    @property
    def slots(self) -> tuple[int, ...]:
        """Input slots commanded."""
        return self.base.slots

    @staticmethod
    def quiet():
        """The context the loop flies in: the law's prints (numba's print writes to ``sys.stdout``) to stderr."""
        return quiet_stdout()

    def failed(self, exc: BaseException) -> Exception | None:
        """The one-line error when ``exc`` was raised in the law (its file in the traceback), else None."""
        import traceback

        from auvcli.resources import display_path
        from auvcli.simulate.blocks.kernels.user_law import CALL, VALUE, LawNotFinite

        if isinstance(exc, IndexError) and "out of bounds" in str(exc):  # only the user's law is bounds-checked
            return UsageError(f"{self.law.spec}: the law indexed out of range in flight (IndexError: {exc}); "
                              f"allowed: indices below len(x) = 12, len(e) = {len(self.base.states)}, len(p) = "
                              f"{len(self.law.parameters)}, len(m) = memory = {self.law.memory}")
        UR = self.shared.get("UR")
        busy = np.flatnonzero(UR[:, CALL] >= 0.0) if UR is not None else ()
        if len(busy):  # the step marks the law's sample in progress: the raise came from the law
            i = int(busy[np.argmin(UR[busy, CALL])])
            what = (f"returned {UR[i, VALUE]}" if isinstance(exc, LawNotFinite)
                    else f"raised {type(exc).__name__}: {exc}")
            return self.law.in_flight(what, float(UR[i, CALL]))
        if type(exc).__module__.startswith("numba") and self.law.file in str(exc):  # a typing error the probe
            first = next((s.strip() for s in str(exc).splitlines() if s.strip().startswith("No implementation")),
                         str(exc).splitlines()[0] if str(exc) else type(exc).__name__)  # did not meet: one line
            return UsageError(f"law {self.law.name} ({display_path(self.law.file)}): numba cannot compile it in the "
                              f"closed loop ({first[:160]}); allowed: indexing and scalar functions (np.minimum, "
                              "np.maximum, abs, np.sign, math.copysign), no np.where, dict or list")
        if not any(f.filename == self.law.file for f in traceback.extract_tb(exc.__traceback__)):
            return None
        return UsageError(f"{self.law.spec}: the law raised {type(exc).__name__}: {exc} (it must return the fin "
                          "command, rad, on every sample)")

    def kernel(self, kctx) -> Kernel | None:
        """The channel's record, the law's inputs ``E``, ``UR`` (with the runs it flies), parameters ``P``,
        memory ``M`` and the step written for the law around the channel's kernel."""
        k = self.channel.kernel(kctx)
        if k is None:
            return None
        step, _why = compiled_form(self.law, len(self.base.states), k.step, len(k.data))
        inputs = _inputs(self.base, self.law, self.on, kctx.B)
        self.shared["UR"] = inputs[1]  # read by :meth:`failed`
        return Kernel((*k.data, *inputs), step)


def _inputs(base: SlidingModeChannel, law: UserLaw, on: np.ndarray, B: int) -> tuple:
    """``E`` (B, n), ``UR`` (B, NCOL; column 3: the law flies the run, 1.0 / 0.0; CALL: -1), ``P`` (B, k),
    ``M`` (B, memory) and ``X`` (B, 12) of a fresh run (:mod:`.kernels.user_law`)."""
    from auvcli.simulate.blocks.kernels.user_law import CALL, NCOL

    P = np.ascontiguousarray(np.broadcast_to(law.values, (B, len(law.parameters))))
    UR = np.zeros((B, NCOL))
    UR[:, 3] = np.broadcast_to(np.asarray(on, bool), (B,))
    UR[:, CALL] = -1.0
    return np.zeros((B, len(base.states))), UR, P, np.zeros((B, law.memory)), np.zeros((B, 12))


@dataclasses.dataclass(frozen=True)
class UserLawInputs(_OnPlane):
    """The NumPy form's first half, after the plane's channel: a kernel that writes the law's inputs of
    its runs into ``shared`` (module docstring)."""

    base: SlidingModeChannel
    law: UserLaw
    on: np.ndarray
    shared: dict

    @property
    def slots(self) -> tuple[int, ...]:
        """Commands none (:class:`UserLawNumpy` writes the slot)."""
        return ()

    def kernel(self, kctx) -> Kernel | None:
        """The base's record, ``UR`` with the errors (kept in ``shared``) and :func:`prepare_step`."""
        from auvcli.simulate.blocks.kernels.user_law import prepare_step

        k = self.base.kernel(kctx)
        if k is None:
            return None
        _E, UR, P, M, _X = _inputs(self.base, self.law, self.on, kctx.B)
        UR = np.concatenate([UR, np.zeros((kctx.B, len(self.base.states)))], axis=1)  # the errors after
        self.shared.update(UR=UR, P=P, M=M, dt=float(kctx.dt), on=UR[:, 3] != 0.0)
        return Kernel((*k.data[:4], UR), prepare_step)


@dataclasses.dataclass(frozen=True)
class UserLawNumpy(_OnPlane):
    """The NumPy form's second half: the law on every run at once, its command into the slot of its runs."""

    base: SlidingModeChannel
    law: UserLaw
    shared: dict

    @property
    def slots(self) -> tuple[int, ...]:
        """Input slots commanded (the base's)."""
        return self.base.slots

    def kernel(self, kctx) -> object:
        """No compiled form by choice (the law is not numba-compatible; the notice was given)."""
        return NOT_COMPILED

    def start(self, ctx, x0) -> None:
        """No state of its own (the memory is ``shared["M"]``)."""
        return None

    def command(self, t, x, refs, state, cmd, signals) -> None:
        """u = law(t, dt, x^T, e^T, ref, u_trim, P^T, M^T) for every run, the command of the law's runs."""
        from auvcli.simulate.blocks.kernels.user_law import NCOL

        sh = self.shared
        UR, on = sh["UR"], sh["on"]
        with np.errstate(all="ignore"):  # a nan or inf command is the one line below, not NumPy's warnings
            u = self.law.call(float(t), sh["dt"], np.asarray(x).T, UR[:, NCOL:].T, UR[:, 1], UR[:, 0], sh["P"].T,
                              sh["M"].T, flying=True)
        u = np.broadcast_to(np.asarray(u, float), (len(UR),))
        bad = on & ~np.isfinite(u)
        if bad.any():  # at the sample it happens, as the compiled step
            raise self.law.in_flight(f"returned {u[bad][0]}", float(t))
        cmd[on, self.base.slot] = u[on]


def base_of(channel) -> SlidingModeChannel:
    """The sliding-mode channel under ``channel`` (itself, or a SlidingLawChannel's base)."""
    base = getattr(channel, "base", channel)
    if not isinstance(base, SlidingModeChannel):
        raise UsageError(f"channel {getattr(channel, 'name', '?')}: a user law replaces a sliding-mode or state-"
                         f"feedback channel, not a {type(channel).__name__}")
    return base


def with_user_law(loop, law: UserLaw, on: np.ndarray | None = None, notice=None) -> tuple:
    """``loop`` with the channel of ``law.plane`` flown by ``law`` on the runs ``on``, and the backend.

    Parameters
    ----------
    loop : ClosedLoop
    law : UserLaw
    on : ndarray of bool (B,), optional
        Runs flown by the law (default all; the others keep the channel's own law).
    notice : callable, optional
        Takes the one notice line when the law flies on the NumPy loop (default: :func:`auvcli.errors.note`).

    Returns
    -------
    (ClosedLoop, str)
        The loop and :data:`COMPILED` or :data:`NUMPY`.

    Raises
    ------
    UsageError
        The loop has no channel of the law's plane, its plant has not the 12 states of ``x``, or the law fails
        on a sample at trim.
    """
    names = [getattr(c, "name", None) for c in loop.channels]
    if law.plane not in names:
        raise UsageError(f"law {law.spec!r}: plane {law.plane!r} is not flown here (channels: "
                         f"{', '.join(str(n) for n in names)})")
    from auvcli.vehicle.dynamics import STATE_NAMES

    states = tuple(getattr(loop.plant, "state_names", STATE_NAMES))
    if states != tuple(STATE_NAMES):  # the law reads x[0..11]: on fewer states it would index past them
        raise UsageError(f"law {law.spec!r}: reads the 12-state x ({' '.join(STATE_NAMES)}); this plant has the "
                         f"states {' '.join(states)} (--plant linear): fly it on the 6-DOF plant (--plant nonlinear)")
    j = names.index(law.plane)
    channel = loop.channels[j]
    base = base_of(channel)
    on = np.ones(len(loop.labels), bool) if on is None else np.asarray(on, bool)
    probe(law, len(base.states))
    step, why = compiled_form(law, len(base.states))
    if step is not None:
        new: tuple = (UserLawChannel(channel, base, law, on),)
        backend = COMPILED
    else:
        from auvcli.errors import note

        if (law.module, law.name, law.digest) not in _NOTICED:  # once per law and process (every chunk builds one)
            _NOTICED.add((law.module, law.name, law.digest))
            (notice or note)(f"law {law.spec}: numba cannot compile it ({why}): flying the NumPy loop")
        shared: dict = {}
        new = (channel, UserLawInputs(base, law, on, shared), UserLawNumpy(base, law, shared))
        backend = NUMPY
    return dataclasses.replace(loop, channels=(*loop.channels[:j], *new, *loop.channels[j + 1:])), backend


__all__ = ["COMPILED", "NUMPY", "backend_of", "loop_backend", "UserLawChannel", "UserLawInputs", "UserLawNumpy",
           "with_user_law"]
