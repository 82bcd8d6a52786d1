"""``auvcli design``: the sliding-mode yaw law at one speed (paper eqs. 16-29); ``--plane dive`` or
``--plane dive-reduced``: the depth (stern-plane) law of ``[design.dive]`` (beyond the paper)."""

from __future__ import annotations

import math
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
from auvcli.config.sections.design import DESIGN_MODELS, design_spec, model_source
from auvcli.config.sections.dive import DIVE_MODELS, DIVE_PLANES, RECOMMENDED_POLES, dive_design_spec
from auvcli.control.design_stage import design_at_speeds
from auvcli.control.smc import SWITCHING, validate_poles
from auvcli.control.spec import PLANES
from auvcli.errors import UsageError


def parse_poles(text: str, n: int = 3) -> tuple[float, ...]:
    """``"0,-0.41,-0.42"`` -> ``n`` validated poles (1/s), else a one-line usage error."""
    parts = [s.strip() for s in text.replace(";", ",").split(",")]
    vals = []
    for s in parts:
        try:
            vals.append(float(s))
        except ValueError:
            raise UsageError(f"--poles: {s!r} in {text!r} is not a number "
                             f"(expected {n} comma-separated numbers, e.g. 0,-0.41,-0.42)") from None
    try:
        p = validate_poles(vals, n)
    except UsageError as exc:
        raise UsageError(f"--{exc}") from None
    return tuple(float(v) for v in p)  # type: ignore[return-value]


def _positive(value: float | None, name: str) -> float | None:
    if value is None:
        return None
    if not math.isfinite(value) or value <= 0:
        raise UsageError(f"{name}: value {value!r} not allowed: must be a finite number > 0")
    return float(value)


