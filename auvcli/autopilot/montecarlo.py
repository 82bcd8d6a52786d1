"""Monte Carlo of the coupled autopilot: the same random vehicles as ``auvcli montecarlo``.

The yaw law ([design]) and the depth law ([design.dive]) are designed on the NOMINAL model at
the Monte Carlo speed; each sample (:func:`auvcli.montecarlo.sampling.draw`, same seed -> the
same samples as the yaw-only study) flies the ``[autopilot]`` combined manoeuvre (its course
and depth steps) with its own current and initial heading error, under ``sign`` and ``tanh``,
in ONE batch per chunk of samples (streaming metrics, no trace): the one Monte Carlo of
:mod:`auvcli.montecarlo.chunks` (the same per-sample trim, chunking and executor) over the
coupled loop builder :class:`CoupledFlight`. Success per channel, by the rules of
:mod:`auvcli.montecarlo.success`:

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
from auvcli.autopilot.study import AutopilotDesign, ManoeuvreSpec, design_autopilot
from auvcli.control.spec import DesignSpec
from auvcli.distributed import Executor
from auvcli.montecarlo.sampling import Samples
from auvcli.montecarlo.spec import MonteCarloSection
from auvcli.montecarlo.success import depth_success, heading_success
from auvcli.simulate import law_channels
from auvcli.simulate.blocks.user_law import backend_of, with_user_law
from auvcli.simulate.flown import setup_record
from auvcli.simulate.loop import run
from auvcli.trim import TrimPoint
from auvcli.vehicle.models import compile_model
from auvcli.vehicle.params import VehicleParams

#: Laws flown on the same samples (and the ``ismc`` / ``sta`` entries of ``[autopilot] switching``).
COUPLED_LAWS = ("sign", "tanh")
#: Metrics whose medians the summary gives per law.
MEDIAN_KEYS = ("heading_settling_time_s", "heading_error_final_deg", "heading_rudder_total_variation_rad",
               "heading_rudder_reversals", "heading_control_energy", "depth_settling_time_s", "depth_error_final_m",
               "depth_error_max_m", "stern_plane_total_variation_rad", "stern_plane_reversals",
               "stern_plane_energy", "pitch_max_deg")
#: The columns of the per-run table a streamed study keeps (all that :meth:`CoupledMonteCarloResult.summary` reads).
KEPT_COLUMNS = ("law", "heading_success", "depth_success", "success", *MEDIAN_KEYS, "diverged_time_s")


def coupled_laws(manoeuvre: ManoeuvreSpec) -> tuple[str, ...]:
    """:data:`COUPLED_LAWS` and the laws beyond the paper's that ``manoeuvre.switching`` names."""
    return COUPLED_LAWS + tuple(x for x in manoeuvre.switching if x in ("ismc", "sta"))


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
    loop : dict
        What the loops flew besides the plant and the laws: sensors (None: the true signals), navigation
        filter, fins (:func:`auvcli.simulate.flown.setup_record`; empty: not recorded).
    streamed : bool
        The study was reduced as it came (:func:`auvcli.montecarlo.stream.reduce_streamed`): ``table``
        holds only :data:`KEPT_COLUMNS` and ``samples`` is a :class:`auvcli.montecarlo.stream.SampleIndex`.
    """

    table: pd.DataFrame
    samples: Samples
    spec: MonteCarloSection
    manoeuvre: ManoeuvreSpec
    diverged: int
    loop: dict = dataclasses.field(default_factory=dict)
    streamed: bool = False

    def __len__(self) -> int:
        return len(self.samples)

    def to_pandas(self) -> pd.DataFrame:
        """The per-run table (not of a streamed result: its rows were written as they came, results.csv)."""
        if self.streamed:
            raise ValueError("CoupledMonteCarloResult.to_pandas: a streamed result keeps no per-run table "
                             "(it was written chunk by chunk: results.csv)")
        return self.table

    def _nav(self) -> tuple[float, float]:
        """What the sensors add to the depth (m) and heading (rad) tolerances (0 on true signals)."""
        man = self.manoeuvre
        return tuple(man.navigation_band) if man.sensors is not None else (0.0, 0.0)

    def summary(self) -> dict:
        """JSON-ready success rates and metric medians per law; the tolerances applied (the sensors' bias
        allowance included, also given apart)."""
        out: dict = {"autopilot": "coupled", "samples": len(self), "seed": self.samples.seed,
                     "speed_mps": self.spec.speed, "diverged_runs": self.diverged,
                     "heading_tolerance_deg": math.degrees(self.spec.heading_tolerance + self._nav()[1]),
                     "depth_tolerance_m": self.manoeuvre.depth_band + self._nav()[0],
                     "sensor_bias_allowance": {"depth_m": self._nav()[0], "heading_deg": math.degrees(self._nav()[1])},
                     "max_saturation_fraction": self.spec.max_saturation_fraction, "loop": self.loop, "laws": {}}
        for law in dict.fromkeys(self.table["law"]):
            t = self.table[self.table["law"] == law]
            med = {}
            for k in MEDIAN_KEYS:
                v = t[k].to_numpy(float)
                v = v[np.isfinite(v)]
                med[k] = float(np.median(v)) if v.size else None
            out["laws"][law] = {"heading_success_rate": float(t["heading_success"].mean()),
                                "depth_success_rate": float(t["depth_success"].mean()),
                                "success_rate": float(t["success"].mean()), "median": med}
        return out


@dataclasses.dataclass(frozen=True)
class CoupledFlight:
    """The coupled autopilot's loops of the Monte Carlo (a :class:`auvcli.montecarlo.chunks.Flight`).

    Each sample flies the ``[autopilot]`` combined manoeuvre (course and depth steps) with its
    current and initial heading error under every law of :data:`COUPLED_LAWS`, one batch per
    chunk (:func:`auvcli.autopilot.build.coupled_loop`); success per channel by the heading and
    depth rules of :mod:`auvcli.montecarlo.success`.

    Attributes
    ----------
    design : AutopilotDesign
        The yaw and depth laws on the nominal model at ``speed`` (one row).
    manoeuvre : ManoeuvreSpec
        The ``[autopilot]`` manoeuvre.
    speed : float
        The Monte Carlo speed, m/s.
    """

    design: AutopilotDesign
    manoeuvre: ManoeuvreSpec
    speed: float
    users: dict = dataclasses.field(default_factory=dict)  # name -> a user's law (auvcli.control.user_laws)
    batch = None

    @property
    def laws(self) -> tuple[str, ...]:
        """The laws flown (:func:`coupled_laws`, then the users' laws)."""
        return coupled_laws(self.manoeuvre) + tuple(self.users)

    @property
    def trim(self) -> TrimPoint:
        """The nominal design's trim."""
        return self.design.trim

    def fly(self, samples: Samples, x_trim: np.ndarray, u_trim: np.ndarray, *, backend: str, index0: int) -> dict:
        """``metrics[law][key]`` of every sample: heading (``heading_*``) and depth metrics, ``diverged_time_s``."""
        man, des = self.manoeuvre, self.design
        names = self.laws
        n, L = len(samples), len(names)
        B = L * n
        laws = np.repeat(np.arange(L), n)
        sample = np.tile(np.arange(n), L)
        tp = TrimPoint(np.full(B, self.speed), x_trim[sample], u_trim[sample], np.zeros(B), np.ones(B, bool),
                       ("",) * B, u_trim[sample, 2].copy())
        psi_ref0 = man.initial_heading
        course = step_reference("psi_d", psi_ref0, list(man.course_steps), B, angle=True)
        depth = step_reference("z_d", man.initial_depth, list(man.depth_steps), B)
        zb, hb = man.bands if man.sensors is not None else (man.depth_band, man.heading_band)
        obs = [heading_metrics(course, des.yaw, B, settling_band=hb), depth_metrics(depth, B, settling_band=zb)]
        p = samples.params.select(sample)
        run_law = [names[j] for j in laws]
        setup = LoopSetup(switching=law_channels.base_switching(run_law),
                          current_ned=samples.current_ned[sample], **_fins_and_sensors(man),
                          initial_heading=psi_ref0 + samples.heading_error0[sample],
                          initial_depth=man.initial_depth, backend=backend,
                          sensor_seeds=np.array([(int(samples.seed) * 1_000_003 + index0 + int(j)) % 2**62
                                                 for j in sample], np.int64))  # the sample's place in the study
        zero, no = np.zeros(B, np.int64), np.zeros(B, bool)
        (yaw, dive), mixed = law_channels.plane_rows(run_law, zero, {"yaw": (des.yaw, (des.yaw_spec,), no),
                                                     "depth": (des.dive, des.dive_specs, no)}, man.law_tuning)
        if mixed is None:  # sign and tanh alone: the design's one row, as before
            yaw, dive = des.yaw, des.dive
        loop, x0 = coupled_loop(p, tp, yaw, dive, references=(course, depth), setup=setup,
                                model=compile_model(p), observers=obs,
                                labels=[f"sample {index0 + i} {names[j]}" for i, j in zip(sample, laws, strict=True)])
        loop = law_channels.wrap_loop(loop, mixed, p.fin_limit)
        for name, law in self.users.items():  # its plane in its runs (tanh on the other)
            loop, _ = with_user_law(loop, law, laws == names.index(name))
        res = run(loop, x0, dt=man.dt, n_steps=max(1, int(round(man.duration / man.dt))), on_divergence="flag")
        gone = np.isfinite(res.diverged_time)
        flat: dict = {}
        for k, v in res.outputs["metrics"].items():
            flat[k if k.startswith("heading_") else f"heading_{k}"] = np.where(gone, np.nan, v.astype(float))
        for k, v in res.outputs["depth_metrics"].items():
            flat[k] = np.where(gone, np.nan, v.astype(float))
        flat["diverged_time_s"] = res.diverged_time
        return {law: {k: v[laws == j] for k, v in flat.items()} for j, law in enumerate(names)}

    def table(self, plan, samples: Samples, metrics: dict, start: int = 0) -> pd.DataFrame:
        """The per-(sample, law) rows of samples ``start ..`` with the heading and depth success of each run."""
        spec = plan.spec
        names = self.laws
        n, L = len(samples), len(names)
        sample = np.tile(np.arange(n), L)
        cols: dict = {"sample": start + sample, "law": [law for law in names for _ in range(n)]}
        fac = samples.factors.iloc[sample].reset_index(drop=True)
        for c in fac.columns:
            cols[c] = fac[c].to_numpy()
        for k in range(3):
            cols[f"current_{'ned'[k]}_mps"] = samples.current_ned[sample, k]
        cols["heading_error0_deg"] = np.degrees(samples.heading_error0[sample])
        for k in metrics[names[0]]:
            cols[k] = np.concatenate([metrics[law][k] for law in names])
        df = pd.DataFrame(cols)
        man = self.manoeuvre
        nz, npsi = man.navigation_band if man.sensors is not None else (0.0, 0.0)  # the sensors' bias allowance
        hspec = dataclasses.replace(spec, heading_tolerance=spec.heading_tolerance + npsi) if npsi else spec
        df["heading_success"] = heading_success(df["heading_error_final_deg"], df["heading_saturation_fraction"],
                                                hspec)
        df["depth_success"] = depth_success(df["depth_error_final_m"], df["stern_plane_saturation_fraction"],
                                            man.depth_band + nz, spec)
        df["success"] = df["heading_success"] & df["depth_success"]
        return df

    def result(self, plan, samples: Samples, metrics: dict, trim_source: str,
               residual: float) -> CoupledMonteCarloResult:
        """The per-(sample, law) table (:meth:`table`) and what the loops flew."""
        df = self.table(plan, samples, metrics)
        diverged = int(np.isfinite(df["diverged_time_s"].to_numpy(float)).sum())
        loop = setup_record(samples.params, LoopSetup(**_fins_and_sensors(self.manoeuvre)))  # as flown by fly()
        return CoupledMonteCarloResult(df, samples, plan.spec, self.manoeuvre, diverged, loop=self.with_users(loop))

    def with_users(self, loop: dict) -> dict:
        """The loop record with each user's law and the loop that flies it."""
        if self.users:
            loop = {**loop, "user_laws": {n: {**u.record(), "backend": backend_of(u, len(getattr(
                self.design, "yaw" if u.plane == "yaw" else "dive").states))} for n, u in self.users.items()}}
        return loop

    def digest(self, plan) -> CoupledDigest:
        """What a streamed Monte Carlo keeps (:class:`CoupledDigest`)."""
        return CoupledDigest(plan)


class CoupledDigest:
    """The coupled Monte Carlo's digest (:class:`auvcli.montecarlo.stream.Digest`): the :data:`KEPT_COLUMNS`
    of each chunk's rows, the loop record of the first chunk.

    Parameters
    ----------
    plan : Plan
        The plan of a coupled Monte Carlo (its flight a :class:`CoupledFlight`).
    """

    def __init__(self, plan) -> None:
        self.plan = plan
        self.kept: list[pd.DataFrame] = []
        self.speeds: list[np.ndarray] = []
        self.loop: dict | None = None

    def add(self, part) -> dict[str, pd.DataFrame]:
        """Keep the chunk's summary columns; return its rows of results.csv per law (:meth:`CoupledFlight.table`)."""
        from auvcli.montecarlo.sampling import from_factors

        plan, flight = self.plan, self.plan.flight
        samples = from_factors(plan.nominal, part.factors, plan.spec.seed)
        df = flight.table(plan, samples, part.metrics, part.start)
        if self.loop is None:  # the first sample's fins, as result() reads them
            self.loop = setup_record(samples.params, LoopSetup(**_fins_and_sensors(flight.manoeuvre)))
        self.kept.append(df[list(KEPT_COLUMNS)])
        self.speeds.append(samples.current_speed_mps)
        return {law: df[df["law"] == law] for law in flight.laws}

    def result(self, trim_source: str, residual: float) -> CoupledMonteCarloResult:
        """The result from the kept columns (rows in the in-memory table's order: law, then sample)."""
        from auvcli.montecarlo.stream import SampleIndex

        spec, flight = self.plan.spec, self.plan.flight
        table = pd.concat([k[k["law"] == law] for law in flight.laws for k in self.kept], ignore_index=True)
        diverged = int(np.isfinite(table["diverged_time_s"].to_numpy(float)).sum())
        samples = SampleIndex(spec, np.concatenate(self.speeds), int(spec.seed), self.plan.nominal.spread_quantities())
        return CoupledMonteCarloResult(table, samples, spec, flight.manoeuvre, diverged,
                                       loop=flight.with_users(self.loop or {}), streamed=True)


def _fins_and_sensors(man: ManoeuvreSpec) -> dict:
    """The :class:`LoopSetup` fields of the manoeuvre's fins and sensors (the flight's and its record's)."""
    return {"fin_saturation": man.fin_saturation, "actuator_lag": man.actuator_lag,
            "fin_rate_limit": man.actuator_lag, "sensors": man.sensors}


def run_coupled_montecarlo(params: VehicleParams, yaw_spec: DesignSpec, dive_spec_at: Callable[[float], DesignSpec],
                           spec: MonteCarloSection, manoeuvre: ManoeuvreSpec, *, backend: str = "auto",
                           executor: Executor | None = None, users: dict | None = None,
                           reduce: Callable | None = None, threads: int | None = None) -> CoupledMonteCarloResult:
    """Run the coupled-autopilot Monte Carlo (the one Monte Carlo, :mod:`auvcli.montecarlo.chunks`,
    over the coupled loop builder :class:`CoupledFlight`).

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
        Plant derivative.
    executor : auvcli.distributed.Executor, optional
        Where the chunks of samples run and their size (default: in-process, chunks of
        :data:`auvcli.montecarlo.chunks.DEFAULT_CHUNK_SIZE` samples); the result does not depend on it.
    users : dict, optional
        Name -> :class:`~auvcli.control.user_laws.UserLaw`, flown after the shipped laws on the same samples.
    reduce : callable, optional
        How the chunk results are reduced (:func:`auvcli.montecarlo.chunks.run_plan`; default: every
        sample kept, :func:`auvcli.montecarlo.chunks.reduce_chunks`).
    threads : int or None
        numba threads of the plant kernel per chunk (None: numba's default); the numbers do not depend on it.

    Returns
    -------
    CoupledMonteCarloResult
    """
    from auvcli.montecarlo.chunks import plan_flight, reduce_chunks, run_plan

    des = design_autopilot(params, [spec.speed], yaw_spec, dive_spec_at)
    plan = plan_flight(params, spec, CoupledFlight(des, manoeuvre, float(spec.speed), users or {}), backend=backend,
                       threads=threads)
    return run_plan(plan, executor=executor, reduce=reduce or reduce_chunks)


def with_user_laws(manoeuvre: ManoeuvreSpec, config_file: str | None, users: dict | None = None
                   ) -> tuple[ManoeuvreSpec, dict]:
    """The coupled study's laws: the users' laws among ``[autopilot] switching`` (loaded, their Name in
    their place) and the users' laws given beside them (``--laws`` / ``laws=``), flown after them.

    Parameters
    ----------
    manoeuvre : ManoeuvreSpec
        With the config's ``switching`` entries.
    config_file : str or None
        The config (named in a bad entry's message).
    users : dict, optional
        Name -> UserLaw given beside the config.

    Returns
    -------
    (ManoeuvreSpec, dict)
        The manoeuvre with the names flown, and every user law (Name -> UserLaw).
    """
    from auvcli.control.user_laws import config_laws

    names, own = config_laws(manoeuvre.switching, config_file, "autopilot.switching")
    return dataclasses.replace(manoeuvre, switching=names), {**own, **(users or {})}
