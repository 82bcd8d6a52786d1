"""Render the coupled-autopilot study: figures (PNG) and the HTML page (``reports/autopilot``).

Only renders: every number comes from :class:`~auvcli.autopilot.study.AutopilotRuns`,
:class:`~auvcli.autopilot.study.Feasibility` and :class:`AutopilotChecks`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from auvcli.autopilot.study import AutopilotRuns, Feasibility
from auvcli.report import layout as L
from auvcli.report.figures import C_CMD, C_LIM, C_SIGN, C_TANH, figure_legend, legend_outside, limit_lines
from auvcli.report.save import shown_and_alternates
from auvcli.vehicle.dynamics import STATE_NAMES

COLOURS = {"sign": C_SIGN, "tanh": C_TANH}
_Z, _TH, _PSI, _PHI = (STATE_NAMES.index(s) for s in ("z", "theta", "psi", "phi"))


@dataclasses.dataclass(frozen=True)
class AutopilotChecks:
    """Pass/fail of the study's acceptance checks (one row each).

    Attributes
    ----------
    table : pandas.DataFrame
        check, speed_mps, switching, value, target, passed.
    """

    table: pd.DataFrame

    def to_pandas(self) -> pd.DataFrame:
        """The table."""
        return self.table

    @property
    def all_passed(self) -> bool:
        """Whether every check passed."""
        return bool(self.table["passed"].all())


def study_checks(study: AutopilotRuns) -> AutopilotChecks:
    """The acceptance checks of the combined manoeuvre and of the depth design.

    - closed-loop linear poles of each depth law equal the placed ones (1e-6 1/s);
    - S is a unit left null vector of A_c (|S| = 1, |S^T A_c| < 1e-9);
    - combined manoeuvre, each speed and switching function: the run settles, and at the end
      |depth error| <= depth band and |heading error| <= heading band.

    Parameters
    ----------
    study : AutopilotRuns

    Returns
    -------
    AutopilotChecks
    """
    rows = []
    d = study.design
    for i, u in enumerate(d.speed):
        ev = np.sort(np.linalg.eigvals(d.dive.Ac[i]).real)
        err = float(np.abs(ev - np.sort(d.dive_specs[i].poles)).max())
        rows.append(("depth poles placed (max |achieved - placed|, 1/s)", float(u), "-", err, "<= 1e-6", err <= 1e-6))
        S = d.dive.S[i]
        res = float(np.abs(S @ d.dive.Ac[i]).max())
        ok = abs(np.linalg.norm(S) - 1) < 1e-12 and res < 1e-9
        rows.append(("S unit left null vector of A_c (max |S^T A_c|)", float(u), "-", res, "< 1e-9, |S| = 1", ok))
    band_z, band_psi = study.spec.depth_band, math.degrees(study.spec.heading_band)
    for u in d.speed:
        for sw in study.spec.switching:
            ez = study.value(u, sw, "combined", "depth_error_final_m")
            ts = study.value(u, sw, "combined", "depth_settling_time_s")
            rows.append(("combined: final |depth error|, m", float(u), sw, abs(ez), f"<= {band_z:g}",
                         abs(ez) <= band_z and math.isfinite(ts)))
            ep = study.value(u, sw, "combined", "heading_error_final_deg")
            tp = study.value(u, sw, "combined", "heading_settling_time_s")
            rows.append(("combined: final |heading error|, deg", float(u), sw, abs(ep), f"<= {band_psi:g}",
                         abs(ep) <= band_psi and math.isfinite(tp)))
    return AutopilotChecks(pd.DataFrame(rows, columns=["check", "speed_mps", "switching", "value", "target",
                                                       "passed"]))


def _figure(w: float, h: float) -> Figure:
    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def combined_figure(study: AutopilotRuns, speed: float) -> Figure:
    """Depth, pitch, stern plane, heading and rudder of the combined manoeuvre at ``speed`` (sign and tanh).

    Parameters
    ----------
    study : AutopilotRuns
    speed : float
    """
    fig = _figure(8.0, 10.0)
    axs = fig.subplots(5, 1, sharex=True)
    t = study.t
    fin = math.degrees(study.fin_limit)
    first = True
    for sw in study.spec.switching:
        b = study.index(speed, sw, "combined")
        c = COLOURS.get(sw, "0.3")
        lw = 0.8 if sw == "sign" else 1.4
        if first:
            axs[0].plot(t, study.z_d[:, b], color=C_CMD, ls="--", lw=1.0, label="commanded depth z_d")
            axs[3].plot(t, np.degrees(study.psi_d[:, b]), color=C_CMD, ls="--", lw=1.0, label="commanded course ψ_d")
            first = False
        axs[0].plot(t, study.x[:, b, _Z], color=c, lw=lw, label=sw)
        axs[1].plot(t, np.degrees(study.x[:, b, _TH]), color=c, lw=lw, label=sw)
        axs[2].plot(t, np.degrees(study.act[:, b, 1]), color=c, lw=lw, label=sw)
        axs[3].plot(t, np.degrees(study.x[:, b, _PSI]), color=c, lw=lw, label=sw)
        axs[4].plot(t, np.degrees(study.act[:, b, 0]), color=c, lw=lw, label=sw)
    axs[0].invert_yaxis()
    axs[0].set_ylabel("depth z, m (down)")
    axs[1].set_ylabel("pitch θ, deg")
    axs[2].set_ylabel("stern plane δs, deg")
    axs[3].set_ylabel("heading ψ, deg")
    axs[4].set_ylabel("rudder δr, deg")
    axs[4].set_xlabel("time t, s")
    limit_lines(axs[2], fin)
    limit_lines(axs[4], fin)
    for ax in axs:
        ax.grid(alpha=0.3)
    fig.suptitle(f"Combined manoeuvre at {speed:g} m/s: depth and course steps together (6-DOF)", fontsize=11)
    figure_legend(fig, axs, ncols=3, where="lower")  # outside the axes: the sign law's chatter fills the fin panels
    return fig


def coupling_figure(study: AutopilotRuns, switching: str = "tanh") -> Figure:
    """Cross-coupling with and without the other channel: depth error in the turn, heading error
    in the depth change, roll in the turn (both speeds).

    Parameters
    ----------
    study : AutopilotRuns
    switching : str
    """
    fig = _figure(10.0, 8.0)
    axs = fig.subplots(3, 1, sharex=True)
    t = study.t
    styles = {0: "-", 1: "--"}
    for i, u in enumerate(study.design.speed):
        for j, (v, lab) in enumerate((("turn", "depth channel on"), ("turn, depth off", "depth channel off"))):
            b = study.index(u, switching, v)
            axs[0].plot(t, study.x[:, b, _Z] - study.z_d[:, b], ls=styles[j], lw=1.2, color=f"C{i}",
                        label=f"{u:g} m/s, {lab}")
            if j == 0:
                axs[2].plot(t, np.degrees(study.x[:, b, _PHI]), lw=1.2, color=f"C{i}", label=f"{u:g} m/s")
        pairs = (("depth change", "yaw channel on"), ("depth change, yaw off", "yaw channel off"))
        for j, (v, lab) in enumerate(pairs):
            b = study.index(u, switching, v)
            e = np.degrees(np.remainder(study.x[:, b, _PSI] - study.psi_d[:, b] + math.pi, 2 * math.pi) - math.pi)
            axs[1].plot(t, e, ls=styles[j], lw=1.2, color=f"C{i}", label=f"{u:g} m/s, {lab}")
    axs[0].set_ylabel("depth error z − z_d, m\n(30° turn, depth held)")
    axs[1].set_ylabel("heading error, deg\n(depth change, course held)")
    axs[2].set_ylabel("roll φ, deg (30° turn)")
    axs[2].set_xlabel("time t, s")
    for ax in axs:
        ax.grid(alpha=0.3)
        legend_outside(ax)
    fig.suptitle(f"Cross-coupling ({switching}): each channel with and without the other", fontsize=11)
    return fig


def current_figure(study: AutopilotRuns, switching: str = "tanh") -> Figure:
    """Depth and heading errors of the combined manoeuvre in still water and in each study current.

    Parameters
    ----------
    study : AutopilotRuns
    switching : str
    """
    fig = _figure(8.0, 6.5)
    axs = fig.subplots(2, 1, sharex=True)
    t = study.t
    variants = ["combined"] + [f"combined, current {k + 1}" for k in range(len(study.spec.study_currents))]
    base = list(study.spec.current_ned)
    base_lab = "no current" if not any(base) else f"current {base} m/s ([autopilot] current_ned_mps)"
    for i, u in enumerate(study.design.speed):
        for j, v in enumerate(variants):
            b = study.index(u, switching, v)
            lab = base_lab if j == 0 else "current " + str(list(study.spec.study_currents[j - 1])) + " m/s"
            ls = ("-", "--", ":", "-.")[j % 4]
            axs[0].plot(t, study.x[:, b, _Z] - study.z_d[:, b], ls=ls, color=f"C{i}", lw=1.2,
                        label=f"{u:g} m/s, {lab}")
            e = np.degrees(np.remainder(study.x[:, b, _PSI] - study.psi_d[:, b] + math.pi, 2 * math.pi) - math.pi)
            axs[1].plot(t, e, ls=ls, color=f"C{i}", lw=1.2, label=f"{u:g} m/s, {lab}")
    # the steps (metres, tens of degrees) and the offsets a current leaves (centimetres, tenths of a degree)
    # on one axis each, nothing clipped: linear near zero, logarithmic beyond
    axs[0].set_yscale("symlog", linthresh=0.1)
    axs[1].set_yscale("symlog", linthresh=1.0)
    axs[0].set_ylabel("depth error z − z_d, m\n(linear within ±0.1, log beyond)")
    axs[1].set_ylabel("heading error, deg\n(linear within ±1, log beyond)")
    axs[1].set_xlabel("time t, s")
    for ax in axs:
        ax.grid(alpha=0.3)
    fig.suptitle(f"Constant ocean current (NED), combined manoeuvre, {switching}", fontsize=11)
    figure_legend(fig, axs, ncols=2, where="lower")
    return fig


def feasibility_figure(feas: Feasibility, fin_limit_deg: float) -> Figure:
    """Depth-step settling time, largest pitch and stern-plane saturation against speed.

    Parameters
    ----------
    feas : Feasibility
    fin_limit_deg : float
    """
    df = feas.table
    fig = _figure(8.0, 7.0)
    axs = fig.subplots(3, 1, sharex=True)
    sp = df["speed_mps"].to_numpy()
    ok = df["feasible"].to_numpy(bool)
    for ax, key, lab in ((axs[0], "depth_settling_time_s", "depth settling time, s"),
                         (axs[1], "pitch_max_deg", "largest |pitch θ|, deg"),
                         (axs[2], "stern_plane_saturation_fraction", "stern plane saturated,\nfraction of run")):
        y = df[key].to_numpy(float)
        ax.plot(sp, y, "o-", color=C_TANH, lw=1.2, label=f"tanh, {feas.depth_step:g} m depth step")
        ax.plot(sp[~ok], y[~ok], "x", color=C_SIGN, ms=9, mew=2, label="not feasible")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axs[2].axhline(0.2, color=C_LIM, ls=(0, (5, 3)), lw=0.9, label="feasibility limit 0.2")
    axs[2].set_xlabel("speed u0, m/s")
    fig.suptitle(f"Where the depth design works (fin limit ±{fin_limit_deg:g} deg)", fontsize=11)
    figure_legend(fig, axs, ncols=3, where="lower")
    return fig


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


def summary(study: AutopilotRuns, feas: Feasibility, checks: AutopilotChecks) -> dict:
    """JSON-ready summary: checks, the headline numbers per speed and switching, the feasible range.

    Parameters
    ----------
    study : AutopilotRuns
    feas : Feasibility
    checks : AutopilotChecks
    """
    out: dict = {"checks_passed": checks.all_passed, "speeds_mps": [float(u) for u in study.design.speed],
                 "runs": {}, "feasible_speed_range_mps": feas.feasible_range}
    keys = ("depth_settling_time_s", "depth_error_final_m", "depth_error_max_m", "depth_overshoot_m", "pitch_max_deg",
            "heading_settling_time_s", "heading_error_final_deg", "heading_overshoot_deg", "roll_max_deg",
            "stern_plane_total_variation_rad", "stern_plane_saturation_fraction",
            "heading_rudder_total_variation_rad", "heading_saturation_fraction")
    for r in study.runs.to_dict("records"):
        out["runs"][f"{r['speed_mps']:g} m/s {r['switching']} {r['variant']}"] = {k: r[k] for k in keys}
    return out


def render(study: AutopilotRuns, feas: Feasibility, checks: AutopilotChecks, *, images: dict, files: Sequence[str],
           out=None, alternates: dict | None = None, folder=None, self_contained: bool = False) -> str:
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
    run_cols = [("speed_mps", "u0 (m/s)", ".3g"), ("switching", "law", "s"),
                ("depth_settling_time_s", "depth settling (s)", ".4g"),
                ("depth_error_final_m", "final depth error (m)", ".2g"),
                ("depth_overshoot_m", "depth overshoot (m)", ".2g"), ("pitch_max_deg", "max |θ| (deg)", ".3g"),
                ("heading_settling_time_s", "heading settling (s)", ".4g"),
                ("heading_error_final_deg", "final heading error (deg)", ".2g"),
                ("heading_overshoot_deg", "heading overshoot (deg)", ".3g"),
                ("stern_plane_total_variation_rad", "stern TV (rad)", ".4g"),
                ("stern_plane_saturation_fraction", "stern saturated", ".3g"),
                ("heading_rudder_total_variation_rad", "rudder TV (rad)", ".4g"),
                ("heading_saturation_fraction", "rudder saturated", ".3g")]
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
    coup_cols = [("speed_mps", "u0 (m/s)", ".3g"), ("switching", "law", "s"),
                 ("z_on", "max |depth error| in turn, depth on (m)", ".3g"),
                 ("z_off", "… depth off (m)", ".3g"),
                 ("psi_on", "max |heading error| in depth change, yaw on (deg)", ".3g"),
                 ("psi_off", "… yaw off (deg)", ".3g"),
                 ("roll_on", "max |roll| in turn, depth on (deg)", ".3g"), ("roll_off", "… depth off (deg)", ".3g")]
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
    curr_cols = [("speed_mps", "u0 (m/s)", ".3g"), ("current", "current NED (m/s)", "s"),
                 ("ez", "final depth error (m)", ".3g"), ("ep", "final heading error (deg)", ".2g"),
                 ("ts", "depth settling (s)", ".4g")]
    feas_cols = [("speed_mps", "u0 (m/s)", ".3g"), ("design_ok", "design", "s"),
                 ("poles_error", "pole error (1/s)", ".2g"), ("stern_plane_trim_deg", "stern trim (deg)", ".3g"),
                 ("depth_settling_time_s", "settling (s)", ".4g"), ("depth_overshoot_m", "overshoot (m)", ".2g"),
                 ("pitch_max_deg", "max |θ| (deg)", ".3g"),
                 ("stern_plane_saturation_fraction", "stern saturated", ".3g"), ("feasible", "feasible", "s"),
                 ("reason", "reason", "s")]
    ck_cols = [("check", "check", "s"), ("speed_mps", "u0 (m/s)", ".3g"), ("switching", "law", "s"),
               ("value", "value", ".3g"), ("target", "target", "s"), ("passed", "passed", "s")]
    fr = feas.feasible_range
    frange = "none" if fr is None else f"{fr[0]:g} – {fr[1]:g} m/s"
    zsteps = ", ".join(f"{z:g} m at {t:g} s" for t, z in sp.depth_steps) or "none"
    csteps = ", ".join(f"{math.degrees(h):g}° at {t:g} s" for t, h in sp.course_steps) or "none"
    ds = d.dive_specs[0]
    body = f"""
