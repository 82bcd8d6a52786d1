"""The time of t = 0 in the logs: an ISO-8601 time with an offset (``log_epoch_utc``), as integer ns since 1970.

Every MCAP log is stamped ``epoch + sample time`` (``[mission] log_epoch_utc`` for ``follow``,
``[simulation] log_epoch_utc`` for ``simulate`` and ``reproduce-paper``). The default is the fixed
:data:`DEFAULT_LOG_EPOCH_UTC`, never the clock, so the same config gives byte-identical logs. Log
times are int64 nanoseconds since 1970 (the MCAP readers' range), so an epoch must lie in
1970-01-01 .. :data:`LATEST_LOG_EPOCH_UTC` (exclusive; about 100 days below the int64 limit of
2262-04-11, room for the longest run).
"""

from __future__ import annotations

import datetime as _dt

#: Default ``log_epoch_utc`` (a fixed, documented time: reproducible logs).
DEFAULT_LOG_EPOCH_UTC = "2026-01-01T00:00:00Z"
#: Epochs from here on are refused (int64 ns since 1970 end at 2262-04-11T23:47:16Z).
LATEST_LOG_EPOCH_UTC = "2262-01-01T00:00:00Z"
_UNIX = _dt.datetime(1970, 1, 1, tzinfo=_dt.UTC)
_LATEST = _dt.datetime(2262, 1, 1, tzinfo=_dt.UTC)


#: What a time without an offset is told to do.
_NEEDS_OFFSET = "give a UTC offset or Z, e.g. 2026-06-01T08:00:00Z or 2026-06-01T10:00:00+02:00"


def _instant(text: str) -> _dt.datetime:
    """An ISO-8601 time with ``Z`` or an offset, as an aware datetime (else :class:`ValueError`)."""
    t = _dt.datetime.fromisoformat(text.strip().replace("Z", "+00:00").replace("z", "+00:00"))
    if t.tzinfo is None:
        raise ValueError(f"time {text!r} has no UTC offset (a local time is not one instant): {_NEEDS_OFFSET}")
    return t


def epoch_ns(text: str) -> int:
    """Parse an ISO-8601 time with ``Z`` or an offset (an exact instant) into ns since the Unix epoch.

    Parameters
    ----------
    text : str
        E.g. ``"2026-01-01T00:00:00Z"`` or ``"2026-01-01T01:00:00+01:00"`` (the same instant).

    Returns
    -------
    int

    Raises
    ------
    ValueError
        When the text is not an ISO-8601 time with an offset, lies before 1970, or not before
        :data:`LATEST_LOG_EPOCH_UTC`.
    """
    t = _instant(text)
    if t < _UNIX:
        raise ValueError(f"time {text!r} before 1970-01-01")
    if t >= _LATEST:
        raise ValueError(f"time {text!r} not before {LATEST_LOG_EPOCH_UTC}: log times are int64 nanoseconds "
                         "since 1970, which end in 2262")
    delta = t - _UNIX
    return (delta.days * 86400 + delta.seconds) * 1_000_000_000 + delta.microseconds * 1000


def _utc_text(t: _dt.datetime) -> str:
    """An aware datetime as ISO-8601 UTC text ending in ``Z`` (microseconds only when not zero)."""
    return t.astimezone(_dt.UTC).replace(tzinfo=None).isoformat() + "Z"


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
    from auvcli.config.reader import _short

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
        raise t.error(key, f"value {_short(raw)} is not an ISO-8601 time with an offset from 1970 to before 2262 "
                           f"such as {DEFAULT_LOG_EPOCH_UTC!r} ({exc})") from None
    return text


#: :data:`DEFAULT_LOG_EPOCH_UTC` in ns since 1970.
DEFAULT_EPOCH_NS = epoch_ns(DEFAULT_LOG_EPOCH_UTC)
