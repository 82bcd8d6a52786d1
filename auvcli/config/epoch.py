"""The ``log_epoch_utc`` key of ``[simulation]`` and ``[mission]``: read and checked at the edge.

The time arithmetic (parsing, the 1970 .. 2262 range of int64 nanoseconds) lives in
:mod:`auvcli.logs.epoch`; this module only reads the TOML value and turns faults into one
:class:`~auvcli.errors.ConfigError` line.
"""

from __future__ import annotations

import datetime as _dt

from auvcli.config.reader import _short
from auvcli.logs.epoch import _NEEDS_OFFSET, DEFAULT_LOG_EPOCH_UTC, _instant, _utc_text, epoch_ns


def read_epoch(t, default: str = DEFAULT_LOG_EPOCH_UTC, key: str = "log_epoch_utc") -> str:
    """Read and check the ``log_epoch_utc`` key of a config table (one line naming the file and key).

    The value is a string (``"2026-06-01T08:00:00Z"``) or a TOML offset date-time written without
    quotes (``2026-06-01T08:00:00Z``); an offset (``+02:00``) names an exact instant, converted to
    UTC. A time without an offset (a TOML local date-time or date, or such a string) is refused.

    Parameters
    ----------
    t : auvcli.config.reader.Table
        The section.
    default : str
        The value when the key is absent.
    key : str

    Returns
    -------
    str
        The time as UTC text: as written when it ends in ``Z``, else converted (``...Z``); parse it
        with :func:`epoch_ns`.

    Raises
    ------
    auvcli.errors.ConfigError
        Not an ISO-8601 time with an offset in 1970 .. 2262.
    """
    raw = t._get(key, default, False, "an ISO-8601 time with an offset")
    if isinstance(raw, (_dt.datetime, _dt.date, _dt.time)):
        if not isinstance(raw, _dt.datetime) or raw.tzinfo is None:
            kind = ("local date-time" if isinstance(raw, _dt.datetime) else
                    "local date" if isinstance(raw, _dt.date) else "local time")
            raise t.error(key, f"a TOML {kind} ({raw.isoformat()}) is not one instant: {_NEEDS_OFFSET}")
        text = _utc_text(raw)
    elif isinstance(raw, str):
        text = raw
    else:
        raise t.error(key, f"expected an ISO-8601 time with an offset such as {DEFAULT_LOG_EPOCH_UTC!r}, "
                           f"got {_short(raw)}")
    try:
        epoch_ns(text)
        if isinstance(raw, str) and not text.strip().upper().endswith("Z"):
            text = _utc_text(_instant(text))  # an offset: the same instant, in UTC
    except (ValueError, OverflowError) as exc:
        shown = raw.isoformat() if isinstance(raw, _dt.datetime) else _short(raw)
        ours = str(exc).startswith("time ")  # the range or a missing offset, said by logs.epoch
        why = f" ({exc})" if ours else " (not a valid date and time, or an offset outside -24:00 .. +24:00)"
        raise t.error(key, f"value {shown} is not an ISO-8601 time with an offset from 1970 to before 2262 "
                           f"such as {DEFAULT_LOG_EPOCH_UTC!r}{why}") from None
    return text


#: :data:`DEFAULT_LOG_EPOCH_UTC` in ns since 1970.
