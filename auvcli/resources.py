"""Where the shipped configuration files live.

In a source checkout they are the repository's ``configs/`` folder; in an installed wheel
the same files are packaged as ``auvcli/configs`` (see ``pyproject.toml``).
"""

from __future__ import annotations

from pathlib import Path


def configs_dir() -> Path:
    """The folder holding ``paper.toml``, ``vehicles/`` and the other shipped configs."""
    pkg = Path(__file__).resolve().parent
    for cand in (pkg / "configs", pkg.parent / "configs"):
        if (cand / "vehicles").is_dir():
            return cand
    return pkg / "configs"


def default_config_path() -> Path:
    """The paper-reproduction config, ``configs/paper.toml``."""
    return configs_dir() / "paper.toml"
