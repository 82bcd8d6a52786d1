"""The paper study: everything ``reproduce-paper`` (and ``check``) computes, once per run.

:func:`run_paper_study` trims and linearises at the paper's two operating points ONCE
(:func:`auvcli.paper.checks.reproduction.reproduce`, which also designs with the paper's design inputs),
designs the simulated laws from the config's design spec on the same models (the one design
function, :func:`auvcli.control.smc.design`), flies the four runs of Figs. 4-5 and computes
the checks, the inconsistency findings and the chattering table. The result, a
:class:`PaperReport`, is what :mod:`auvcli.report.paper_report` renders (and nothing there
computes).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

# Light at import (numpy and the design stage only): the CLI checks its limits with PAPER_RUNS
# before SciPy's signal module, pandas or the checks load (imported where used).
from auvcli.control.design_stage import DesignResult, design_at_speeds, design_on
from auvcli.control.spec import DesignSpec, LinearisedSource

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from auvcli.paper.checks.record import Check
    from auvcli.paper.checks.reproduction import Reproduction
    from auvcli.paper.consistency.record import Finding
    from auvcli.simulate.result import SimResult
    from auvcli.vehicle.params import VehicleParams

#: The runs behind Figs. 4 and 5: (figure, speed m/s, switching).
PAPER_RUNS: tuple[tuple[str, float, str], ...] = (
    ("fig4", 0.75, "sign"), ("fig4", 0.75, "tanh"), ("fig5", 1.5, "sign"), ("fig5", 1.5, "tanh"))


@dataclasses.dataclass(frozen=True)
class PaperReport:
    """Everything ``reproduce-paper`` computes (nothing written yet).

    Attributes
    ----------
    reproduction : Reproduction
        Trim, linear models and laws with the paper's design inputs.
    checks : list of Check
    findings : list of Finding
    design : DesignResult
        The design of the simulated laws (the config's design spec at the paper's speeds).
    sim : SimResult
        The four closed-loop runs of :data:`PAPER_RUNS`, with traces.
    chattering : DataFrame
        Sign vs tanh per speed (see :func:`chattering_table`).
    timings : dict
        Wall time per stage, s.
    inputs : list of dict
        Printed design inputs (phi of (28)/(29)) with the values used; not checks
        (:func:`auvcli.paper.checks.references.design_inputs`).
    runs : tuple of (figure, speed, switching)
        The runs of ``sim`` in order (:data:`PAPER_RUNS`).
    backend : str or None
        The plant backend that flew them (``numba`` or ``numpy``; ``None``: not recorded, e.g.
        without runs).
    law_runs : tuple of (str, SimResult, int)
        Other laws flown on the paper's manoeuvre (e.g. super-twisting), each ``(law name, runs,
        index)``, compared with the paper's sign and tanh runs in :meth:`law_comparison` (the report's
        "Beyond the paper"); not in the paper's checks or ``summary.json``.
    """

    reproduction: Reproduction
    checks: list[Check]
    findings: list[Finding]
    design: DesignResult
    sim: object
    chattering: pd.DataFrame
    timings: dict
    inputs: list = dataclasses.field(default_factory=list)
    runs: tuple[tuple[str, float, str], ...] = PAPER_RUNS
    backend: str | None = None
    law_runs: tuple = ()

    def law_comparison(self) -> pd.DataFrame:
        """Sign, tanh and the :attr:`law_runs` on the paper's manoeuvre (:func:`law_comparison`; empty without runs)."""
        import pandas as pd

        if self.sim is None:
            return pd.DataFrame()
        return law_comparison([*paper_law_runs(self.sim), *self.law_runs])

    def to_pandas(self) -> pd.DataFrame:
        """One row per check (the ``tables/checks.csv`` of the report)."""
        from auvcli.paper.checks.record import to_frame

        return to_frame(self.checks)

    @property
    def counts(self) -> dict[str, int]:
        """Checks per status."""
        from auvcli.paper.checks.record import counts

        return counts(self.checks)

    @property
    def ok(self) -> bool:
        """No check failed."""
        return self.counts["fail"] == 0

    def summary(self) -> dict:
        """JSON-ready summary: check counts (overall and by kind), the failed checks, the published
        inconsistencies, the inputs and the chattering table (the report's ``summary.json`` adds its
        file list)."""
        from auvcli.paper.checks.record import counts_by_kind

        by_kind = counts_by_kind(self.checks)
        return {"counts": self.counts, "n_checks": len(self.checks), "ok": self.ok,
                "counts_by_kind": by_kind, "reproduction_passes": by_kind["model-vs-paper"]["pass"],
                "inconsistencies": [c.id for c in self.checks if c.status == "published-inconsistency"],
                "failed": [c.id for c in self.checks if c.status == "fail"],
                "inputs": [x["id"] for x in self.inputs],
                "chattering": self.chattering.to_dict(orient="records")}


