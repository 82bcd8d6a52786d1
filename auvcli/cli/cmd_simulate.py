"""``auvcli simulate``: closed-loop sliding-mode yaw control on the 6-DOF model (Figs. 4-5)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import typer

from auvcli import guards
from auvcli.cli.app import (
    ConfigOpt,
    JsonOpt,
    VehicleOpt,
    app,
    check_choice,
    check_speed,
    emit_json,
    figure_options,
    get_config,
)
from auvcli.config.sections.design import DEFAULTS_SOURCE, design_spec
from auvcli.errors import UsageError
from auvcli.output.paths import check_file_target
from auvcli.simulate.metrics import BOUND_NOT_APPLICABLE

OutOpt = typer.Option(None, "--out", help="Where to write the run. A name ending in .mcap (or an existing file): the "
                                          "MCAP log, written atomically. Any other name: a folder with run.mcap, "
                                          "run.csv (the time series) and the figures (--format), built aside and "
                                          "moved into place whole.")
FileForceOpt = typer.Option(False, "--force", help="Replace an existing file at --out, or a folder auvcli did not "
                                                   "write (never a device or an input).")
SimFormatOpt = typer.Option(None, "--format", help="Figure formats of --out FOLDER, comma-separated: png, svg, pdf "
                                                   "(default png).")
SimDpiOpt = typer.Option(None, "--dpi", help="Resolution of the PNG figures of --out FOLDER, dots per inch "
                                             "(default 100).")
ShowOpt = typer.Option(False, "--plot", help="Show the run's figures in windows when a display exists (else one "
                                             "note).")
#: The log's name inside an ``--out`` folder (its table is ``run.csv``).
RUN_STEM = "run"


def out_is_folder(out: Path) -> bool:
    """How ``simulate --out`` is read: a folder unless the name ends in ``.mcap`` or names an existing non-folder.

    Parameters
    ----------
    out : Path
        The ``--out`` value.

    Returns
    -------
    bool
        True: a folder (log, table, figures); False: the MCAP file itself (as before folders existed).
    """
    import os
    import stat

    if out.suffix.lower() == ".mcap":
        return False
    try:
        return stat.S_ISDIR(os.lstat(out).st_mode)
    except OSError:
        return True  # a new name without .mcap

_ROWS = (
    ("heading_error_final_deg", "final heading error", "deg", ".4f"),
    ("settling_time_s", "settling time (from last course change)", "s", ".2f"),
    ("overshoot_deg", "overshoot", "deg", ".4f"),
    ("reaching_time_s", "reaching time |sigma| <= band", "s", ".2f"),
    ("reaching_time_bound_s", "theoretical |sigma0|/eta", "s", ".2f"),
    ("reaching_time_bound_disturbed_s", "bound |sigma0|/(eta - ||S|| max||Delta f||)", "s", ".2f"),
    ("rudder_total_variation_rad", "rudder total variation", "rad", ".4f"),
    ("rudder_reversals", "rudder rate reversals", "count", "d"),
    ("control_energy", "control energy ∫δr² dt", "rad² s", ".5f"),
    ("saturation_fraction", "time in saturation", "fraction of the run", ".4f"),
    ("delta_f_max", "disturbance max ‖Δf‖", "σ-units/s (m/s², rad/s²)", ".3g"),
)


def settings_notes(sim, params) -> list[str]:
    """The non-default plant settings of a ``[simulation]`` section, as short phrases (empty when none).

    Parameters
    ----------
    sim : SimulationSection
    params : VehicleParams
        For the actuator time constant and the fin limit.
    """
    notes = []
    if any(c != 0.0 for c in sim.current_ned):
        notes.append("ocean current [" + ", ".join(f"{c:g}" for c in sim.current_ned) + "] m/s NED")
    if sim.actuator_lag:
        notes.append(f"actuator lag on (time constant {float(params.fin_time_constant):g} s)")
    if not sim.rudder_saturation:
        notes.append(f"rudder saturation OFF (fin limit +-{math.degrees(float(params.fin_limit)):g} deg ignored)")
    if sim.sway_reference == "ground":
        notes.append("sway feedback relative to the ground (sway_reference = ground)")
    return notes


def design_source(spec) -> str:
    """Where the simulated law's design inputs came from, in words (the JSON ``design.source``).

    Parameters
    ----------
    spec : DesignSpec
        From :func:`auvcli.config.sections.design.design_spec`.
    """
    where = "[design] defaults" if spec.source == DEFAULTS_SOURCE else "config [design]"
    return f"{where}: {spec.eta.text}, phi = {spec.phi:g}"


def run_provenance(cfg, plant: str, batch_size: int) -> dict:
    """Deterministic provenance of a run for the MCAP metadata: config + file hashes, versions, git, backend."""
    from auvcli.provenance import provenance
    from auvcli.vehicle.plant import resolve_backend

    backend = resolve_backend("auto", batch_size) if plant == "nonlinear" else "numpy"
    rec = provenance(cfg)["deterministic"]
    rec["simulation_backend"] = backend
    rec["plant"] = plant
    return rec


def user_law_option(laws: str | None, command: str, plane: str = "yaw") -> object | None:
    """The user law of ``--laws`` (None for ``smc`` or none); a shipped law other than smc is refused."""
    if laws is None or laws.strip() == "smc":
        return None
    from auvcli.control.user_laws import FORM, is_user_law, load
    from auvcli.errors import UsageError

    if not is_user_law(laws):
        raise UsageError(f"--laws: value {laws!r} not allowed for {command}: smc (the [design] law) or your own "
                         f"law, {FORM}")
    user = load(laws.strip())
    from auvcli.cli.app import note_laws

    note_laws(user)
    if user.plane != plane:
        raise UsageError(f"--laws: {user.spec} commands the {user.plane} plane; {command} flies the {plane} plane "
                         f"only (set plane = {plane!r})")
    return user


@app.command("simulate")
def simulate_cmd(
    speed: float = typer.Option(..., "--speed", help="Trim speed u0, m/s (> 0)."),
    switching: str = typer.Option(None, "--switching", help="tanh or sign (default: the config's)."),
    plant: str = typer.Option("nonlinear", "--plant", help="nonlinear (6-DOF) or linear (the law's yaw model)."),
    laws: str = typer.Option(None, "--laws", help="The rudder's law: smc (the [design] law, default) or your own, "
                                                  "FILE.py:Name or module:Name (README: Write your own controller)."),
    config: Path = ConfigOpt,
    vehicle: str | None = VehicleOpt,
    out: Path = OutOpt,
    force: bool = FileForceOpt,
    json_out: bool = JsonOpt,
    formats: str = SimFormatOpt,
    dpi: float = SimDpiOpt,
    show: bool = ShowOpt,
) -> None:
    """Simulate the sliding-mode course controller at SPEED with the config's [simulation] scenario."""
    from auvcli.simulate.pipeline import run_design_and_simulate

    u0 = check_speed(speed)
    check_choice(plant, "--plant", ("nonlinear", "linear"))
    folder = out is not None and out_is_folder(out)
    fmts, dpi_v = figure_options("png" if formats is None else formats, dpi)
    if not folder and (formats is not None or dpi is not None):
        opt = "--format" if formats is not None else "--dpi"
        raise UsageError(f"{opt}: applies to the figures of --out FOLDER (a name not ending in .mcap); "
                         + ("--out FILE.mcap writes only the log" if out is not None else "no --out was given"))
    user = user_law_option(laws, "simulate")
    cfg = get_config(config, vehicle)
    if folder:
        from auvcli.output.folder import OutputDir

        OutputDir(out, force=force, command="simulate").precheck()  # after the config: its files are inputs in use
    elif out is not None:
        check_file_target(out, force=force, option="--out")  # after the config: its files are inputs in use
    sim = cfg.section("simulation")
    est = guards.simulation_estimate(sim, 1, trace=out is not None or show, logs=int(out is not None),
                                     tables=int(folder))  # FOLDER: run.mcap and run.csv
    est = guards.with_report(est, figures=5, formats=fmts, dpi=dpi_v) if folder else est
    guards.check(est, cfg.section("limits"), where=f"{cfg.display_path}: ",
                 lower="a larger dt_s, a shorter duration_s" + (" or a larger log_every" if out else "")
                       + " in [simulation]" + (", or fewer --format / a lower --dpi" if guards.figures_matter(est)
                                               else ""))
    sw = sim.switching if switching is None else check_choice(switching, "--switching", ("tanh", "sign"))
    spec = design_spec(cfg, command="simulate")
    params = cfg.vehicle.load()
    res, des = run_design_and_simulate(params, spec, sim, [u0], [sw], plant=plant,
                                       trace=out is not None or show, user_law=user)
    law = des.law
    rec = res.record(0)
    if user is not None:  # the law and the loop that flew it (the smc run's JSON is unchanged)
        rec.update(law=user.name, backend=res.law_backend, user_law=user.record())
    design = law.record(0)
    design["source"] = design_source(spec)
    scenario = {
        "assumption": "the paper does not state its course command or disturbance; this scenario is assumed",
        # the config's degrees back from radians, to 12 decimals (30, not 29.999999999999996)
        "course": [{"time_s": t, "heading_deg": round(math.degrees(h), 12)}
                   for t, h in zip(sim.course.times_s, sim.course.headings_rad, strict=True)],
        "initial_heading_deg": math.degrees(sim.initial_heading),
        "disturbance": dataclasses.asdict(sim.disturbance),
        "current_ned_mps": list(sim.current_ned),
        "actuator_lag": sim.actuator_lag, "rudder_saturation": sim.rudder_saturation,
        "sway_reference": sim.sway_reference,
    }
    files: list[str] = []
    if out is not None or show:
        meta = {"config": cfg.raw, "config_file": cfg.display_path, "scenario": scenario, "design": design,
                "provenance": run_provenance(cfg, plant, 1), **held_records(des, params, sim, plant)}
        files = write_outputs(res, meta, out=out, folder=folder, force=force, epoch_ns=sim.epoch_ns,
                              figures={"formats": fmts, "dpi": dpi_v, "show": show})
    mcap = None if out is None else (out / f"{RUN_STEM}.mcap" if folder else out)
    if json_out:
        emit_json({**rec, "design": design, "scenario": scenario,
                   **({"mcap": str(mcap)} if mcap is not None else {}),
                   **({"out": str(out), "files": files} if folder else {})})
        return
    flown = f"{sw} switching" if user is None else f"your law {user.name} on the rudder"
    typer.echo(f"{cfg.vehicle.title}: closed loop at u0 = {u0:g} m/s, {flown}, {plant} plant, dt = {res.dt:g} s, "
               f"{res.duration:g} s")
    notes = settings_notes(sim, cfg.vehicle.load())
    if notes:
        typer.echo("settings: " + "; ".join(notes))
    if user is not None:
        typer.echo(f"law {user.name} ({user.spec}, yours; flown by the {res.law_backend}); sigma and the bounds "
                   f"below are of the [design] law's surface")
    else:
        typer.echo(f"law ({design['source']}): {law.law_text(0, sw)}")
    course = ", ".join(f"{c['time_s']:g} s -> {c['heading_deg']:g} deg" for c in scenario["course"]) or "none"
    typer.echo(f"course (assumed scenario): {course}; disturbance: {sim.disturbance.kind}; "
               f"eq. 22 with the disturbance alone as Δf: eta = {rec['eta']:g} > max ‖Δf‖ = "
               f"{res.metrics['delta_f_max'][0]:.3g} σ-units/s: "
               f"{'holds' if rec['eq22_holds'] else 'VIOLATED'}")
    bound_ok = rec["reaching_time_bound_applies"]
    table = []  # (label, value text, unit): no unit after a word such as "n/a (saturated)"
    for key, label, unit, fmt in _ROWS:
        v = rec[key]
        if key.startswith("reaching_time_bound") and not bound_ok:
            table.append((label, "n/a (saturated)", ""))
        elif v is None and key == "reaching_time_bound_disturbed_s" and res.metrics[key][0] == math.inf:
            table.append((label, "none (eta <= bound)", ""))
        else:
            table.append((label, "n/a (not reached)", "") if v is None else (label, format(v, fmt), unit))
    lw = max(len(label) for label, _, _ in table)  # columns fit the longest label and value: units line up
    w = max(14, *(len(txt) for _, txt, _ in table))
    for label, txt, unit in table:
        typer.echo(f"  {label:<{lw}} {txt:>{w}} {unit}".rstrip())
    if rec["reaching_time_within_bound"] is False:
        typer.echo(f"reaching time {rec['reaching_time_s']:.2f} s is later than the disturbed bound "
                   f"{rec['reaching_time_bound_disturbed_s']:.2f} s: the bounds are those of the linear design model "
                   f"with the disturbance as Delta f (eq. 22); this plant's own departure from that model is not in "
                   f"Delta f, so they are no guarantee for it")
    if not bound_ok:
        pct = 100 * rec["saturation_fraction"]
        typer.echo(f"reaching-time bounds not applicable: the rudder saturated ({pct:.3g} % of the run) and "
                   f"{BOUND_NOT_APPLICABLE}")
    if folder:
        typer.echo(f"wrote {out}/: {', '.join(files)}")
    elif out is not None:
        typer.echo(f"wrote {out}")


