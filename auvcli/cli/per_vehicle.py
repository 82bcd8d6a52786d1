"""Several vehicles in one command: ``--vehicle nps_auv_ii,remus100`` (``follow``, ``sweep``), ``sweep --config A
--config B`` (each vehicle on its own scenario).

Each vehicle is flown by the command exactly as alone (its own trim, designs, time base and
report), its report written to ``OUT/<vehicle>/``; then ``OUT/index.html`` puts them side by side
(:mod:`auvcli.report.vehicles_report`: the table, figures with every vehicle, links to each report).
``OUT`` is one output folder (:class:`~auvcli.output.folder.OutputDir`, the single-vehicle command's
rules for a folder that exists): the vehicles' folders are written inside its temporary folder, the
page last, and it appears complete or not at all. The command prints the vehicles side by side
(``follow``: the laws' metrics; ``sweep``: the feasible speed range) and ``--json`` prints
``{"vehicles": {name: record, ...}, "side_by_side": [...], "vehicle": [...], "index_html": ...}``.
One vehicle (no comma, one ``--config``) is the single-vehicle command, unchanged.

Why not one merged result: the vehicles have different trims, designs and finish times (the
follow trace ends at each vehicle's last finish), so a merged result would need a vehicle axis in
every figure and log; the per-vehicle reports are the single-vehicle ones, and the page compares them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from auvcli.errors import UsageError


def vehicle_list(vehicle: str | None) -> list[str | None]:
    """The ``--vehicle`` value as a list: ``[vehicle]`` without a comma, else its names (each once, non-empty).

    Parameters
    ----------
    vehicle : str or None
        A registered name, a vehicle file, or a comma list of them.
    """
    if vehicle is None or "," not in vehicle:
        return [vehicle]
    names = [v.strip() for v in vehicle.split(",")]
    if any(not v for v in names) or len({folder_name(v) for v in names}) != len(names):
        raise UsageError(f"--vehicle: value {vehicle!r} not allowed: a comma list of distinct vehicle names or "
                         "files (distinct file stems: each names its report folder), e.g. nps_auv_ii,remus100")
    return names


def check_distinct(vehicles: Sequence[tuple[str, str | Path]], option: str = "--vehicle") -> None:
    """Refuse (one line, exit 2, before any work) a vehicle named twice: ``vehicles`` = (as named, its vehicle file).

    Two different files of one model (a stock REMUS 100 and a user's edited copy) are two vehicles;
    the same file twice (by its registered name and its path, or by two configs) is one.

    Parameters
    ----------
    vehicles : sequence of (str, path)
        Each vehicle as the user named it (a name, a file, a config) and the vehicle file it resolves to.
    option : str
        The option that named them.
    """
    from auvcli.resources import display_path

    seen: dict[Path, str] = {}
    for named, file in vehicles:
        key = Path(file).resolve()
        if key in seen:
            raise UsageError(f"{option}: {seen[key]} and {named} are both the vehicle file {display_path(key)}: "
                             "name each vehicle once")
        seen[key] = named


def folder_name(vehicle: str) -> str:
    """The sub-folder of a vehicle's report: its registered name, or its file's stem."""
    return Path(vehicle).stem if vehicle.endswith(".toml") else vehicle


def run_each(items: Sequence[tuple[str, Callable[[Path], tuple[str, Any, str]]]], out: Path, *, force: bool,
             command: str, page: Callable[[Any, list], Any], option: str = "--vehicle") -> list:
    """Fly every item into ``out/<folder>`` inside the one output folder ``out``, then write its page.

    Parameters
    ----------
    items : sequence of (folder, fly)
        ``fly(folder path)`` flies one vehicle into that folder; returns ``(its config's vehicle section
        (:class:`~auvcli.config.scenario.VehicleSection`), result, the config shown)``.
    out : Path
        The page's folder (``--out``); refused before any work as the single-vehicle command refuses it.
    force : bool
        ``--force``.
    command : str
        The command (the folder's marker).
    page : callable
        ``page(od, vehicles)`` writes the page into the open :class:`~auvcli.output.folder.OutputDir`.
    option : str
        The option that named the vehicles (messages).

    Returns
    -------
    list of :class:`~auvcli.report.vehicles_report.Vehicle`
        In the order flown, each named by its file's ``[source] name`` (by its folder where two share one).
    """
    from auvcli.output.folder import OutputDir
    from auvcli.report.vehicles_report import Vehicle

    OutputDir(out, force=force, command=command).precheck()  # refuse a bad --out before any work
    done: list = []
    with OutputDir(out, force=force, command=command) as od:
        files = []
        for folder, fly in items:
            section, rec, shown = fly(od.tmp / folder)
            files.append((folder, section.file))
            check_distinct(files, option)  # checked before any work, too
            done.append(Vehicle(model=section.model, folder=folder, result=rec, config=shown, name=section.title))
        titles = [v.title for v in done]
        done = [v if titles.count(v.title) == 1 else dataclasses.replace(v, name=v.folder) for v in done]
        page(od, done)
    return done


def table(rows: Sequence[dict], columns: Sequence[tuple[str, str, str]]) -> list[str]:
    """Rows as aligned text: ``columns`` = (key, header, format) (first column left-aligned, text)."""
    key0, head0, _ = columns[0]
    w0 = max(len(head0), *(len(str(r[key0])) for r in rows))
    out = [f"{head0:<{w0}}" + "".join(f" {h:>11}" for _, h, _ in columns[1:])]
    for r in rows:
        cells = []
        for k, _, f in columns[1:]:
            v = r.get(k)
            cells.append(f" {'-':>11}" if v is None or (isinstance(v, float) and v != v) else f" {v:>11{f}}")
        out.append(f"{str(r[key0]):<{w0}}" + "".join(cells))
    return out
