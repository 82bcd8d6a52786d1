"""Typer's command-line values of the plain types read without loading pydantic (~50 ms of every command).

Typer (>= 0.29) coerces every option value through a pydantic ``TypeAdapter``: the first option
of a command imports pydantic and builds one adapter per option, ~40-50 ms of CPU per command
(measured: 20 % of ``auvcli trim``, 9 % of ``auvcli simulate``; ``benchmarks/bench_startup.py``).
The options of auvcli are plain ``float``, ``int``, ``str`` and ``Path`` values. For those, and only
when the value is one the adapter would take in exactly this form, the value is converted here to
the same result:

- ``float`` / ``int``: an ASCII decimal (``[+-]digits[.digits][e[+-]digits]``, ``int`` digits only,
  at most 100 characters) -> ``float(text)`` / ``int(text)`` (pydantic parses these the same,
  tested over many values); an ``int`` value for ``float`` -> ``float(value)``;
- ``str``: a ``str`` value, as it is; ``bool``: a ``bool`` value, as it is (a flag);
- ``Path`` with typer's default path flags: a ``str`` value -> ``Path(text)`` (a ``Path`` as it is) when no
  file is there or
  it is readable (typer's own checks for those flags; an unreadable file takes typer's path and its
  message).

Anything else (another type, range limits, a parser, a malformed number, unicode digits, ...)
takes typer's own pydantic path for that option, so every error message is typer's.
``tests/unit/test_fastparams.py`` checks the results against typer's adapters. When typer's
internals differ from the ones known here nothing is changed.
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path
from typing import Any

_FLOAT = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_INT = re.compile(r"[+-]?[0-9]+", re.ASCII)
_MAX_LEN = 100
#: Returned by :func:`fast_value` when the value takes typer's own path.
SLOW = object()
_INSTALLED: list[bool] = []


def fast_value(annotation: Any, value: Any) -> Any:
    """The coerced value of a ``float``, ``int``, ``str`` or ``bool`` option, or :data:`SLOW`.

    Parameters
    ----------
    annotation : type
        The option's annotation.
    value : object
        The value from the command line (or the default).
    """
    if annotation is str:
        return value if type(value) is str else SLOW
    if annotation is bool:  # a flag's value (typer converts only a non-bool one, e.g. from an environment variable)
        return value if type(value) is bool else SLOW
    if annotation is float:
        if type(value) is float:
            return value
        if type(value) is int:
            return float(value)
        if type(value) is str and len(value) <= _MAX_LEN and _FLOAT.fullmatch(value):
            return float(value)
        return SLOW
    if annotation is int:
        if type(value) is int:
            return value
        if type(value) is str and len(value) <= _MAX_LEN and _INT.fullmatch(value):
            return int(value)
        return SLOW
    return SLOW


#: Typer's default path flags (the only ones the fast path knows the checks of).
_PATH_DEFAULTS = {"exists": False, "file_okay": True, "dir_okay": True, "writable": False, "readable": True,
                  "resolve_path": False, "allow_dash": False, "path_type": None}


def fast_path(value: Any) -> Any:
    """The coerced value of a ``Path`` option with typer's default flags, or :data:`SLOW`.

    Parameters
    ----------
    value : object
    """
    if type(value) is str:
        rv = Path(value)
    elif isinstance(value, Path):  # a default: typer keeps a Path as it is
        rv = value
    else:
        return SLOW
    try:
        os.stat(rv)
    except OSError:
        return rv  # nothing there: typer's default flags accept it as it is
    except Exception:  # noqa: BLE001 - e.g. an embedded NUL: typer's own path says what is wrong
        return SLOW
    return rv if os.access(rv, os.R_OK) else SLOW


def _plain(descriptor: Any) -> bool:
    """Whether an option is a plain float / int / str / bool / Path one: no metadata, range, parser, choices, file."""
    info = descriptor.parameter_info
    ann = descriptor.annotation
    if ann not in (float, int, str, bool, Path) or descriptor.validation_annotation is not ann:
        return False
    if descriptor.file_annotation is not None or getattr(info, "parser", None) is not None:
        return False
    if getattr(info, "min", None) is not None or getattr(info, "max", None) is not None or getattr(info, "clamp", None):
        return False
    if ann is Path and any(getattr(info, k, object()) != v for k, v in _PATH_DEFAULTS.items()):
        return False
    return descriptor.choices is None


def install() -> bool:
    """Read plain option values without pydantic in typer's parameters (once per process).

    Returns
    -------
    bool
        Whether typer's internals were the known ones (and the fast path is in place).
    """
    if _INSTALLED:
        return _INSTALLED[0]
    try:
        from typer import _coercion, core

        base = _coercion.RuntimeParam
        build = _coercion.build_runtime_param
        param_cls = core._TyperParameter
        own = param_cls.get_runtime_param
        dataclasses.fields(base)
    except (ImportError, AttributeError, TypeError):  # another typer: its own path
        _INSTALLED.append(False)
        return False

    @dataclasses.dataclass(frozen=True)
    class FastRuntimeParam(base):  # type: ignore[misc, valid-type]
        """Plain values converted here; any other value by typer's own runtime parameter."""

        descriptor: Any = None

        def _coerce_value(self, value: Any, param: Any, ctx: Any) -> Any:
            out = fast_path(value) if self.annotation is Path else fast_value(self.annotation, value)
            if out is SLOW:
                return build(self.descriptor)._coerce_value(value, param=param, ctx=ctx)
            return out

    def get_runtime_param(self: Any) -> Any:
        if self._runtime_param is None and _plain(self.type_descriptor):
            d = self.type_descriptor
            self._runtime_param = FastRuntimeParam(parameter_info=d.parameter_info, annotation=d.annotation,
                                                   descriptor=d)
        return own(self)

    param_cls.get_runtime_param = get_runtime_param
    _INSTALLED.append(True)
    return True
