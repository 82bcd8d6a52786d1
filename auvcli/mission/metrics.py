"""Path-following metrics of B missions from a sampled trace (compute only; rendering elsewhere).

Window of mission b: from t = 0 to its finish time (the time the last waypoint was reached,
or the end of the trace when it was not). Tracking errors (cross-track y_e, vertical-track z_e)
are measured from ``transient`` on; fin activity over the whole window:

- ``*_rms`` = sqrt(mean of e^2 over the samples in the window), ``*_max`` = max |e|;
- fin total variation = sum |delta_{k+1} - delta_k|, fin energy = integral of delta^2 dt
  (trapezoids), each per fin (rudder, stern plane, ...);
- time at the fin limit = sum of h_k over the steps whose starting sample has
  |delta_k| >= limit - :data:`FIN_LIMIT_TOL_RAD` (left rectangles; a lagged fin approaches the clipped
  command only asymptotically, so a fin within the tolerance counts as at the limit), and its fraction
  of the window's duration; NaN without a fin limit;
- fin reversals (the chattering count) = sign changes of the fin rate: the increments
  |delta_{k+1} - delta_k| <= :data:`auvcli.simulate.metrics.REVERSAL_TOL_RAD` are ignored and a reversal
  is an increment whose sign is opposite to the last counted one (the definition of the autopilot's
  ``rudder_reversals`` / ``stern_plane_reversals``);
- time per leg = differences of the waypoint arrival times; time to finish = arrival at the
  last waypoint (NaN when not reached);
- why the run ended (``finish_reason``): ``finished`` (the last waypoint's sphere of acceptance
  was entered), ``duration limit`` (``duration_limit_s`` was reached first; ``end_leg`` is the
  leg then active and ``distance_left`` the distance to its end waypoint plus the legs after it),
  ``missed waypoint`` (the same, but the vehicle had passed the plane normal to the leg at its end
  waypoint outside the sphere: the guidance flies on along the leg's line, more time does not
  help) or ``diverged`` (the state became non-finite at ``diverged_time``; its tracking and fin metrics
  are NaN, as in :func:`auvcli.simulate.simulate`);
- ``min_depth`` = the shallowest recorded depth in the window (< 0: above the surface, which the
  model does not have).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import pandas as pd

from auvcli.simulate.metrics import REVERSAL_TOL_RAD

#: A fin at or beyond ``limit - FIN_LIMIT_TOL_RAD`` (0.06 deg) is at its limit, rad.
FIN_LIMIT_TOL_RAD = 1e-3


@dataclasses.dataclass(frozen=True)
class MissionMetrics:
    """Metrics of B missions (arrays with the batch axis first).

    Attributes
    ----------
    cross_track_rms, cross_track_max : ndarray, (B,)
        m, after the transient.
    vertical_track_rms, vertical_track_max : ndarray, (B,)
        m, after the transient.
    fin_names : tuple of str
    fin_total_variation : ndarray, (B, F)
        rad.
    fin_energy : ndarray, (B, F)
        rad^2 s.
    leg_times : ndarray, (B, N - 1)
        s (NaN for legs not completed or padding).
    finish_time : ndarray, (B,)
        s (NaN when the last waypoint was not reached).
    finished : ndarray of bool, (B,)
    transient : float
        s.
    end_leg : ndarray of int, (B,) or None
        Leg active when the run ended (k: p_k -> p_{k+1}; n - 1 once finished).
    distance_left : ndarray, (B,) or None
        m (0 when finished).
    min_depth : ndarray, (B,) or None
        Shallowest recorded depth in the window, m (< 0: above the surface).
    diverged_time : ndarray, (B,) or None
        s (NaN: the run did not diverge).
    missed : ndarray of bool, (B,) or None
        Unfinished and past the active leg's end waypoint (outside its sphere of acceptance).
    fin_time_at_limit : ndarray, (B, F) or None
        Time with the fin at its limit, s (NaN: no limit given).
    fin_limit_fraction : ndarray, (B, F) or None
        The same as a fraction of the window's duration.
    fin_reversals : ndarray, (B, F) or None
        Sign changes of the fin rate (float: NaN for a diverged run).
    """

    cross_track_rms: np.ndarray
    cross_track_max: np.ndarray
    vertical_track_rms: np.ndarray
    vertical_track_max: np.ndarray
    fin_names: tuple[str, ...]
    fin_total_variation: np.ndarray
    fin_energy: np.ndarray
    leg_times: np.ndarray
    finish_time: np.ndarray
    finished: np.ndarray
    transient: float
    end_leg: np.ndarray | None = None
    distance_left: np.ndarray | None = None
    min_depth: np.ndarray | None = None
    diverged_time: np.ndarray | None = None
    missed: np.ndarray | None = None
    fin_time_at_limit: np.ndarray | None = None
    fin_limit_fraction: np.ndarray | None = None
    fin_reversals: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.finished)

    @property
    def finish_reason(self) -> np.ndarray:
        """Why each run ended: ``finished``, ``duration limit``, ``missed waypoint`` or ``diverged`` (B,) of str."""
        no = np.zeros(len(self), bool)
        gone = no if self.diverged_time is None else np.isfinite(self.diverged_time)
        missed = no if self.missed is None else self.missed
        return np.where(self.finished, "finished", np.where(gone, "diverged", np.where(
            missed, "missed waypoint", "duration limit")))

    def to_pandas(self) -> pd.DataFrame:
        """One row per mission; SI units in the column names."""
        cols = {"finished": self.finished, "finish_time_s": self.finish_time,
                "cross_track_rms_m": self.cross_track_rms, "cross_track_max_m": self.cross_track_max,
                "vertical_track_rms_m": self.vertical_track_rms, "vertical_track_max_m": self.vertical_track_max}
        for j, f in enumerate(self.fin_names):
            cols[f"{f}_total_variation_rad"] = self.fin_total_variation[:, j]
            cols[f"{f}_energy_rad2s"] = self.fin_energy[:, j]
            for key, v in (("time_at_limit_s", self.fin_time_at_limit), ("limit_fraction", self.fin_limit_fraction),
                           ("reversals", self.fin_reversals)):
                if v is not None:
                    cols[f"{f}_{key}"] = v[:, j]
        for j in range(self.leg_times.shape[1]):
            cols[f"leg{j}_time_s"] = self.leg_times[:, j]
        cols["finish_reason"] = self.finish_reason
        for key, v in (("end_leg", self.end_leg), ("distance_left_m", self.distance_left),
                       ("min_depth_m", self.min_depth), ("diverged_time_s", self.diverged_time)):
            if v is not None:
                cols[key] = v
        if self.min_depth is not None:
            cols["above_surface"] = self.min_depth < 0.0
        return pd.DataFrame(cols, index=pd.RangeIndex(len(self), name="mission"))

    def record(self, i: int = 0) -> dict:
        """JSON-ready metrics of mission ``i`` (NaN -> None).

        Parameters
        ----------
        i : int

        Returns
        -------
        dict
        """
        df = self.to_pandas()
        out = {k: _json_value(df[k].iloc[i]) for k in df.columns}
        for k, v in out.items():  # the reversals are counts (accumulated as floats): integers, as in metrics.csv
            if k.endswith("_reversals") and isinstance(v, float) and v.is_integer():
                out[k] = int(v)
        return out


def _json_value(v):
    """A metric as JSON: bool, int, str or float (NaN -> None)."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, str):
        return v
    v = float(v)
    return v if np.isfinite(v) else None