@app.command("design")
def design_cmd(
    speed: float = typer.Option(..., "--speed", help="Design speed u0, m/s (> 0)."),
    eta: float = typer.Option(None, "--eta", help="Reaching-law gain eta (> 0); default: the [design] eta rule."),
    phi: float = typer.Option(None, "--phi", help="Boundary-layer thickness phi (> 0); default: [design] phi."),
    poles: str = typer.Option(None, "--poles", help="Closed-loop poles, e.g. 0,-0.41,-0.42 (one at 0)."),
    model: str = typer.Option(None, "--model", help="Design model: numeric | analytic | printed-eq10."),
    switching: str = typer.Option("tanh", "--switching", help="Switching function of the printed law: tanh | sign."),
    plane: str = typer.Option("yaw", "--plane", help="Control plane: yaw (rudder; [design]) | dive | dive-reduced "
                              "(stern plane; [design.dive])."),
    config: Path = ConfigOpt,
    vehicle: str | None = VehicleOpt,
    json_out: bool = JsonOpt,
) -> None:
    """Sliding-mode law at SPEED: K (Ackermann), A_c, S, S'b, gain, eq. 22 check.

    Default the rudder law of the yaw plane ([design]); --plane dive | dive-reduced gives the
    stern-plane depth law of [design.dive] (poles scaled with the speed).

    Exit 3 when there is no trim, the pair (A, b) is unreachable or S'b = 0.
    """
    u0 = check_speed(speed)
    check_choice(plane, "--plane", tuple(PLANES))
    eta_v = _positive(eta, "--eta")
    phi_v = _positive(phi, "--phi")
    poles_v = parse_poles(poles, len(PLANES[plane][0])) if poles is not None else None
    if model is not None:
        check_choice(model, "--model", DESIGN_MODELS if plane == "yaw" else DIVE_MODELS)
    check_choice(switching, "--switching", SWITCHING)
    cfg = get_config(config, vehicle)
    if plane == "yaw":
        spec = design_spec(cfg).replace(eta=eta_v, phi=phi_v, poles=poles_v,
                                        model=None if model is None else model_source(model))
    else:
        spec = _dive_spec(cfg, u0, plane, eta_v, phi_v, poles_v, model)
    params = cfg.vehicle.load()  # printed-eq10 checks it is the paper's vehicle
    res = design_at_speeds(params, [u0], spec)
    rec = res.record(0, switching)
    law_lines = []
    sec = cfg.section("design")
    if sec.law != "smc":  # the [design] law beyond the paper's, in either plane: its own gains
        from auvcli.control.laws import design_law

        ld = design_law(sec.law, res.linear, res.trim, spec, sec.tuning)
        # "law" names the law flown (as in every run's JSON); the eq. 28 text is the paper's law on this model
        rec = {**rec, "law": sec.law, "smc_law": rec["law"], "law_design": ld.record(0)}
        law_lines = ld.lines(0)
    if json_out:
        emit_json(rec)
        return
    law = res.law
    st = law.states
    if law_lines:
        from auvcli.control.laws import DESCRIPTION

        typer.echo(f"{cfg.vehicle.title}: {sec.law} {law.plane} law at u0 = {u0:g} m/s ({res.model} model): "
                   f"{DESCRIPTION[sec.law]}")
        typer.echo(f"  the paper's law (eq. 28) on this model, for comparison: {rec['smc_law']}")
    else:
        typer.echo(f"{cfg.vehicle.title}: sliding-mode {law.plane} law at u0 = {u0:g} m/s ({res.model} model)")
        typer.echo(f"  {rec['law']}")
    typer.echo(f"  poles   {', '.join(f'{p:g}' for p in law.poles)}   eta {law.eta[0]:g} ({res.eta_rule})   "
               f"phi {law.phi[0]:g}")
    if law.passengers:
        typer.echo(f"  {law.passenger_text(0)}")
    typer.echo("K =")
    typer.echo(fmt_matrix(law.K[0][None], ("K",), st))
    typer.echo("A_c = A - b K =")
    typer.echo(fmt_matrix(law.Ac[0], st, st))
    typer.echo("S =")
    typer.echo(fmt_matrix(law.S[0][None], ("S",), st))
    typer.echo(f"S'b             {law.S_dot_b[0]:.6g}")
    typer.echo(f"switching gain  {law.switching_gain[0]:.6g}  (= -eta / S'b)")
    ev = law.closed_loop_eigenvalues()[0]
    typer.echo("eig(A_c)        " + ", ".join(_fmt_complex(z) for z in ev))
    status = {"holds": "holds", "fails": "FAILS",
              "equality": "equality: eta = |S| |Delta f|, only the non-strict form (>=) holds"}[rec["eq22_status"]]
    key = "[design.dive] delta_f_bound" if law.plane != "yaw" else "[design] delta_f_bound"
    test = (f"eta > |S| |Delta f| with declared |Delta f| <= {res.delta_f_bound:g}" if res.delta_f_bound > 0
            else f"eta > 0 (no |Delta f| bound declared: {key} = 0)")
    typer.echo(f"eq. 22          {test}: {status} (margin {rec['eq22_margin']:.3g})")
    for line in law_lines:
        typer.echo(line)


def _dive_spec(cfg, u0: float, plane: str, eta_v, phi_v, poles_v, model):
    """The depth spec of ``[design.dive]`` at ``u0`` for ``plane`` with the command-line overrides.

    A plane other than the table's takes that plane's recommended poles (scaled like the table's).
    """
    import dataclasses

    from auvcli.autopilot.design import ANALYTIC_DIVE
    from auvcli.control.spec import NUMERIC

    sec = cfg.section("design").dive
    spec = dive_design_spec(cfg, u0)
    if plane not in DIVE_PLANES:  # pragma: no cover - checked by the caller
        raise UsageError(f"--plane: value {plane!r} not allowed")
    if plane != sec.plane:
        spec = dataclasses.replace(spec, plane=plane, poles=dataclasses.replace(
            sec, poles=RECOMMENDED_POLES[plane]).poles_at(u0), source=spec.source + f", recommended {plane} poles")
    src = None if model is None else (NUMERIC if model == "numeric" else ANALYTIC_DIVE)
    return spec.replace(eta=eta_v, phi=phi_v, poles=poles_v, model=src)


def _fmt_complex(z: complex) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:.6g}"
    return f"{z.real:.6g}{z.imag:+.6g}j"