# --------------------------------------------------------------------------------------
# simulation


def simulate_paper_runs(sim, design, params) -> SimResult:
    """The closed-loop runs of :data:`PAPER_RUNS` with the ``[simulation]`` scenario ``sim``.

    Parameters
    ----------
    sim : SimulationSection
        Manoeuvre, disturbance, current, integration settings.
    design : DesignResult
        Laws at the paper's speeds (row order ``P.PAPER_SPEEDS``).
    params : VehicleParams

    Returns
    -------
    SimResult
        Four runs with traces, labelled e.g. ``"u0=0.75 sign"``.
    """
    from auvcli.simulate.pipeline import fly_manoeuvre
    from auvcli.vehicle.dynamics import compile_model

    speeds = [float(s) for s in design.speed]
    index = [speeds.index(s) for _, s, _ in PAPER_RUNS]
    switching = [sw for _, _, sw in PAPER_RUNS]
    # backend "auto": the compiled kernel when numba is installed (~30x faster than the NumPy
    # derivative for these 4 runs; same equations, tested equal by the simulate tests).
    return fly_manoeuvre(params, design.trim, design.law, sim, switching=switching, index=index,
                         trace_every=sim.log_every, model=compile_model(params))


def chattering_table(sim, design) -> pd.DataFrame:
    """Sign vs tanh at each speed: rudder total variation, rate reversals, control energy, tracking, reaching.

    Parameters
    ----------
    sim : SimResult
        The runs of :data:`PAPER_RUNS`.
    design : DesignResult
        Their laws (for the speeds).

    The reaching columns hold the measured reaching time, the ideal bound |sigma0|/eta and the
    bound with the disturbance |sigma0|/(eta - ||S|| max||Delta f||) (``inf``: no finite bound).

    Returns
    -------
    DataFrame
        One row per speed with the sign and tanh values and their ratios (sign / tanh).
    """
    import pandas as pd

    rows = []
    speeds = [float(s) for s in design.speed]
    m = sim.metrics
    for s in sorted(set(speeds)):
        runs = {sw: i for i, (_, sp, sw) in enumerate(PAPER_RUNS) if sp == s}
        row = {"speed_mps": s}
        for sw, i in runs.items():
            row[f"tv_{sw}_rad"] = float(m["rudder_total_variation_rad"][i])
            row[f"reversals_{sw}"] = int(m["rudder_reversals"][i])
            row[f"energy_{sw}_rad2s"] = float(m["control_energy"][i])
            row[f"settling_{sw}_s"] = float(m["settling_time_s"][i])
            row[f"overshoot_{sw}_deg"] = float(m["overshoot_deg"][i])
            row[f"final_error_{sw}_deg"] = float(m["heading_error_final_deg"][i])
            row[f"saturation_{sw}"] = float(m["saturation_fraction"][i])
            row[f"reaching_{sw}_s"] = float(m["reaching_time_s"][i])
            row[f"reaching_bound_{sw}_s"] = float(m["reaching_time_bound_s"][i])
            row[f"reaching_bound_disturbed_{sw}_s"] = float(m["reaching_time_bound_disturbed_s"][i])
        row["tv_ratio"] = row["tv_sign_rad"] / row["tv_tanh_rad"] if row["tv_tanh_rad"] > 0 else float("inf")
        row["energy_ratio"] = row["energy_sign_rad2s"] / row["energy_tanh_rad2s"]
        row["energy_excess_pct"] = 100.0 * (row["energy_ratio"] - 1.0)
        rows.append(row)
    return pd.DataFrame(rows)


#: Columns of :func:`law_comparison`: (column, metric of :mod:`auvcli.simulate.metrics`).
COMPARISON_METRICS = (("rudder_total_variation_rad", "rudder_total_variation_rad"),
                      ("rudder_reversals", "rudder_reversals"), ("control_energy_rad2s", "control_energy"),
                      ("heading_settling_time_s", "settling_time_s"), ("heading_overshoot_deg", "overshoot_deg"),
                      ("heading_error_final_deg", "heading_error_final_deg"),
                      ("rudder_saturation_fraction", "saturation_fraction"))


def paper_law_runs(sim: SimResult) -> list[tuple[str, SimResult, int]]:
    """The paper's own runs as ``(law name, runs, index)``: each run named by its switching (``sign``, ``tanh``).

    Parameters
    ----------
    sim : SimResult
        The runs of :data:`PAPER_RUNS`.

    Returns
    -------
    list of (str, SimResult, int)
    """
    return [(sim.switching[i], sim, i) for i in range(len(sim))]


