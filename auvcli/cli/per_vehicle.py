"""Several vehicles in one command: ``--vehicle nps_auv_ii,remus100`` (``follow``, ``sweep``).

Each vehicle is flown by the command exactly as alone (its own trim, designs, time base and
report), its report written to ``OUT/<vehicle>/`` (each folder complete or not at all); the command
then prints the vehicles side by side (``follow``: the laws' metrics; ``sweep``: the feasible speed
range) and ``--json`` prints ``{"vehicles": {name: record, ...}, "side_by_side": [...], "vehicle": [...]}``.
One vehicle (no comma) is the single-vehicle command, unchanged.

Why not one merged result: the vehicles have different trims, designs and finish times (the
follow trace ends at each vehicle's last finish), so a merged report would need a vehicle axis in
every figure and log; the per-vehicle reports are the single-vehicle ones, and the side-by-side
table is what compares them.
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
    if any(not v for v in names) or len(set(names)) != len(names):
        raise UsageError(f"--vehicle: value {vehicle!r} not allowed: a comma list of distinct vehicle names or "
                         "files, e.g. nps_auv_ii,remus100")
    return names


def folder_name(vehicle: str) -> str:
    """The sub-folder of a vehicle's report: its registered name, or its file's stem."""
    return Path(vehicle).stem if vehicle.endswith(".toml") else vehicle


def run_each(vehicles: Sequence[str], out: Path, one: Callable[[str, Path], tuple[str, Any]]) -> dict[str, Any]:
    """``one(vehicle, out / folder)`` for every vehicle, in order: ``{model name: what it returned}``.

    Parameters
    ----------
    vehicles : sequence of str
    out : Path
        The parent folder of the per-vehicle reports.
    one : callable
        Flies one vehicle into its folder; returns ``(registered model name, record)``.
    """
    done: dict[str, Any] = {}
    for v in vehicles:
        name, rec = one(v, out / folder_name(v))
        if name in done:
            raise UsageError(f"--vehicle: {v!r} is the model {name!r} again: name each vehicle once")
        done[name] = rec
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
