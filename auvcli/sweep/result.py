"""The sweep's result: one entry per speed (trim, yaw models, design, closed-loop metrics, feasibility)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from auvcli.control.smc import SlidingModeLaw
from auvcli.control.spec import DesignSpec
from auvcli.linearize import LinearModel
from auvcli.simulate import SimResult
from auvcli.sweep.engine import ENGINE
from auvcli.sweep.spec import SweepSection
from auvcli.trim import TrimPoint

#: Yaw-plane entries reported per model: (column stem, row, col) of A and b.
A_ENTRIES = (("A_vv", 0, 0), ("A_vr", 0, 1), ("A_rv", 1, 0), ("A_rr", 1, 1))
B_ENTRIES = (("b_v", 0), ("b_r", 1))


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """Everything the sweep computed, one entry per speed (leading axis N).

    Attributes
    ----------
    speed : ndarray (N,)
        Speeds, m/s.
    trim : TrimPoint
    numeric, analytic : LinearModel
        Yaw-plane models (v, r, psi; rudder).
    law : SlidingModeLaw
        The design of every speed (NaN rows where the design failed).
    design_reason : tuple of str
        Why a design failed ("" when it did not).
    sim : SimResult
        Closed-loop metrics of every speed (one batch of the project's engine).
    feasible : ndarray of bool (N,)
    reason : tuple of str
    inputs : DesignSpec
        The design every speed got.
    manoeuvre : SimulationSection
        The ``[simulation]`` manoeuvre every speed flew.
    spec : SweepSection
        The sweep's spec: feasibility thresholds used (:attr:`max_saturation_fraction`,
        :attr:`course_tolerance`) and the gain-scheduling manoeuvre (``spec.schedule``).
    dive : pandas.DataFrame or None
        Diving-plane design columns per speed (:func:`auvcli.autopilot.design.dive_columns`;
        appended to :meth:`to_pandas`), None when the sweep was run without a depth design.
    """

    speed: np.ndarray
    trim: TrimPoint
    numeric: LinearModel
    analytic: LinearModel
    law: SlidingModeLaw
    design_reason: tuple[str, ...]
    sim: SimResult
    feasible: np.ndarray
    reason: tuple[str, ...]
    inputs: DesignSpec
    manoeuvre: object
    spec: SweepSection
    dive: pd.DataFrame | None = None

    def __len__(self) -> int:
        return len(self.speed)

    @property
    def max_saturation_fraction(self) -> float:
        """Saturation share above which a speed is infeasible (from :attr:`spec`)."""
        return self.spec.max_saturation_fraction

    @property
    def course_tolerance(self) -> float:
        """Final heading error above which the course counts as not reached, rad (from :attr:`spec`)."""
        return self.spec.course_tolerance

    def open_loop_poles(self, which: str = "numeric") -> np.ndarray:
        """Eigenvalues of the yaw-plane A, sorted by real part (descending), (N, 3) complex."""
        A = (self.numeric if which == "numeric" else self.analytic).A
        ok = np.isfinite(A).all(axis=(-2, -1))  # a vehicle model without this model: NaN rows
        if ok.all():
            ev = np.linalg.eigvals(A)
        else:
            ev = np.full(A.shape[:-1], np.nan + 0j)
            ev[ok] = np.linalg.eigvals(A[ok])
        key = np.lexsort((ev.imag, -ev.real), axis=-1)
        return np.take_along_axis(ev, key, axis=-1)

    def to_pandas(self) -> pd.DataFrame:
        """One row per speed: trim, A and b, gains, poles, metrics, flags.

        ``A_vv, A_vr, A_rv, A_rr, b_v, b_r`` are the yaw-plane entries of the model the design
        used (``inputs.model``; analytic or numeric); ``<entry>_numeric`` and ``<entry>_analytic`` are both models.
        """
        tp, law = self.trim, self.law
        cols: dict[str, object] = {
            "speed_mps": self.speed,
            "propeller_rpm": tp.propeller_rpm,
            "feasible": self.feasible,
            "reason": list(self.reason),
            "trim_feasible": tp.feasible,
            "rudder_trim_rad": tp.inputs[:, 0],
            "stern_plane_trim_rad": tp.inputs[:, 1],
            "theta_trim_rad": tp.state[:, 10],
            "trim_residual_norm": tp.residual_norm,
        }
        dm = self.analytic if self.inputs.model.name == "analytic" else self.numeric
        for name, i, j in A_ENTRIES:  # the design model's entries, unsuffixed (issue 5's column names)
            cols[name] = dm.A[:, i, j]
        for name, i in B_ENTRIES:
            cols[name] = dm.B[:, i, 0]
        for lm in (self.numeric, self.analytic):
            for name, i, j in A_ENTRIES:
                cols[f"{name}_{lm.method}"] = lm.A[:, i, j]
            for name, i in B_ENTRIES:
                cols[f"{name}_{lm.method}"] = lm.B[:, i, 0]
        for k, s in enumerate(law.states):
            cols[f"K_{s}"] = law.K[:, k]
        for k, s in enumerate(law.states):
            cols[f"S_{s}"] = law.S[:, k]
        cols["S_dot_b"] = law.S_dot_b
        cols["switching_gain"] = law.switching_gain
        cols["eta"] = law.eta
        cols["phi"] = law.phi
        for which in ("numeric", "analytic"):
            ev = self.open_loop_poles(which)
            for k in range(3):
                cols[f"ol_pole{k + 1}_re_{which}"] = ev[:, k].real
                cols[f"ol_pole{k + 1}_im_{which}"] = ev[:, k].imag
        for key, val in self.sim.metrics.items():
            cols[key] = val
        if self.dive is not None:  # the diving-plane columns come last (existing columns unchanged)
            for key in self.dive.columns:
                cols[key] = self.dive[key].to_numpy()
        return pd.DataFrame(cols)

    def summary(self) -> dict:
        """JSON-ready summary (settings and counts; rows come from :meth:`to_pandas`)."""
        return {
            "speeds": self.speed.tolist(),
            "n_speeds": len(self),
            "n_feasible": int(self.feasible.sum()),
            "infeasible_speeds_mps": self.speed[~self.feasible].tolist(),
            "design": {"poles": list(self.inputs.poles), "eta_rule": self.inputs.eta.text,
                       "phi": self.inputs.phi, "source": self.inputs.source, "model": self.inputs.model.name},
            "manoeuvre": manoeuvre_record(self.manoeuvre),
            "feasibility": {"max_saturation_fraction": self.max_saturation_fraction,
                            "course_tolerance_deg": _deg(self.course_tolerance)},
            "engine": ENGINE,
        }


def _deg(x) -> float:
    """Radians to degrees, rounded to 9 decimals (30 deg, not 29.999999999999996)."""
    return round(float(np.degrees(x)), 9)


def manoeuvre_record(man) -> dict:
    """JSON-ready description of a ``[simulation]`` manoeuvre (degrees rounded to 1e-9)."""
    c = man.course
    return {"duration_s": man.duration, "dt_s": man.dt, "switching": man.switching,
            "initial_heading_deg": _deg(man.initial_heading),
            "course_times_s": list(c.times_s), "course_deg": [_deg(h) for h in c.headings_rad],
            "disturbance": dataclasses.asdict(man.disturbance), "current_ned_mps": list(man.current_ned),
            "actuator_lag": man.actuator_lag, "rudder_saturation": man.rudder_saturation,
            "settling_band_deg": _deg(man.settling_band)}
