"""index.html of a speed sweep: settings, feasibility, figures, the table, gain scheduling.

The page uses the shared layout (:mod:`auvcli.report.layout`): common style, header linking
the other reports, a files section; numbers with units never wrap.
"""

from __future__ import annotations

import html
import math
import os
import re
from collections.abc import Mapping, Sequence

import pandas as pd

from auvcli.report import layout as L
from auvcli.report.names import count
from auvcli.vehicle.models import title_of

TABLE_COLS = [("speed_mps", "u0 (m/s)", "speed"), ("propeller_rpm", "propeller (rpm)", "{:.0f}"),
              ("K_v", "K_v (rad s/m)", "{:.4f}"), ("K_r", "K_r (s)", "{:.4f}"), ("S_v", "S_v", "{:.4f}"),
              ("S_r", "S_r", "{:.4f}"), ("S_psi", "S_psi", "{:.4f}"), ("switching_gain", "gain g (rad)", "{:.4f}"),
              ("eta", "η (σ-units/s)", "{:.5f}"), ("ol_pole2_re_numeric", "open-loop pole 2, Re (1/s)", "{:.4f}"),
              ("ol_pole3_re_numeric", "open-loop pole 3, Re (1/s)", "{:.4f}"),
              ("settling_time_s", "settling time (s)", "{:.1f}"),
              ("overshoot_deg", "overshoot (deg)", "{:.3f}"),
              ("saturation_fraction", "rudder saturation (fraction of the run)", "{:.3f}")]

#: Headers of the gain-scheduling table: metric key -> header (unit in parentheses).
SCHEDULE_COLS = {"heading_error_final_deg": "final heading error (deg)", "settling_time_s": "settling time (s)",
                 "overshoot_deg": "overshoot (deg)", "rudder_total_variation_rad": "rudder total variation (rad)",
                 "rudder_reversals": "rudder-rate reversals (count over the run)",
                 "control_energy": "control energy ∫δr² dt (rad² s)",
                 "saturation_fraction": "rudder saturation (fraction of the run)"}

#: Descriptions of the sweep's files (files section).
FILE_NOTES = {"gains": "K, S, switching gain and η against speed", "poles": "open-loop yaw poles",
              "model": "yaw-plane A and b entries", "metrics": "closed-loop metrics against speed",
              "schedule": "gain-scheduled vs fixed law on a speed change"}

#: Widest number of the table in its fixed format; a wider one is shown to 4 significant digits.
_CELL_CHARS = 10


def _th(h: str) -> str:
    """A header cell text: escaped, its unit in parentheses kept on one line."""
    return re.sub(r"\(([^()]*)\)$", r'<span class="num">(\1)</span>', html.escape(h))


def _fmt(v, f: str) -> str:
    if f == "speed":  # at the precision it was given (1.885 and 1.89 stay distinct), at least 2 decimals
        from auvcli.speedgrid import format_speed

        return format_speed(v)
    try:
        if isinstance(v, float) and not math.isfinite(v):
            return "&ndash;"
        s = f.format(v)
        return s if len(s) <= _CELL_CHARS or not isinstance(v, float) else f"{v:.4g}"  # 183786.6691 -> 1.838e+05
    except (TypeError, ValueError):
        return html.escape(str(v))


def _table(df: pd.DataFrame) -> str:
    head = "".join(f"<th>{_th(h)}</th>" for _, h, _ in TABLE_COLS) + "<th class='l'>feasible / reason</th>"
    rows = []
    for _, r in df.sort_values("speed_mps").iterrows():
        cells = "".join(f"<td>{_fmt(r[c], f)}</td>" for c, _, f in TABLE_COLS)
        why = "yes" if r["feasible"] else "no: " + html.escape(str(r["reason"]))
        rows.append(f"<tr class='{'' if r['feasible'] else 'bad'}'>{cells}<td class='l'>{why}</td></tr>")
    return f"<div class='tablewrap'><table><tr>{head}</tr>{''.join(rows)}</table></div>"


def _kv(d: dict, raw: bool = False) -> str:
    rows = "".join(f"<tr><th class='l'>{html.escape(str(k))}</th><td class='l'>{v if raw else html.escape(str(v))}"
                   f"</td></tr>" for k, v in d.items())
    return f"<table>{rows}</table>"


def _figure_html(fn: str, caption: str, alternates: Mapping[str, Sequence[str]]) -> str:
    return L.figure(fn, caption, alternates=alternates.get(fn, ()))


