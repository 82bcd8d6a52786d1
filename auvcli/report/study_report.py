"""Outputs of a design study: CSV tables, JSON summary, the Pareto figure, provenance and index.html.

Folder layout (written atomically through :class:`auvcli.output.folder.OutputDir`)::

    study.csv         one row per point: inputs, design, nominal metrics, Monte Carlo success, feasibility
    pareto.csv        the rows on the Pareto front (settling time, rudder total variation, MC success)
    study.json        summary (the same as ``auvcli study --json``)
    pareto.png        settling time against rudder total variation, coloured by MC success, front ringed
    provenance.json   config, versions, git revision, seeds (deterministic)
    index.html        the page (shared layout, every file linked)
"""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence

from auvcli.output.folder import OutputDir
from auvcli.output.serialize import json_safe
from auvcli.report import layout as L
from auvcli.report.layout import escape as _e
from auvcli.report.names import count, vehicle_fields, vehicle_title
from auvcli.report.save import save_figure, shown_and_alternates
from auvcli.report.study_figures import pareto_figure
from auvcli.study.result import StudyResult
from auvcli.vehicle.models import title_of

FILES = ("study.csv", "pareto.csv", "study.json", "pareto.png", "provenance.json", "index.html")
DESCRIPTIONS = {"study.csv": "one row per design point: inputs, gains, nominal metrics, Monte Carlo success, reason",
                "pareto.csv": "the points on the Pareto front", "study.json": "summary (the same as --json)",
                **{f"pareto.{x}": "Pareto scatter" for x in ("png", "svg", "pdf")}}


_n = functools.partial(L.num, inf="&ndash;")  # a number; an infinite one is a dash


def write(od: OutputDir, result: StudyResult, summary: dict, config, *, formats: Sequence[str] = ("png",),
          dpi: float = 100, self_contained: bool = False) -> None:
    """Write every file of :data:`FILES` into the open output folder ``od``.

    The parameters are those of :func:`auvcli.report.montecarlo_report.write`, with ``result`` the
    :class:`StudyResult` and one figure (``pareto``).
    """
    od.write_csv("study.csv", result.to_pandas())
    od.write_csv("pareto.csv", result.front())
    od.write_json("study.json", json_safe({**summary, **vehicle_fields(config)}))
    man = result.plan.manoeuvre
    fig = pareto_figure(result.table, duration_s=float(man.duration), with_mc=result.plan.study.mc_samples > 0,
                        title=f"{vehicle_title(config)}: design study: {count(len(result), 'point')}, "
                              f"{summary['n_front']} on the front")
    shown, alternates = shown_and_alternates(save_figure(fig, od, "pareto", formats=formats, dpi=dpi))
    s = result.plan.study
    prov = od.write_provenance(config, seed=s.mc_seed,
                               extra={"backend": result.plan.backend, "points_seed": s.seed if s.mode == "random"
                                      else None, "n_points": len(result)})
    od.write_text("index.html", render(result, summary, prov, files=L.folder_files(od.tmp), out=od.path,
                                       image=shown, alternates=alternates, folder=od.tmp,
                                       self_contained=self_contained))


_COLS = (("point", "point", "d"), ("poles", "poles (1/s)", "poles"),
         ("eta", "η", ".3g"), ("phi", "φ", ".3g"), ("speed_mps", "speed (m/s)", ".3g"),
         ("settling_time_s", "settling time (s)", ".1f"), ("rudder_total_variation_rad", "rudder TV (rad)", ".3g"),
         ("overshoot_deg", "overshoot (deg)", ".3g"), ("heading_error_final_deg", "final heading error (deg)", ".3g"),
         ("mc_success_rate", "MC success", "%"))


def _table(df, limit: int | None = None) -> str:
    head = "".join(f"<th>{_e(h)}</th>" for _, h, _ in _COLS) + "<th class='l'>feasible / reason</th>"
    rows = []
    for _, r in (df if limit is None else df.head(limit)).iterrows():
        cells = []
        for c, _, f in _COLS:
            v = r[c] if c in r else None
            if f == "poles":
                v = ", ".join(L.num(r[f"pole{j}"], ".3g") for j in (1, 2, 3))
                cells.append(f"<td class='num'>{v}</td>")
            elif f == "d":
                cells.append(f"<td class='num'>{int(v)}</td>")
            elif f == "%":
                cells.append(f"<td class='num'>{'&ndash;' if v != v else f'{100 * v:.0f}&nbsp;%'}</td>")
            else:
                cells.append(f"<td class='num'>{_n(v, f)}</td>")
        why = "yes" if r["feasible"] else f"no: {_e(r['reason'])}"
        cls = "" if r["feasible"] else " class='bad'"
        rows.append(f"<tr{cls}>{''.join(cells)}<td class='l'>{why}</td></tr>")
    return f"<div class='tablewrap'><table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>"


