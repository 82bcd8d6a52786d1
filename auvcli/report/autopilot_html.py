"""The HTML pages of the coupled autopilot: its study (``reports/autopilot/index.html``) and its Monte Carlo.

Only renders: every number comes from :class:`~auvcli.autopilot.study.AutopilotRuns`,
:class:`~auvcli.autopilot.study.Feasibility` and :class:`~auvcli.autopilot.checks.AutopilotChecks`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from auvcli.autopilot.checks import AutopilotChecks
from auvcli.autopilot.study import AutopilotRuns, Feasibility
from auvcli.report import flown as FL
from auvcli.report import layout as L

if TYPE_CHECKING:
    from auvcli.autopilot.montecarlo import CoupledMonteCarloResult

_RUN_COLS = [("speed_mps", "u0 (m/s)", ".3g"), ("switching", "law", "s"),
             ("depth_settling_time_s", "depth settling (s)", ".4g"),
             ("depth_error_final_m", "final depth error (m)", ".2g"),
             ("depth_overshoot_m", "depth overshoot (m)", ".2g"), ("pitch_max_deg", "max |θ| (deg)", ".3g"),
             ("heading_settling_time_s", "heading settling (s)", ".4g"),
             ("heading_error_final_deg", "final heading error (deg)", ".2g"),
             ("heading_overshoot_deg", "heading overshoot (deg)", ".3g"),
             ("stern_plane_total_variation_rad", "stern TV (rad)", ".4g"),
             ("stern_plane_saturation_fraction", "stern saturated", ".3g"),
             ("heading_rudder_total_variation_rad", "rudder TV (rad)", ".4g"),
             ("heading_saturation_fraction", "rudder saturated", ".3g"),
             ("stern_plane_reversals", "stern reversals", ".0f"),
             ("heading_rudder_reversals", "rudder reversals", ".0f"),
             ("stern_plane_energy", "stern energy (rad² s)", ".3g"),
             ("heading_control_energy", "rudder energy (rad² s)", ".3g")]
_COUP_COLS = [("speed_mps", "u0 (m/s)", ".3g"), ("switching", "law", "s"),
             ("z_on", "max |depth error| in turn, depth on (m)", ".3g"),
             ("z_off", "… depth off (m)", ".3g"),
             ("psi_on", "max |heading error| in depth change, yaw on (deg)", ".3g"),
             ("psi_off", "… yaw off (deg)", ".3g"),
             ("roll_on", "max |roll| in turn, depth on (deg)", ".3g"), ("roll_off", "… depth off (deg)", ".3g")]
_CURR_COLS = [("speed_mps", "u0 (m/s)", ".3g"), ("current", "current NED (m/s)", "s"),
             ("ez", "final depth error (m)", ".3g"), ("ep", "final heading error (deg)", ".2g"),
             ("ts", "depth settling (s)", ".4g")]
_FEAS_COLS = [("speed_mps", "u0 (m/s)", ".3g"), ("design_ok", "design", "s"),
             ("poles_error", "pole error (1/s)", ".2g"), ("stern_plane_trim_deg", "stern trim (deg)", ".3g"),
             ("depth_settling_time_s", "settling (s)", ".4g"), ("depth_overshoot_m", "overshoot (m)", ".2g"),
             ("pitch_max_deg", "max |θ| (deg)", ".3g"),
             ("stern_plane_saturation_fraction", "stern saturated", ".3g"), ("feasible", "feasible", "s"),
             ("reason", "reason", "s")]
_CK_COLS = [("check", "check", "s"), ("speed_mps", "u0 (m/s)", ".3g"), ("switching", "law", "s"),
            ("value", "value", ".3g"), ("target", "target", "s"), ("passed", "passed", "s")]


def _coupling_rows(study: AutopilotRuns) -> list[dict]:
    """The cross-coupling table: each channel's error with the other channel on and off."""
    d, sp = study.design, study.spec
    coup = []
    for u in d.speed:
        for sw in sp.switching:
            coup.append({"speed_mps": u, "switching": sw,
                         "z_on": study.value(u, sw, "turn", "depth_error_max_m"),
                         "z_off": study.value(u, sw, "turn, depth off", "depth_error_max_m"),
                         "psi_on": study.value(u, sw, "depth change", "heading_overshoot_deg"),
                         "psi_off": study.value(u, sw, "depth change, yaw off", "heading_overshoot_deg"),
                         "roll_on": study.value(u, sw, "turn", "roll_max_deg"),
                         "roll_off": study.value(u, sw, "turn, depth off", "roll_max_deg")})
    return coup


def _current_rows(study: AutopilotRuns) -> list[dict]:
    """The ocean-current table (tanh runs; NaN without tanh)."""
    d, sp = study.design, study.spec
    curr = []
    for u in d.speed:
        for k, c in enumerate(sp.study_currents):
            v = f"combined, current {k + 1}"
            curr.append({"speed_mps": u, "current": " ".join(f"{x:g}" for x in c),
                         "ez": study.value(u, "tanh", v, "depth_error_final_m") if "tanh" in sp.switching else np.nan,
                         "ep": study.value(u, "tanh", v, "heading_error_final_deg") if "tanh" in sp.switching
                         else np.nan,
                         "ts": study.value(u, "tanh", v, "depth_settling_time_s") if "tanh" in sp.switching
                         else np.nan})
    return curr