def law_comparison(flown: Sequence[tuple[str, SimResult, int]]) -> pd.DataFrame:
    """Chattering and tracking of any laws flown on the paper's manoeuvre, one row per (speed, law).

    Generic over the laws: each entry names a law and points at one run of a :class:`SimResult`
    (the paper's sign and tanh runs from :func:`paper_law_runs`; a super-twisting run of the same
    manoeuvre from its own result). Columns: ``speed_mps``, ``law``, the metrics of
    :data:`COMPARISON_METRICS` and ``rudder_time_at_limit_s`` = saturation fraction x the run's
    duration (the time its rudder command was clipped at the fin limit).

    Parameters
    ----------
    flown : sequence of (str, SimResult, int)

    Returns
    -------
    DataFrame
        Sorted by speed, the laws in the order given.
    """
    import pandas as pd

    rows = []
    for k, (name, res, i) in enumerate(flown):
        r = {"speed_mps": float(res.speed[i]), "law": name, "_order": k}
        for col, key in COMPARISON_METRICS:
            r[col] = float(res.metrics[key][i])
        r["rudder_time_at_limit_s"] = r["rudder_saturation_fraction"] * float(res.duration)
        rows.append(r)
    df = pd.DataFrame(rows)
    if not len(df):
        return df
    return df.sort_values(["speed_mps", "_order"], kind="stable").drop(columns="_order").reset_index(drop=True)


def design_simulated_laws(rep: Reproduction, spec: DesignSpec) -> DesignResult:
    """The simulated laws: ``spec`` at the reproduction's speeds, on the reproduction's models.

    The ``numeric`` and ``analytic`` yaw models and the trim are the reproduction's (no second
    trim or linearisation); another source (e.g. the printed eq. 10) builds its own model.

    Parameters
    ----------
    rep : Reproduction
        Trim and linear models at the paper's speeds.
    spec : DesignSpec
        The config's design spec.

    Returns
    -------
    DesignResult
    """
    models = {"numeric": rep.numeric, "analytic": rep.analytic}
    if spec.plane == "yaw" and spec.model.name in models and isinstance(spec.model, LinearisedSource):
        return design_on(models[spec.model.name], rep.trim, spec)
    return design_at_speeds(rep.params, rep.speeds, spec)


def run_paper_study(params: VehicleParams, design: DesignSpec, sim, *, simulate: bool = True,
                    tuning: object | None = None) -> PaperReport:
    """Run the pipeline and the checks for the paper's two operating points (each stage once).

    Parameters
    ----------
    params : VehicleParams
        The vehicle (``configs/paper.toml``: rho = 1000 kg/m^3 reproduces the paper).
    design : DesignSpec
        The config's ``[design]``: the simulated laws and the model-vs-paper checks (the
        paper-vs-paper chain of eqs. 23-25 always uses the printed inputs).
    sim : SimulationSection
        The manoeuvre of the four runs.
    simulate : bool
        Also run the four closed-loop simulations (Figs. 4-5).
    tuning : LawTuning, optional
        ``[design]``'s law parameters: the super-twisting runs of "Beyond the paper"
        (:func:`auvcli.paper.beyond.simulate_beyond_runs`; default :data:`auvcli.control.laws.DEFAULT_TUNING`).

    Returns
    -------
    PaperReport
    """
    from auvcli.paper.checks import paper_checks
    from auvcli.paper.checks.references import design_inputs
    from auvcli.paper.checks.reproduction import eq22_from_trace, reproduce
    from auvcli.paper.consistency import findings

    t = {}
    t0 = time.perf_counter()
    rep = reproduce(params, spec=design)
    t["reproduce_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    des = design_simulated_laws(rep, design)
    t["design_s"] = time.perf_counter() - t1
    import pandas as pd

    runs, ch, backend, beyond = None, pd.DataFrame(), None, ()
    if simulate:
        t1 = time.perf_counter()
        runs = simulate_paper_runs(sim, des, params)
        backend = run_backend()
        ch = chattering_table(runs, des)
        if tuning is None:
            from auvcli.control.laws import DEFAULT_TUNING as tuning
        from auvcli.paper.beyond import simulate_beyond_runs

        beyond = tuple(simulate_beyond_runs(sim, des, params, tuning))
        t["simulate_s"] = time.perf_counter() - t1
        # eq. 22 on the model: the paper runs flown with the [simulation] switching (the checks' law)
        idx = [next(k for k, (_, s, w) in enumerate(PAPER_RUNS) if s == float(sp) and w == sim.switching)
               for sp in rep.speeds]
        rep = dataclasses.replace(rep, eq22=eq22_from_trace(rep, runs.trace, idx, sim))
    t1 = time.perf_counter()
    checks = paper_checks(rep)
    t["checks_s"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    fs = findings(rep)
    t["findings_s"] = time.perf_counter() - t1
    return PaperReport(rep, checks, fs, des, runs, ch, t, design_inputs(rep), backend=backend, law_runs=beyond)


def run_backend() -> str:
    """The plant backend :func:`simulate_paper_runs` flies with here (``backend="auto"``: numba when installed)."""
    from auvcli.vehicle.plant import resolve_backend

    return resolve_backend("auto", len(PAPER_RUNS))