def render(df: pd.DataFrame, summary: dict, figures: list[tuple[str, str]], provenance: dict,
           schedule: dict | None = None, schedule_figure: str | None = None, *,
           schedule_note: str | None = None, files: Sequence[str] = (),
           alternates: Mapping[str, Sequence[str]] | None = None, out: str | os.PathLike[str] | None = None,
           folder: str | os.PathLike[str] | None = None, self_contained: bool = False) -> str:
    """The page as text.

    Parameters
    ----------
    df : DataFrame
        ``sweep.csv`` contents.
    summary : dict
        ``SweepResult.summary()``.
    figures : list of (file, caption)
        Images shown (PNG, or SVG when no PNG is written).
    provenance : dict
        Deterministic provenance record (config, versions, git revision).
    schedule : dict, optional
        ``ScheduleResult.summary()``.
    schedule_figure : str, optional
        File name of its figure.
    schedule_note : str, optional
        Why there is no gain-scheduling section (shown when ``schedule`` is None).
    files : sequence of str
        Every file of the report folder (linked in the files section).
    alternates : mapping, optional
        Image file -> the same figure in other formats (linked under the figure).
    out : path, optional
        Final folder of the report (sibling reports are linked in the header).
    folder : path, optional
        Folder holding the images now (for ``self_contained``).
    self_contained : bool
        Inline the images as data URIs.
    """
    alts = alternates or {}
    d, m, f = summary["design"], summary["manoeuvre"], summary["feasibility"]
    bad = df[~df.feasible.astype(bool)].sort_values("speed_mps")
    bad_html = ("<p>All speeds feasible.</p>" if bad.empty else
                "<ul>" + "".join(f"<li><b>{L.num(r.speed_mps, 'g', 'm/s')}</b>: {html.escape(str(r.reason))}</li>"
                                 for r in bad.itertuples()) + "</ul>")
    figs = "".join(_figure_html(fn, c, alts) for fn, c in figures)
    sched_html = ""
    if schedule is None and schedule_note:
        sched_html = f"""<h2>Beyond the paper: gain scheduling across the sweep</h2>
<p class="note">{html.escape(schedule_note)}</p>"""
    if schedule is not None:
        runs = schedule["runs"]
        keys = list(SCHEDULE_COLS)
        head = "<th class='l'>run</th>" + "".join(f"<th>{_th(SCHEDULE_COLS[k])}</th>" for k in keys)
        rows = "".join("<tr><td class='l'>" + html.escape(r["label"]) + "</td>" +
                       "".join(f"<td>{_fmt(r.get(k), '{:.4g}')}</td>" for k in keys) + "</tr>" for r in runs)
        sfig = (_figure_html(schedule_figure, "Gain-scheduled vs fixed law on a speed change", alts)
                if schedule_figure else "")
        sched_html = f"""<h2>Beyond the paper: gain scheduling across the sweep</h2>
<p class="note">{html.escape(schedule['description'])}</p>
<div class="tablewrap"><table><tr>{head}</tr>{rows}</table></div>
<p>Metrics refer to the last course step (at {L.num(schedule['last_step_s'], 'g', 's')}).</p>
{sfig}"""
    cfg = provenance.get("config") or {}
    git = provenance.get("git") or {}
    rev = "not a git checkout" if not git.get("revision") else (
        git["revision"] + (" (uncommitted changes)" if git.get("dirty") else ""))
    prov = {"config file": cfg.get("file"), "config sha256": cfg.get("sha256"),
            "vehicle file": (cfg.get("vehicle") or {}).get("file"), "git revision": rev,
            "versions": ", ".join(f"{k} {v}" for k, v in (provenance.get("versions") or {}).items())}
    e = html.escape
    course = ", ".join(f"{L.num(c, '.4g', 'deg')} at {L.num(t, 'g', 's')}"
                       for c, t in zip(m['course_deg'], m['course_times_s'], strict=True))
    settings = {"poles": e(str(d['poles'])), "eta rule": e(str(d['eta_rule'])), "phi": e(str(d['phi'])),
                "design model": e(str(d['model'])), "design inputs from": e(str(d['source'])),
                "manoeuvre": f"commanded course ψ_d {course}, {L.num(m['duration_s'], 'g', 's')}, "
                             f"dt {L.num(m['dt_s'], 'g', 's')}, {e(str(m['switching']))}",
                "disturbance": e(str(m['disturbance']['kind'])),
                "feasibility": f"saturated &gt; {L.num(100 * f['max_saturation_fraction'], 'g', '%')} of the run, "
                               f"or final heading error &gt; {L.num(f['course_tolerance_deg'], 'g', 'deg')}, "
                               f"or no trim within limits"}
    body = f"""<h1>Speed sweep of the {html.escape(title_of(cfg))} sliding-mode yaw law</h1>
<p>{count(summary['n_speeds'], 'speed')} from {L.num(min(summary['speeds']), 'g', 'm/s')} to
{L.num(max(summary['speeds']), 'g', 'm/s')}; <b>{summary['n_feasible']}</b> feasible. For every speed: trim (eq. 6),
numeric (full 6-DOF) and analytic (eq. 9) yaw-plane models, the sliding-mode design (eqs. 23-28) and the
closed-loop nonlinear simulation, all speeds in one vectorised batch ({html.escape(summary['engine'])}).
Data: <a href="sweep.csv"><code>sweep.csv</code></a>; every file: <a href="#files">Files</a>.</p>
<h2>Settings</h2>
{_kv(settings, raw=True)}
<p class="note">The manoeuvre is an assumption (the paper states none). Speeds beyond the propeller limit
keep their (flagged) trim and design; they are simulated with the propeller at its limit.</p>
<h2>Infeasible speeds</h2>{bad_html}
<h2>Figures</h2>
<p>Shaded bands mark infeasible speeds.</p>
{figs}
<h2>Table</h2>
<p class="note">Open-loop poles 2 and 3: real parts of the nonzero eigenvalues of the numeric yaw-plane model A
(pole 1 is the heading integrator at 0), not the design's closed-loop poles.</p>
{_table(df)}
{sched_html}
<h2>Provenance</h2>
{_kv(prov)}
<p>Full record: <a href="provenance.json"><code>provenance.json</code></a>; date, host and command line:
<code>.auvcli-output.json</code>.</p>"""
    notes = {f"{k}.{x}": v for k, v in FILE_NOTES.items() for x in ("png", "svg", "pdf")}
    return L.page(f"auvcli sweep ({title_of(cfg)})", body, "sweep", files, out=out, folder=folder,
                  self_contained=self_contained, descriptions=notes)
