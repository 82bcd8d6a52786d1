"""The result of flying missions (:func:`auvcli.mission.run.run_follow`): metrics, arrivals, traces."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from auvcli.mission.metrics import MissionMetrics
from auvcli.mission.spec import MissionSpec

#: A run "lost its track" (:meth:`FollowResult.lost_track`) when its track error exceeds this many acceptance
#: radii and this many times its mission's longest leg: a near miss of a waypoint, or a leg steeper than the
#: vehicle can dive, leaves it within about a leg of its track (e.g. 154 m off a 90 m leg at 89 deg); a law
#: that drives it away goes farther (a wrong-signed depth law: 4-5 legs). The warnings then blame the law.
LOST_TRACK_RADII, LOST_TRACK_LEGS = 10.0, 2.0
#: Per-fin metrics summarised per law (suffixes of the ``<fin>_...`` columns of ``to_pandas``).
FIN_SUMMARY = ("total_variation_rad", "energy_rad2s", "time_at_limit_s", "limit_fraction", "reversals")
#: Tracking metrics summarised per law.
TRACK_SUMMARY = ("cross_track_rms_m", "cross_track_max_m", "vertical_track_rms_m", "vertical_track_max_m",
                 "finish_time_s")


def _samples_to(t: np.ndarray, end: float) -> int:
    """Number of samples of ``t`` up to the first one at or after ``end`` (all when none is)."""
    return int(min(len(t), np.searchsorted(t, end - 1e-9, side="left") + 1))


@dataclasses.dataclass(frozen=True)
class FollowResult:
    """B missions flown by each law (run r = law index * B + mission index).

    Attributes
    ----------
    missions : tuple of MissionSpec
        The B missions (the same for every law).
    laws : tuple of str
        The laws flown (each over all missions).
    law : tuple of str
        Law of every run (L * B,).
    mission_index : ndarray of int, (L * B,)
    metrics : MissionMetrics
        One row per run.
    arrival : ndarray, (L * B, N)
        Waypoint arrival times, s (NaN: not reached / padding).
    t : ndarray, (T,)
        Times of the decimated trace, s.
    state : ndarray, (T, L * B, 12)
        Plant state at ``t``.
    act : ndarray, (T, L * B, 3)
        Applied inputs [rudder, stern plane, propeller] at ``t``.
    refs : dict of str -> ndarray (T, L * B)
        ``psi_d``, ``theta_d``, ``z_d`` and the guidance diagnostics (``los.cross_track`` ...).
    current : ndarray, (T, L * B, 3)
        Ocean current (NED, m/s) at ``t``.
    dt : float
        Step of the simulation, s.
    designs : dict
        JSON-ready design record of each law at the first mission's speed.
    backend : str
        What flew the loops: ``numba-compiled-loop`` (the compiled loop), else the NumPy loop's plant
        backend (``numpy`` or ``numba``).
    duration : float
        Time flown (the longest ``duration_limit_s`` of the missions, on the step grid), s. The
        trace ends at the last run's finish (when every run finished) or here.
    loop : dict
        What the loops flew besides the plant and the laws: the sensors (None: the true signals), the
        navigation filter, the fins' lag and rate limit, the reference filter
        (:func:`auvcli.simulate.flown.loop_record`; empty: not recorded).
    """

    missions: tuple[MissionSpec, ...]
    laws: tuple[str, ...]
    law: tuple[str, ...]
    mission_index: np.ndarray
    metrics: MissionMetrics
    arrival: np.ndarray
    t: np.ndarray
    state: np.ndarray
    act: np.ndarray
    refs: dict
    current: np.ndarray
    dt: float
    designs: dict
    backend: str
    duration: float = float("nan")
    loop: dict = dataclasses.field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.law)

    def run_index(self, law: str, mission: int = 0) -> int:
        """Run of ``law`` on mission ``mission``.

        Parameters
        ----------
        law : str
        mission : int

        Returns
        -------
        int
        """
        return self.laws.index(law) * len(self.missions) + int(mission)

    def end_time(self, i: int) -> float:
        """Time run ``i`` ended: its finish, else the end of the flight (duration limit), s.

        Parameters
        ----------
        i : int

        Returns
        -------
        float
        """
        ft = float(self.metrics.finish_time[i])
        return ft if np.isfinite(ft) else float(self.duration)

    def lost_track(self, i: int) -> str:
        """Whether run ``i`` left its track by more than :data:`LOST_TRACK_RADII` acceptance radii and
        :data:`LOST_TRACK_LEGS` times the longest leg (no near miss, no infeasible leg: its law does not hold it).

        Parameters
        ----------
        i : int

        Returns
        -------
        str
            ``"vertical-track error up to N m (depth law)"`` (or cross-track, yaw), else ``""`` (also for a
            diverged run's NaN).
        """
        met, m = self.metrics, self.missions[int(self.mission_index[i])]
        leg = float(np.max(m.leg_lengths))
        err, which, plane = max((float(met.vertical_track_max[i]), "vertical", "depth"),
                                (float(met.cross_track_max[i]), "cross", "yaw"))
        lost = err > max(LOST_TRACK_RADII * m.acceptance_radius, LOST_TRACK_LEGS * leg)
        return f"{which}-track error up to {err:.3g} m ({plane} law)" if lost else ""

    def samples(self, i: int) -> int:
        """Recorded samples of run ``i`` up to its end (:meth:`end_time`; the first sample at or after it).

        Parameters
        ----------
        i : int

        Returns
        -------
        int
        """
        return _samples_to(self.t, self.end_time(i))

    def to_pandas(self) -> pd.DataFrame:
        """One row per run: law, guidance, current seed and the metrics (SI units in the names)."""
        df = self.metrics.to_pandas()
        m = [self.missions[i] for i in self.mission_index]
        df.insert(0, "law", list(self.law))
        df.insert(1, "mission", self.mission_index)
        df.insert(2, "guidance", [x.guidance.kind for x in m])
        df.insert(3, "current", [x.current.kind for x in m])
        df.insert(4, "current_seed", [x.current.seed for x in m])
        df.index.name = "run"
        return df

    def summary_columns(self) -> list[str]:
        """The metric columns summarised per law (:meth:`law_summary`), in table order."""
        df = self.metrics.to_pandas()
        fins = [f"{f}_{k}" for k in FIN_SUMMARY for f in self.metrics.fin_names]
        return [c for c in (*TRACK_SUMMARY, *fins) if c in df]

    def law_summary(self) -> pd.DataFrame:
        """One row per law, over its runs (the missions: seeds, guidance variants): ``runs``, ``finished``,
        and for each of :meth:`summary_columns` its ``_mean``, ``_std`` (sample, ddof 1; NaN for one
        run), ``_min`` and ``_max`` over the runs where it is finite (a diverged run's metrics are NaN;
        ``finish_time_s`` is over the finished runs).

        Returns
        -------
        pandas.DataFrame
            Index ``law`` in the order flown.
        """
        df = self.to_pandas()
        cols = self.summary_columns()
        rows = []
        for law in self.laws:
            sub = df[df["law"] == law]
            r = {"law": law, "runs": len(sub), "finished": int(sub["finished"].sum())}
            for c in cols:
                v = sub[c].to_numpy(float)
                v = v[np.isfinite(v)]
                r[f"{c}_mean"] = float(v.mean()) if len(v) else np.nan
                r[f"{c}_std"] = float(v.std(ddof=1)) if len(v) > 1 else np.nan
                r[f"{c}_min"] = float(v.min()) if len(v) else np.nan
                r[f"{c}_max"] = float(v.max()) if len(v) else np.nan
            rows.append(r)
        return pd.DataFrame(rows).set_index("law")

    def summary(self) -> dict:
        """JSON-ready summary: per run the metrics (each with its ``law``), per law the mean / std / min /
        max over its runs (:meth:`law_summary`), the designs and what the loops flew (``loop``: sensors,
        navigation filter, fins, reference filter); what ``auvcli follow --json`` prints."""
        runs = []
        for i in range(len(self)):
            rec = {"law": self.law[i], "mission": int(self.mission_index[i]),
                   "guidance": self.missions[self.mission_index[i]].guidance.kind,
                   "current_seed": int(self.missions[self.mission_index[i]].current.seed)}
            rec.update(self.metrics.record(i))
            runs.append(rec)
        ls = self.law_summary()
        laws = []
        for law, r in ls.iterrows():
            laws.append({"law": law, "runs": int(r["runs"]), "finished": int(r["finished"]),
                         "metrics": {c: {k: _num(r[f"{c}_{k}"]) for k in ("mean", "std", "min", "max")}
                                     for c in self.summary_columns()}})
        return {"dt_s": self.dt, "duration_limit_s": self.duration, "backend": self.backend, "runs": runs,
                "laws": laws, "designs": self.designs, "loop": self.loop}


def _num(v) -> float | None:
    """A float for JSON (NaN -> None)."""
    v = float(v)
    return v if np.isfinite(v) else None
