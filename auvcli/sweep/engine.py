"""The sweep's closed-loop simulation: all speeds in ONE batch call of the project's engine.

Uses :func:`auvcli.simulate.pipeline.fly_manoeuvre` (the one loop builder and time loop) with
the config's ``[simulation]`` manoeuvre (course command, disturbance, current, switching,
saturation, lag). One run per speed, each under its own law.

Speeds whose trim needs more than the propeller limit are flown with the propeller at the
limit (the actuator cannot do more), so they decelerate towards the fastest feasible trim;
their rows are flagged by the trim reason anyway.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auvcli.control.smc import SlidingModeLaw
from auvcli.simulate.pipeline import fly_manoeuvre
from auvcli.simulate.result import SimResult
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import Model
from auvcli.vehicle.params import VehicleParams

ENGINE = "auvcli.simulate (one batch of all speeds)"


def clip_propeller(params: VehicleParams, tp: TrimPoint) -> TrimPoint:
    """``tp`` with the propeller input limited to the vehicle's propeller limit."""
    inputs = tp.inputs.copy()
    inputs[:, 2] = np.minimum(inputs[:, 2], float(params.propeller_limit))
    return dataclasses.replace(tp, inputs=inputs)


def simulate_sweep(params: VehicleParams, model: Model, law: SlidingModeLaw, tp: TrimPoint,
                   sim_section) -> SimResult:
    """Fly the ``[simulation]`` manoeuvre at every trim point of ``tp`` under its own law.

    Parameters
    ----------
    params : VehicleParams
    model : Model
        Compiled model of ``params``.
    law : SlidingModeLaw
        One law per speed (same order as ``tp``).
    tp : TrimPoint
        Initial trim states and inputs.
    sim_section : SimulationSection
        The manoeuvre.

    Returns
    -------
    SimResult
        Metrics of every speed (no trace).
    """
    return fly_manoeuvre(params, clip_propeller(params, tp), law, sim_section, switching=sim_section.switching,
                         model=model, labels=[f"u0={u:g}" for u in tp.speed], on_divergence="flag")
