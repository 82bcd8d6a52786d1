"""Scenario configs: a TOML file -> a frozen, validated :class:`Config`.

Layout (every section optional unless stated; unknown sections and keys are errors)::

    [vehicle]
    model = "nps_auv_ii"                # a registered model (auvcli vehicles); default: the file's
    file = "vehicles/nps_auv_ii.toml"   # relative to the config file; default: the model's file
    water_density_kg_m3 = 1000.0        # rho; 1000 reproduces the paper; default: the model's (REMUS 100: 1026)

Further sections (design, simulation, ...) are parsed by the readers named in
``SECTION_READERS``; each reads its own table and returns a frozen dataclass.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

from auvcli.config import vehicles
from auvcli.config.reader import Table, _short, load_toml
from auvcli.resources import configs_dir, display_path
from auvcli.vehicle.models import DEFAULT, MODELS
from auvcli.vehicle.params import VehicleParams


@dataclasses.dataclass(frozen=True)
class VehicleSection:
    """The ``[vehicle]`` section: which data file of which registered model, and the water it swims in."""

    file: Path
    water_density: float = 1000.0
    model: str = DEFAULT
    chosen_by: str = ""  # "--vehicle SPEC" when the command line replaced the config's vehicle

    def load(self) -> VehicleParams:
        """Load and validate the vehicle data file (its model's parameters), read once per section.

        The section reads its file when the config is loaded (to check it before any work); the title,
        the announcement and the command's work then use those parameters (immutable) again.
        """
        params = self.__dict__.get("_params")
        if params is None:
            params = vehicles.load(self.model, self.file, self.water_density)
            object.__setattr__(self, "_params", params)
        return params

    def __getstate__(self) -> dict:
        """Pickled without the parameters read (read again where it is unpickled, e.g. a Dask worker)."""
        return {k: v for k, v in self.__dict__.items() if k != "_params"}

    @property
    def title(self) -> str:
        """The vehicle as printed in every output: its file's ``[source] name`` (``"REMUS 100"``)."""
        return self.load().name


@dataclasses.dataclass(frozen=True)
class Config:
    """A validated scenario configuration (SI units inside).

    Attributes
    ----------
    path : Path or None
        File it came from (``None`` for the built-in defaults).
    raw : dict
        The parsed TOML, kept for provenance records.
    vehicle : VehicleSection
    sections : Mapping
        Other sections by name, each a frozen dataclass from its reader (:class:`Sections`: every
        section, its defaults when the file does not have it).
    origin : str
        How the file was chosen (:data:`ORIGINS`): ``"--config"`` (named explicitly),
        ``"auvcli.toml"`` (found in the working folder) or ``"shipped"`` (the packaged paper config).
    """

    path: Path | None
    raw: dict
    vehicle: VehicleSection
    sections: Mapping = dataclasses.field(default_factory=dict)
    origin: str = "--config"

    @property
    def display_path(self) -> str:
        """The config file as shown to the user: relative to the working folder where possible."""
        return display_path(self.path)

    def with_vehicle(self, spec: str | None) -> Config:
        """This config with its vehicle replaced by ``--vehicle NAME|FILE`` (``None``: unchanged).

        The config's water density stays when the model is the config's own; another model swims in
        its default water (:attr:`auvcli.vehicle.models.VehicleModel.water_density`).
        """
        if spec is None:
            return self
        base = Path(self.path).resolve().parent if self.path is not None else Path.cwd()
        model, file = vehicles.resolve(spec, base)
        rho = self.vehicle.water_density if model == self.vehicle.model else MODELS[model].water_density
        section = VehicleSection(file=file, water_density=rho, model=model, chosen_by=f"--vehicle {spec}")
        section.load()
        return dataclasses.replace(self, vehicle=section)

    def section(self, name: str) -> Any:
        """The parsed section ``name`` (its defaults when the file did not have it)."""
        return self.sections[name]


def _read_vehicle(t: Table, base: Path) -> VehicleSection:
    # Relative to the config file's folder; a relative path not found there is looked up
    # in the shipped configs folder, so a user config can name "vehicles/nps_auv_ii.toml".
    named = t.string("model", choices=tuple(MODELS)) if t.has("model") else None
    p = t.path("file", base, MODELS[named or DEFAULT].file, fallback=configs_dir())
    model = vehicles.model_of_file(p)
    if named is not None and model != named:
        raise t.error("file", f"{display_path(p)} is a {model} vehicle file, not a {named} one ([vehicle] model)")
    rho = t.number("water_density_kg_m3", MODELS[model].water_density, gt=0.0, le=2000.0)
    t.finish()
    section = VehicleSection(file=p, water_density=rho, model=model)
    section.load()  # validate the vehicle file now, before any work starts (< 1 ms)
    return section


#: Every section other than [vehicle] -> its reader ``module:function`` in :mod:`auvcli.config.sections`, in
#: the order they are read (the first bad section is the one named). A reader's module is imported only when
#: the config has the section, or when its defaults are first asked for (:class:`Sections`): a command loads
#: the spec modules of the sections its config has, not of every section it could have.
SECTION_READERS: dict[str, str] = {
    "autopilot": "autopilot:read_autopilot", "design": "design:read_design",
    "operating_points": "design:read_operating_points", "limits": "limits:read_limits",
    "mission": "mission:read_mission", "montecarlo": "montecarlo:read_montecarlo", "sensors": "sensors:read_sensors",
    "simulation": "simulation:read_simulation", "study": "study:read_study", "sweep": "sweep:read_sweep",
}


def section_reader(name: str) -> Callable[[Table, Path], Any]:
    """The reader ``reader(table, base_dir)`` of section ``name`` (a key of :data:`SECTION_READERS`), imported."""
    import importlib

    module, function = SECTION_READERS[name].split(":")
    return getattr(importlib.import_module(f"auvcli.config.sections.{module}"), function)


class Sections(Mapping):
    """Every section of a config by name (:data:`SECTION_READERS` order), each its reader's frozen result.

    The sections the file has are read (and checked) when the config is loaded; the others are their
    readers' defaults, read from an empty table when first asked for (a reader returns its defaults for an
    empty table and cannot fail on one), so a command does not import the spec modules of sections neither
    its config nor its work has.

    Parameters
    ----------
    read : dict
        The sections read so far, by name.
    file : str
        The config file, as its messages name it.
    base : Path
        The config file's folder (the readers' base for relative paths).
    """

    def __init__(self, read: dict[str, Any], file: str, base: Path) -> None:
        self._read = dict(read)
        self._file = file
        self._base = base

    def __getitem__(self, name: str) -> Any:
        if name not in self._read:
            if name not in SECTION_READERS:
                raise KeyError(name)
            self._read[name] = section_reader(name)(Table({}, self._file, name), self._base)
        return self._read[name]

    def __iter__(self) -> Iterator[str]:
        return iter(SECTION_READERS)

    def __len__(self) -> int:
        return len(SECTION_READERS)

    def __repr__(self) -> str:
        return repr(dict(self.items()))


#: Name of the config file looked up in the working folder when no ``--config`` is given.
LOCAL_CONFIG_NAME = "auvcli.toml"

#: How a config file was chosen -> the words used in messages and provenance.
ORIGINS: dict[str, str] = {
    "--config": "named with --config",
    "auvcli.toml": "found in the working folder",
    "shipped": "the shipped paper config",
}


def resolve_config_path(path: str | Path | None = None) -> tuple[Path, str]:
    """Which config file to use, by the rule every command and the Python API follow.

    1. ``path`` when given (``--config FILE``);
    2. else ``auvcli.toml`` in the current working folder, when it exists (when it is not a
       readable regular file, e.g. a folder, a FIFO or a broken symbolic link, it is refused,
       never skipped);
    3. else the shipped paper config (``configs/paper.toml`` of the package).

    Parameters
    ----------
    path : path, optional
        The file named explicitly.

    Returns
    -------
    tuple of (Path, str)
        The file and its origin key (``"--config"``, ``"auvcli.toml"`` or ``"shipped"``, see
        :data:`ORIGINS`).
    """
    from auvcli.resources import default_config_path

    if path is not None:
        return Path(path), "--config"
    if os.path.lexists(Path.cwd() / LOCAL_CONFIG_NAME):
        return Path(LOCAL_CONFIG_NAME), "auvcli.toml"  # then read, or refused when it is not a readable file
    return default_config_path(), "shipped"


def load_config(path: str | Path | None = None) -> Config:
    """Read and validate a scenario config, chosen by :func:`resolve_config_path`.

    Parameters
    ----------
    path : path, optional
        The config file; ``None``: ``auvcli.toml`` in the working folder if there is one,
        else the shipped ``paper.toml``.

    Raises
    ------
    ConfigError
        On any syntax, key, type or range problem, naming the file and key.
    """
    p, origin = resolve_config_path(path)
    raw = load_toml(p)
    root = Table(raw, str(p))
    base = p.resolve().parent
    allowed = ["vehicle", *sorted(SECTION_READERS)]
    for name, value in raw.items():
        if name not in allowed:
            hint = _close(name, allowed)
            what = f"section [{name}]" if isinstance(value, dict) else f"top-level key {name!r} = {_short(value)}"
            raise root.error(name, f"unknown {what}{hint}; allowed sections: {', '.join(allowed)}")
    vehicle = _read_vehicle(root.table("vehicle"), base)
    read = {name: section_reader(name)(root.table(name), base) for name in SECTION_READERS if name in raw}
    root.finish()
    return Config(path=p, raw=raw, vehicle=vehicle, sections=Sections(read, str(p), base), origin=origin)


def _close(word: str, options: list[str]) -> str:
    import difflib

    m = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    return f" (did you mean [{m[0]}]?)" if m else ""


def _import_section_readers() -> None:
    """Import every reader of :data:`SECTION_READERS` (each section's module and the spec modules it reads into)."""
    for name in SECTION_READERS:
        section_reader(name)