def render(result: StudyResult, summary: dict, provenance: dict, *, files: Sequence[str] = (),
           out: str | os.PathLike[str] | None = None, image: str = "pareto.png", alternates: Sequence[str] = (),
           folder: str | os.PathLike[str] | None = None, self_contained: bool = False) -> str:
    """The index.html page as text (every number from ``result`` / ``summary``).

    Parameters
    ----------
    result : StudyResult
        The study.
    summary : dict
        ``result.summary()``.
    provenance : dict
        Deterministic provenance record.
    files : sequence of str
        Every file of the report folder.
    out : path, optional
        Final folder of the report (sibling reports are linked in the header).
    image : str
        The Pareto figure shown (PNG, else SVG).
    alternates : sequence of str
        The same figure in the other formats (linked in its caption).
    folder : path, optional
        Folder holding the image now (for ``self_contained``).
    self_contained : bool
        Inline the image as a data URI.

    Returns
    -------
    str
    """
    s = summary
    man, mc = s["manoeuvre"], s["monte_carlo"]
    inp = s["inputs"]
    if s["mode"] == "grid":
        what = (f"grid: {len(inp['pole_sets'])} pole sets {_e(inp['pole_sets'])} × η {_e(inp['eta'])} × "
                f"φ {_e(inp['phi'])} × speeds {_e(inp['speeds_mps'])} m/s")
    else:
        what = (f"random: {count(inp['points'], 'point')} (seed {inp['seed']}), pole 2 in {_e(inp['pole2'])}, "
                f"pole 3 in {_e(inp['pole3'])} 1/s, η in {_e(inp['eta'])}, φ in {_e(inp['phi'])}, speed in "
                f"{_e(inp['speed_mps'])} m/s")
    course = ", ".join(f"{_n(h, 'g', 'deg')} at {_n(t, 'g', 's')}"
                       for t, h in zip(man["course_times_s"], man["course_deg"], strict=True))
    obj = ", ".join(f"{_e(k)} ({'minimise' if v == 'min' else 'maximise'})" for k, v in s["objectives"].items())
    infeas = "".join(f"<li>{c} &times; {_e(r)}</li>" for r, c in s["infeasible"].items()) or "<li>none</li>"
    settings = [
        ("points", what),
        ("design", f"{_e(s['design']['model'])} yaw model of each point's speed, the point's poles, constant η and "
                   f"φ; declared ‖Δf‖ bound {s['design']['delta_f_bound']:g}"),
        ("manoeuvre ([simulation])", f"ψ_d {course}; {_n(man['duration_s'], 'g', 's')} at dt "
                                     f"{_n(man['dt_s'], 'g', 's')}; {_e(man['switching'])} law; disturbance "
                                     f"{_e(man['disturbance']['kind'])}; rudder saturation {man['rudder_saturation']}"),
        ("Monte Carlo", f"{mc['samples_per_point']} samples per point, seed {mc['seed']}, {_e(mc['samples'])}; "
                        f"{_e(mc['distribution'])} spreads {_e(mc['spread'])}; current up to "
                        f"{_n(mc['current_speed_max_mps'], 'g', 'm/s')}; initial heading error ±"
                        f"{_n(mc['initial_heading_error_deg'], 'g', 'deg')}; success: |final heading error| ≤ "
                        f"{_n(mc['success']['heading_tolerance_deg'], 'g', 'deg')} and rudder saturated &lt; "
                        f"{_n(100 * mc['success']['max_saturation_fraction'], 'g', '%')} of the run"),
        ("front objectives", obj),
        ("engine", f"{_e(s['backend'])} plant derivative; each chunk of points is one batch of points × "
                   f"(nominal + samples) runs"),
    ]
    dl = "".join(f"<dt>{_e(k)}</dt><dd>{v}</dd>" for k, v in settings)
    cfg = provenance.get("config") or {}
    git = provenance.get("git") or {}
    rev = "not a git checkout" if not git.get("revision") else (
        git["revision"] + (" (uncommitted changes)" if git.get("dirty") else ""))
    pdl = "".join(f"<dt>{_e(k)}</dt><dd>{_e(v)}</dd>" for k, v in
                  (("config file", cfg.get("file")), ("config sha256", cfg.get("sha256")), ("git revision", rev)))
    front = result.front()
    law = s["design"].get("law", "smc")
    title = {"smc": "the sliding-mode yaw law", "ismc": "the integral sliding-mode yaw law (ismc)",
             "sta": "the super-twisting yaw law (sta)"}.get(law, f"the {_e(law)} yaw law")
    sta_note = ("<p class='note'>The super-twisting law's gains k<sub>1</sub>, k<sub>2</sub> come from <code>[design] "
                "disturbance_rate_bound_radps</code>, not from &eta; or &phi;: points that differ only in &eta; "
                "or &phi; fly the same law.</p>" if law == "sta" else "")
    vt = title_of(cfg)
    body = f"""<h1>Design study of {title} on the {_e(vt)}</h1>{sta_note}
<p class="sub">{count(s['n_points'], 'design point')}, {s['n_feasible']} feasible (designed, flown and settled),
<b>{s['n_front']} on the Pareto front</b>
of settling time, rudder total variation and Monte Carlo success.</p>
{L.figure(image, "Settling time against rudder total variation (log); colour: Monte Carlo success; "
          "ringed: the Pareto front (point numbers).", alt="Pareto scatter", alternates=alternates)}
<h2>Pareto front</h2>
<p class="note">Non-dominated feasible points (no other point is at least as good in every objective and better in
one), sorted by settling time. All points: <a href="study.csv"><code>study.csv</code></a>; the front:
<a href="pareto.csv"><code>pareto.csv</code></a>.</p>
{_table(front)}
<h2>Infeasible points</h2>
<ul>{infeas}</ul>
<h2>All points</h2>
<p class="note">Points that did not settle within {_n(man['settling_band_deg'], 'g', 'deg')} by the end of the run
have no settling time: they are infeasible (reason &ldquo;not settled&rdquo;) and not on the front.</p>
{_table(result.table, limit=500)}
<h2>Settings</h2>
<dl>{dl}</dl>
<h2>Provenance</h2>
<dl>{pdl}</dl>"""
    return L.page(f"auvcli design study ({vt})", body, "study", files, out=out, descriptions=DESCRIPTIONS,
                  folder=folder,
                  self_contained=self_contained)