<h1>Coupled autopilot: steering and diving together (beyond the paper)</h1>
<p class="sub">The paper designs the yaw plane only and names the limitation itself (section 3). Here the
yaw sliding-mode law (rudder, [design]) and a depth sliding-mode law (stern plane, [design.dive], the
same design method: Ackermann with one pole at 0, S the left null vector, g = −η/(Sᵀb), boundary layer φ)
fly together on the full 6-DOF model; the propeller is held at trim ({L.escape(sp.propeller)}).
Depth z is NED (positive down).</p>
<h2>Checks</h2>
<p>{'All checks pass.' if checks.all_passed else '<b>Some checks fail.</b>'}</p>
{_table(checks.table, ck_cols)}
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
{_table(comb, run_cols)}
{''.join(fig(f'combined_{i}', f'Combined manoeuvre at {u:g} m/s (sign and tanh)') for i, u in enumerate(d.speed))}
<h2>Cross-coupling</h2>
<p>The 30° turn with the depth command held, and the depth change with the course held, each with the other
channel on and off (off: that fin held at trim).</p>
{_table(pd.DataFrame(coup), coup_cols)}
{fig('coupling', 'Cross-coupling, tanh')}
<h2>Constant ocean current</h2>
<p>Velocity feedback is relative to the water. A uniform horizontal current moves the vehicle over
ground but does not change its depth or heading; a vertical current needs a steady climb relative to the
water, which the sliding surface only holds with a depth offset (the pure sliding-mode law has no
integrator; <code>depth_ki</code> in the builder adds one).</p>
{_table(pd.DataFrame(curr), curr_cols)}
{fig('current', 'Combined manoeuvre in constant currents, tanh')}
<h2>Feasible speed range of the depth design</h2>
<p>Feasible: trim exists, the poles are placed, and a {feas.depth_step:g} m tanh depth step settles within
{sp.depth_band:g} m with the stern plane saturated for less than 20 % of the run. Feasible range:
<b>{L.escape(frange)}</b>. The linear design columns are also in <code>sweep.csv</code> (auvcli sweep).</p>
{_table(feas.table, feas_cols)}
{fig('feasibility', 'Depth step against speed')}
"""
    return L.page("Coupled autopilot", body, "autopilot", files, out=out, folder=folder, self_contained=self_contained)


def figure_plan(study: AutopilotRuns) -> dict[str, str]:
    """The study's figures but the feasibility one: key -> file stem, in page order.

    Parameters
    ----------
    study : AutopilotRuns
    """
    plan = {f"combined_{i}": f"combined_{u:g}mps".replace(".", "p") for i, u in enumerate(study.design.speed)}
    plan["coupling"] = "coupling"
    if "tanh" in study.spec.switching and study.spec.study_currents:
        plan["current"] = "current"
    return plan


def _draw(key: str, study: AutopilotRuns, feas: Feasibility | None) -> Figure:
    if key.startswith("combined_"):
        return combined_figure(study, float(study.design.speed[int(key.split("_")[1])]))
    if key == "coupling":
        return coupling_figure(study, "tanh" if "tanh" in study.spec.switching else study.spec.switching[0])
    if key == "current":
        return current_figure(study, "tanh")
    if key == "feasibility" and feas is not None:
        return feasibility_figure(feas, math.degrees(study.fin_limit))
    raise KeyError(f"no autopilot figure {key!r}")


def figure_files(inputs: tuple, names: Sequence[str], formats: Sequence[str] = ("png",), dpi: float = 100,
                 ) -> dict[str, list[tuple[str, bytes]]]:
    """Draw the figures ``names`` and return their files' bytes (nothing written): a render
    function of :mod:`auvcli.report.figure_jobs` (the bytes :func:`auvcli.report.save.save_figure` writes).

    Parameters
    ----------
    inputs : (AutopilotRuns, Feasibility or None)
        The data (the feasibility figure needs the second).
    names : sequence of str
        Keys of :func:`figure_plan`, or ``"feasibility"``.
    formats : sequence of str
    dpi : float

    Returns
    -------
    dict
        key -> [(file name, bytes), ...] in the order of ``formats``.
    """
    from auvcli.report.save import figure_bytes

    study, feas = inputs
    stems = {**figure_plan(study), "feasibility": "feasibility"}
    out = {}
    for key in names:
        fig = _draw(key, study, feas)
        out[key] = [(f"{stems[key]}.{f}", figure_bytes(fig, f, dpi=dpi)) for f in formats]
        fig.clear()
    return out


class AutopilotFigures:
    """The study's figures (but the feasibility one) drawn on a worker while the parent works on.

    One job per figure on ``worker`` (forked after the study, so the study reaches it through the
    fork: ``worker`` holds it as ``Kept("study")``); :meth:`collect` takes back the jobs not
    started yet and draws them here (work stealing), then waits for the others. The bytes are
    the same whichever process drew a figure.

    Parameters
    ----------
    worker : auvcli.worker.Worker
        Created with ``initial={"study": study}``.
    study : AutopilotRuns
    formats : sequence of str
    dpi : float
    """

    def __init__(self, worker, study: AutopilotRuns, formats: Sequence[str] = ("png",), dpi: float = 100) -> None:
        from auvcli.worker import Kept, call

        self.worker, self.study, self.formats, self.dpi = worker, study, tuple(formats), dpi
        self.names = tuple(figure_plan(study))
        self.jobs = [(worker.submit(call, _with_study, Kept("study"), (key,), self.formats, dpi), (key,),
                      (study, None)) for key in self.names]

    def collect(self) -> dict[str, list[tuple[str, bytes]]]:
        """Every job's files (key -> [(file name, bytes)]); those not started are drawn here."""
        from auvcli.report.figure_jobs import _collect

        return _collect(self.worker, self.jobs, figure_files, self.formats, self.dpi, steal=True)


