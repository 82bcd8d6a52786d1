"""A strict reader for TOML tables.

Every key must be consumed by the schema that reads it; leftovers (misspelled or unknown
keys) are an error naming the file and the key. Values are type- and range-checked here so
that the rest of the package only ever sees validated SI numbers.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from auvcli.errors import ConfigError


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, turning every failure into a one-line :class:`ConfigError`.

    Parameters
    ----------
    path : str or Path
        File to read.

    Returns
    -------
    dict
        The parsed document.
    """
    p = Path(path)
    if not p.exists():
        raise ConfigError(str(p), "", "file not found")
    if not p.is_file():
        raise ConfigError(str(p), "", "not a regular file")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(p), "", f"TOML syntax error: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(p), "", f"cannot read file: {exc}") from None


class Table:
    """A view of one TOML table that tracks which keys were read.

    Parameters
    ----------
    data : dict
        The table's contents.
    file : str
        File the table came from (for messages).
    prefix : str
        Dotted path of this table inside the file ("" for the root).
    """

    def __init__(self, data: dict[str, Any], file: str, prefix: str = "") -> None:
        if not isinstance(data, dict):
            raise ConfigError(file, prefix, f"expected a table, got {_tname(data)}")
        self.data = data
        self.file = file
        self.prefix = prefix
        self._used: set[str] = set()

    def key(self, name: str) -> str:
        """Dotted name of ``name`` inside this table."""
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, message: str) -> ConfigError:
        """A :class:`ConfigError` for key ``name`` of this table."""
        return ConfigError(self.file, self.key(name), message)

    def has(self, name: str) -> bool:
        """Whether the table holds ``name``."""
        return name in self.data

    def _get(self, name: str, default: Any, required: bool) -> Any:
        self._used.add(name)
        if name not in self.data:
            if required:
                raise self.error(name, "missing required key")
            return default
        return self.data[name]

    def table(self, name: str, required: bool = False) -> Table:
        """Sub-table ``name`` (an empty one when absent and not required)."""
        value = self._get(name, {}, required)
        if not isinstance(value, dict):
            raise self.error(name, f"expected a table, got {_tname(value)}")
        return Table(value, self.file, self.key(name))

    def tables(self, name: str) -> list[Table]:
        """Array of tables ``name`` (``[[name]]``); empty when absent."""
        value = self._get(name, [], False)
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(name, f"expected an array of tables, got {_tname(value)}")
        return [Table(v, self.file, f"{self.key(name)}[{i}]") for i, v in enumerate(value)]

    def number(
        self,
        name: str,
        default: float | None = None,
        *,
        required: bool = False,
        gt: float | None = None,
        ge: float | None = None,
        lt: float | None = None,
        le: float | None = None,
    ) -> float:
        """A finite real number, range-checked."""
        value = self._get(name, default, required or default is None)
        return check_number(value, self.file, self.key(name), gt=gt, ge=ge, lt=lt, le=le)

    def integer(
        self, name: str, default: int | None = None, *, required: bool = False,
        ge: int | None = None, le: int | None = None,
    ) -> int:
        """An integer, range-checked."""
        value = self._get(name, default, required or default is None)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected an integer, got {_tname(value)} {value!r}")
        if ge is not None and value < ge or le is not None and value > le:
            raise self.error(name, f"value {value} outside the allowed range {_rng(ge, le)}")
        return value

    def string(
        self, name: str, default: str | None = None, *, required: bool = False,
        choices: tuple[str, ...] | None = None,
    ) -> str:
        """A string, optionally one of ``choices``."""
        value = self._get(name, default, required or default is None)
        if not isinstance(value, str):
            raise self.error(name, f"expected a string, got {_tname(value)} {value!r}")
        if choices is not None and value not in choices:
            raise self.error(name, f"value {value!r} not one of {', '.join(choices)}")
        return value

    def boolean(self, name: str, default: bool | None = None, *, required: bool = False) -> bool:
        """A boolean."""
        value = self._get(name, default, required or default is None)
        if not isinstance(value, bool):
            raise self.error(name, f"expected true or false, got {_tname(value)} {value!r}")
        return value

    def numbers(
        self, name: str, default: list[float] | None = None, *, required: bool = False,
        length: int | None = None, min_length: int = 0,
    ) -> tuple[float, ...]:
        """An array of finite real numbers."""
        value = self._get(name, default, required or default is None)
        if not isinstance(value, list):
            raise self.error(name, f"expected an array of numbers, got {_tname(value)}")
        if length is not None and len(value) != length:
            raise self.error(name, f"expected {length} numbers, got {len(value)}")
        if len(value) < min_length:
            raise self.error(name, f"expected at least {min_length} numbers, got {len(value)}")
        return tuple(check_number(v, self.file, f"{self.key(name)}[{i}]") for i, v in enumerate(value))

    def finish(self) -> None:
        """Raise on keys that no reader consumed (misspelled or unknown keys)."""
        extra = [k for k in self.data if k not in self._used]
        if extra:
            known = ", ".join(sorted(self._used)) or "none"
            raise self.error(extra[0], f"unknown key (allowed here: {known})")


def check_number(
    value: Any, file: str | None, key: str, *, gt: float | None = None, ge: float | None = None,
    lt: float | None = None, le: float | None = None,
) -> float:
    """Validate a finite real number and its range, or raise :class:`ConfigError`."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(file, key, f"expected a number, got {_tname(value)} {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(file, key, f"expected a finite number, got {value!r}")
    bad = (
        (gt is not None and not v > gt) or (ge is not None and not v >= ge)
        or (lt is not None and not v < lt) or (le is not None and not v <= le)
    )
    if bad:
        raise ConfigError(file, key, f"value {v:g} outside the allowed range {_rng(ge, le, gt, lt)}")
    return v


def _rng(ge=None, le=None, gt=None, lt=None) -> str:
    lo = f"> {gt:g}" if gt is not None else (f">= {ge:g}" if ge is not None else "")
    hi = f"< {lt:g}" if lt is not None else (f"<= {le:g}" if le is not None else "")
    return " and ".join(s for s in (lo, hi) if s) or "any"


def _tname(value: Any) -> str:
    return {dict: "table", list: "array", str: "string", bool: "boolean", int: "integer",
            float: "float"}.get(type(value), type(value).__name__)
