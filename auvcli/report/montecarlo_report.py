"""Outputs of a Monte Carlo study: CSV tables, JSON summary, figures, provenance and index.html.

Folder layout (written atomically through :class:`auvcli.output.folder.OutputDir`)::

    results.csv       one row per (sample, law): factors, current, initial heading error, metrics, success
    worst.csv         the worst samples of the law under test, with their parameters
    summary.json      the same results as ``auvcli montecarlo --json``
    histograms.png    settling time, overshoot, rudder total variation, control energy per law
    failures.png      |final heading error| against the current speed, per law
                      (.svg/.pdf as well or instead with ``formats``)
    provenance.json   config, versions, git revision, seed (byte-identical for the same inputs;
                      date, host and command line go to the marker .auvcli-output.json)
    index.html        the page (shared layout: header linking the other reports, every file linked;
                      ``self_contained=True`` inlines the images)
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping, Sequence

from auvcli.montecarlo.run import WORST_KEYS, MonteCarloResult
from auvcli.output.folder import OutputDir
from auvcli.output.serialize import json_safe
from auvcli.report import layout as L
from auvcli.report.layout import escape
from auvcli.report.montecarlo_figures import LABELS, failure_map, histograms
from auvcli.report.names import vehicle_fields, vehicle_title
from auvcli.report.save import name_vehicle, save_figure, shown_and_alternates
from auvcli.vehicle.models import title_of

FILES = ("results.csv", "worst.csv", "summary.json", "histograms.png", "failures.png", "provenance.json",
         "index.html")


_e = escape


_n = functools.partial(L.num, inf="&ndash;")  # a number; an infinite one is a dash


def write(od: OutputDir, result: MonteCarloResult, summary: dict, config, *, formats: Sequence[str] = ("png",),
          dpi: float = 100, self_contained: bool = False, results_written: bool = False) -> None:
    """Write every file of :data:`FILES` into the open output folder ``od`` (figures in each of ``formats``).

    Parameters
    ----------
    od : OutputDir
        The open output folder.
    result : MonteCarloResult
        The study.
    summary : dict
        ``result.summary()``.
    config : Config
        The loaded config; its provenance is recorded with :meth:`OutputDir.write_provenance`
        (seed of the samples, backend).
    formats : sequence of str
        Figure formats (``png``, ``svg``, ``pdf``); the page shows the PNG (else the SVG).
    dpi : float
        Resolution of the raster figures, dots per inch.
    self_contained : bool
        Inline the images in index.html as data URIs.
    results_written : bool
        results.csv is in ``od`` already (streamed chunk by chunk: :mod:`auvcli.montecarlo.stream`).
    """
    import matplotlib.pyplot as plt

    if not results_written:
        od.write_csv("results.csv", result.to_pandas())
    od.write_csv("worst.csv", result.worst(count=20))
    od.write_json("summary.json", json_safe({**summary, **vehicle_fields(config)}))
    title = (f"Monte Carlo: {len(result)} samples at {result.spec.speed:g} m/s, seed {result.samples.seed} "
             f"(same samples for every law)")
    images, alternates = {}, {}
    current = {"current_speed_mps": result.samples.current_speed_mps}  # all the failure map reads of the samples
    for stem, fig in (("histograms", histograms(result.metrics, result.success, result.laws, title)),
                      ("failures", failure_map(current, result.metrics, result.success, result.laws,
                                               math.degrees(result.spec.heading_tolerance)))):
        names = save_figure(name_vehicle(fig, vehicle_title(config)), od, stem, formats=formats, dpi=dpi)
        plt.close(fig)
        images[stem], alternates[images[stem]] = shown_and_alternates(names)
    prov = od.write_provenance(config, seed=result.samples.seed, extra={"backend": result.backend})
    od.write_text("index.html", render(result, summary, prov, files=L.folder_files(od.tmp), images=images,
                                       alternates=alternates, out=od.path, folder=od.tmp,
                                       self_contained=self_contained))


def _law_table(summary: dict) -> str:
    keys = (("settling_time_s", "settling time (s)", ".1f"), ("overshoot_deg", "overshoot (deg)", ".3g"),
            ("rudder_total_variation_rad", "rudder total variation (rad)", ".3g"),
            ("control_energy", "control energy &int;&delta;r&sup2;&nbsp;dt (rad&sup2;&nbsp;s)", ".3g"),
            ("saturation_fraction", "rudder saturation (fraction of the run)", ".3f"))
    head = ("<tr><th class='l'>law</th><th>success</th><th>course not reached</th><th>saturated runs</th>"
            + "".join(f"<th>{h}<br>median [p5, p95]</th>" for _, h, _ in keys) + "</tr>")
    rows = []
    for law in summary["laws"]:
        s = summary["laws"][law]
        cells = "".join(
            f"<td class='num'>{_n(s['metrics'][k]['median'], f)} [{_n(s['metrics'][k]['p5'], f)}, "
            f"{_n(s['metrics'][k]['p95'], f)}]</td>" for k, _, f in keys)
        rows.append(f"<tr><td class='l'>{_e(LABELS.get(law, law))}</td>"
                    f"<td class='num'><b>{100 * s['success_rate']:.1f}&nbsp;%</b>"
                    f" ({s['n_success']})</td><td class='num'>{s['n_course_not_reached']}</td>"
                    f"<td class='num'>{s['n_saturated']}</td>{cells}</tr>")
    return f"<div class='tablewrap'><table><thead>{head}</thead><tbody>{''.join(rows)}</tbody></table></div>"


def _worst_table(result: MonteCarloResult, count: int = 10) -> str:
    df = result.worst(count=count)
    # show the factors that deviate most from 1 across these samples, plus current and heading error
    fac_cols = [c for c in df.columns if c not in ("sample", "success", *WORST_KEYS, "current_speed_mps",
                                                   "current_direction_rad", "heading_error0_rad")]
    dev = (df[fac_cols] - 1.0).abs().max().sort_values(ascending=False)
    show = list(dev.index[:6])
    cols = [("sample", "sample", "d"), ("heading_error_final_deg", "final heading error (deg)", ".3g"),
            ("settling_time_s", "settling time (s)", ".1f"),
            ("saturation_fraction", "rudder saturation (fraction of the run)", ".3f"),
            ("current_speed_mps", "current speed (m/s)", ".3f"),
            ("current_direction_rad", "current direction (deg)", ".0f"),
            ("heading_error0_rad", "initial heading error (deg)", ".2f")] + [(c, c, ".3f") for c in show]
    head = "".join(f"<th>{_e(h)}</th>" for _, h, _ in cols) + "<th>success</th>"
    rows = []
    for _, r in df.iterrows():
        cells = []
        for c, _, fmt in cols:
            v = r[c]
            if c in ("current_direction_rad", "heading_error0_rad"):
                v = math.degrees(v)
            cells.append(f"<td class='num'>{_n(v, fmt) if fmt != 'd' else int(v)}</td>")
        rows.append("<tr>" + "".join(cells) + f"<td>{'yes' if r['success'] else 'no'}</td></tr>")
    return f"<div class='tablewrap'><table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>"


def _count(n: int) -> str:
    """``three`` (the shipped laws), else the number."""
    return "three" if n == 3 else str(n)


def _current_table(bc: dict) -> str:
    e = bc["edges_mps"]
    head = "<th class='l'>ocean current speed (m/s)</th>" + "".join(
        f"<th>{e[i]:.3g} &ndash; {e[i + 1]:.3g}<br>({bc['count'][i]} samples)</th>" for i in range(len(e) - 1))
    rows = "".join(f"<tr><td class='l'>{_e(LABELS.get(law, law))}</td>" + "".join(
        f"<td class='num'>{'&ndash;' if v is None else f'{100 * v:.0f}&nbsp;%'}</td>" for v in bc[law]) + "</tr>"
        for law in bc if law not in ("edges_mps", "count"))
    return f"<div class='tablewrap'><table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table></div>"


def render(result: MonteCarloResult, summary: dict, provenance: dict, *, files: Sequence[str] = (),
           images: Mapping[str, str] | None = None, alternates: Mapping[str, Sequence[str]] | None = None,
           out: str | os.PathLike[str] | None = None, folder: str | os.PathLike[str] | None = None,
           self_contained: bool = False) -> str:
    """The index.html page as text (every number from ``result`` / ``summary``).

    Parameters
    ----------
    result : MonteCarloResult
        The study.
    summary : dict
        ``result.summary()``.
    provenance : dict
        Deterministic provenance record.
    files : sequence of str
        Every file of the report folder (linked in the files section).
    images : mapping, optional
        ``{"histograms": file, "failures": file}`` shown (default the PNGs).
    alternates : mapping, optional
        Image file -> the same figure in other formats.
    out : path, optional
        Final folder of the report (sibling reports are linked in the header).
    folder : path, optional
        Folder holding the images now (for ``self_contained``).
    self_contained : bool
        Inline the images as data URIs.
    """
    img = {"histograms": "histograms.png", "failures": "failures.png", **(images or {})}
    alts = alternates or {}
    s = summary
    sw = s["switching"]
    d = s["design"]
    man = s["manoeuvre"]
    unc = s["uncertainty"]
    base = s["baseline"]
    off = unc.get("spread_not_applied", ())
    spread = ", ".join(f"{g} &plusmn;{100 * v:g} %" + (" (not applied: this vehicle model has no parameter in the "
                                                         "group)" if g in off else "")
                       for g, v in unc["spread"].items())
    course = ", ".join(f"{_n(h, 'g', 'deg')} at {_n(t, 'g', 's')}"
                       for t, h in zip(man["course_times_s"], man["course_deg"], strict=True))
    dist = man["disturbance"]
    dtext = "none" if dist["kind"] == "none" else (
        f"{dist['kind']}: sway {dist['sway_force_N']:g} N, yaw {dist['yaw_moment_Nm']:g} N m"
        + (f", period {dist['period_s']:g} s" if dist["kind"] == "sinusoid" else ""))
    rates = " ".join(f"<span class='{'pass' if s['laws'][law]['success_rate'] >= 0.95 else 'fail'}'>"
                     f"{_e(LABELS.get(law, law))}: {100 * s['laws'][law]['success_rate']:.1f}&nbsp;%</span>"
                     for law in s["laws"])
    cfg = provenance.get("config") or {}
    versions = ", ".join(f"{k} {v}" for k, v in (provenance.get("versions") or {}).items())
    settings = [
        ("samples, seed", f"{s['samples']}, {s['seed']} (same seed &rarr; identical numbers)"),
        ("speed", f"{_n(s['speed_mps'], 'g', 'm/s')}; all {_count(len(s['laws']))} laws fly every sample; worst "
                  "samples listed for "
                  f"{_e(sw)}"),
        ("design (nominal model)", f"{_e(d['model'])} model, poles {_e(d['poles'])}, "
                                   f"K = {_e([round(k, 4) for k in d['K']])}, S = {_e([round(k, 4) for k in d['S']])}, "
                                   f"gain {d['switching_gain']:.4g}, "
                                   f"eta {d['eta']:g}, phi {d['phi']:g}"),
        ("uncertainty", f"{_e(unc['distribution'])}: {spread}"),
        ("ocean current", f"uniform speed in [0, {_n(unc['current_speed_max_mps'], 'g', 'm/s')}], uniform direction"),
        ("initial heading error", f"uniform in &plusmn;{_n(unc['initial_heading_error_deg'], 'g', 'deg')}"),
        ("manoeuvre ([simulation])", f"commanded course ψ_d {course}; {_n(man['duration_s'], 'g', 's')}, "
                                     f"dt {_n(man['dt_s'], 'g', 's')}; disturbance "
                                     f"{_e(dtext)}; rudder saturation {man['rudder_saturation']}, "
                                     f"actuator lag {man['actuator_lag']}"),
        ("success", f"|final heading error| &le; {_n(s['criteria']['heading_tolerance_deg'], 'g', 'deg')} and rudder "
                    f"saturated &lt; {_n(100 * s['criteria']['max_saturation_fraction'], 'g', '%')} of the run"),
        ("baseline", f"{_e(base['description'])}; heading poles {_e(base['heading_poles'])} 1/s; K_lin = "
                     f"{_e([round(k, 4) for k in base['K']])}, k_i = {base['integrator_gain']:.4g}"),
        ("trim", f"{_e(s['trim']['source'])} (nominal trim residual under the samples' parameters: "
                 f"max |x_dot| = {s['trim']['nominal_residual_max']:.2g})"),
        ("engine", f"one batch of {len(s['laws']) * s['samples']} runs ({_e(result.backend)} plant derivative), "
                   "streaming metrics"),
    ]
    dl = "".join(f"<dt>{_e(k)}</dt><dd>{v}</dd>" for k, v in settings)
    git = provenance.get("git") or {}
    rev = "not a git checkout" if not git.get("revision") else (
        git["revision"] + (" (uncommitted changes)" if git.get("dirty") else ""))
    prov = [("config file", cfg.get("file")), ("config sha256", cfg.get("sha256")), ("git revision", rev),
            ("versions", versions)]
    pdl = "".join(f"<dt>{_e(k)}</dt><dd>{_e(v)}</dd>" for k, v in prov)
    fig_h = L.figure(img["histograms"], "Distributions over the samples (log axes where the laws differ by orders "
                     "of magnitude).", alternates=alts.get(img["histograms"], ()), alt="histograms")
    fig_f = L.figure(img["failures"], "Final heading error against the ocean current's speed.",
                     alternates=alts.get(img["failures"], ()), alt="failures against current")
    body = f"""<h1>Monte Carlo robustness of the sliding-mode yaw law on the {_e(title_of(cfg))}</h1>