def _with_study(study: AutopilotRuns, names: tuple, formats: tuple, dpi: float) -> dict:
    return figure_files((study, None), names, formats, dpi)


def write(od, study: AutopilotRuns, feas: Feasibility, checks: AutopilotChecks, config, *,
          formats: Sequence[str] = ("png",), dpi: float = 100, figures: AutopilotFigures | None = None,
          self_contained: bool = False) -> dict:
    """Write runs.csv, design.csv, feasibility.csv, checks.csv, summary.json, the figures and index.html.

    Parameters
    ----------
    od : OutputDir
        The open output folder.
    study : AutopilotRuns
    feas : Feasibility
    checks : AutopilotChecks
    config : Config
        For the provenance record.
    formats : sequence of str
    dpi : float
    figures : AutopilotFigures, optional
        The figures of :func:`figure_plan` already being drawn (same formats and dpi); default:
        drawn here.
    self_contained : bool
        Inline the images in index.html.

    Returns
    -------
    dict
        The summary.
    """
    od.write_csv("runs.csv", study.to_pandas())
    od.write_csv("design.csv", study.design.to_pandas())
    od.write_csv("feasibility.csv", feas.to_pandas())
    od.write_csv("checks.csv", checks.to_pandas())
    summ = summary(study, feas, checks)
    from auvcli.output import json_safe

    od.write_json("summary.json", json_safe(summ))
    keys = [*figure_plan(study), "feasibility"]
    here = [k for k in keys if figures is None or k not in figures.names]
    rendered = figure_files((study, feas), here, formats, dpi)
    if figures is not None:
        rendered.update(figures.collect())
    images, alternates = {}, {}
    for key in keys:
        names = []
        for rel, data in rendered[key]:
            od.write_bytes(rel, data)
            names.append(rel)
        images[key], alternates[key] = shown_and_alternates(names)
    od.write_provenance(config)
    od.write_text("index.html", render(study, feas, checks, images=images, files=L.folder_files(od.tmp), out=od.path,
                                       alternates=alternates, folder=od.tmp, self_contained=self_contained))
    return summ
