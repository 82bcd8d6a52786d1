"""``auvcli linearize``: the linear model at trim (paper eqs. 7-10; diving plane beyond the paper)."""

from __future__ import annotations

from pathlib import Path

import typer

from auvcli.cli.app import (
    ConfigOpt,
    JsonOpt,
    VehicleOpt,
    app,
    check_choice,
    check_speed,
    emit_json,
    fmt_matrix,
    get_config,
)
from auvcli.linearize import analytic_yaw, numeric
from auvcli.linearize.dive import analytic_dive, analytic_dive_reduced
from auvcli.trim import trim
from auvcli.vehicle.models import for_params

#: Allowed values of --plane.
PLANES: tuple[str, ...] = ("yaw", "dive", "dive-reduced", "full")


@app.command("linearize")
def linearize_cmd(
    speed: float = typer.Option(..., "--speed", help="Surge speed u0, m/s (> 0)."),
    method: str = typer.Option("numeric", "--method", help="numeric (linmod, eq. 10) or analytic (eqs. 7-9)."),
    plane: str = typer.Option("yaw", "--plane", help=(
        "yaw (v, r, psi; rudder), dive (w, q, theta, z; stern plane), dive-reduced "
        "(q, theta, z; w neglected, Healey-Lienard) or full (12 states, 3 inputs).")),
    config: Path = ConfigOpt,
    vehicle: str | None = VehicleOpt,
    json_out: bool = JsonOpt,
) -> None:
    """Linear model at the straight, level trim at SPEED."""
    u0 = check_speed(speed)
    check_choice(method, "--method", ("numeric", "analytic"))
    check_choice(plane, "--plane", PLANES)
    if method == "analytic" and plane == "full":
        raise_usage("--plane full needs --method numeric (the analytic models are yaw, dive, dive-reduced)")
    params = get_config(config, vehicle).vehicle.load()
    if method == "analytic":
        for_params(params).check_analytic(plane)
        lm = {"yaw": analytic_yaw, "dive": analytic_dive, "dive-reduced": analytic_dive_reduced}[plane](params, u0)
    else:
        lm = numeric(params, trim(params, u0))
        if plane == "yaw":
            lm = lm.yaw()
        elif plane == "dive":
            lm = lm.dive()
        elif plane == "dive-reduced":
            lm = lm.dive_reduced()
    if json_out:
        emit_json(lm.record(0))
        return
    typer.echo(f"{params.name}: {method} {plane}-plane model at u0 = {u0:g} m/s")
    rec = lm.record(0)
    typer.echo("units: states " + ", ".join(f"{n} [{u}]" for n, u in zip(lm.states, rec["state_units"], strict=True))
               + "; inputs " + ", ".join(f"{n} [{u}]" for n, u in zip(lm.inputs, rec["input_units"], strict=True)))
    typer.echo("A =")
    small = plane != "full"
    style = "f" if small else "g"
    prec_a = 4 if plane == "yaw" else 5 if small else 3
    typer.echo(fmt_matrix(lm.A[0], lm.states, lm.states, prec_a, style))
    typer.echo("B =")
    typer.echo(fmt_matrix(lm.B[0], lm.states, lm.inputs, 5 if small else 3, style))


def raise_usage(msg: str) -> None:
    """Raise a usage error (exit 2)."""
    from auvcli.errors import UsageError

    raise UsageError(msg)
