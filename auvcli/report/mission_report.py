"""Outputs of ``auvcli follow``: metrics, figures, Foxglove MCAP logs, provenance and index.html.

Folder layout (written atomically through :class:`auvcli.output.folder.OutputDir`)::

    metrics.csv       one row per run (law x mission): cross/vertical-track RMS and max after the
                      transient, fin total variation, energy, time at the fin limit and rate
                      reversals, time per leg and to finish
    laws.csv          one row per law: the mean, std, min and max of those metrics over its runs
    metrics.json      the same as ``auvcli follow --json`` (``loop``: the sensors, navigation filter, fins and
                      reference filter flown; sensors null on the true signals)
    track.png         north-east plan view with the waypoints and the depth profile
    errors.png        cross-track and vertical-track error against time
    actuators.png     rudder, stern plane, propeller
    current.png       the ocean current of the shown missions
    batch.png         (batches of two or more missions) RMS and finish time per mission
    <law>.mcap        the batch's first mission flown by <law> (the page names it), from t = 0 to its
                      finish (or the duration limit): /state, /control, /reference (auvcli schemas),
                      /tf, /vehicle/pose, /mission/path (Foxglove, 3D panel), from [mission] log_epoch_utc
    provenance.json   config, versions, git revision (byte-identical for the same inputs); ``extra.loop``:
                      what was flown (``--ideal-sensors``: sensors null, whatever the config's [sensors])
    index.html        the page (shared layout)
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np

from auvcli.logs.foxglove import foxglove_topics, write_topics
from auvcli.logs.mcap_log import json_topic
from auvcli.logs.read import plot_records
from auvcli.output.folder import OutputDir
from auvcli.output.serialize import json_safe
from auvcli.report import flown as FL
from auvcli.report import layout as L
from auvcli.report import mission_figures as F
from auvcli.report.flown_design import flown_design, flown_phi
from auvcli.report.law_text import design_text as _design_text
from auvcli.report.law_text import pid_gains
from auvcli.report.layout import escape as _e
from auvcli.report.names import law_title, vehicle_fields, vehicle_title
from auvcli.report.save import save_named
from auvcli.vehicle.dynamics import STATE_NAMES

CONTROL = ("rudder_actual", "stern_plane_actual", "propeller_actual", "yaw_error", "depth_error")
REFERENCE = ("heading_command", "pitch_command", "depth_command", "cross_track", "vertical_track",
             "along_track", "leg", "beta_hat", "alpha_hat", "current_north", "current_east", "current_down")
_REF_KEYS = ("psi_d", "theta_d", "z_d", "los.cross_track", "los.vertical_track", "los.along_track", "los.leg",
             "los.beta_hat", "los.alpha_hat")


def shown_runs(result, max_missions: int = 2) -> list[int]:
    """Runs drawn in the time-series figures: every law on the first ``max_missions`` missions.

    Parameters
    ----------
    result : FollowResult
    max_missions : int

    Returns
    -------
    list of int
    """
    nm = min(len(result.missions), max_missions)
    return [result.run_index(law, m) for m in range(nm) for law in result.laws]


def mcap_topics(result, i: int) -> list:
    """The MCAP topics of run ``i`` (auvcli topics + Foxglove 3D topics), stamped from the mission epoch.

    Parameters
    ----------
    result : FollowResult
    i : int

    Returns
    -------
    list of Topic
    """
    m = result.missions[result.mission_index[i]]
    ep = m.epoch_ns
    n = result.samples(i)  # the log ends at the run's finish (or its duration limit)
    t = result.t[:n]
    sig = {k: v[:n] for k, v in result.refs.items()}
    act, state = result.act[:n], result.state[:n]
    ctl = np.stack([act[:, i, 0], act[:, i, 1], act[:, i, 2], sig["yaw.error"][:, i], sig["depth.error"][:, i]], -1)
    ref = np.concatenate([np.stack([sig[k][:, i] for k in _REF_KEYS], -1), result.current[:n, i]], -1)
    return [json_topic("/state", "auvcli.State", STATE_NAMES, state[:, i], t, ep),
            json_topic("/control", "auvcli.MissionControl", CONTROL, ctl, t, ep),
            json_topic("/reference", "auvcli.MissionReference", REFERENCE, ref, t, ep),
            *foxglove_topics(t, state[:, i], m.waypoint_array, ep)]


def write(od: OutputDir, result, config, *, fin_limit: float, mission_file: str = "",
          formats: Sequence[str] = ("png",), dpi: float = 100, self_contained: bool = False) -> list[str]:
    """Write the report files into the open output folder ``od``.

    Parameters
    ----------
    od : OutputDir
    result : FollowResult
    config : Config or None
        The scenario config (vehicle) for the provenance.
    fin_limit : float
        Fin saturation, rad (drawn on the actuator figure).
    mission_file : str
        The mission file (named on the page and in the provenance).
    formats : sequence of str
        Figure formats.
    dpi : float
        Raster resolution.
    self_contained : bool
        Inline the images in index.html.

    Returns
    -------
    list of str
        The MCAP files written.
    """
    od.write_csv("metrics.csv", result.to_pandas())
    od.write_csv("laws.csv", result.law_summary().reset_index())
    rec = json_safe(result.summary())
    od.write_json("metrics.json", {**rec, **vehicle_fields(config)})
    runs = shown_runs(result)
    figs = [("track", F.track(result, runs)), ("errors", F.errors(result, runs)),
            ("actuators", F.actuators(result, runs, fin_limit)), ("current", F.current(result, runs))]
    if len(result.missions) >= 2:
        figs.append(("batch", F.batch_metrics(result)))
    vt = vehicle_title(config)
    images, alternates = save_named(figs, od, vehicle=vt, formats=formats, dpi=dpi)
    mcaps = []
    for law in result.laws:
        i = result.run_index(law, 0)
        name = f"{law.replace('/', '-')}.mcap"  # a per-plane pair yaw/depth: yaw-depth.mcap
        write_topics(od.file(name), mcap_topics(result, i),
                     metadata={"metrics": rec["runs"][i], "design": rec["designs"].get(law, {}),
                               "mission_file": mission_file, **plot_records(fin_limit=fin_limit, vehicle=vt)})
        mcaps.append(name)
    prov = od.write_provenance(config, extra={"mission_file": mission_file, "backend": result.backend,
                                              "loop": rec.get("loop")})  # what was flown, not the config
    od.write_text("index.html", render(result, rec, prov, images, mcaps, mission_file,
                                       files=L.folder_files(od.tmp), out=od.path, alternates=alternates,
                                       folder=od.tmp, self_contained=self_contained))
    return mcaps


def law_lines(result) -> list[str]:
    """The laws side by side as text (stdout of ``auvcli follow``): one line per law flown, the means over its
    runs of the tracking and fin metrics.

    Parameters
    ----------
    result : FollowResult

    Returns
    -------
    list of str
        A header line, then one line per law.
    """
    ls = result.law_summary()
    cols = (("cross_track_rms_m", "y_e RMS m", ".3g"), ("vertical_track_rms_m", "z_e RMS m", ".3g"),
            ("rudder_total_variation_rad", "rud TV rad", ".3g"),
            ("stern_plane_total_variation_rad", "stn TV rad", ".3g"),
            ("rudder_time_at_limit_s", "rud@lim s", ".3g"), ("stern_plane_time_at_limit_s", "stn@lim s", ".3g"),
            ("rudder_reversals", "rud rev #", ".0f"), ("stern_plane_reversals", "stn rev #", ".0f"))
    cols = tuple(c for c in cols if f"{c[0]}_mean" in ls)
    over = f"mean of {len(result.missions)} missions" if len(result.missions) > 1 else "one mission"
    out = [f"{'law (' + over + ')':<28} {'finished':>9}" + "".join(f" {h:>10}" for _, h, _ in cols)]
    for law, r in ls.iterrows():
        out.append(f"{law_title(law):<28} {f'{int(r.finished)}/{int(r.runs)}':>9}"
                   + "".join(f" {r[f'{c}_mean']:10{f}}" for c, _, f in cols))
    return out


def _listed(items: Sequence[str], most: int = 4) -> str:
    """``a; b; c`` (at most ``most`` items, then how many more)."""
    more = f"; and {len(items) - most} more" if len(items) > most else ""
    return "; ".join(items[:most]) + more


def notices(result, mission_file: str = "") -> list[str]:
    """What the user must be told about the runs (one stderr line each, without ``auvcli:``).

    An unfinished run (the duration limit reached first: its leg and the distance left, the key
    to raise) and a vehicle that rose above the surface (the model has no free surface).

    Parameters
    ----------
    result : FollowResult
    mission_file : str
        The mission file (named in the lines).

    Returns
    -------
    list of str
    """
    met = result.metrics
    where = f" ({mission_file})" if mission_file else ""
    out = []
    lost = {i: why for i in range(len(result)) if (why := result.lost_track(i))}
    late = [i for i in range(len(result)) if met.finish_reason[i] in ("duration limit", "missed waypoint")]
    if late:
        k = [int(met.end_leg[i]) for i in late]
        missed = [met.finish_reason[i] == "missed waypoint" and i not in lost for i in late]
        runs = [f"{F.run_label(result, i)} on leg {j} (p{j}->p{j + 1}), {met.distance_left[i]:.0f} m left"
                + (f", p{j + 1} passed outside its sphere of acceptance" if x else "")
                + (f", {lost[i]}" if i in lost else "")
                for i, j, x in zip(late, k, missed, strict=True)]
        hints = ([LOST_HINT] if any(i in lost for i in late) else []) + (
            ["raise [mission] acceptance_radius_m or ease the leg (a waypoint counts only inside its sphere)"]
            if any(missed) else ["raise [mission] duration_limit_s"] if any(i not in lost for i in late) else [])
        out.append(f"warning: {len(late)} of {len(result)} runs did not finish: duration limit "
                   f"{result.duration:g} s reached{where}: {_listed(runs)}; {'; '.join(hints)}")
    high = [i for i in range(len(result)) if met.min_depth is not None and met.min_depth[i] < 0.0]
    if high:
        runs = [f"{F.run_label(result, i)} to depth {met.min_depth[i]:.3g} m" for i in high]
        hint = (LOST_HINT if all(i in lost for i in high) else
                "the model has no free surface there (no waves, no loss of lift): keep waypoints deeper "
                "(min_depth_m in metrics.json)")
        out.append(f"warning: {len(high)} of {len(result)} runs rose above the surface{where}: {_listed(runs)}; "
                   f"{hint}")
    return out


#: The hint for a run that left its track (:meth:`FollowResult.lost_track`): its law, not the mission's keys.
LOST_HINT = "a run that far off its track is its law's doing: check that law's signs and gains (errors.png)"


def _n(v, fmt: str = ".3g", unit: str | None = None) -> str:
    return L.num(v, fmt, unit, inf="&ndash;")


def _metrics_table(result) -> str:
    df = result.to_pandas()
    cols = [("law", "law", None), ("guidance", "guidance", None), ("current_seed", "current seed", "d"),
            ("finished", "finished", None), ("finish_time_s", "time to finish (s)", ".1f"),
            ("cross_track_rms_m", "cross-track RMS (m)", ".3g"), ("cross_track_max_m", "cross-track max (m)", ".3g"),
            ("vertical_track_rms_m", "vertical RMS (m)", ".3g"), ("vertical_track_max_m", "vertical max (m)", ".3g"),
            ("rudder_total_variation_rad", "rudder TV (rad)", ".3g"), ("rudder_energy_rad2s", "rudder energy (rad² s)",
                                                                       ".3g"),
            ("stern_plane_total_variation_rad", "stern-plane TV (rad)", ".3g"),
            ("stern_plane_energy_rad2s", "stern-plane energy (rad² s)", ".3g"),
            ("rudder_time_at_limit_s", "rudder at limit (s)", ".3g"),
            ("stern_plane_time_at_limit_s", "stern plane at limit (s)", ".3g"),
            ("rudder_reversals", "rudder reversals", ".0f"), ("stern_plane_reversals", "stern-plane reversals", ".0f")]
    cols = [c for c in cols if c[0] in df]
    head = "".join(f"<th>{_e(h)}</th>" for _, h, _ in cols)
    rows = []
    for _, r in df.iterrows():
        cells = []
        for c, _, f in cols:
            v = r[c]
            if f is None:
                text = (law_title(v) if c == "law" else str(v).upper()) if c != "finished" else \
                    ("yes" if v else f"no: {_unfinished(r)}")
                cells.append(f"<td class='l'>{_e(text)}</td>")
            elif f == "d":
                cells.append(f"<td class='num'>{int(v)}</td>")
            else:
                cells.append(f"<td class='num'>{_n(v, f)}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return f"<div class='tablewrap'><table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>"


#: Columns of the per-law table: (metric column, heading, format).
_LAW_COLS = (("cross_track_rms_m", "cross-track RMS (m)", ".3g"), ("cross_track_max_m", "cross-track max (m)", ".3g"),
             ("vertical_track_rms_m", "vertical RMS (m)", ".3g"), ("vertical_track_max_m", "vertical max (m)", ".3g"),
             ("rudder_total_variation_rad", "rudder TV (rad)", ".3g"),
             ("stern_plane_total_variation_rad", "stern-plane TV (rad)", ".3g"),
             ("rudder_energy_rad2s", "rudder energy (rad² s)", ".3g"),
             ("stern_plane_energy_rad2s", "stern-plane energy (rad² s)", ".3g"),
             ("rudder_time_at_limit_s", "rudder at limit (s)", ".3g"),
             ("stern_plane_time_at_limit_s", "stern plane at limit (s)", ".3g"),
             ("rudder_reversals", "rudder reversals", ".4g"), ("stern_plane_reversals", "stern-plane reversals", ".4g"),
             ("finish_time_s", "time to finish (s)", ".1f"))


def _laws_table(result) -> str:
    """The laws side by side: one column per law flown (any number, in the order flown), one row per metric:
    its mean over the law's runs, ± the sample std and [min, max] when the law flew two or more missions."""
    ls = result.law_summary()
    cols = [c for c in _LAW_COLS if f"{c[0]}_mean" in ls]
    head = "<th class='l'>metric</th>" + "".join(f"<th>{_e(law_title(law))}</th>" for law in ls.index)
    rows = ["<tr><th class='l'>finished</th>" + "".join(
        f"<td class='num'>{int(r['finished'])} of {int(r['runs'])}</td>" for _, r in ls.iterrows()) + "</tr>"]
    for c, h, f in cols:
        cells = []
        for _, r in ls.iterrows():
            text = _n(r[f"{c}_mean"], f)
            if r["runs"] > 1 and np.isfinite(r[f"{c}_std"]):
                text += (f" &plusmn; {_n(r[f'{c}_std'], '.2g')}<br><span style='color:#5a6470;font-size:85%'>"
                         f"[{_n(r[f'{c}_min'], f)}, {_n(r[f'{c}_max'], f)}]</span>")
            cells.append(f"<td class='num'>{text}</td>")
        rows.append(f"<tr><th class='l'>{_e(h)}</th>" + "".join(cells) + "</tr>")
    n = len(result.missions)
    over = (f"Each law over the same {n} missions: mean &plusmn; sample std, [min, max] (a diverged run's metrics "
            "are left out, time to finish is over the finished runs). " if n > 1 else "")
    note = (f"<p class='sub'>{over}At limit: time with |applied fin| within 0.06&deg; of the fin limit; reversals: "
            "sign changes of the fin rate (a chattering count: a small noise wiggle counts as much as a full swing, "
            "so read it with the total variation). Per run: the table below and "
            "<code>metrics.csv</code>; per law: <code>laws.csv</code>.</p>")
    return (f"<div class='tablewrap'><table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>"
            f"</div>{note}")


