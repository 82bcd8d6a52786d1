"""From a config to closed-loop runs: trim -> numeric linearisation -> yaw law -> batch.

The library side of ``auvcli simulate``: no printing, no argument parsing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from auvcli.control import smc
from auvcli.errors import UsageError
from auvcli.linearize import analytic_yaw, numeric
from auvcli.paper import published
from auvcli.paper.published import PAPER_ETA, PAPER_PHI, PAPER_POLES, PAPER_SPEEDS
from auvcli.simulate.engine import ControllerBatch, ScenarioBatch, simulate
from auvcli.simulate.result import SimResult
from auvcli.simulate.scenario import (
    CourseProfile,
    DisturbanceProfile,
    course_batch,
    disturbance_batch,
)
from auvcli.trim import TrimPoint, trim
from auvcli.vehicle.dynamics import compile_model
from auvcli.vehicle.params import VehicleParams


@dataclasses.dataclass(frozen=True)
class DesignInputs:
    """Poles, eta, phi and design model of the sliding-mode design for each speed."""

    poles: tuple[float, float, float]
    eta: np.ndarray
    phi: np.ndarray
    source: str
    model: str = "numeric"


def paper_eta(speed: float) -> float:
    """The paper's reaching gain: eta = 0.002 at 0.75 m/s, 0.004 at 1.5 m/s, i.e. proportional to u0."""
    for s, e in PAPER_ETA.items():
        if abs(speed - s) < 1e-12:
            return float(e)
    s0 = min(PAPER_ETA)
    return float(PAPER_ETA[s0] * speed / s0)


def design_inputs(cfg, speeds: Sequence[float]) -> DesignInputs:
    """Design inputs from the config's ``[design]`` section (the paper's when there is none).

    Parameters
    ----------
    cfg : Config or None
    speeds : sequence of float, m/s
    """
    sp = [float(s) for s in speeds]
    sections = getattr(cfg, "sections", {}) if cfg is not None else {}
    if "design" in sections:
        sec = cfg.section("design")
        eta = np.atleast_1d(np.asarray(sec.eta_for(np.asarray(sp)), float))
        return DesignInputs(tuple(sec.poles), eta, np.full(len(sp), float(sec.phi)),
                            f"config [design]: {sec.eta_rule_text}, phi = {sec.phi:g}", sec.model)
    return DesignInputs(tuple(PAPER_POLES), np.array([paper_eta(s) for s in sp]), np.full(len(sp), PAPER_PHI),
                        "paper (eta = 0.002 u0 / 0.75, phi = 0.01)")


def design_laws(
    params: VehicleParams, speeds: Sequence[float], di: DesignInputs,
) -> tuple[TrimPoint, smc.SlidingModeLaw]:
    """Trim, then the yaw design model (``di.model``) and the sliding-mode design at each speed.

    ``numeric``: linearisation of the full model at trim; ``analytic``: eqs. 7-9;
    ``printed-eq10``: the paper's printed eq. 10 (0.75 m/s only).
    """
    tp = trim(params, np.asarray(speeds, float))
    if di.model == "analytic":
        lm = analytic_yaw(params, tp.speed)
        A, b = lm.A, lm.B[..., 0]
    elif di.model == "printed-eq10":
        if not np.allclose(tp.speed, PAPER_SPEEDS[0]):
            raise UsageError(f"design model printed-eq10 is only valid at {PAPER_SPEEDS[0]:g} m/s, "
                             f"got {tp.speed.tolist()}")
        A = np.broadcast_to(published.matrix("eq10.A"), (len(tp), 3, 3))
        b = np.broadcast_to(published.vector("eq10.b"), (len(tp), 3))
    else:
        lm = numeric(params, tp).yaw()
        A, b = lm.A, lm.B[..., 0]
    law = smc.design(A, b, poles=di.poles, eta=di.eta, phi=di.phi, speed=tp.speed)
    return tp, law


