"""Test helper: the yaw autopilot's runs, built and flown through the one builder.

:func:`yaw_runs` gathers what differs between B runs (trim rows, law rows, switching, integrator
gains, course and disturbance per run, current, initial state, labels) and :func:`loop_of` /
:func:`fly` pass it to :func:`auvcli.simulate.yaw.yaw_loop` (a :class:`LoopSetup` on
:func:`auvcli.simulate.build.coupled_loop`) and :func:`auvcli.simulate.yaw.yaw_result`. Tests may
replace ``x0`` (any initial state), ``trim`` or ``law`` with :func:`dataclasses.replace`.
(pytest puts ``tests/`` on ``sys.path``: ``from _yaw import yaw_runs, fly``.)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from auvcli.control.smc import SlidingModeLaw
from auvcli.errors import UsageError
from auvcli.simulate.build import RUDDER
from auvcli.simulate.loop import ClosedLoop
from auvcli.simulate.result import SimResult
from auvcli.simulate.scenario import (
    CourseBatch,
    CourseProfile,
    DisturbanceBatch,
    DisturbanceProfile,
    course_batch,
    disturbance_batch,
)
from auvcli.simulate.setup import LoopSetup
from auvcli.simulate.yaw import DEFAULT_DT, DEFAULT_SETTLING_BAND, law_rows, yaw_loop, yaw_result
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import STATE_NAMES, Model, compile_model


@dataclasses.dataclass(frozen=True)
class YawRuns:
    """B runs of the yaw autopilot (see the module note)."""

    params: object
    trim: TrimPoint
    law: SlidingModeLaw
    switching: tuple[str, ...]
    ki: np.ndarray
    course: CourseBatch
    disturbance: DisturbanceBatch
    current_ned: np.ndarray | None
    x0: np.ndarray
    labels: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.trim)

    @property
    def speed(self) -> np.ndarray:
        return self.trim.speed


def yaw_runs(params, tp: TrimPoint, law: SlidingModeLaw, switching: str | Sequence[str], *,
             index: Sequence[int] | None = None, course=None, disturbance=None, current_ned=(0.0, 0.0, 0.0),
             initial_heading: float | np.ndarray = 0.0, ki: float | np.ndarray = 0.0,
             labels: Sequence[str] | None = None) -> YawRuns:
    """Runs j = trim point / law row ``index[j]`` (default j), each with its course and disturbance."""
    idx = np.arange(len(tp)) if index is None else np.asarray(index, int)
    B = len(idx)
    sw = list(switching) if not isinstance(switching, str) else [switching] * B
    trim = tp.select(idx)
    psi0 = np.broadcast_to(np.asarray(initial_heading, float), (B,)).copy()
    x0 = trim.state.copy()
    x0[:, STATE_NAMES.index("psi")] = psi0
    course = CourseProfile() if course is None else course
    disturbance = DisturbanceProfile() if disturbance is None else disturbance
    courses = [course] * B if isinstance(course, CourseProfile) else list(course)
    dists = [disturbance] * B if isinstance(disturbance, DisturbanceProfile) else list(disturbance)
    cur = np.broadcast_to(np.asarray(current_ned, float), (B, 3)).copy()
    if labels is None:
        labels = [f"u0={tp.speed[i]:g} {s}" for i, s in zip(idx, sw, strict=True)]
    return YawRuns(params, trim, law_rows(law, idx), tuple(sw), np.broadcast_to(np.asarray(ki, float), (B,)).copy(),
                   course_batch(courses, psi0), disturbance_batch(dists), cur if np.any(cur) else None, x0,
                   tuple(labels))


def loop_of(runs: YawRuns, *, model: Model | None = None, plant: str = "nonlinear", rudder_saturation: bool = True,
            actuator_lag: bool = False, trace_every: int = 0, settling_band=DEFAULT_SETTLING_BAND,
            reaching_band=None, backend: str = "auto", sway_reference: str = "water") -> tuple[ClosedLoop, np.ndarray]:
    """The runs' closed loop from :func:`yaw_loop` and their initial state ``runs.x0``."""
    if sway_reference not in ("water", "ground"):
        raise UsageError(f"sway_reference: value {sway_reference!r} not allowed: choose water or ground")
    x0 = np.asarray(runs.x0, float)
    setup = LoopSetup(switching=list(runs.switching), yaw_ki=runs.ki, current_ned=runs.current_ned,
                      water_relative=sway_reference == "water", fin_saturation=rudder_saturation,
                      actuator_lag=actuator_lag, fin_slots=(RUDDER,), trace_every=trace_every,
                      initial_heading=x0[:, STATE_NAMES.index("psi")], initial_depth=None, backend=backend,
                      disturbance=runs.disturbance, plant=plant)
    loop, _ = yaw_loop(runs.params, runs.trim, runs.law, course=runs.course, setup=setup, settling_band=settling_band,
                       reaching_band=reaching_band, model=model, labels=runs.labels)
    if plant == "nonlinear":  # the runs' own initial state (any, not only trim with a heading)
        return loop, x0.copy()
    v, r, psi = (STATE_NAMES.index(n) for n in ("v", "r", "psi"))
    return loop, np.stack([x0[:, v] - runs.trim.state[:, v], x0[:, r], x0[:, psi]], -1)


def fly(runs: YawRuns, *, duration: float, dt: float = DEFAULT_DT, trace: bool = False, trace_every: int = 1,
        model: Model | None = None, on_divergence: str = "raise", **loop_options) -> SimResult:
    """Fly the runs (``loop_options``: those of :func:`loop_of`) and return their :class:`SimResult`."""
    if trace_every < 1:
        raise UsageError("trace_every: must be >= 1")
    model = model if model is not None else compile_model(runs.params)
    loop, x0 = loop_of(runs, model=model, trace_every=trace_every if trace else 0, **loop_options)
    return yaw_result(loop, x0, dt=dt, duration=duration, speed=runs.speed, on_divergence=on_divergence)
