"""The ``[limits]`` config section: how large a request may be before it is refused.

Layout (optional; these are the defaults)::

    [limits]
    max_steps = 1e9          # vehicle-steps of one command: RK4 steps per run x runs
    max_trace_mb = 2000      # memory of a recorded trace (simulate --out, reproduce-paper logs)
    max_output_mb = 2000     # size of the written logs / report (estimated before writing)

A request above a limit is refused before any work (exit 2) with the estimate and the
option that lowers it (see :mod:`auvcli.guards`); a request above 5 % of a limit is
run, with the estimate printed on stderr first.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from auvcli.config.reader import Table


@dataclasses.dataclass(frozen=True)
class LimitsSection:
    """The ``[limits]`` section (see the module docstring for the keys).

    Attributes
    ----------
    max_steps : float
        Vehicle-steps (RK4 steps per run times runs) one command may take.
    max_trace_bytes : float
        Memory a recorded trace may take, bytes.
    max_output_bytes : float
        Size the written logs / report may take, bytes.
    """

    max_steps: float = 1e9
    max_trace_bytes: float = 2000e6
    max_output_bytes: float = 2000e6


def read_limits(t: Table, base: Path) -> LimitsSection:
    """Read and validate ``[limits]`` (defaults for an empty table).

    Parameters
    ----------
    t : Table
        The ``[limits]`` table.
    base : Path
        Folder of the config file (unused; the reader signature of every section).

    Returns
    -------
    LimitsSection
    """
    d = LimitsSection()
    steps = t.number("max_steps", d.max_steps, ge=1.0, le=1e15)
    trace = t.number("max_trace_mb", d.max_trace_bytes / 1e6, gt=0.0, le=1e9)
    output = t.number("max_output_mb", d.max_output_bytes / 1e6, gt=0.0, le=1e9)
    t.finish()
    return LimitsSection(max_steps=steps, max_trace_bytes=trace * 1e6, max_output_bytes=output * 1e6)
