"""Run logs: MCAP files (JSON messages with JSON Schemas) of simulated runs."""

from auvcli.logs.mcap_log import McapRun, read_run, write_run

__all__ = ["McapRun", "read_run", "write_run"]