def held_records(des, params, sim, plant: str) -> dict:
    """The metadata records that let a log's plots show what the log's topics do not: the stern plane and the
    propeller held at trim (6-DOF plant) and the fin limit (when the rudder saturates)."""
    from auvcli.logs.read import plot_records

    return plot_records(held=des.trim.inputs[0] if plant == "nonlinear" and des.trim is not None else None,
                        fin_limit=params.fin_limit if sim.rudder_saturation else None, vehicle=params.name)


def write_outputs(res, meta: dict, *, out: Path | None, folder: bool, force: bool, epoch_ns: int,
                  figures: dict) -> list[str]:
    """Write the run's log (``out`` a file), or its log, table and figures (``out`` a folder); show the figures.

    Parameters
    ----------
    res : SimResult
        One run, with a trace.
    meta : dict
        The log's metadata records.
    out : Path or None
        ``--out`` (None: only shown).
    folder : bool
        ``out`` is a folder (:func:`out_is_folder`).
    force : bool
        ``--force``.
    epoch_ns : int
        The log's epoch.
    figures : dict
        ``formats``, ``dpi`` (None: the default) and ``show`` (``--plot``).

    Returns
    -------
    list of str
        The files written into the folder (empty for a file or none).
    """
    from auvcli.logs.mcap_log import run_bytes, write_run  # mcap and pandas load only when a log is written
    from auvcli.logs.read import read_log

    files, log = [], None
    if folder:
        from auvcli.output.folder import OutputDir
        from auvcli.report.run_figures import DPI, write_run_plots

        with OutputDir(out, force=force, command="simulate") as od:
            path = write_run(od.file(f"{RUN_STEM}.mcap"), res, 0, epoch_ns=epoch_ns, metadata=meta)
            log = read_log(path, name=str(out / f"{RUN_STEM}.mcap"))  # the figures of the log, as `auvcli plot`
            files = [f"{RUN_STEM}.mcap", *write_run_plots(od, log, RUN_STEM, formats=figures["formats"],
                                                          dpi=figures["dpi"] or DPI)]
    elif out is not None:
        write_run(out, res, 0, force=force, epoch_ns=epoch_ns, metadata=meta)
    if figures["show"]:
        from auvcli.errors import note
        from auvcli.report.run_figures import show_figures

        reason = show_figures(log or read_log(run_bytes(res, 0, meta, epoch_ns=epoch_ns), name="the run"))
        if reason:
            note(reason)
    return files
