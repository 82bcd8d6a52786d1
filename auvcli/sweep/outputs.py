"""Write a sweep's outputs into an :class:`auvcli.output.OutputDir`: sweep.csv,
sweep.json (summary), provenance.json, schedule.csv/json (gain scheduling), the figures
and index.html."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd

from auvcli.config.scenario import Config
from auvcli.output import OutputDir, json_safe
from auvcli.provenance import deterministic_provenance
from auvcli.report import sweep_figures, sweep_html
from auvcli.sweep.run import SweepResult
from auvcli.sweep.schedule import ScheduleResult, run_schedule, schedule_skip_reason
from auvcli.vehicle.dynamics import compile_model

FIGURES = (("gains.png", "gains_figure", "K, S, switching gain and eta against speed"),
           ("poles.png", "poles_figure", "Open-loop yaw poles, numeric and analytic models"),
           ("model.png", "model_figure", "Yaw-plane A and b entries (scaled by u0 and u0^2)"),
           ("metrics.png", "metrics_figure", "Closed-loop metrics of the manoeuvre"))


def write_tables(od: OutputDir, config: Config, result: SweepResult) -> ScheduleResult | None:
    """sweep.csv (one row per speed), sweep.json, provenance.json, and the gain-scheduling
    run (schedule.json, schedule_trace.csv).

    Returns
    -------
    ScheduleResult or None
        ``None`` when the sweep has fewer than two schedulable speeds; then schedule.json
        holds ``{"skipped": <reason>}`` and there is no trace (see :func:`schedule_note`).
    """
    od.write_csv("sweep.csv", result.to_pandas())
    od.write_json("sweep.json", json_safe(result.summary()))
    od.write_provenance(config, extra={"speeds_mps": result.speed.tolist()})
    skip = schedule_skip_reason(result)
    if skip:
        od.write_json("schedule.json", {"skipped": skip})
        return None
    params = config.vehicle.load()
    sched = run_schedule(config, result, params, compile_model(params))
    od.write_json("schedule.json", json_safe(sched.summary()))
    t, course, runs = sched.figure_data()
    tr = {"t_s": t, "course_deg": course}
    for lab, r in runs.items():
        key = lab.replace(" ", "_").replace("/", "")
        for k, v in r.items():
            tr[f"{key}.{k}"] = v
    od.write_csv("schedule_trace.csv", pd.DataFrame(tr))
    return sched


def write_report(od: OutputDir, config: Config, result: SweepResult, sched: ScheduleResult | None) -> None:
    """The PNG figures and index.html (``sched=None``: the page says why there is no gain schedule)."""
    df = result.to_pandas()
    figs = []
    for fn, maker, caption in FIGURES:
        fig = getattr(sweep_figures, maker)(df)
        od.save_figure(fn, fig, dpi=100)
        plt.close(fig)
        figs.append((fn, caption))
    sfig = None
    if sched is not None:
        fig = sweep_figures.schedule_figure(*sched.figure_data())
        od.save_figure("schedule.png", fig, dpi=100)
        plt.close(fig)
        sfig = "schedule.png"
    prov = json_safe(deterministic_provenance(config, extra={"speeds_mps": result.speed.tolist()}))
    page = sweep_html.render(df, result.summary(), figs, prov,
                             None if sched is None else json_safe(sched.summary()), sfig,
                             schedule_note=schedule_skip_reason(result) if sched is None else None)
    od.write_text("index.html", page)
