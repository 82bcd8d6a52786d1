"""Run logs: MCAP files (JSON messages with JSON Schemas) of simulated runs.

``read_run``, ``write_run`` and ``McapRun`` (:mod:`auvcli.logs.mcap_log`) load on first use, so
that :mod:`auvcli.logs.epoch` (read by the config readers) stays light.
"""

__all__ = ["McapRun", "read_run", "write_run"]


def __getattr__(name: str) -> object:
    if name in __all__:
        from auvcli.logs import mcap_log

        return getattr(mcap_log, name)
    raise AttributeError(f"module 'auvcli.logs' has no attribute {name!r}")
