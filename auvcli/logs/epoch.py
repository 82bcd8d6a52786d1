"""The time of t = 0 in the logs: an ISO-8601 UTC time (``log_epoch_utc``), as integer ns since 1970.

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


def epoch_ns(text: str) -> int:
    """Parse an ISO-8601 time (``Z`` or an offset; naive = UTC) into ns since the Unix epoch.

    Parameters
    ----------
    text : str
        E.g. ``"2026-01-01T00:00:00Z"``.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        When the text is not an ISO-8601 time, lies before 1970, or not before
        :data:`LATEST_LOG_EPOCH_UTC`.
    """
    t = _dt.datetime.fromisoformat(text.strip().replace("Z", "+00:00").replace("z", "+00:00"))
    if t.tzinfo is None:
        t = t.replace(tzinfo=_dt.UTC)
    if t < _UNIX:
        raise ValueError(f"time {text!r} before 1970-01-01")
    if t >= _LATEST:
        raise ValueError(f"time {text!r} not before {LATEST_LOG_EPOCH_UTC}: log times are int64 nanoseconds "
                         "since 1970, which end in 2262")
    delta = t - _UNIX
    return (delta.days * 86400 + delta.seconds) * 1_000_000_000 + delta.microseconds * 1000


def read_epoch(t, default: str = DEFAULT_LOG_EPOCH_UTC, key: str = "log_epoch_utc") -> str:
    """Read and check the ``log_epoch_utc`` key of a config table (one line naming the file and key).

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
        The text as written (parse it with :func:`epoch_ns`).

    Raises
    ------
    auvcli.errors.ConfigError
        Not an ISO-8601 UTC time in 1970 .. 2262.
    """
    text = t.string(key, default)
    try:
        epoch_ns(text)
    except (ValueError, OverflowError) as exc:
        raise t.error(key, f"value {text!r} is not an ISO-8601 UTC time from 1970 to before 2262 such as "
                           f"{DEFAULT_LOG_EPOCH_UTC!r} ({exc})") from None
    return text


#: :data:`DEFAULT_LOG_EPOCH_UTC` in ns since 1970.
DEFAULT_EPOCH_NS = epoch_ns(DEFAULT_LOG_EPOCH_UTC)
