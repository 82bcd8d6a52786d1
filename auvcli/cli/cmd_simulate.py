"""``auvcli simulate``: closed-loop sliding-mode yaw control on the 6-DOF model (Figs. 4-5)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import typer

from auvcli import guards
from auvcli.cli.app import ConfigOpt, JsonOpt, app, check_choice, check_speed, emit_json, get_config
from auvcli.config.sections.design import DEFAULTS_SOURCE, design_spec
from auvcli.output.paths import check_file_target
from auvcli.simulate.metrics import BOUND_NOT_APPLICABLE

OutOpt = typer.Option(None, "--out", help="Write the run as an MCAP log to this new file (written atomically).")
FileForceOpt = typer.Option(False, "--force", help="Replace an existing file at --out (never a device or an input).")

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
        notes.append(f"actuator lag on (time constant {float(params.actuator_time_constant):g} s)")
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
    out: Path = OutOpt,
    force: bool = FileForceOpt,
    json_out: bool = JsonOpt,
) -> None:
    """Simulate the sliding-mode course controller at SPEED with the config's [simulation] scenario."""
    from auvcli.simulate.pipeline import run_design_and_simulate

    u0 = check_speed(speed)
    check_choice(plant, "--plant", ("nonlinear", "linear"))
    user = user_law_option(laws, "simulate")
    cfg = get_config(config)
    if out is not None:
        check_file_target(out, force=force, option="--out")  # after the config: its files are inputs in use
    sim = cfg.section("simulation")
    guards.check(guards.simulation_estimate(sim, 1, trace=out is not None, logs=int(out is not None)),
                 cfg.section("limits"), where=f"{cfg.display_path}: ",
                 lower="a larger dt_s, a shorter duration_s" + (" or a larger log_every" if out else "")
                       + " in [simulation]")
    sw = sim.switching if switching is None else check_choice(switching, "--switching", ("tanh", "sign"))
    spec = design_spec(cfg, command="simulate")
    res, des = run_design_and_simulate(cfg.vehicle.load(), spec, sim, [u0], [sw], plant=plant,
                                       trace=out is not None, user_law=user)
    law = des.law
    rec = res.record(0)
    if user is not None:  # the law and the loop that flew it (the smc run's JSON is unchanged)
        rec.update(law=user.name, backend=res.law_backend, user_law=user.record())
    design = law.record(0)
    design["source"] = design_source(spec)
    scenario = {
        "assumption": "the paper does not state its course command or disturbance; this scenario is assumed",
        "course": [[t, math.degrees(h)] for t, h in zip(sim.course.times_s, sim.course.headings_rad, strict=True)],
        "initial_heading_deg": math.degrees(sim.initial_heading),
        "disturbance": dataclasses.asdict(sim.disturbance),
        "current_ned_mps": list(sim.current_ned),
        "actuator_lag": sim.actuator_lag, "rudder_saturation": sim.rudder_saturation,
        "sway_reference": sim.sway_reference,
    }
    if out is not None:
        from auvcli.logs.mcap_log import write_run  # mcap and pandas load only when a log is written

        write_run(out, res, 0, force=force, epoch_ns=sim.epoch_ns,
                  metadata={"config": cfg.raw, "config_file": cfg.display_path, "scenario": scenario,
                            "design": design, "provenance": run_provenance(cfg, plant, 1)})
    if json_out:
        emit_json({**rec, "design": design, "scenario": scenario,
                   **({"mcap": str(out)} if out is not None else {})})
        return
    typer.echo(f"closed loop at u0 = {u0:g} m/s, {sw} switching, {plant} plant, dt = {res.dt:g} s, "
               f"{res.duration:g} s")
    notes = settings_notes(sim, cfg.vehicle.load())
    if notes:
        typer.echo("settings: " + "; ".join(notes))
    if user is not None:
        typer.echo(f"law {user.name} ({user.spec}, yours; flown by the {res.law_backend}); sigma and the bounds "
                   f"below are of the [design] law's surface")
    else:
        typer.echo(f"law ({design['source']}): {law.law_text(0, sw)}")
    course = ", ".join(f"{t:g} s -> {d:g} deg" for t, d in scenario["course"]) or "none"
    typer.echo(f"course (assumed scenario): {course}; disturbance: {sim.disturbance.kind}; "
               f"eq. 22 eta = {rec['eta']:g} > max ‖Δf‖ = {res.metrics['delta_f_max'][0]:.3g} σ-units/s: "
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
    if not bound_ok:
        pct = 100 * rec["saturation_fraction"]
        typer.echo(f"reaching-time bounds not applicable: the rudder saturated ({pct:.3g} % of the run) and "
                   f"{BOUND_NOT_APPLICABLE}")
    if out is not None:
        typer.echo(f"wrote {out}")
