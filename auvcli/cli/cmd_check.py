"""``auvcli check``: the paper's printed numbers against the reproduction, as a compact table (no figures).

Exit status 0 when no check fails, 1 when any does. The same checks as ``reproduce-paper``
(:mod:`auvcli.paper.checks`); the acceptance tests are built on them.
"""

from __future__ import annotations

from pathlib import Path

import typer

from auvcli.cli.app import ConfigOpt, JsonOpt, app, emit_json, get_config
from auvcli.errors import CheckFailed

_MARK = {"pass": "pass", "fail": "FAIL", "published-inconsistency": "INCONSISTENT"}


def _g(x) -> str:
    return "-" if x is None else f"{x:.6g}"


@app.command("check")
def check_cmd(config: Path = ConfigOpt, json_out: bool = JsonOpt) -> None:
    """Check every printed number of the paper against the model (compact table; exit 1 on a fail)."""
    from auvcli.paper.checks import counts, run_checks

    cfg = get_config(config)
    _, checks = run_checks(cfg.vehicle.load())
    n = counts(checks)
    if json_out:
        emit_json({"n_checks": len(checks), "counts": n, "ok": n["fail"] == 0,
                   "checks": [c.record() for c in checks]})
    else:
        w = max(len(c.id) for c in checks)
        typer.echo(f"{'id':<{w}}  {'eq.':<5} {'published':>12} {'reproduced':>12} {'rel err':>9} {'tol':>9}  verdict")
        for c in checks:
            rel = "-" if c.rel_error is None else f"{100 * c.rel_error:.3g}%"
            pub = _g(c.published) if c.published is not None else "ref " + _g(c.reference)
            typer.echo(f"{c.id:<{w}}  {c.equation:<5} {pub:>12} {_g(c.reproduced):>12} {rel:>9} "
                       f"{c.tolerance:>9.3g}  {_MARK[c.status]}")
        typer.echo(f"{len(checks)} checks: {n['pass']} pass, {n['published-inconsistency']} published-inconsistency, "
                   f"{n['fail']} fail")
    if n["fail"]:
        raise CheckFailed(f"{n['fail']} check(s) failed: " + ", ".join(c.id for c in checks if c.status == "fail"))