@dataclasses.dataclass(frozen=True, eq=False)
class MissionTrace:
    """What the metrics of B missions are computed from: a trace on a common time grid.

    Attributes
    ----------
    t : ndarray, (T,)
        Sample times, s (increasing).
    cross_track, vertical_track : ndarray, (T, B)
        y_e and z_e, m.
    fins : ndarray, (T, B, F)
        Fin deflections, rad.
    arrival : ndarray, (B, N)
        Waypoint arrival times (``LosState.arrival``; NaN = not reached / padding), s.
    n_waypoints : array of int, (B,)
        Real waypoints per mission.
    fin_names : sequence of str
        Name of every fin column.
    fin_limit : float or ndarray (F,), optional
        Fin saturation, rad (time at the limit; None: not measured).
    """

    t: np.ndarray
    cross_track: np.ndarray
    vertical_track: np.ndarray
    fins: np.ndarray
    arrival: np.ndarray
    n_waypoints: np.ndarray | Sequence[int]
    fin_names: Sequence[str] = ("rudder", "stern_plane")
    fin_limit: float | np.ndarray | None = None


@dataclasses.dataclass(frozen=True, eq=False)
class MissionEnd:
    """Where each of B runs ended (for ``end_leg``, ``distance_left`` and ``missed waypoint``).

    Attributes
    ----------
    leg : ndarray of int, (T, B)
        Active leg at every sample of the :class:`MissionTrace`.
    end_position : ndarray, (B, 3)
        NED position at the end of the run, m.
    waypoints : ndarray, (B, N, 3)
        The missions' waypoints (padded), m.
    """

    leg: np.ndarray
    end_position: np.ndarray
    waypoints: np.ndarray