def _run_cols(df: pd.DataFrame) -> list[tuple[str, str, str]]:
    """The run table's columns: with a ``law`` column in the runs (several control laws flown), the law and its
    switching function side by side; columns the runs do not have are left out."""
    cols = list(_RUN_COLS)
    if "law" in df:
        cols[1:2] = [("law", "law", "s"), ("switching", "switching", "s")]
    return [c for c in cols if c[0] in df]


def _table(df: pd.DataFrame, cols: Sequence[tuple[str, str, str]]) -> str:
    head = "".join(f"<th>{L.escape(h)}</th>" for _, h, _ in cols)
    body = []
    for r in df.to_dict("records"):
        cells = []
        for k, _, fmt in cols:
            v = r[k]
            cells.append(f"<td class='l'>{L.escape(v)}</td>" if fmt == "s" else f"<td>{L.num(v, fmt)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<div class='tablewrap'><table><tr>{head}</tr>{''.join(body)}</table></div>"


def render(study: AutopilotRuns, feas: Feasibility, checks: AutopilotChecks, *, images: dict, files: Sequence[str],
           out=None, alternates: dict | None = None, folder=None, self_contained: bool = False,
           vehicle: str = "") -> str:
    """The HTML page of the study.

    Parameters
    ----------
    study : AutopilotRuns
    feas : Feasibility
    checks : AutopilotChecks
    images : dict
        Figure key -> file name.
    files : sequence of str
        Files of the folder (files section).
    out : path, optional
        Final folder (for the header links).
    alternates : dict, optional
        Figure key -> the same figure in the other formats (linked in its caption).
    folder : path, optional
        Folder holding the images now (for ``self_contained``).
    self_contained : bool
        Inline the images as data URIs.
    vehicle : str
        The vehicle's title (its file's ``[source] name``), named in the header.
    """
    alts = alternates or {}

    def fig(key: str, caption: str) -> str:
        return L.figure(images[key], caption, alternates=alts.get(key, ())) if key in images else ""

    d, sp = study.design, study.spec
    dt = d.to_pandas()
    st = d.dive.states
    design_cols = [("speed_mps", "u0 (m/s)", ".3g")] + [(f"dive_K_{s}", f"K_{s}", ".4g") for s in st] + \
        [(f"dive_S_{s}", f"S_{s}", ".4g") for s in st] + [("dive_switching_gain", "g (rad)", ".4g"),
                                                          ("dive_eta", "η", ".3g"), ("dive_phi", "φ", ".3g"),
                                                          ("dive_poles_placed", "placed poles (1/s)", "s"),
                                                          ("dive_poles_achieved", "eig(A − bK) (1/s)", "s")]
    runs = study.runs
    comb = runs[runs["variant"] == "combined"]
    frange = feas.range_text("–")
    zsteps = ", ".join(f"{z:g} m at {t:g} s" for t, z in sp.depth_steps) or "none"
    csteps = ", ".join(f"{math.degrees(h):g}° at {t:g} s" for t, h in sp.course_steps) or "none"
    ds = d.dive_specs[0]
    body = f"""
<h1>Coupled autopilot of the {L.escape(vehicle)}: steering and diving together (beyond the paper)</h1>
<p class="sub">The paper designs the yaw plane only and names the limitation itself (section 3). Here the
yaw sliding-mode law (rudder, [design]) and a depth sliding-mode law (stern plane, [design.dive], the
same design method: Ackermann with one pole at 0, S the left null vector, g = −η/(Sᵀb), boundary layer φ)
fly together on the full 6-DOF model; the propeller is held at trim ({L.escape(sp.propeller)}).
Depth z is NED (positive down).</p>
<p><b>{FL.HEADING}</b>: {FL.loop_line(study.loop)}.</p>
<h2>Checks</h2>
<p>{'All checks pass.' if checks.all_passed else '<b>Some checks fail.</b>'}</p>
{_table(checks.table, _CK_COLS)}
<h2>Depth design</h2>
<p>Plane <b>{L.escape(d.dive.plane)}</b> (states {L.escape(', '.join(st))}), model {L.escape(ds.model.name)},
{L.escape(ds.eta.text)}, φ = {ds.phi:g}; poles scaled with u0 (source: {L.escape(ds.source)}).
Sign convention of S: unit length with its first entry (S_{L.escape(st[0])}) &gt; 0.</p>
{_table(dt, design_cols)}
<h2>Combined manoeuvre</h2>
<p>Depth steps: {L.escape(zsteps)} (from {sp.initial_depth:g} m); course steps: {L.escape(csteps)};
{sp.duration:g} s, dt = {sp.dt:g} s; fins saturate at ±{math.degrees(study.fin_limit):g}°.
During the reaching phase the depth channel glides at a constant rate η/|S_z| (the zero pole is
z's own integrator), then the placed poles settle it.</p>
{_table(comb, _run_cols(comb))}
{''.join(fig(f'combined_{i}', f'Combined manoeuvre at {u:g} m/s (sign and tanh)') for i, u in enumerate(d.speed))}
<h2>Cross-coupling</h2>
<p>The 30° turn with the depth command held, and the depth change with the course held, each with the other
channel on and off (off: that fin held at trim).</p>
{_table(pd.DataFrame(_coupling_rows(study)), _COUP_COLS)}
{fig('coupling', 'Cross-coupling, tanh')}
<h2>Constant ocean current</h2>
<p>Velocity feedback is relative to the water. A uniform horizontal current moves the vehicle over
ground but does not change its depth or heading; a vertical current needs a steady climb relative to the
water, which the sliding surface only holds with a depth offset (the pure sliding-mode law has no
integrator; <code>depth_ki</code> in the builder adds one).</p>
{_table(pd.DataFrame(_current_rows(study)), _CURR_COLS)}
{fig('current', 'Combined manoeuvre in constant currents, tanh')}
<h2>Feasible speed range of the depth design</h2>
<p>Feasible: trim exists, the poles are placed, and a {feas.depth_step:g} m tanh depth step settles within
{sp.depth_band:g} m with the stern plane saturated for less than 20 % of the run, flown with
{L.escape(feas.sensors)} sensors (the true signals: a property of the design does not depend on random
sensor draws). Feasible range:
<b>{L.escape(frange)}</b>. The linear design columns are also in <code>sweep.csv</code> (auvcli sweep).</p>
{_table(feas.table, _FEAS_COLS)}
{fig('feasibility', 'Depth step against speed')}
"""
    return L.page(f"Coupled autopilot ({vehicle})", body, "autopilot", files, out=out, folder=folder,
                  self_contained=self_contained)


def montecarlo_page(result: CoupledMonteCarloResult, *, files, out=None, vehicle: str = "") -> str:
    """A short HTML page of the coupled Monte Carlo (success rates and medians per law).

    Parameters
    ----------
    result : CoupledMonteCarloResult
    files : sequence of str
    out : path, optional
    vehicle : str
        The vehicle's title, named in the header.
    """
    s = result.summary()
    rows = []
    for law, v in s["laws"].items():
        m = v["median"]
        rows.append(f"<tr><td class='l'>{L.escape(law)}</td><td>{L.num(100 * v['heading_success_rate'], '.1f', '%')}"
                    f"</td><td>{L.num(100 * v['depth_success_rate'], '.1f', '%')}</td>"
                    f"<td>{L.num(100 * v['success_rate'], '.1f', '%')}</td>"
                    f"<td>{L.num(m['heading_rudder_total_variation_rad'], '.4g')}</td>"
                    f"<td>{L.num(m['stern_plane_total_variation_rad'], '.4g')}</td>"
                    f"<td>{L.num(m['heading_control_energy'], '.4g')}</td><td>{L.num(m['stern_plane_energy'], '.4g')}"
                    f"</td><td>{L.num(m['depth_settling_time_s'], '.4g')}</td></tr>")
    body = (f"<h1>Monte Carlo: coupled autopilot of the {L.escape(vehicle)}, {len(result)} samples at "
            f"{result.spec.speed:g} m/s, seed "
            f"{result.samples.seed}</h1><p class='sub'>Yaw and depth laws designed on the nominal model; each sample "
            "flies the [autopilot] combined manoeuvre with its current and initial heading error. Success: "
            f"|final heading error| &le; {s['heading_tolerance_deg']:g}&deg; and |final depth error| &le; "
            f"{s['depth_tolerance_m']:g} m{_allowance(s)}, each fin saturated &lt; "
            f"{100 * s['max_saturation_fraction']:g} % of the run. Diverged runs: {s['diverged_runs']}.</p>"
            f"<p><b>{FL.HEADING}</b>: {FL.loop_line(s.get('loop'))}.</p>"
            "<table><tr><th class='l'>law</th><th>heading success</th><th>depth success</th><th>both</th>"
            "<th>rudder TV (rad, median)</th><th>stern TV (rad, median)</th><th>rudder energy (median)</th>"
            "<th>stern energy (median)</th><th>depth settling (s, median)</th></tr>" + "".join(rows) + "</table>")
    return L.page(f"Monte Carlo (coupled autopilot, {vehicle})", body, "montecarlo", files, out=out)


def _allowance(s: dict) -> str:
    """The sensors' bias allowance inside the coupled Monte Carlo's tolerances, as text (empty on true signals)."""
    a = s.get("sensor_bias_allowance") or {}
    if not (a.get("depth_m") or a.get("heading_deg")):
        return ""
    return (f" (each including 3 &times; the sensors' bias std: {a['heading_deg']:g}&deg; and {a['depth_m']:g} m; "
            "an autopilot holds the heading and depth it measures)")
