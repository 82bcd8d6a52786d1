"""Monte Carlo of the coupled autopilot: the same random vehicles as ``auvcli montecarlo``.

The yaw law ([design]) and the depth law ([design.dive]) are designed on the NOMINAL model at
the Monte Carlo speed; each sample (:func:`auvcli.montecarlo.sampling.draw`, same seed -> the
same samples as the yaw-only study) flies the ``[autopilot]`` combined manoeuvre (its course
and depth steps) with its own current and initial heading error, under ``sign`` and ``tanh``,
in ONE batch (streaming metrics, no trace). Success per channel:

- heading: |final heading error| <= ``heading_tolerance`` and rudder saturated < the limit;
- depth: |final depth error| <= the depth band of ``[autopilot]`` and stern plane saturated
  < the same limit.

Chattering metrics of both channels: rudder and stern-plane total variation, reversals, energy.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pandas as pd

from auvcli.autopilot.build import coupled_loop, depth_metrics, heading_metrics, step_reference
from auvcli.autopilot.spec import LoopSetup
from auvcli.autopilot.study import ManoeuvreSpec, design_autopilot
from auvcli.control.spec import DesignSpec
from auvcli.montecarlo.run import trim_samples
from auvcli.montecarlo.sampling import Samples, draw
from auvcli.montecarlo.spec import MonteCarloSection
from auvcli.simulate.loop import run
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import compile_model
from auvcli.vehicle.params import VehicleParams

#: Laws flown on the same samples.
COUPLED_LAWS = ("sign", "tanh")


@dataclasses.dataclass(frozen=True)
class CoupledMonteCarloResult:
    """Per (sample, law) metrics of the coupled autopilot.

    Attributes
    ----------
    table : pandas.DataFrame
        sample, law, the factors, current, heading metrics (``heading_*``), depth metrics,
        heading_success, depth_success, success.
    samples : Samples
    spec : MonteCarloSection
    manoeuvre : ManoeuvreSpec
    diverged : int
        Runs whose state became non-finite (their metrics are NaN, counted as failures).
    """

    table: pd.DataFrame
    samples: Samples
    spec: MonteCarloSection
    manoeuvre: ManoeuvreSpec
    diverged: int

    def __len__(self) -> int:
        return len(self.samples)

    def to_pandas(self) -> pd.DataFrame:
        """The per-run table."""
        return self.table

    def summary(self) -> dict:
        """JSON-ready success rates and metric medians per law."""
        out: dict = {"autopilot": "coupled", "samples": len(self), "seed": self.samples.seed,
                     "speed_mps": self.spec.speed, "diverged_runs": self.diverged,
                     "heading_tolerance_deg": math.degrees(self.spec.heading_tolerance),
                     "depth_tolerance_m": self.manoeuvre.depth_band,
                     "max_saturation_fraction": self.spec.max_saturation_fraction, "laws": {}}
        keys = ("heading_settling_time_s", "heading_error_final_deg", "heading_rudder_total_variation_rad",
                "heading_rudder_reversals", "heading_control_energy", "depth_settling_time_s", "depth_error_final_m",
                "depth_error_max_m", "stern_plane_total_variation_rad", "stern_plane_reversals",
                "stern_plane_energy", "pitch_max_deg")
        for law in COUPLED_LAWS:
            t = self.table[self.table["law"] == law]
            med = {}
            for k in keys:
                v = t[k].to_numpy(float)
                v = v[np.isfinite(v)]
                med[k] = float(np.median(v)) if v.size else None
            out["laws"][law] = {"heading_success_rate": float(t["heading_success"].mean()),
                                "depth_success_rate": float(t["depth_success"].mean()),
                                "success_rate": float(t["success"].mean()), "median": med}
        return out


def run_coupled_montecarlo(params: VehicleParams, yaw_spec: DesignSpec, dive_spec_at: Callable[[float], DesignSpec],
                           spec: MonteCarloSection, manoeuvre: ManoeuvreSpec, *,
                           backend: str = "auto") -> CoupledMonteCarloResult:
    """Run the coupled-autopilot Monte Carlo.

    Parameters
    ----------
    params : VehicleParams
        Nominal vehicle (single set).
    yaw_spec : DesignSpec
    dive_spec_at : callable
        ``speed -> DesignSpec`` of the depth law.
    spec : MonteCarloSection
        Samples, seed, speed, uncertainty, tolerances.
    manoeuvre : ManoeuvreSpec
        The ``[autopilot]`` manoeuvre (course and depth steps, duration, bands).
    backend : str

    Returns
    -------
    CoupledMonteCarloResult
    """
    des = design_autopilot(params, [spec.speed], yaw_spec, dive_spec_at)
    samples = draw(params, spec)
    n = len(samples)
    model = compile_model(samples.params)
    x_trim, u_trim, _, _ = trim_samples(samples, des.trim, spec.speed, model)
    L = len(COUPLED_LAWS)
    B = L * n
    laws = np.repeat(np.arange(L), n)
    sample = np.tile(np.arange(n), L)
    tp = TrimPoint(np.full(B, spec.speed), x_trim[sample], u_trim[sample], np.zeros(B), np.ones(B, bool),
                   ("",) * B, u_trim[sample, 2].copy())
    psi_ref0 = manoeuvre.initial_heading
    course = step_reference("psi_d", psi_ref0, list(manoeuvre.course_steps), B, angle=True)
    depth = step_reference("z_d", manoeuvre.initial_depth, list(manoeuvre.depth_steps), B)
    obs = [heading_metrics(course, des.yaw, B, settling_band=manoeuvre.heading_band),
           depth_metrics(depth, B, settling_band=manoeuvre.depth_band)]
    p = samples.params.select(sample)
    setup = LoopSetup(switching=[COUPLED_LAWS[j] for j in laws], current_ned=samples.current_ned[sample],
                      fin_saturation=manoeuvre.fin_saturation, actuator_lag=manoeuvre.actuator_lag,
                      initial_heading=psi_ref0 + samples.heading_error0[sample],
                      initial_depth=manoeuvre.initial_depth, backend=backend)
    loop, x0 = coupled_loop(p, tp, des.yaw, des.dive, references=(course, depth), setup=setup,
                            model=compile_model(p), observers=obs,
                            labels=[f"sample {i} {COUPLED_LAWS[j]}" for i, j in zip(sample, laws, strict=True)])
    n_steps = max(1, int(round(manoeuvre.duration / manoeuvre.dt)))
    res = run(loop, x0, dt=manoeuvre.dt, n_steps=n_steps, on_divergence="flag")
    gone = np.isfinite(res.diverged_time)
    cols: dict = {"sample": sample, "law": [COUPLED_LAWS[j] for j in laws]}
    fac = samples.factors.iloc[sample].reset_index(drop=True)
    for c in fac.columns:
        cols[c] = fac[c].to_numpy()
    for k in range(3):
        cols[f"current_{'ned'[k]}_mps"] = samples.current_ned[sample, k]
    cols["heading_error0_deg"] = np.degrees(samples.heading_error0[sample])
    for k, v in res.outputs["metrics"].items():
        cols[k if k.startswith("heading_") else f"heading_{k}"] = np.where(gone, np.nan, v.astype(float))
    for k, v in res.outputs["depth_metrics"].items():
        cols[k] = np.where(gone, np.nan, v.astype(float))
    cols["diverged_time_s"] = res.diverged_time
    df = pd.DataFrame(cols)
    with np.errstate(invalid="ignore"):
        hs = ((np.abs(df["heading_error_final_deg"]) <= math.degrees(spec.heading_tolerance))
              & (df["heading_saturation_fraction"] < spec.max_saturation_fraction))
        ds = ((np.abs(df["depth_error_final_m"]) <= manoeuvre.depth_band)
              & (df["stern_plane_saturation_fraction"] < spec.max_saturation_fraction))
    df["heading_success"] = hs.to_numpy(bool)
    df["depth_success"] = ds.to_numpy(bool)
    df["success"] = df["heading_success"] & df["depth_success"]
    return CoupledMonteCarloResult(df, samples, spec, manoeuvre, int(gone.sum()))
