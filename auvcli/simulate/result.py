"""Result of a batch of closed-loop runs: per-run metrics and (optionally) time series."""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from auvcli.simulate.metrics import METRIC_KEYS, bound_applies, finite_or_none

if TYPE_CHECKING:
    import pandas as pd


@dataclasses.dataclass(frozen=True)
class Trace:
    """Sampled time series of B runs (n samples).

    Attributes
    ----------
    t : ndarray, (n,)
        Sample times, s.
    state : ndarray, (n, B, nx)
        Plant state (12 states of the nonlinear model, or v, r, psi of the linear one), SI.
    state_names : tuple of str
    heading_command : ndarray, (n, B)
        psi_d, rad.
    heading_error : ndarray, (n, B)
        wrap(psi - psi_d), rad.
    rudder_command : ndarray, (n, B)
        Law output (absolute, before saturation), rad.
    rudder_actual : ndarray, (n, B)
        Rudder applied to the plant (after saturation and lag), rad.
    sigma : ndarray, (n, B)
        Sliding variable S^T x_err.
    switching : ndarray, (n, B)
        sat(sigma / phi): tanh(sigma/phi), sign(sigma), or 0 for the linear law.
    """

    t: np.ndarray
    state: np.ndarray
    state_names: tuple[str, ...]
    heading_command: np.ndarray
    heading_error: np.ndarray
    rudder_command: np.ndarray
    rudder_actual: np.ndarray
    sigma: np.ndarray
    switching: np.ndarray


@dataclasses.dataclass(frozen=True)
class SimResult:
    """Closed-loop simulation of a batch of B scenarios.

    Attributes
    ----------
    labels : tuple of str
        One label per run.
    speed : ndarray, (B,)
        Trim speed, m/s.
    switching : tuple of str
        Switching function per run (tanh, sign, linear).
    plant : str
        ``nonlinear`` (6-DOF model) or ``linear`` (the law's yaw-plane model).
    dt, duration : float
        Step and length, s.
    metrics : dict of ndarray (B,)
        See :mod:`auvcli.simulate.metrics`.
    eta : ndarray, (B,)
        Reaching-law gain of each run.
    trace : Trace or None
        Time series when requested.
    law_backend : str or None
        A user's law flew the rudder: the loop that flew it (``numba-compiled-loop`` or ``numpy-loop``).
    law : str or None
        A user's law flew the rudder: its Name (in :meth:`record`, the log's ``run`` record).
    """

    labels: tuple[str, ...]
    speed: np.ndarray
    switching: tuple[str, ...]
    plant: str
    dt: float
    duration: float
    metrics: dict
    eta: np.ndarray
    trace: Trace | None = None
    law_backend: str | None = None
    law: str | None = None

    def __len__(self) -> int:
        return len(self.labels)

    def eq22_holds(self) -> np.ndarray:
        """Eq. 22 with the run's disturbance: eta > ||S|| max ||Delta f|| (||S|| = 1)."""
        return self.eta > self.metrics["delta_f_max"]

    def record(self, i: int = 0) -> dict:
        """JSON-ready metrics of run ``i`` (NaN -> null)."""
        out = {"label": self.labels[i], "plant": self.plant, "speed_mps": float(self.speed[i]),
               "switching": self.switching[i], "dt_s": self.dt, "duration_s": self.duration}
        if self.law is not None:  # a user's law flew the rudder (the switching is its sigma's, of the design)
            out = {**out, "law": self.law}
        for k in METRIC_KEYS:
            v = self.metrics[k][i]
            out[k] = int(v) if k == "rudder_reversals" else finite_or_none(v)
        out["eta"] = float(self.eta[i])
        out["eq22_holds"] = bool(self.eq22_holds()[i])
        out["reaching_time_bound_applies"] = bool(bound_applies(self.metrics["saturation_fraction"][i]))
        out["reaching_time_within_bound"] = self.within_bound(i)
        return out

    def within_bound(self, i: int = 0) -> bool | None:
        """Whether run ``i`` reached the band no later than its disturbed bound (one step of slack: the
        reaching time is sampled at the steps), ``None`` where that bound says nothing: saturated rudder,
        no finite bound (eta <= ||S|| max ||Delta f||) or the band not reached.

        The bound is that of the linear design model with the run's disturbance as Delta f (eq. 22); a
        nonlinear plant's own departure from that model is not in Delta f, so ``False`` is possible and
        means the guarantee does not carry over to the plant flown.
        """
        t_r = float(self.metrics["reaching_time_s"][i])
        bound = float(self.metrics["reaching_time_bound_disturbed_s"][i])
        if not bound_applies(self.metrics["saturation_fraction"][i]) or not math.isfinite(bound):
            return None
        return bool(t_r <= bound + self.dt) if math.isfinite(t_r) else None

    def to_pandas(self) -> pd.DataFrame:
        """Metrics, one row per run."""
        import pandas as pd  # lazy: loading a config (which names these blocks) must not load pandas

        df = pd.DataFrame({"label": list(self.labels), "speed_mps": self.speed,
                           "switching": list(self.switching), "plant": self.plant})
        for k in METRIC_KEYS:
            df[k] = self.metrics[k]
        df["eq22_holds"] = self.eq22_holds()
        return df

    def trace_frame(self, i: int = 0) -> pd.DataFrame:
        """Time series of run ``i`` (needs a trace), indexed by time in s."""
        if self.trace is None:
            raise ValueError("no trace recorded (simulate with trace=True)")
        tr = self.trace
        d = {name: tr.state[:, i, j] for j, name in enumerate(tr.state_names)}
        d.update(heading_command=tr.heading_command[:, i], heading_error=tr.heading_error[:, i],
                 rudder_command=tr.rudder_command[:, i], rudder_actual=tr.rudder_actual[:, i],
                 sigma=tr.sigma[:, i], switching=tr.switching[:, i])
        import pandas as pd

        return pd.DataFrame(d, index=pd.Index(tr.t, name="t_s"))
