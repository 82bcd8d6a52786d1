"""``auvcli init [DIR]``: editable copies of the shipped configs.

Writes into ``DIR`` (default: the current folder)::

    auvcli.toml               the paper config (used by default when auvcli runs in DIR)
    sweep.toml                the speed-sweep config
    study.toml                the design-study config (auvcli study)
    autopilot.toml            the steering-and-diving config (auvcli autopilot)
    vehicles/nps_auv_ii.toml  the vehicle data both name (``[vehicle] file``, relative to the config)
    missions/example.toml     the example waypoint mission
    vehicles/remus100.toml    the REMUS 100 vehicle file (``--vehicle remus100``, ``[vehicle] model = "remus100"``)
    remus100_scenario.toml    the paper's manoeuvre flown by the REMUS 100 (``[vehicle] model = "remus100"``)

All or nothing (:func:`auvcli.output.fileset.write_file_set`): nothing is overwritten without ``--force``
(an existing file is a usage error, exit 2, one line naming it, and then no file is written at
all); a device, FIFO, socket or folder in the place of a file, a file in the place of a folder, or
a sub-folder that is a symbolic link to a place outside ``DIR`` is refused even with ``--force``;
a failed write (full disk) leaves every file as it was (exit 1).
"""

from __future__ import annotations

from pathlib import Path

import typer

from auvcli.cli.app import JsonOpt, app, emit_json
from auvcli.errors import UsageError

#: (file in the shipped configs folder, name written in DIR, what it is).
FILES: tuple[tuple[str, str, str], ...] = (
    ("paper.toml", "auvcli.toml", "the paper config; used by default when you run auvcli in this folder"),
    ("sweep.toml", "sweep.toml", "the speed-sweep config (auvcli sweep --config sweep.toml)"),
    ("study.toml", "study.toml", "the design-study config (auvcli study --config study.toml)"),
    ("autopilot.toml", "autopilot.toml", "the steering-and-diving config (auvcli autopilot --config autopilot.toml)"),
    ("vehicles/nps_auv_ii.toml", "vehicles/nps_auv_ii.toml", "the vehicle data the configs name"),
    ("missions/example.toml", "missions/example.toml", "an example waypoint mission"),
    ("vehicles/remus100.toml", "vehicles/remus100.toml", "the REMUS 100 vehicle file (--vehicle remus100)"),
    ("remus100_scenario.toml", "remus100_scenario.toml",
     "the paper's manoeuvre flown by the REMUS 100 (auvcli simulate --config remus100_scenario.toml)"),
)


def init_files(folder: Path, force: bool = False) -> list[Path]:
    """Copy the shipped configs into ``folder``; return the files written.

    Parameters
    ----------
    folder : Path
        Target folder (created when missing).
    force : bool
        Overwrite existing files.

    Raises
    ------
    UsageError
        A target is refused (see the module docstring; nothing is written then), or a shipped file is missing.
    OutputError
        Writing failed; every file is as it was.
    """
    from auvcli.output.fileset import write_file_set
    from auvcli.resources import configs_dir, display_path

    src = configs_dir()
    plan = []
    for name, target, _ in FILES:
        s = src / name
        if not s.is_file():
            raise UsageError(f"init: shipped config {display_path(s)} is missing from the installation")
        plan.append((target, s.read_bytes()))
    return write_file_set(folder, plan, force=force, option="init")


#: A str, not a Path: the text as typed (``Path("")`` is ``Path(".")``).
FolderArg = typer.Argument(".", help="Folder to write into (default: the current folder).", metavar="DIR")
InitForceOpt = typer.Option(False, "--force", help="Overwrite existing files (never a device, FIFO, socket or folder).")


@app.command("init")
def init_cmd(
    folder: str = FolderArg,
    force: bool = InitForceOpt,
) -> None:
    """Write editable copies of the shipped configs: auvcli.toml (paper), sweep.toml, study.toml, autopilot.toml,
    vehicles/, missions/.

    Afterwards every command run in that folder uses its auvcli.toml (unless --config names another
    file); the vehicle path inside it resolves to the copied vehicles/nps_auv_ii.toml.
    """
    from auvcli.resources import display_path

    if not folder:  # an empty DIR is a slip, not a request for the current folder
        raise UsageError("init: argument DIR is empty: name a folder, or leave DIR out for the current folder")
    written = init_files(Path(folder), force=force)
    for (_, _, what), path in zip(FILES, written, strict=True):
        typer.echo(f"wrote {display_path(path)}  ({what})")


@app.command("vehicles")
def vehicles_cmd(json_out: bool = JsonOpt) -> None:
    """List the registered vehicle models: name (for --vehicle and [vehicle] model), vehicle file, citation.

    The file is the one ``--vehicle NAME`` flies from the current folder: next to the config the commands
    use there (``auvcli init``'s copies in an init folder), else the shipped one."""
    from auvcli.config.scenario import resolve_config_path
    from auvcli.resources import configs_dir, display_path, find_file
    from auvcli.vehicle.models import DEFAULT, MODELS

    base = resolve_config_path()[0].resolve().parent  # --vehicle NAME's folder: the config's

    def file_of(m) -> str:
        return display_path(find_file(m.file, base, configs_dir())[0] or configs_dir() / m.file)

    rows = [{"name": m.name, "title": m.title, "file": file_of(m),
             "citation": m.citation, "default": m.name == DEFAULT, "water_density_kg_m3": m.water_density,
             "analytic_planes": list(m.analytic_planes)} for m in MODELS.values()]
    if json_out:
        emit_json({"vehicles": rows})
        return
    for r in rows:
        lin = "analytic and numeric" if r["analytic_planes"] else "numeric"
        typer.echo(f"{r['name']:<12} {r['title']}{' (default)' if r['default'] else ''}: {r['file']}; "
                   f"water {r['water_density_kg_m3']:g} kg/m^3 unless the config sets it; {lin} linearisation")
        typer.echo(f"{'':<12} {r['citation']}")