<p class="sub">{s['samples']} random vehicles and environments around the nominal {_e(title_of(cfg))} at
{_n(s['speed_mps'], 'g', 'm/s')};
the controller is designed once, on the nominal model. Every law flies the same samples.</p>
<div class="badges">{rates}</div>
<h2>Success and metrics</h2>
{_law_table(s)}
<p class="note">Metrics refer to the last course change. Settling time: |heading error| within
{_n(man['settling_band_deg'], 'g', 'deg')} for good (runs not settled by the end are excluded from its statistics).
Data per sample: <a href="results.csv"><code>results.csv</code></a>; summary:
<a href="summary.json"><code>summary.json</code></a>; every file: <a href="#files">Files</a>.</p>
{fig_h}
{fig_f}
<h2>Success against the ocean current</h2>
{_current_table(s['by_current_speed'])}
<h2>Worst samples ({_e(sw)})</h2>
<p class="note">Failures first, then by |final heading error|. Factor columns: the perturbations that deviate most
from nominal among these samples (all factors: <a href="worst.csv"><code>worst.csv</code></a>).</p>
{_worst_table(result)}
<h2>Settings</h2>
<dl>{dl}</dl>
<h2>Provenance</h2>
<dl>{pdl}</dl>
<p class="note">Full record: <a href="provenance.json"><code>provenance.json</code></a>; date, host and command
line: <code>.auvcli-output.json</code>.</p>"""
    return L.page(f"auvcli Monte Carlo ({title_of(cfg)})", body, "montecarlo", files, out=out, folder=folder,
                  self_contained=self_contained,
                  descriptions={"histograms.png": "distributions per law", "failures.png": "error against current"})
