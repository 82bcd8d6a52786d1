"""From specs to closed-loop runs: the design study (trim -> plane model -> the one design) -> the yaw loop -> result.

The library side of ``auvcli simulate``: :func:`run_design_and_simulate` takes the vehicle,
the :class:`~auvcli.control.spec.DesignSpec` and the ``[simulation]`` spec (never a config);
no printing, no argument parsing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from auvcli.control import smc
from auvcli.control.design_stage import DesignResult, design_at_speeds
from auvcli.control.spec import DesignSpec
from auvcli.simulate.result import SimResult
from auvcli.simulate.scenario import course_batch
from auvcli.simulate.yaw import law_rows, yaw_loop, yaw_result, yaw_setup
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import Model
from auvcli.vehicle.models import compile_model
from auvcli.vehicle.params import VehicleParams


def fly_manoeuvre(
    params: VehicleParams, tp: TrimPoint, law: smc.SlidingModeLaw, sim, *, switching: str | Sequence[str],
    index: Sequence[int] | None = None, trace_every: int = 0, plant: str = "nonlinear", model: Model | None = None,
    backend: str = "auto", labels: Sequence[str] | None = None, on_divergence: str = "raise",
) -> SimResult:
    """Fly the ``[simulation]`` manoeuvre ``sim`` with the yaw autopilot, run j from trim point ``index[j]``
    (the loop of :func:`manoeuvre_loop`, flown by :func:`auvcli.simulate.yaw.yaw_result`).

    Parameters
    ----------
    params, tp, law, sim, switching, index, trace_every, plant, model, backend, labels
        See :func:`manoeuvre_loop`.
    on_divergence : {"raise", "flag"}
        See :func:`auvcli.simulate.yaw.yaw_result`.

    Returns
    -------
    SimResult
    """
    loop, x0, trim = manoeuvre_loop(params, tp, law, sim, switching=switching, index=index, trace_every=trace_every,
                                    plant=plant, model=model, backend=backend, labels=labels)
    return yaw_result(loop, x0, dt=sim.dt, duration=sim.duration, speed=trim.speed, on_divergence=on_divergence)


def manoeuvre_loop(
    params: VehicleParams, tp: TrimPoint, law: smc.SlidingModeLaw, sim, *, switching: str | Sequence[str],
    index: Sequence[int] | None = None, trace_every: int = 0, plant: str = "nonlinear", model: Model | None = None,
    backend: str = "auto", labels: Sequence[str] | None = None,
) -> tuple:
    """The closed loop of the ``[simulation]`` manoeuvre ``sim`` with the yaw autopilot, run j from trim point
    ``index[j]``.

    Built with the one builder (:func:`auvcli.simulate.build.yaw_loop`). Every run starts at its trim
    state with the manoeuvre's initial heading and flies the manoeuvre's course, disturbance and current.

    Parameters
    ----------
    params : VehicleParams
        Single, or batched (B,).
    tp, law : TrimPoint, SlidingModeLaw
        Operating points and their laws (same length).
    sim : SimulationSection
        Manoeuvre, disturbance, current, integration settings.
    switching : str or sequence of str
        Switching function, one or one per run.
    index : sequence of int, optional
        Operating point of each run (default: run j uses point j).
    trace_every : int
        Keep every n-th sample in the trace (0: no trace).
    plant : {"nonlinear", "linear"}
        The 6-DOF model or the law's plane model.
    model : Model, optional
        Compiled model of ``params``.
    backend : {"auto", "numpy", "numba"}
        Plant derivative backend.
    labels : sequence of str, optional
        Default ``"u0=<speed> <switching>"``.

    Returns
    -------
    tuple
        ``(loop, x0, trim)``: the :class:`~auvcli.simulate.loop.ClosedLoop`, its initial states and the runs'
        trim points.
    """
    idx = np.arange(len(tp)) if index is None else np.asarray(index, int)
    B = len(idx)
    sw = [switching] * B if isinstance(switching, str) else list(switching)
    trim = tp.select(idx)
    psi0 = np.full(B, float(sim.initial_heading))
    setup = yaw_setup(sim, B, switching=sw, current_ned=sim.current_ned, initial_heading=psi0, backend=backend,
                      trace_every=trace_every, plant=plant)
    if labels is None:
        labels = [f"u0={tp.speed[i]:g} {s}" for i, s in zip(idx, sw, strict=True)]
    loop, x0 = yaw_loop(params, trim, law_rows(law, idx), course=course_batch([sim.course] * B, psi0), setup=setup,
                        settling_band=sim.settling_band, reaching_band=sim.reaching_band, model=model, labels=labels)
    return loop, x0, trim


def run_design_and_simulate(
    params: VehicleParams, design: DesignSpec, sim, speeds: Sequence[float], switching: Sequence[str], *,
    plant: str = "nonlinear", trace: bool = False, user_law=None,
) -> tuple[SimResult, DesignResult]:
    """Design at the distinct speeds, then simulate runs (speed_j, switching_j) with the ``sim`` scenario.

    Parameters
    ----------
    params : VehicleParams
        The vehicle (single set).
    design : DesignSpec
        The design's inputs and model source (a source without trim cannot be flown).
    sim : SimulationSection
        Manoeuvre, disturbance, current, integration settings.
    speeds, switching : sequences of equal length B
        Trim speed (m/s) and switching function of each run.
    plant : {"nonlinear", "linear"}
        The 6-DOF model or the law's plane model.
    trace : bool
        Keep the time traces.
    user_law : UserLaw, optional
        A user's yaw law (:mod:`auvcli.control.user_laws`) flies the rudder instead of the designed one
        (:func:`auvcli.simulate.blocks.user_law.with_user_law`; the result's ``law_backend`` names what flew it).

    Returns
    -------
    (SimResult, DesignResult of the distinct speeds, ascending)
    """
    uniq = sorted(set(float(s) for s in speeds))
    des = design_at_speeds(params, uniq, design)
    tp = des.trim if des.trim is not None else trim_for(params, uniq)
    index = [uniq.index(float(s)) for s in speeds]
    if user_law is None:
        return fly_manoeuvre(params, tp, des.law, sim, switching=switching, index=index, plant=plant,
                             trace_every=sim.log_every if trace else 0, model=compile_model(params)), des
    from auvcli.simulate.blocks.user_law import loop_backend, with_user_law

    loop, x0, trim = manoeuvre_loop(params, tp, des.law, sim, switching=switching, index=index, plant=plant,
                                    trace_every=sim.log_every if trace else 0, model=compile_model(params),
                                    labels=[f"u0={float(s):g} {user_law.name}" for s in speeds])
    loop, flown = with_user_law(loop, user_law)
    res = yaw_result(loop, x0, dt=sim.dt, duration=sim.duration, speed=trim.speed)
    return dataclasses.replace(res, law_backend=loop_backend(loop, flown), law=user_law.name), des


def trim_for(params: VehicleParams, speeds: Sequence[float]) -> TrimPoint:
    """Trim points to fly a law designed on a model without trim (e.g. the printed eq. 10)."""
    from auvcli.trim import trim

    return trim(params, np.asarray(speeds, float))
