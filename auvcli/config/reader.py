"""A strict reader for TOML tables.

Every key must be consumed by the schema that reads it; leftovers (misspelled or unknown
keys) are an error naming the file and the key. Values are type- and range-checked here so
that the rest of the package only ever sees validated SI numbers.
"""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path
from typing import Any

from auvcli.errors import ConfigError

#: Deepest nesting of arrays / inline tables accepted in a config (a real config needs 3).
MAX_DEPTH = 64

_BOM = b"\xef\xbb\xbf"


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, turning every failure into a one-line :class:`ConfigError`.

    A UTF-8 byte-order mark at the start (as some Windows editors write) is accepted and
    skipped. Arrays or inline tables nested deeper than :data:`MAX_DEPTH` are refused before
    parsing (the parser is recursive). The file is recorded as an input in use, so no output
    of the run may replace it (:func:`auvcli.output.paths.note_input`).

    Parameters
    ----------
    path : str or Path
        File to read.

    Returns
    -------
    dict
        The parsed document.
    """
    from auvcli.output.paths import note_input

    p = Path(path)
    if not p.exists():
        if p.is_symlink():
            raise ConfigError(str(p), "", f"a symbolic link to {os.readlink(p)!r}, which does not exist")
        raise ConfigError(str(p), "", "file not found")
    if not p.is_file():
        raise ConfigError(str(p), "", "not a regular file")
    try:
        data = p.read_bytes()
        note_input(p)
        if data.startswith(_BOM):
            data = data[len(_BOM):]
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(str(p), "", f"not UTF-8 text (byte {exc.start}): TOML files must be UTF-8") from None
    except OSError as exc:
        raise ConfigError(str(p), "", f"cannot read file: {exc.strerror or exc}") from None
    # the nesting cannot exceed the number of openers: scan only a text that has more than allowed
    depth, line = _max_depth(text) if text.count("[") + text.count("{") > MAX_DEPTH else (0, 0)
    if depth > MAX_DEPTH:
        raise ConfigError(str(p), "", f"arrays or inline tables nested {depth} deep (line {line}); "
                                      f"at most {MAX_DEPTH} levels are allowed")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(p), "", f"TOML syntax error: {exc}") from None
    except RecursionError:
        raise ConfigError(str(p), "", f"nesting too deep to read; at most {MAX_DEPTH} levels are allowed") from None


def _max_depth(text: str) -> tuple[int, int]:
    """Deepest nesting of ``[``/``{`` in values (strings and comments skipped) and its line.

    An over-estimate at worst (a table header ``[a]`` counts 1 and closes again); fast, one pass.
    """
    depth = best = 0
    line = best_line = 1
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
        elif c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        elif c in "\"'":
            triple = text.startswith(c * 3, i)
            end = c * 3 if triple else c
            j = i + len(end)
            while j < n:
                if c == '"' and text[j] == "\\":
                    j += 2
                    continue
                if text.startswith(end, j):
                    break
                if not triple and text[j] == "\n":
                    break
                j += 1
            line += text.count("\n", i, j)
            i = j + len(end)
            continue
        elif c in "[{":
            depth += 1
            if depth > best:
                best, best_line = depth, line
        elif c in "]}":
            depth = max(0, depth - 1)
        i += 1
    return best, best_line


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

    def _get(self, name: str, default: Any, required: bool, expect: str = "") -> Any:
        self._used.add(name)
        if name not in self.data:
            if required:
                raise self.error(name, f"missing required key{f' (expected {expect})' if expect else ''}"
                                       f"{self._instead(name)}")
            return default
        return self.data[name]

    def _instead(self, name: str) -> str:
        """A key of the table not read yet and spelt like ``name`` (``rudder_limit_rad`` for ``rudder_limit_deg``)."""
        import difflib

        close = difflib.get_close_matches(name, [k for k in self.data if k not in self._used], n=1, cutoff=0.8)
        return f"; the table has {close[0]!r} instead (misspelt, or another unit?)" if close else ""

    def table(self, name: str, required: bool = False) -> Table:
        """Sub-table ``name`` (an empty one when absent and not required)."""
        value = self._get(name, {}, required, "a table")
        if not isinstance(value, dict):
            raise self.error(name, f"expected a table [{self.key(name)}], got {_tname(value)} {_short(value)}")
        return Table(value, self.file, self.key(name))

    def tables(self, name: str) -> list[Table]:
        """Array of tables ``name`` (``[[name]]``); empty when absent."""
        value = self._get(name, [], False)
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(name, f"expected an array of tables [[{self.key(name)}]], got {_tname(value)} "
                                   f"{_short(value)}")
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
        """A finite real number (integers accepted, booleans, NaN and infinity not), range-checked."""
        value = self._get(name, default, required or default is None, _expect_number(gt, ge, lt, le))
        return check_number(value, self.file, self.key(name), gt=gt, ge=ge, lt=lt, le=le)

    def integer(
        self, name: str, default: int | None = None, *, required: bool = False,
        ge: int | None = None, le: int | None = None,
    ) -> int:
        """An integer (not a boolean, not a float such as ``3.0``), range-checked."""
        allowed = "an integer" + (f" {_rng(ge, le)}" if ge is not None or le is not None else "")
        value = self._get(name, default, required or default is None, allowed)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected {allowed}, got {_tname(value)} {_short(value)}")
        if ge is not None and value < ge or le is not None and value > le:
            raise self.error(name, f"value {value} outside the allowed range {_rng(ge, le)}")
        return value

    def string(
        self, name: str, default: str | None = None, *, required: bool = False,
        choices: tuple[str, ...] | None = None,
    ) -> str:
        """A string, optionally one of ``choices``."""
        allowed = f"one of {', '.join(choices)}" if choices is not None else "a string"
        value = self._get(name, default, required or default is None, allowed)
        if not isinstance(value, str):
            raise self.error(name, f"expected {allowed}, got {_tname(value)} {_short(value)}")
        if choices is not None and value not in choices:
            hint = _suggest(value, choices)
            raise self.error(name, f"value {_short(value)} not one of {', '.join(choices)}{hint}")
        return value

    def boolean(self, name: str, default: bool | None = None, *, required: bool = False) -> bool:
        """A boolean."""
        value = self._get(name, default, required or default is None, "true or false")
        if not isinstance(value, bool):
            raise self.error(name, f"expected true or false, got {_tname(value)} {_short(value)}")
        return value

    def numbers(
        self, name: str, default: list[float] | None = None, *, required: bool = False,
        length: int | None = None, min_length: int = 0, max_length: int | None = None,
        gt: float | None = None, ge: float | None = None, lt: float | None = None, le: float | None = None,
    ) -> tuple[float, ...]:
        """An array of finite real numbers, each range-checked (``gt``/``ge``/``lt``/``le``)."""
        if length is not None:
            size = f"{length}"
        elif max_length is not None:
            size = f"{min_length} to {max_length}"
        else:
            size = f"at least {min_length}" if min_length else ""
        each = _rng(ge, le, gt, lt)
        allowed = f"an array of {size + ' ' if size else ''}numbers" + (f", each {each}" if each != "any" else "")
        value = self._get(name, default, required or default is None, allowed)
        if not isinstance(value, list):
            raise self.error(name, f"expected {allowed}, got {_tname(value)} {_short(value)}")
        n = len(value)
        if (length is not None and n != length) or n < min_length or (max_length is not None and n > max_length):
            raise self.error(name, f"expected {allowed}, got {n} value{'s' if n != 1 else ''} {_short(value)}")
        return tuple(check_number(v, self.file, f"{self.key(name)}[{i}]", gt=gt, ge=ge, lt=lt, le=le)
                     for i, v in enumerate(value))

    def path(
        self, name: str, base: str | Path, default: str | None = None, *, required: bool = False,
        must_exist: bool = True, kind: str = "file", fallback: str | Path | None = None,
    ) -> Path:
        """A file or folder path; relative paths are taken relative to ``base`` (the config's folder).

        Parameters
        ----------
        name : str
            Key.
        base : str or Path
            Folder that relative paths are relative to.
        default : str, optional
            Value when the key is absent.
        required : bool
            Raise when the key is absent and there is no default.
        must_exist : bool
            Require the path to exist (as a ``kind``).
        kind : {"file", "folder"}
            What the path must be when it exists.
        fallback : str or Path, optional
            Second folder tried for a relative path not found under ``base`` (e.g. the
            shipped configs folder).

        Returns
        -------
        Path
            Absolute, resolved path.
        """
        rel = self.string(name, default, required=required)
        if not rel.strip():
            raise self.error(name, f"empty path not allowed: expected a {kind} path")
        from auvcli.resources import find_file

        found, cands = find_file(rel, base, fallback, kind)
        if found is not None:
            return found.resolve()
        if not must_exist:
            return cands[0].resolve()
        from auvcli.resources import display_path

        tried = " or ".join(repr(display_path(c)) for c in cands)
        what = "is not a " + kind if any(os.path.lexists(c) for c in cands) else "not found"
        raise self.error(name, f"{kind} {rel!r} {what} (looked for {tried})")

    def finish(self) -> None:
        """Raise on keys that no reader consumed (misspelled or unknown keys)."""
        extra = [k for k in self.data if k not in self._used]
        if extra:
            k = extra[0]
            known = ", ".join(sorted(self._used)) or "none"
            hint = _suggest(k, sorted(self._used))
            if not self.prefix and isinstance(self.data[k], dict):
                raise self.error(k, f"unknown section [{k}]{hint}; allowed sections: {known}")
            where = "top-level key" if not self.prefix else "key"
            raise self.error(k, f"unknown {where} (value {_short(self.data[k])}){hint}; allowed here: {known}")


def check_number(
    value: Any, file: str | None, key: str, *, gt: float | None = None, ge: float | None = None,
    lt: float | None = None, le: float | None = None,
) -> float:
    """Validate a finite real number and its range, or raise :class:`ConfigError`."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(file, key, f"expected {_expect_number(gt, ge, lt, le)}, got {_tname(value)} {_short(value)}")
    try:
        v = float(value)
    except OverflowError:  # an integer too large for a float
        v = math.inf
    if not math.isfinite(v):
        raise ConfigError(file, key, f"expected {_expect_number(gt, ge, lt, le)}, got {_short(value)}")
    bad = (
        (gt is not None and not v > gt) or (ge is not None and not v >= ge)
        or (lt is not None and not v < lt) or (le is not None and not v <= le)
    )
    if bad:
        raise ConfigError(file, key, f"value {v:g} outside the allowed range {_rng(ge, le, gt, lt)}")
    return v


def _expect_number(gt=None, ge=None, lt=None, le=None) -> str:
    r = _rng(ge, le, gt, lt)
    return "a finite number" + (f" {r}" if r != "any" else "")


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)`` on one line, cut to ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _suggest(word: str, options) -> str:
    import difflib

    close = difflib.get_close_matches(str(word), [str(o) for o in options], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _fmt(x: float) -> str:
    if isinstance(x, int) or (float(x).is_integer() and abs(x) < 1e16):
        return str(int(x))
    return f"{x:g}"


def _rng(ge=None, le=None, gt=None, lt=None) -> str:
    lo = f"> {_fmt(gt)}" if gt is not None else (f">= {_fmt(ge)}" if ge is not None else "")
    hi = f"< {_fmt(lt)}" if lt is not None else (f"<= {_fmt(le)}" if le is not None else "")
    return " and ".join(s for s in (lo, hi) if s) or "any"


def _tname(value: Any) -> str:
    return {dict: "table", list: "array", str: "string", bool: "boolean", int: "integer",
            float: "float"}.get(type(value), type(value).__name__)