def _unfinished(row) -> str:
    """Why a run did not finish (a row of ``FollowResult.to_pandas``)."""
    if row["finish_reason"] == "diverged":
        return f"diverged at {row['diverged_time_s']:.4g} s"
    k = int(row["end_leg"])
    why = f", p{k + 1} passed outside its sphere of acceptance" if row["finish_reason"] == "missed waypoint" else ""
    return f"duration limit on leg {k}, {row['distance_left_m']:.0f} m left{why}"


def _legs_table(result) -> str:
    n = result.metrics.leg_times.shape[1]
    head = "<th class='l'>run</th>" + "".join(f"<th>leg {j} (p{j}&rarr;p{j + 1}) s</th>" for j in range(n))
    rows = []
    for i in range(len(result)):
        rows.append(f"<tr><td class='l'>{_e(F.run_label(result, i))}</td>"
                    + "".join(f"<td class='num'>{_n(v, '.1f')}</td>" for v in result.metrics.leg_times[i]) + "</tr>")
    return f"<div class='tablewrap'><table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table></div>"


def render(result, rec: dict, provenance: dict, images: dict, mcaps: Sequence[str], mission_file: str = "", *,
           files: Sequence[str] = (), out: str | os.PathLike[str] | None = None,
           alternates: dict | None = None, folder: str | os.PathLike[str] | None = None,
           self_contained: bool = False) -> str:
    """The index.html page (every number from ``result`` / ``rec``).

    Parameters
    ----------
    result : FollowResult
    rec : dict
        ``json_safe(result.summary())``.
    provenance : dict
        Deterministic provenance record.
    images : dict
        Figure stem -> file shown.
    mcaps : sequence of str
        MCAP files written.
    mission_file : str
    files : sequence of str
        Files of the folder (files section).
    out : path, optional
        Final folder (sibling reports in the header).
    alternates : dict, optional
        Figure stem -> the same figure in the other formats (linked in its caption).
    folder : path, optional
        Folder holding the images now (for ``self_contained``).
    self_contained : bool
        Inline the images as data URIs.

    Returns
    -------
    str
    """
    alts = alternates or {}
    nm = len(result.missions)
    shown = sorted({int(result.mission_index[i]) for i in shown_runs(result)})
    drawn = ("" if len(shown) == nm else
             f"; drawn: {len(shown)} of the {nm} missions ({'; '.join(F.mission_label(result, k) for k in shown)}), "
             "every mission in the tables and batch.png")
    logged = F.mission_label(result, 0)
    m = result.missions[0]
    ap = m.autopilot
    wp = m.waypoint_array
    length = float(m.leg_lengths.sum())
    cur = m.current
    if cur.kind == "none":
        ctext = "none (still water)"
    else:
        ctext = (f"{cur.kind}: speed {_n(cur.speed.mean, 'g', 'm/s')} towards {math.degrees(cur.direction.mean):g}&deg;"
                 f", vertical {_n(cur.vertical.mean, 'g', 'm/s')}")
        if cur.kind == "gauss-markov":
            ctext += (f"; random walk (seeds {sorted({x.current.seed for x in result.missions})}), speed in "
                      f"[{cur.speed.lower:g}, {cur.speed.upper:g}] m/s, direction in "
                      f"[{math.degrees(cur.direction.lower):g}, {math.degrees(cur.direction.upper):g}]&deg;")
    d = rec["designs"]
    ff = ", &theta; error from the leg elevation" if ap.depth_pitch_feedforward else ""
    cruise = (_n(m.speed, 'g', 'm/s') if m.speed is not None else _n(m.propeller * 60 / 2 / math.pi, 'g', 'rpm'))
    rows = [("mission", f"{_e(mission_file)}: {len(wp)} waypoints, {len(wp) - 1} legs, {_n(length / 1000, '.3g', 'km')}"
                        f", depths {wp[:, 2].min():g}&ndash;{wp[:, 2].max():g} m, cruise "
                        f"{cruise}"
                        f", sphere of acceptance {_n(m.acceptance_radius, 'g', 'm')} (a waypoint is reached "
                        "inside it)"),
            ("guidance", ", ".join(sorted({x.guidance.kind.upper() for x in result.missions}))
             + f": look-ahead {_n(m.guidance.lookahead_horizontal, 'g', 'm')} (horizontal), "
               f"{_n(m.guidance.lookahead_vertical, 'g', 'm')} (vertical); ALOS gains "
               f"{m.guidance.gain_horizontal:g}, {m.guidance.gain_vertical:g}"),
            ("ocean current", ctext),
            ("SMC ([mission.autopilot])", f"yaw on [v, r, &psi;]: {flown_design(d, 'yaw', ap.yaw_poles, ap.yaw_eta)}, "
                                          f"&phi; {flown_phi(d, 'yaw', ap.yaw_phi)}; depth on [q, &theta;, z] "
                                          f"tracking z_d: {flown_design(d, 'depth', ap.depth_poles, ap.depth_eta)}, "
                                          f"&phi; {flown_phi(d, 'depth', ap.depth_phi)}"
                                          f"{ff} "
                                          "(not the paper's &eta; = 0.004: it turns too slowly for LOS)"),
            ("PID baseline", "heading PID on [v, r, &psi;] + pitch PID on [q, &theta;] tracking the guidance's "
                             "&theta;_d (the vertical LOS law is the depth outer loop); poles by placement on the "
                             "same linear models, conditional-integration anti-windup at the fin limits"
             + (f"; heading gains {pid_gains(d['pid']['heading'])}, pitch gains {pid_gains(d['pid']['pitch'])}"
                if "pid" in d else "")),
            (FL.HEADING, FL.loop_line(rec.get("loop"))),
            ("simulation", f"6-DOF nonlinear model, RK4, dt {_n(result.dt, 'g', 's')}, {len(result.missions)} "
                           f"mission(s) x {len(result.laws)} law(s) in one batch per law, backend "
                           f"{_e(result.backend)}; metrics after {_n(m.transient, 'g', 's')}"),
            ("Foxglove", f"{', '.join(mcaps)}: mission {_e(logged)}"
                         + (f" (the first of the {nm} missions; the others are not logged)" if nm > 1 else "")
                         + f", one log per law, each ending at its run's finish (or at the duration limit); "
                         f"open in Foxglove, 3D panel, fixed frame <code>world</code>; "
                         f"timestamps from {_e(m.log_epoch_utc)}"),
            ("versions", _e(", ".join(f"{k} {v}" for k, v in (provenance.get("versions") or {}).items())))]
    law_rows = {"smc": "SMC ([mission.autopilot])", "pid": "PID baseline"}  # only the laws flown are described
    rows = [r for r in rows if r[0] not in {t for law, t in law_rows.items() if law not in result.laws}]
    at = next(k for k, r in enumerate(rows) if r[0] == FL.HEADING)  # the laws' rows together
    rows[at:at] = [(F.law_label(law), _design_text(d.get(law))) for law in result.laws if law not in law_rows]
    settings = "".join(f"<tr><th class='l'>{k}</th><td class='l'>{v}</td></tr>" for k, v in rows)
    flown = " vs ".join(law_title(law) for law in result.laws)  # the laws flown: "SMC vs PID", or "PID" alone
    vt = vehicle_title(provenance.get("config") or {})  # the vehicle flown, as recorded
    body = (f"<h1>Path following of the {_e(vt)}: {len(wp) - 1}-leg mission, {_e(flown)}</h1>"
            f"<div class='tablewrap'><table><tbody>{settings}</tbody></table></div>"
            f"<h2>Laws side by side</h2>{_laws_table(result)}"
            f"<h2>Metrics per run</h2>{_metrics_table(result)}<h2>Time per leg</h2>{_legs_table(result)}"
            "<h2>Figures</h2>"
            + "".join(L.figure(images[stem], caption, alternates=alts.get(stem, ())) for stem, caption in (
                ("track", "Plan view (path, waypoints, trajectories) and depth profile" + drawn),
                ("errors", "Cross-track and vertical-track error" + drawn),
                ("actuators", "Rudder, stern plane and propeller" + drawn),
                ("current", "Ocean current" + drawn),
                ("batch", f"Every mission of the batch ({len(result.missions)}), each flown by every law")
            ) if stem in images))
    return L.page(f"Mission ({vt})", body, "mission", files, out=out, folder=folder, self_contained=self_contained)
