"""Vehicle files of every registered model: which model a file is, and its loader.

The models themselves are :data:`auvcli.vehicle.models.MODELS`; this module (the config layer) maps
each to the reader of its vehicle file and tells a file's model from its sections: a REMUS 100 file
has ``[hull]`` (:mod:`auvcli.config.remus_file`), an NPS AUV II file ``[constants]``
(:mod:`auvcli.config.vehicle_file`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from auvcli.config.reader import load_toml
from auvcli.errors import UsageError
from auvcli.vehicle.models import DEFAULT, MODELS


def _load_nps(path: str | Path, water_density: float) -> Any:
    from auvcli.config.vehicle_file import load_vehicle

    return load_vehicle(path, water_density=water_density)


def _load_remus(path: str | Path, water_density: float) -> Any:
    from auvcli.config.remus_file import load_remus100

    return load_remus100(path, water_density=water_density)


#: model name -> (loader(path, water_density), the section that marks its files).
LOADERS: dict[str, tuple[Callable[[str | Path, float], Any], str]] = {
    "nps_auv_ii": (_load_nps, "constants"),
    "remus100": (_load_remus, "hull"),
}


def model_of_file(path: str | Path) -> str:
    """The registered model a vehicle file is written for (by its marking section).

    A file with none of the marking sections is the default model's (whose reader then names what
    is missing, as it always did).
    """
    raw = load_toml(path)
    for name, (_, marker) in LOADERS.items():
        if marker in raw:
            return name
    return DEFAULT


def load(model: str, path: str | Path, water_density: float) -> Any:
    """Read and validate the vehicle file ``path`` of model ``model``."""
    return LOADERS[model][0](path, water_density)


def resolve(spec: str, base: Path) -> tuple[str, Path]:
    """``--vehicle NAME|FILE`` -> (model name, vehicle file).

    A registered NAME is its vehicle file (``vehicles/<name>.toml``) next to the config, else the
    shipped copy; anything else is a path (relative to the working folder) whose model is read from
    the file.

    Raises
    ------
    UsageError
        Neither a registered model nor an existing regular file (one line).
    """
    from auvcli.resources import configs_dir, find_file

    if spec in MODELS:
        found = find_file(MODELS[spec].file, base, configs_dir())[0]
        if found is None:
            raise UsageError(f"--vehicle: the vehicle file {MODELS[spec].file} of {spec} is missing")
        return spec, found.resolve()
    p = Path(spec).expanduser()
    if "," in spec and not p.is_file():
        raise UsageError(f"--vehicle: value {spec!r} is a comma list: only follow and sweep take a comma list of "
                         "vehicles; this command flies one (a registered model or a vehicle file)")
    if not spec.strip() or not p.is_file():
        raise UsageError(f"--vehicle: value {spec!r} is neither a registered model ({', '.join(MODELS)}) "
                         f"nor a vehicle file")
    _not_a_scenario(p)
    return model_of_file(p), p.resolve()


def _not_a_scenario(path: Path) -> None:
    """Refuse (one line) a scenario config named as a vehicle file (it has none of the vehicle files' sections)."""
    from auvcli.config.scenario import SECTION_READERS

    raw = load_toml(path)
    if any(marker in raw for _, marker in LOADERS.values()) or "source" in raw:
        return
    if set(raw) & {"vehicle", *SECTION_READERS}:
        marks = " or ".join(f"[{m}] ({MODELS[n].title})" for n, (_, m) in LOADERS.items())
        raise UsageError(f"--vehicle: {path} is a scenario config (--config), not a vehicle file: a vehicle file "
                         f"has [source] and {marks}")
