"""The Typer application object and helpers shared by the command modules.

Commands only parse arguments, call the library and render its result objects; all
numbers come from the library. Errors that are the user's to fix are printed as one line
on stderr with the exit status of :mod:`auvcli.errors`.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import typer

from auvcli.cli import fastparams
from auvcli.config.scenario import Config, load_config
from auvcli.errors import UsageError
from auvcli.guards import check_choice, check_speed  # noqa: F401  (the commands' option checks, shared with the API)

CONFIG_RULE = ("Config: --config FILE if given, else auvcli.toml in the current folder, else the shipped paper "
               "config (`auvcli init` writes editable copies). Each command names every file it read on stderr "
               "(`auvcli: config: PATH`, `auvcli: vehicle: PATH`, ...) when it succeeds.")

#: The stderr lines naming the input files the running command read (announced when it succeeds;
#: cleared when a command starts).
_USED: list[str] = []
#: The registered name and the title of the vehicle the running command flies (the ``vehicle`` and
#: ``vehicle_title`` fields of its JSON).
_VEHICLE: list[str] = []


def note_file(role: str, path: str | Path | None, why: str = "") -> None:
    """Record an input file the running command read: one ``auvcli: ROLE: PATH (WHY)`` line on success.

    Parameters
    ----------
    role : str
        What the file is (``config``, ``vehicle``, ``mission``).
    path : path
        The file (shown by :func:`auvcli.resources.display_path`).
    why : str
        How it was chosen (omitted when empty).
    """
    from auvcli.resources import display_path

    line = f"auvcli: {role}: {display_path(path)}" + (f" ({why})" if why else "")
    if line not in _USED:
        _USED.append(line)


def note_laws(users) -> None:
    """Record the files of users' laws (:class:`~auvcli.control.user_laws.UserLaw`, one or a Name -> law map)
    read by the running command: ``auvcli: law: FILE (Name, your PLANE law)`` on success."""
    for law in (users.values() if isinstance(users, dict) else [users] if users is not None else []):
        note_file("law", law.file, f"{law.name}, your {law.plane} law")


def announce_config() -> None:
    """After a command succeeded (and its output was written): one stderr line per input file it read.

    Called by :func:`auvcli.cli.main` only for exit status 0, so that a failing command (including
    one whose standard output could not be written) still prints exactly one (error) line.
    """
    for line in _USED:
        sys.stderr.write(line + "\n")
    _USED.clear()


fastparams.install()  # plain option values without loading pydantic (~50 ms of every command)

app = typer.Typer(
    name="auvcli",
    help="Sliding-mode autopilots of AUVs (the NPS AUV II of the paper, the REMUS 100): trim, linearise, design, "
         "simulate, fly missions, report.\n\n" + CONFIG_RULE,
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _print_version(value: bool) -> None:
    """``--version``: the installed version (package metadata), exit 0; nothing heavy is imported."""
    if value:
        import auvcli

        typer.echo(f"auvcli {auvcli.__version__}")
        raise typer.Exit()


@app.callback()
def _start(version: bool = typer.Option(False, "--version", is_eager=True, callback=_print_version,
                                        help="Print the version and exit.")) -> None:
    # runs before every command: forget the configs of an earlier (failed) run in this process
    _USED.clear()
    _VEHICLE.clear()


ConfigOpt = typer.Option(None, "--config", help="Scenario config (TOML). Default: auvcli.toml in the current "
                                                 "folder if it exists, else the shipped paper config.")
JsonOpt = typer.Option(False, "--json", help="Print the result as JSON on stdout.")
VehicleOpt = typer.Option(None, "--vehicle", help="Vehicle model: a registered name (auvcli vehicles: nps_auv_ii, "
                                                   "remus100) or a vehicle file; replaces the config's [vehicle].")
ForceOpt = typer.Option(False, "--force", help="Replace an output folder that auvcli did not write.")


FormatOpt = typer.Option("png", "--format", help="Figure formats, comma-separated: png, svg, pdf (e.g. png,svg,pdf); "
                                                 "the page shows the PNG (else the SVG) and links the others.")
DpiOpt = typer.Option(None, "--dpi", help="Resolution of the raster figures, dots per inch (default: the report's, "
                                          "100-110).")
SelfContainedOpt = typer.Option(False, "--self-contained", help="Inline the images in index.html (one HTML file "
                                                                "that stands alone).")


def figure_options(formats: str, dpi: float | None) -> tuple[tuple[str, ...], float | None]:
    """``--format`` and ``--dpi`` checked: (formats, dpi), else a one-line usage error.

    Parameters
    ----------
    formats : str
        ``--format`` value, e.g. ``"png,svg"``.
    dpi : float or None
        ``--dpi`` value (``None``: the report's default).
    """
    from auvcli.report.save import parse_formats

    try:
        fmts = parse_formats(formats)
    except ValueError as exc:
        raise UsageError(f"--format: {exc} (got {formats!r})") from None
    if dpi is not None and (not math.isfinite(dpi) or not 20 <= dpi <= 1200):
        raise UsageError(f"--dpi: value {dpi!r} not allowed: must be a number in 20 .. 1200")
    return fmts, (None if dpi is None else float(dpi))


def out_folder_option(default: str) -> Any:
    """The ``--out FOLDER`` option of a command that writes a report folder (built atomically)."""
    return typer.Option(Path(default), "--out", help="Output folder (built aside, then moved into place whole).")


def check_file_option(path: Path | None, name: str) -> Path | None:
    """A command-line file option: not empty, not a folder, else a one-line usage error.

    Parameters
    ----------
    path : Path or None
        The option's value (``None``: not given).
    name : str
        The option, e.g. ``--config``.
    """
    if path is not None:
        text = str(path)
        if text in ("", ".") or path.is_dir():
            what = "an empty path or a folder" if text == "." else "a folder"
            raise UsageError(f"{name}: value {text!r} is {what}, not a regular file: name a TOML file")
    return path


def get_config(path: Path | None, vehicle: str | None = None) -> Config:
    """Load the scenario config: ``--config FILE``, else ./auvcli.toml, else the shipped paper config.

    The config and the vehicle file it names are announced on stderr when the command succeeds
    (with the vehicle's title, how it was chosen and its water); the JSON output names the vehicle.

    Parameters
    ----------
    path : Path or None
        The ``--config`` value.
    vehicle : str or None
        The ``--vehicle NAME|FILE`` value (replaces the config's vehicle).
    """
    from auvcli.resources import find_file
    from auvcli.vehicle.models import MODELS

    base = load_config(check_file_option(path, "--config"))
    cfg = base.with_vehicle(vehicle)
    line = config_line(cfg)
    if line not in _USED:
        _USED.append(line)
    v = cfg.vehicle
    _VEHICLE[:] = [v.model, v.title]
    water = f"; water {v.water_density:g} kg/m^3"
    if v.chosen_by:
        note_file("vehicle", v.file, f"{v.title}, {v.chosen_by}{water}")
        if base.vehicle.model != v.model:
            _USED.append(other_vehicle_note(cfg, base.vehicle.title))
        return cfg
    table = cfg.raw.get("vehicle") or {}
    key = "file" if "file" in table or "model" not in table else "model"
    written = str(table.get("file", MODELS[v.model].file))
    shipped = find_file(written, Path(cfg.path).resolve().parent)[0] is None  # not next to the config
    note_file("vehicle", v.file, f"{v.title}, [vehicle] {key} of {cfg.display_path}"
                                 + (", the shipped copy" if shipped else "") + water)
    return cfg


def other_vehicle_note(cfg: Config, written_for: str) -> str:
    """The stderr note when ``--vehicle`` flies another model than the config's: the scenario (disturbance,
    design, spreads) was sized for that vehicle, and the model's own scenario file is named when one ships
    (``configs/<model>_scenario.toml``, also written by ``auvcli init``)."""
    from auvcli.resources import configs_dir, display_path

    v = cfg.vehicle
    name = f"{v.model}_scenario.toml"
    local = Path(cfg.path).resolve().parent / name  # the copy auvcli init wrote next to the config, if there
    own = local if local.is_file() else configs_dir() / name
    shipped = own.parent.resolve() == configs_dir().resolve()
    copy = " (auvcli init writes a copy)" if shipped else ""
    hint = f"; the {v.title}'s own scenario is {display_path(own)}{copy}" if own.is_file() else ""
    return (f"auvcli: note: {cfg.display_path} was written for the {written_for} (its disturbance, designs and "
            f"spreads are sized for it), now flown by the {v.title}{hint}")


def paper_vehicle_only(cfg: Config, command: str) -> None:
    """Refuse (one line, exit 2) a vehicle other than the NPS AUV II for a command that checks the paper.

    The paper's printed numbers are the NPS AUV II's; flying them on another vehicle would check nothing.
    """
    from auvcli.vehicle.models import DEFAULT, MODELS

    v = cfg.vehicle
    if v.model != DEFAULT:
        how = v.chosen_by or f"[vehicle] of {cfg.display_path}"
        raise UsageError(f"{command}: the paper's checks apply to the {MODELS[DEFAULT].title} only, not the "
                         f"{MODELS[v.model].title} ({how}): run trim, linearize, design or simulate for it")


def config_line(cfg: Config) -> str:
    """The stderr line naming a config and how it was chosen: ``auvcli: config: sweep.toml (named with --config)``."""
    from auvcli.config.scenario import ORIGINS

    return f"auvcli: config: {cfg.display_path} ({ORIGINS[cfg.origin]})"


def _default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def dumps(obj: Any) -> str:
    """Deterministic JSON text (sorted keys are not used: key order is part of the schema)."""
    import json

    return json.dumps(obj, indent=2, default=_default, allow_nan=False)


def emit_json(obj: Any) -> None:
    """Write ``obj`` as JSON to stdout; a record of a command that read a vehicle ends with its ``vehicle`` name
    and ``vehicle_title``."""
    if _VEHICLE and isinstance(obj, dict) and "vehicle" not in obj:
        obj = {**obj, "vehicle": _VEHICLE[0], "vehicle_title": _VEHICLE[1]}
    sys.stdout.write(dumps(obj) + "\n")


def fmt_matrix(M: np.ndarray, rows: tuple[str, ...], cols: tuple[str, ...], prec: int = 4,
               style: str = "f") -> str:
    """A small labelled matrix as text (``style`` "f": fixed decimals, "g": significant digits)."""
    w = max(10, prec + 7, *(len(c) + 2 for c in cols))
    head = " " * 8 + "".join(f"{c:>{w}}" for c in cols)
    lines = [head]
    for name, row in zip(rows, np.atleast_2d(M), strict=False):
        lines.append(f"{name:>8}" + "".join(f"{v + 0.0:>{w}.{prec}{style}}" for v in row))
    return "\n".join(lines)
