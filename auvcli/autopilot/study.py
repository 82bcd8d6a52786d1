"""The coupled-autopilot study: designs, manoeuvres, cross-coupling, current, feasible speeds.

:func:`design_autopilot` makes the yaw law (``[design]``) and the depth law (``[design.dive]``,
poles scaled with the speed) at each speed; :func:`run_study` flies, in ONE batched loop
(:func:`auvcli.simulate.loop.run`), every (speed, switching function, variant):

``combined``
    the configured course and depth steps at once, both channels on;
``turn`` / ``turn, depth off``
    the course steps only (depth command held), with the depth channel on / off (stern plane
    held at trim): the depth excursion and roll during the turn;
``depth change`` / ``depth change, yaw off``
    the depth steps only, with the yaw channel on / off: the heading excursion;
``combined, current k``
    the combined manoeuvre in the study's k-th constant current (``study_currents``).

A channel "off" is the same channel with K = 0 and g = 0 for that run (its command is then exactly the
trim input), so all variants share one loop. :func:`feasible_speeds` repeats the depth design and a
depth step over a grid of speeds (where is the depth design feasible?), flown with ideal sensors
(the true signals, whatever ``[sensors]`` says): feasibility is a property of the design, which must
not depend on random sensor draws. Everything returns result
objects with ``to_pandas()``; rendering is in :mod:`auvcli.report.autopilot`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from auvcli.autopilot.build import (
    STERN_PLANE,
    coupled_loop,
    depth_metrics,
    heading_metrics,
    step_reference,
)
from auvcli.autopilot.feasibility import Feasibility  # noqa: F401 - re-exported
from auvcli.autopilot.spec import LoopSetup, ManoeuvreSpec
from auvcli.control.design_stage import design_at_speeds
from auvcli.control.smc import SlidingModeLaw, stack_laws
from auvcli.control.spec import DesignSpec
from auvcli.errors import AuvcliError
from auvcli.simulate import law_channels
from auvcli.simulate.blocks import RampReference
from auvcli.simulate.blocks.user_law import with_user_law
from auvcli.simulate.flown import setup_record
from auvcli.simulate.loop import run
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import STATE_NAMES
from auvcli.vehicle.models import compile_model
from auvcli.vehicle.params import VehicleParams

#: Trace decimation of the study (every sample: a decimated trace would alias the sign law's chattering).
TRACE_EVERY = 1
#: The variants of each (speed, switching): (name, course steps?, depth steps?, yaw on?, depth on?,
#: index of the study current or -1); one ``combined, current k`` per study current is added.
VARIANTS: tuple[tuple[str, bool, bool, bool, bool, int], ...] = (
    ("combined", True, True, True, True, -1),
    ("turn", True, False, True, True, -1),
    ("turn, depth off", True, False, True, False, -1),
    ("depth change", False, True, True, True, -1),
    ("depth change, yaw off", False, True, False, True, -1),
)


def variants_of(spec: ManoeuvreSpec) -> tuple[tuple[str, bool, bool, bool, bool, int], ...]:
    """:data:`VARIANTS` plus one ``combined, current k`` (k = 1, 2, ...) per study current.

    Parameters
    ----------
    spec : ManoeuvreSpec
    """
    return VARIANTS + tuple((f"combined, current {k + 1}", True, True, True, True, k)
                            for k in range(len(spec.study_currents)))


@dataclasses.dataclass(frozen=True)
class AutopilotDesign:
    """Yaw and depth laws at a vector of speeds (rows = speeds) and their trim.

    Attributes
    ----------
    speed : ndarray, (N,)
    yaw : SlidingModeLaw
    dive : SlidingModeLaw
    trim : TrimPoint
    yaw_spec : DesignSpec
    dive_specs : tuple of DesignSpec
        The depth spec at each speed (poles scaled).
    """

    speed: np.ndarray
    yaw: SlidingModeLaw
    dive: SlidingModeLaw
    trim: TrimPoint
    yaw_spec: DesignSpec
    dive_specs: tuple[DesignSpec, ...]

    def to_pandas(self) -> pd.DataFrame:
        """One row per speed: depth K, S, g, placed and achieved closed-loop poles."""
        rows = []
        for i, u in enumerate(self.speed):
            r = {"speed_mps": float(u), "dive_plane": self.dive.plane}
            for j, s in enumerate(self.dive.states):
                r[f"dive_K_{s}"] = float(self.dive.K[i, j])
            for j, s in enumerate(self.dive.states):
                r[f"dive_S_{s}"] = float(self.dive.S[i, j])
            r["dive_switching_gain"] = float(self.dive.switching_gain[i])
            r["dive_eta"] = float(self.dive.eta[i])
            r["dive_phi"] = float(self.dive.phi[i])
            r["dive_poles_placed"] = " ".join(f"{p:.4g}" for p in self.dive_specs[i].poles)
            ev = np.sort(np.linalg.eigvals(self.dive.Ac[i]).real)
            r["dive_poles_achieved"] = " ".join(f"{p:.4g}" for p in ev)
            rows.append(r)
        return pd.DataFrame(rows)


def design_autopilot(params: VehicleParams, speeds: Sequence[float], yaw_spec: DesignSpec,
                     dive_spec_at: Callable[[float], DesignSpec]) -> AutopilotDesign:
    """The yaw and depth laws at ``speeds`` (one design call per speed for the depth poles).

    Both planes are linearised about one trim, the yaw design's: solved once over ``speeds``
    (jointly, so a depth law at u agrees with one designed at u alone to the trim solver's
    tolerance, ~1e-9 relative, not bit for bit).

    Parameters
    ----------
    params : VehicleParams
    speeds : sequence of float
        m/s.
    yaw_spec : DesignSpec
        Yaw-plane spec (same at every speed; eta from its rule).
    dive_spec_at : callable
        ``speed -> DesignSpec`` of the diving plane.

    Returns
    -------
    AutopilotDesign

    Raises
    ------
    InfeasibleError
        No trim or no sliding mode at a speed.
    """
    from auvcli.control.design_stage import design_on
    from auvcli.control.pace import pace_spec

    sp = np.asarray(speeds, float)
    yaw = design_at_speeds(params, sp, yaw_spec)
    yaw_spec, s = pace_spec(yaw_spec, yaw.linear)  # never slower than the vehicle's own modes (control.pace)
    if s != 1.0:
        yaw = design_on(yaw.linear, yaw.trim, yaw_spec)
    # both planes linearise the same straight-and-level trim: the yaw design's, not solved again
    tps = [None if yaw.trim is None else yaw.trim.select(np.array([k])) for k in range(len(sp))]
    dives, specs = [], []
    for u, tp in zip(sp, tps, strict=True):
        d = design_at_speeds(params, [float(u)], dive_spec_at(float(u)), trim_points=tp)
        spec_u, s = pace_spec(dive_spec_at(float(u)), d.linear)
        dives.append((d if s == 1.0 else design_on(d.linear, d.trim, spec_u)).law)
        specs.append(spec_u)
    return AutopilotDesign(sp, yaw.law, stack_laws(dives), yaw.trim, yaw_spec, tuple(specs))


@dataclasses.dataclass(frozen=True)
class AutopilotRuns:
    """The flown runs: metrics per run and decimated traces (the whole study is :class:`AutopilotResult`).

    Attributes
    ----------
    runs : pandas.DataFrame
        speed_mps, switching, variant, the heading metrics (``heading_*``: the definitions of
        :mod:`auvcli.simulate.metrics`), the depth metrics
        (:mod:`auvcli.simulate.blocks.depth`), ``roll_max_deg``, ``current_ned_mps``.
    t : ndarray, (n,)
        Trace times, s.
    x : ndarray, (n, B, 12)
        Trace states.
    act : ndarray, (n, B, 3)
        Actual inputs (rad, rad, rad/s).
    psi_d, z_d : ndarray, (n, B)
        References.
    fin_limit : float
        rad.
    design : AutopilotDesign
    spec : ManoeuvreSpec
    loop : dict
        The sensors (None: true signals), navigation filter and fins flown (:func:`auvcli.simulate.flown.setup_record`).
    """

    runs: pd.DataFrame
    t: np.ndarray
    x: np.ndarray
    act: np.ndarray
    psi_d: np.ndarray
    z_d: np.ndarray
    fin_limit: float
    design: AutopilotDesign
    spec: ManoeuvreSpec
    loop: dict = dataclasses.field(default_factory=dict)

    def to_pandas(self) -> pd.DataFrame:
        """The per-run metrics table."""
        return self.runs

    def index(self, speed: float, switching: str, variant: str) -> int:
        """Run index of (speed, switching, variant).

        Parameters
        ----------
        speed : float
        switching : str
        variant : str
        """
        r = self.runs
        u = r["speed_mps"].to_numpy(float)
        # the exact speed flown; a near one (e.g. 0.1 + 0.2 for 0.3) only when no run has the exact value
        near = u == speed if np.any(u == speed) else np.isclose(u, speed, rtol=1e-9, atol=0.0)
        m = near & (r["switching"] == switching).to_numpy() & (r["variant"] == variant).to_numpy()
        hits = np.flatnonzero(m)
        if len(hits) != 1:
            raise KeyError(f"no single run for {speed}, {switching}, {variant}")
        return int(hits[0])

    def value(self, speed: float, switching: str, variant: str, key: str) -> float:
        """Metric ``key`` of one run.

        Parameters
        ----------
        speed : float
        switching : str
        variant : str
        key : str
        """
        return float(self.runs[key].iloc[self.index(speed, switching, variant)])


def run_study(params: VehicleParams, design: AutopilotDesign, spec: ManoeuvreSpec, *,
              variants: Sequence[str] | None = None, backend: str = "auto", users: dict | None = None) -> AutopilotRuns:
    """Fly every (speed, switching, variant) of the study in one batched loop.

    Parameters
    ----------
    params : VehicleParams
    design : AutopilotDesign
        Laws at ``spec.speeds`` (same order).
    spec : ManoeuvreSpec
    variants : sequence of str, optional
        Names of :func:`variants_of` to fly (default all).
    backend : str
        Plant derivative backend.
    users : dict, optional
        Name in ``spec.switching`` -> :class:`~auvcli.control.user_laws.UserLaw`: a user's law flies its
        plane in its runs (tanh on the other plane; trim where the variant turns the plane off).

    Returns
    -------
    AutopilotRuns
    """
    chosen = [v for v in variants_of(spec) if variants is None or v[0] in variants]
    combos = [(i, sw, v) for i in range(len(design.speed)) for sw in spec.switching for v in chosen]
    B = len(combos)
    idx = np.array([c[0] for c in combos])
    yaw_off = np.array([not c[2][3] for c in combos])
    dive_off = np.array([not c[2][4] for c in combos])
    names = [c[1] for c in combos]  # sign / tanh, or ismc / sta (auvcli.simulate.law_channels)
    (yaw_law, dive_law), mixed = law_channels.plane_rows(names, idx, {
        "yaw": (design.yaw, (design.yaw_spec,), yaw_off), "depth": (design.dive, design.dive_specs, dive_off)},
        spec.law_tuning)
    tp = design.trim.select(idx)
    z0 = spec.initial_depth
    psi0 = spec.initial_heading
    course = step_reference("psi_d", psi0, [list(spec.course_steps) if c[2][1] else [] for c in combos], B,
                            angle=True)
    depth = step_reference("z_d", z0, [list(spec.depth_steps) if c[2][2] else [] for c in combos], B)
    refs: list = [course, depth]
    if spec.propeller == "commanded":
        refs.append(RampReference("propeller", tp.inputs[:, 2].copy(), np.full(B, spec.propeller_speed),
                                  spec.propeller_time, 0.0))
    cur = np.array([spec.study_currents[c[2][5]] if c[2][5] >= 0 else spec.current_ned for c in combos], float)
    zb, hb = spec.bands if spec.sensors is not None else (spec.depth_band, spec.heading_band)
    obs = [heading_metrics(course, yaw_law, B, settling_band=hb), depth_metrics(depth, B, settling_band=zb)]
    labels = [f"{design.speed[c[0]]:g} m/s {c[1]} {c[2][0]}" for c in combos]
    model = compile_model(params)
    setup = LoopSetup(switching=law_channels.base_switching(names), propeller=spec.propeller, current_ned=cur,
                      fin_saturation=spec.fin_saturation, actuator_lag=spec.actuator_lag,
                      fin_rate_limit=spec.actuator_lag, trace_every=TRACE_EVERY,
                      initial_heading=psi0, initial_depth=z0, backend=backend, sensors=spec.sensors,
                      sensor_seeds=[i * len(chosen) + chosen.index(v) for i, _sw, v in combos])  # per (speed, variant)
    loop, x0 = coupled_loop(params, tp, yaw_law, dive_law, references=refs, setup=setup, model=model,
                            observers=obs, labels=labels)
    loop = law_channels.wrap_loop(loop, mixed, params.fin_limit)
    flown, users = {}, users or {}
    if any(":" in n and n not in users for n in names):  # a user's law must come loaded (config_laws)
        raise AuvcliError(f"switching: {next(n for n in names if ':' in n and n not in users)} is not loaded")
    for name, law in users.items():
        off = yaw_off if law.plane == "yaw" else dive_off
        loop, be = with_user_law(loop, law, (np.array(names) == name) & ~off)
        flown[name] = {**law.record(), "backend": be}
    n_steps = max(1, int(round(spec.duration / spec.dt)))
    res = run(loop, x0, dt=spec.dt, n_steps=n_steps)
    tr = res.outputs["trace"]
    hm, dm = res.outputs["metrics"], res.outputs["depth_metrics"]
    x = tr["x"]
    roll = np.degrees(np.abs(x[:, :, STATE_NAMES.index("phi")]).max(axis=0))
    rows = []
    for b, (i, sw, v) in enumerate(combos):
        r = {"speed_mps": float(design.speed[i]), "switching": sw, "variant": v[0],
             "yaw_channel": v[3], "depth_channel": v[4],
             "current_ned_mps": " ".join(f"{c:g}" for c in cur[b])}
        for k, val in hm.items():
            r[k if k.startswith("heading_") else f"heading_{k}"] = float(val[b])
        for k, val in dm.items():
            r[k] = float(val[b])
        r["roll_max_deg"] = float(roll[b])
        rows.append(r)
    fin = float(np.asarray(params.fin_limit, float).ravel()[0])
    return AutopilotRuns(pd.DataFrame(rows), tr["t"], x, tr["act"], tr["psi_d"], tr["z_d"], fin, design, spec,
                         loop={**setup_record(params, setup), **({"user_laws": flown} if flown else {})})


def feasible_speeds(params: VehicleParams, speeds: Sequence[float], yaw_spec: DesignSpec,
                    dive_spec_at: Callable[[float], DesignSpec], spec: ManoeuvreSpec, *,
                    max_saturation_fraction: float = 0.2, backend: str = "auto") -> Feasibility:
    """Depth design and a tanh depth step (the study's first depth step) at each speed of a grid.

    A speed is feasible when the trim exists, the design places its poles (Ackermann; S^T b != 0),
    and the nonlinear depth step settles within the depth band with the stern plane saturated for
    less than ``max_saturation_fraction`` of the run. The step flies with ideal sensors (``spec.sensors``
    is ignored): feasibility is a property of the design and must not depend on random sensor draws.

    Parameters
    ----------
    params : VehicleParams
    speeds : sequence of float
        m/s.
    yaw_spec : DesignSpec
    dive_spec_at : callable
    spec : ManoeuvreSpec
    max_saturation_fraction : float
    backend : str

    Returns
    -------
    Feasibility
    """
    rows, ok_speeds = [], []
    for u in speeds:  # one small design per speed (not a hot path)
        r = {"speed_mps": float(u), "trim_ok": True, "design_ok": True, "reason": ""}
        try:
            d = design_autopilot(params, [u], yaw_spec, dive_spec_at)
            ev = np.sort(np.linalg.eigvals(d.dive.Ac[0]).real)
            r["poles_error"] = float(np.abs(ev - np.sort(d.dive_specs[0].poles)).max())
            r["stern_plane_trim_deg"] = math.degrees(float(d.trim.inputs[0, STERN_PLANE]))
            ok_speeds.append((float(u), d))
        except AuvcliError as exc:
            r["design_ok"] = False
            r["trim_ok"] = "trim" not in str(exc).lower() and "propeller" not in str(exc).lower()
            r["reason"] = str(exc)
        rows.append(r)
    z_step = spec.depth_steps[0][1] - spec.initial_depth if spec.depth_steps else 0.0
    if ok_speeds:
        design = AutopilotDesign(
            np.array([u for u, _ in ok_speeds]), stack_laws([d.yaw for _, d in ok_speeds]),
            stack_laws([d.dive for _, d in ok_speeds]), _cat_trim([d.trim for _, d in ok_speeds]), yaw_spec,
            tuple(d.dive_specs[0] for _, d in ok_speeds))
        one = dataclasses.replace(spec, switching=("tanh",), sensors=None)  # ideal sensors: the true signals
        st = run_study(params, design, one, variants=("depth change",), backend=backend).runs
        by = {float(s): row for s, row in zip(st["speed_mps"], st.to_dict("records"), strict=True)}
        for r in rows:
            m = by.get(r["speed_mps"])
            for k in ("depth_settling_time_s", "depth_error_final_m", "depth_overshoot_m", "pitch_max_deg",
                      "stern_plane_saturation_fraction"):
                r[k] = float("nan") if m is None else float(m[k])
    for r in rows:
        sat = r.get("stern_plane_saturation_fraction", float("nan"))
        settled = math.isfinite(r.get("depth_settling_time_s", float("nan")))
        r["feasible"] = bool(r["design_ok"] and settled and sat < max_saturation_fraction)
        if r["design_ok"] and not r["feasible"]:
            r["reason"] = ("depth step not settled" if not settled else
                           f"stern plane saturated {100 * sat:.0f} % of the run")
    cols = ["speed_mps", "trim_ok", "design_ok", "poles_error", "stern_plane_trim_deg", "depth_settling_time_s",
            "depth_error_final_m", "depth_overshoot_m", "pitch_max_deg", "stern_plane_saturation_fraction",
            "feasible", "reason"]
    return Feasibility(pd.DataFrame(rows).reindex(columns=cols), float(z_step), "ideal")


def _cat_trim(tps: Sequence[TrimPoint]) -> TrimPoint:
    return TrimPoint(*(np.concatenate([getattr(t, k) for t in tps]) for k in
                       ("speed", "state", "inputs", "residual_norm", "feasible")),
                     tuple(r for t in tps for r in t.reason),
                     np.concatenate([t.required_propeller for t in tps]))


@dataclasses.dataclass(frozen=True)
class AutopilotResult:
    """Everything ``auvcli autopilot`` computes: the designs, the flown study, the feasible speeds, the checks.

    Attributes
    ----------
    design : AutopilotDesign
        The yaw and depth laws at the study speeds.
    study : AutopilotRuns
        The flown (speed, switching, variant) runs.
    feasibility : Feasibility
        The depth design and step over ``feasibility_speeds_mps``.
    checks : auvcli.autopilot.checks.AutopilotChecks
        The acceptance checks (``checks.all_passed``).
    """

    design: AutopilotDesign
    study: AutopilotRuns
    feasibility: Feasibility
    checks: Any

    def to_pandas(self) -> pd.DataFrame:
        """The per-run metrics table of the study (the report's ``runs.csv``)."""
        return self.study.to_pandas()

    def summary(self) -> dict:
        """The JSON summary the CLI prints with ``--json`` (checks, headline numbers, feasible range)."""
        from auvcli.autopilot.checks import summary

        return summary(self.study, self.feasibility, self.checks)
