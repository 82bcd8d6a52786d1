"""Write a sweep's outputs into an :class:`auvcli.output.OutputDir`: sweep.csv,
sweep.json (summary), provenance.json, schedule.csv/json (gain scheduling), the figures
and index.html."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from auvcli.config.scenario import Config
from auvcli.output import OutputDir, json_safe
from auvcli.provenance import deterministic_provenance
from auvcli.report import sweep_figures, sweep_html
from auvcli.report.figures import close
from auvcli.report.layout import folder_files
from auvcli.report.save import save_figure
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


def write_report(od: OutputDir, config: Config, result: SweepResult, sched: ScheduleResult | None, *,
                 formats: Sequence[str] = ("png",), dpi: float = 100, self_contained: bool = False) -> None:
    """The figures and index.html (``sched=None``: the page says why there is no gain schedule).

    Parameters
    ----------
    od : OutputDir
        The open output folder.
    config : Config
        The loaded config (provenance, vehicle parameters for the rudder limit).
    result : SweepResult
        The sweep.
    sched : ScheduleResult or None
        The gain-scheduling run, if any.
    formats : sequence of str
        Figure formats (``png``, ``svg``, ``pdf``); the page shows the PNG (else the SVG).
    dpi : float
        Resolution of the raster figures, dots per inch.
    self_contained : bool
        Inline the images in index.html as data URIs.
    """
    df = result.to_pandas()
    figs, alternates = [], {}

    def save(stem: str, fig) -> str:
        names = save_figure(fig, od, stem, formats=formats, dpi=dpi)
        close(fig)
        shown = next((n for n in names if n.endswith((".png", ".svg"))), names[0])
        alternates[shown] = [n for n in names if n != shown]
        return shown

    for fn, maker, caption in FIGURES:
        figs.append((save(fn.rsplit(".", 1)[0], getattr(sweep_figures, maker)(df)), caption))
    sfig = None
    if sched is not None:
        fin_limit = config.vehicle.load().fin_limit
        sfig = save("schedule", sweep_figures.schedule_figure(*sched.figure_data(), fin_limit=fin_limit))
    prov = json_safe(deterministic_provenance(config, extra={"speeds_mps": result.speed.tolist()}))
    page = sweep_html.render(df, result.summary(), figs, prov,
                             None if sched is None else json_safe(sched.summary()), sfig,
                             schedule_note=schedule_skip_reason(result) if sched is None else None,
                             files=folder_files(od.tmp), alternates=alternates, out=od.path, folder=od.tmp,
                             self_contained=self_contained)
    od.write_text("index.html", page)