def time_sum(a: np.ndarray) -> np.ndarray:
    """Sum over the time axis (0) of ``a`` (T, B, ...), each run's series on its own: the series is made
    contiguous and summed pairwise, so a run's sum is the same bytes in any batch (``a.sum(0)`` sums a
    batch of B > 1 row after row and one of B = 1 pairwise: the last bits then depend on the batch).

    Parameters
    ----------
    a : ndarray, (T, ...)

    Returns
    -------
    ndarray, a.shape[1:]
    """
    return np.ascontiguousarray(np.moveaxis(np.asarray(a, float), 0, -1)).sum(-1)


def mission_metrics(trace: MissionTrace, transient: float, *, ended: MissionEnd | None = None,
                    depth_t: np.ndarray | None = None, depth: np.ndarray | None = None,
                    diverged_time: np.ndarray | None = None) -> MissionMetrics:
    """Metrics of B missions from a trace on a common time grid.

    Parameters
    ----------
    trace : MissionTrace
        Times, tracking errors, fins, waypoint arrival times.
    transient : float
        Tracking errors before this time are ignored, s.
    ended : MissionEnd, optional
        Where the runs ended (``end_leg`` and ``distance_left``).
    depth_t, depth : ndarray (T', ) and (T', B), optional
        Recorded times, s, and depths z, m (``min_depth``).
    diverged_time : ndarray, (B,), optional
        Time each run's state became non-finite (NaN: it did not), s.

    Returns
    -------
    MissionMetrics
    """
    t = np.asarray(trace.t, float)
    ye = np.asarray(trace.cross_track, float)
    ze = np.asarray(trace.vertical_track, float)
    d = np.asarray(trace.fins, float)
    arr = np.asarray(trace.arrival, float)
    n = np.asarray(trace.n_waypoints, dtype=int)
    B = ye.shape[1]
    rows = np.arange(B)
    finish = arr[rows, n - 1]
    finished = np.isfinite(finish)
    end = np.where(finished, finish, t[-1])
    window = t[:, None] <= end[None, :]                      # (T, B)
    track = window & (t[:, None] >= transient)
    cnt = track.sum(0)

    def rms_max(e):
        e2 = np.where(track, e * e, 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            rms = np.where(cnt > 0, np.sqrt(time_sum(e2) / np.maximum(cnt, 1)), np.nan)
        mx = np.where(cnt > 0, np.where(track, np.abs(e), 0.0).max(0), np.nan)
        return rms, mx

    y_rms, y_max = rms_max(ye)
    z_rms, z_max = rms_max(ze)
    seg = (window[1:] & window[:-1])[..., None]              # (T-1, B, 1): both ends in the window
    tv = time_sum(np.where(seg, np.abs(np.diff(d, axis=0)), 0.0))
    h = np.diff(t)[:, None, None]
    energy = time_sum(np.where(seg, 0.5 * (d[1:] ** 2 + d[:-1] ** 2) * h, 0.0))
    at_limit, limit_frac = _time_at_limit(d, trace.fin_limit, seg[..., 0], h[..., 0])
    rev = fin_reversals(d, seg[..., 0])
    legs = np.diff(arr, axis=1)
    legs[np.arange(legs.shape[1])[None, :] >= (n - 1)[:, None]] = np.nan
    end_leg = left = min_depth = gone = missed = None
    if ended is not None:
        end_leg = np.asarray(ended.leg)[-1].astype(int)
        wp = np.asarray(ended.waypoints, float)
        seg = np.linalg.norm(np.diff(wp, axis=1), axis=-1)                     # (B, N - 1), 0 on padding
        after = np.where(np.arange(seg.shape[1])[None, :] > end_leg[:, None], seg, 0.0).sum(1)
        nxt = wp[rows, np.minimum(end_leg + 1, wp.shape[1] - 1)]
        rel = np.asarray(ended.end_position, float) - nxt
        left = np.where(finished, 0.0, np.linalg.norm(rel, axis=1) + after)
        # past the plane normal to the active leg at its end waypoint: (p - p_{k+1}) . (p_{k+1} - p_k) > 0
        missed = ~finished & (np.einsum("bi,bi->b", rel, nxt - wp[rows, end_leg]) > 0.0)
    if depth is not None and depth_t is not None:
        z = np.asarray(depth, float)
        inside = np.asarray(depth_t, float)[:, None] <= end[None, :]
        min_depth = np.where(inside, z, np.inf).min(0)
    if diverged_time is not None:
        gone = np.asarray(diverged_time, float)
        bad = np.isfinite(gone)
        y_rms, y_max, z_rms, z_max = (np.where(bad, np.nan, v) for v in (y_rms, y_max, z_rms, z_max))
        tv, energy, at_limit, limit_frac, rev = (np.where(bad[:, None], np.nan, v)
                                                 for v in (tv, energy, at_limit, limit_frac, rev))
    return MissionMetrics(y_rms, y_max, z_rms, z_max, tuple(trace.fin_names), tv, energy, legs, finish, finished,
                          float(transient), end_leg, left, min_depth, gone, missed, at_limit, limit_frac, rev)


def _time_at_limit(d: np.ndarray, limit, seg: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Time at the fin limit (B, F), s, and its fraction of the window (left rectangles; NaN without a limit).

    Parameters
    ----------
    d : ndarray, (T, B, F)
        Fins, rad.
    limit : float, ndarray (F,) or None
        rad.
    seg : ndarray of bool, (T - 1, B)
        Steps inside the window.
    h : ndarray, (T - 1, 1)
        Steps, s.
    """
    nan = np.full(d.shape[1:], np.nan)
    if limit is None:
        return nan, nan.copy()
    lim = np.broadcast_to(np.asarray(limit, float), d.shape[2:])
    at = np.abs(d[:-1]) >= lim - FIN_LIMIT_TOL_RAD                   # (T-1, B, F), the step's starting sample
    w = np.where(seg, h, 0.0)[..., None]                             # (T-1, B, 1)
    time = time_sum(w * at)
    span = time_sum(np.broadcast_to(w, at.shape))
    with np.errstate(invalid="ignore", divide="ignore"):
        return time, np.where(span > 0, time / span, np.nan)


def fin_reversals(d: np.ndarray, seg: np.ndarray | None = None, tol: float = REVERSAL_TOL_RAD) -> np.ndarray:
    """Sign changes of the fin rate (the chattering count), per run and fin.

    An increment ``delta_{k+1} - delta_k`` counts when its size is above ``tol``; a reversal is a
    counted increment whose sign is opposite to the previous counted one (the streaming
    definition of :func:`auvcli.simulate.blocks.kernels._jit.variation`).

    Parameters
    ----------
    d : ndarray, (T, B, F)
        Fins, rad.
    seg : ndarray of bool, (T - 1, B), optional
        Steps counted (default all).
    tol : float
        rad per step.

    Returns
    -------
    ndarray, (B, F)
        float.
    """
    dd = np.diff(np.asarray(d, float), axis=0)
    dk = ((dd > tol).astype(np.int8) - (dd < -tol).astype(np.int8))       # counted increments: +-1, else 0
    if seg is not None:
        dk *= seg[..., None]
    cols = np.ascontiguousarray(dk.reshape(dk.shape[0], -1).T)             # (B * F, T - 1)
    col, k = np.nonzero(cols)                                             # the counted increments, column-major
    v = cols[col, k]
    flip = (v[1:] != v[:-1]) & (col[1:] == col[:-1])                      # opposite to the previous counted one
    return np.bincount(col[1:][flip], minlength=cols.shape[0]).reshape(dk.shape[1:]).astype(float)
