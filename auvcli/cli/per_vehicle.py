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


def check_distinct(models: Sequence[tuple[str, str]], option: str = "--vehicle") -> None:
    """Refuse (one line, exit 2, before any work) a model named twice: ``models`` = (as named, registered name).

    Parameters
    ----------
    models : sequence of (str, str)
        Each vehicle as the user named it (a name, a file, a config) and its registered model.
    option : str
        The option that named them.
    """
    seen: dict[str, str] = {}
    for named, model in models:
        if model in seen:
            raise UsageError(f"{option}: {seen[model]} and {named} are both the model {model!r}: name each "
                             "vehicle once")
        seen[model] = named


def folder_name(vehicle: str) -> str:
    """The sub-folder of a vehicle's report: its registered name, or its file's stem."""
    return Path(vehicle).stem if vehicle.endswith(".toml") else vehicle


def run_each(items: Sequence[tuple[str, Callable[[Path], tuple[str, Any, str]]]], out: Path, *, force: bool,
             command: str, page: Callable[[Any, list], Any], option: str = "--vehicle") -> list:
    """Fly every item into ``out/<folder>`` inside the one output folder ``out``, then write its page.

    Parameters
    ----------
    items : sequence of (folder, fly)
        ``fly(folder path)`` flies one vehicle into that folder; returns ``(registered model name, result,
        the config shown)``.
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
        In the order flown.
    """
    from auvcli.output.folder import OutputDir
    from auvcli.report.vehicles_report import Vehicle

    OutputDir(out, force=force, command=command).precheck()  # refuse a bad --out before any work
    done: list = []
    with OutputDir(out, force=force, command=command) as od:
        for folder, fly in items:
            name, rec, shown = fly(od.tmp / folder)
            check_distinct([(v.folder, v.model) for v in done] + [(folder, name)], option)  # checked before, too
            done.append(Vehicle(model=name, folder=folder, result=rec, config=shown))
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
