"""Write a sweep's outputs into an :class:`auvcli.output.OutputDir`: sweep.csv,
sweep.json (summary), provenance.json, the gain-scheduling run, the figures and index.html."""

from __future__ import annotations

from auvcli.config.scenario import Config
from auvcli.output import OutputDir, json_safe
from auvcli.provenance import deterministic_provenance
from auvcli.sweep.run import SweepResult


def write_tables(od: OutputDir, config: Config, result: SweepResult):
    """sweep.csv (one row per speed), sweep.json and provenance.json; returns the schedule result (or None)."""
    od.write_csv("sweep.csv", result.to_pandas())
    od.write_json("sweep.json", json_safe(result.summary()))
    od.write_json("provenance.json", deterministic_provenance(config))
    return None


def write_report(od: OutputDir, config: Config, result: SweepResult, sched) -> None:
    """Figures and index.html (added in the next increment)."""
    return None
