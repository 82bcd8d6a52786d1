"""``auvcli trim``: straight, level-flight trim at one speed (paper eq. 6)."""

from __future__ import annotations

from pathlib import Path

import typer

from auvcli.cli.app import ConfigOpt, JsonOpt, VehicleOpt, app, check_speed, emit_json, get_config
from auvcli.trim import trim


@app.command("trim")
def trim_cmd(
    speed: float = typer.Option(..., "--speed", help="Surge speed u0, m/s (> 0)."),
    config: Path = ConfigOpt,
    vehicle: str | None = VehicleOpt,
    json_out: bool = JsonOpt,
) -> None:
    """Trim inputs for straight, level flight at SPEED (exit 3 if beyond the actuator limits)."""
    u0 = check_speed(speed)
    cfg = get_config(config, vehicle)
    params = cfg.vehicle.load()
    rec = trim(params, u0).record(0)
    if json_out:
        emit_json(rec)
        return
    typer.echo(f"{params.name}: trim at u0 = {rec['speed_mps']:g} m/s (rho = {params.water_density:g} kg/m^3)")
    typer.echo(f"  rudder       {_rad(rec['rudder_rad'])} rad")
    typer.echo(f"  stern plane  {_rad(rec['stern_plane_rad'])} rad")
    typer.echo(f"  propeller    {rec['propeller_rpm']:.2f} rpm")
    typer.echo(f"  roll phi     {_rad(rec['phi_rad'])} rad")
    typer.echo(f"  pitch theta  {_rad(rec['theta_rad'])} rad")
    typer.echo(f"  residual     {rec['residual_norm']:.2e}")


def _rad(x: float) -> str:
    """An angle in rad at 1e-6 rad; a value that rounds to zero (e.g. -3.7e-23 from the solver) prints as 0."""
    return f"{round(x, 6) + 0.0: .6f}"