def build_batch(
    params: VehicleParams, tp: TrimPoint, law: smc.SlidingModeLaw, switching: Sequence[str], *,
    index: Sequence[int] | None = None, course: CourseProfile | Sequence[CourseProfile] | None = None,
    disturbance: DisturbanceProfile | Sequence[DisturbanceProfile] | None = None,
    current_ned=(0.0, 0.0, 0.0), initial_heading: float | np.ndarray = 0.0, ki: float | np.ndarray = 0.0,
    labels: Sequence[str] | None = None,
) -> ScenarioBatch:
    """A :class:`ScenarioBatch` from trim points and laws (row ``index[j]`` for run j).

    Parameters
    ----------
    params : VehicleParams
        Single, or batched (B,).
    tp, law : TrimPoint, SlidingModeLaw
        Operating points and their laws (same length).
    switching : sequence of str, length B
        Switching function per run.
    index : sequence of int, optional
        Operating point of each run (default: run j uses point j).
    course, disturbance : profile or sequence of profiles, optional
        Default: a 30 deg step at 5 s; no disturbance.
    current_ned : array_like, (3,) or (B, 3)
    initial_heading : float or array_like (B,), rad
    ki : float or array_like (B,)
        Heading-integrator gain.
    labels : sequence of str, optional
    """
    idx = np.arange(len(tp)) if index is None else np.asarray(index, int)
    B = len(idx)
    sw = list(switching) if not isinstance(switching, str) else [switching] * B
    ctl = ControllerBatch.from_law(law, sw, idx, ki)
    x0 = tp.state[idx].copy()
    psi0 = np.broadcast_to(np.asarray(initial_heading, float), (B,)).copy()
    x0[:, 11] = psi0
    course = CourseProfile() if course is None else course
    disturbance = DisturbanceProfile() if disturbance is None else disturbance
    courses = [course] * B if isinstance(course, CourseProfile) else list(course)
    dists = [disturbance] * B if isinstance(disturbance, DisturbanceProfile) else list(disturbance)
    cur = np.broadcast_to(np.asarray(current_ned, float), (B, 3)).copy()
    if labels is None:
        labels = [f"u0={tp.speed[i]:g} {s}" for i, s in zip(idx, sw, strict=True)]
    return ScenarioBatch(params, tp.speed[idx].copy(), x0, tp.state[idx].copy(), tp.inputs[idx].copy(), ctl,
                         course_batch(courses, psi0), disturbance_batch(dists), cur if np.any(cur) else None,
                         tuple(labels))


def run_from_config(
    cfg, speeds: Sequence[float], switching: Sequence[str], *, plant: str = "nonlinear", trace: bool = False,
    section=None,
) -> tuple[SimResult, smc.SlidingModeLaw, DesignInputs]:
    """Simulate runs (speed_j, switching_j) with the config's ``[simulation]`` scenario.

    Parameters
    ----------
    cfg : Config
    speeds, switching : sequences of equal length B
    plant : {"nonlinear", "linear"}
    trace : bool
    section : SimulationSection, optional
        Overrides ``cfg.section("simulation")``.

    Returns
    -------
    (SimResult, SlidingModeLaw of the distinct speeds, DesignInputs)
    """
    sim = section if section is not None else cfg.section("simulation")
    params = cfg.vehicle.load()
    uniq = sorted(set(float(s) for s in speeds))
    di = design_inputs(cfg, uniq)
    tp, law = design_laws(params, uniq, di)
    index = [uniq.index(float(s)) for s in speeds]
    batch = build_batch(params, tp, law, switching, index=index, course=sim.course, disturbance=sim.disturbance,
                        current_ned=sim.current_ned, initial_heading=sim.initial_heading)
    res = simulate(batch, **sim.engine_options(), plant=plant, trace=trace, trace_every=sim.log_every,
                   model=compile_model(params))
    return res, law, di
