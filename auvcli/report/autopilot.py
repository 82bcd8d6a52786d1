"""Render the coupled-autopilot study: its figures and the report folder (``reports/autopilot``).

Only renders: every number comes from :class:`~auvcli.autopilot.study.AutopilotRuns`,
:class:`~auvcli.autopilot.study.Feasibility` and :class:`~auvcli.autopilot.checks.AutopilotChecks`;
the page is :mod:`auvcli.report.autopilot_html`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from auvcli.autopilot.checks import AutopilotChecks, summary
from auvcli.autopilot.study import AutopilotRuns, Feasibility
from auvcli.report import layout as L
from auvcli.report.autopilot_html import render
from auvcli.report.figures import C_CMD, C_LIM, C_SIGN, C_TANH, figure_legend, legend_outside, limit_lines
from auvcli.report.names import vehicle_fields, vehicle_title
from auvcli.report.save import shown_and_alternates
from auvcli.vehicle.dynamics import STATE_NAMES

COLOURS = {"sign": C_SIGN, "tanh": C_TANH, "ismc": "#1e8449", "sta": "#7d3c98"}
_Z, _TH, _PSI, _PHI = (STATE_NAMES.index(s) for s in ("z", "theta", "psi", "phi"))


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
                 vehicle: str = "") -> dict[str, list[tuple[str, bytes]]]:
    """Draw the figures ``names`` and return their files' bytes (nothing written; the bytes
    :func:`auvcli.report.save.save_figure` writes).

    Parameters
    ----------
    inputs : (AutopilotRuns, Feasibility or None)
        The data (the feasibility figure needs the second).
    names : sequence of str
        Keys of :func:`figure_plan`, or ``"feasibility"``.
    formats : sequence of str
    dpi : float
    vehicle : str
        The vehicle's title, named in each figure's title (:func:`auvcli.report.save.name_vehicle`).

    Returns
    -------
    dict
        key -> [(file name, bytes), ...] in the order of ``formats``.
    """
    from auvcli.report.save import figure_bytes, name_vehicle

    study, feas = inputs
    stems = {**figure_plan(study), "feasibility": "feasibility"}
    out = {}
    for key in names:
        fig = name_vehicle(_draw(key, study, feas), vehicle)
        out[key] = [(f"{stems[key]}.{f}", figure_bytes(fig, f, dpi=dpi)) for f in formats]
        fig.clear()
    return out


def write(od, study: AutopilotRuns, feas: Feasibility, checks: AutopilotChecks, config, *,
          formats: Sequence[str] = ("png",), dpi: float = 100, self_contained: bool = False) -> dict:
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
    from auvcli.output.serialize import json_safe

    od.write_json("summary.json", json_safe({**summ, **vehicle_fields(config)}))
    keys = [*figure_plan(study), "feasibility"]
    vt = vehicle_title(config)
    rendered = figure_files((study, feas), keys, formats, dpi, vehicle=vt)
    images, alternates = {}, {}
    for key in keys:
        names = []
        for rel, data in rendered[key]:
            od.write_bytes(rel, data)
            names.append(rel)
        images[key], alternates[key] = shown_and_alternates(names)
    od.write_provenance(config, extra={"loop": summ["loop"]})  # what was flown (--ideal-sensors: sensors null)
    od.write_text("index.html", render(study, feas, checks, images=images, files=L.folder_files(od.tmp), out=od.path,
                                       alternates=alternates, folder=od.tmp, self_contained=self_contained, vehicle=vt))
    return summ
