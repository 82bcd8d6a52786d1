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


DEFAULT_EPOCH_NS = epoch_ns(DEFAULT_LOG_EPOCH_UTC)
