"""Write a sweep's outputs into an :class:`auvcli.output.folder.OutputDir`: sweep.csv,
sweep.json (summary), provenance.json, schedule.csv/json (gain scheduling), the figures
and index.html."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from auvcli.output.folder import OutputDir
from auvcli.output.serialize import json_safe
from auvcli.provenance import deterministic_provenance
from auvcli.report import sweep_figures, sweep_html
from auvcli.report.layout import folder_files
from auvcli.report.names import vehicle_fields
from auvcli.report.save import parse_formats, shown_and_alternates
from auvcli.report.sweep_figures import SweepFigureInputs
from auvcli.sweep.run import SweepResult
from auvcli.sweep.schedule import ScheduleResult, run_schedule, schedule_skip_reason
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import Model
from auvcli.vehicle.models import compile_model
from auvcli.vehicle.params import VehicleParams

FIGURES = (("gains.png", "gains_figure", "K, S, switching gain and eta against speed"),
           ("poles.png", "poles_figure", "Open-loop yaw poles, numeric and analytic models"),
           ("model.png", "model_figure", "Yaw-plane A and b entries (scaled by u0 and u0^2)"),
           ("metrics.png", "metrics_figure", "Closed-loop metrics of the manoeuvre"))


def write_tables(od: OutputDir, config, result: SweepResult, *, params: VehicleParams,
                 model: Model | None = None, schedule_trim: TrimPoint | None = None) -> ScheduleResult | None:
    """sweep.csv (one row per speed), sweep.json, provenance.json, and the gain-scheduling
    run (schedule.json, schedule_trace.csv).

    Parameters
    ----------
    od : OutputDir
        The open output folder.
    config : auvcli.config.scenario.Config or None
        For the provenance record only (the sweep itself comes from ``result``'s specs).
    result : SweepResult
        The sweep.
    params : VehicleParams
        The vehicle the sweep flew.
    model : Model, optional
        Compiled model of ``params`` (compiled here when not given).
    schedule_trim : TrimPoint, optional
        The trim of the ``[sweep.schedule]`` speeds from :func:`auvcli.sweep.validate.check_sweep`
        (solved again when not given).

    Returns
    -------
    ScheduleResult or None
        ``None`` when the sweep has fewer than two schedulable speeds; then schedule.json
        holds ``{"skipped": <reason>}`` and there is no trace (see :func:`schedule_note`).
    """
    od.write_csv("sweep.csv", result.to_pandas())
    od.write_json("sweep.json", json_safe({**result.summary(), **vehicle_fields(config)}))
    od.write_provenance(config, extra={"speeds_mps": result.speed.tolist()})
    skip = schedule_skip_reason(result)
    if skip:
        od.write_json("schedule.json", {"skipped": skip})
        return None
    model = model if model is not None else compile_model(params)
    sched = run_schedule(result, params, model, schedule_trim=schedule_trim)
    od.write_json("schedule.json", json_safe(sched.summary()))
    t, course, runs = sched.figure_data()
    tr = {"t_s": t, "course_deg": course}
    for lab, r in runs.items():
        key = lab.replace(" ", "_").replace("/", "")
        for k, v in r.items():
            tr[f"{key}.{k}"] = v
    od.write_csv("schedule_trace.csv", pd.DataFrame(tr))
    return sched


def _stem(fn: str) -> str:
    return fn.rsplit(".", 1)[0]


def write_report(od: OutputDir, config, result: SweepResult, sched: ScheduleResult | None, *,
                 params: VehicleParams, formats: Sequence[str] = ("png",), dpi: float = 100,
                 self_contained: bool = False) -> None:
    """The figures and index.html (``sched=None``: the page says why there is no gain schedule).

    Parameters
    ----------
    od : OutputDir
        The open output folder.
    config : auvcli.config.scenario.Config or None
        For the provenance record only.
    result : SweepResult
        The sweep.
    sched : ScheduleResult or None
        The gain-scheduling run, if any.
    params : VehicleParams
        The vehicle the sweep flew (its rudder limit in the schedule figure).
    formats : sequence of str
        Figure formats (``png``, ``svg``, ``pdf``); the page shows the PNG (else the SVG).
    dpi : float
        Resolution of the raster figures, dots per inch.
    self_contained : bool
        Inline the images in index.html as data URIs.
    """
    df = result.to_pandas()
    fmts = parse_formats(formats)
    alternates: dict[str, list[str]] = {}

    def shown(stem: str) -> str:
        first, alternates[first] = shown_and_alternates([f"{stem}.{f}" for f in fmts])  # save_figure's names
        return first

    stems = [_stem(fn) for fn, _, _ in FIGURES] + (["schedule"] if sched is not None else [])
    inputs = SweepFigureInputs(df, None if sched is None else sched.figure_data(),
                               0.0 if sched is None else float(params.fin_limit), vehicle=params.name)
    rendered = sweep_figures.figure_files(inputs, tuple(stems), fmts, dpi)
    for stem in stems:
        for rel, data in rendered[stem]:
            od.write_bytes(rel, data)
    figs = [(shown(_stem(fn)), caption) for fn, _, caption in FIGURES]
    sfig = shown("schedule") if sched is not None else None
    prov = json_safe(deterministic_provenance(config, extra={"speeds_mps": result.speed.tolist()}))
    page = sweep_html.render(df, result.summary(), figs, prov,
                             None if sched is None else json_safe(sched.summary()), sfig,
                             schedule_note=schedule_skip_reason(result) if sched is None else None,
                             files=folder_files(od.tmp), alternates=alternates, out=od.path, folder=od.tmp,
                             self_contained=self_contained)
    od.write_text("index.html", page)
