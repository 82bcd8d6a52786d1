"""Exceptions that map to the CLI's exit statuses.

Exit status 2: usage or configuration error; 3: physically infeasible request;
1: a check failed or an output could not be written. The CLI prints ``str(exc)`` as a single line, never a traceback.
"""

from __future__ import annotations

import sys

#: Notes held while a CLI command runs (see :func:`note`); None outside a command.
_held_notes: list[str] | None = None


class AuvcliError(Exception):
    """Base class for errors that are the user's to fix (no traceback shown)."""

    exit_code: int = 2


class UsageError(AuvcliError):
    """A bad command-line argument (exit status 2)."""

    exit_code = 2


class ConfigError(AuvcliError):
    """A bad configuration file or value (exit status 2).

    Parameters
    ----------
    file : str or None
        Path of the file concerned (``None`` for a command-line value); an absolute path is shown
        as :func:`auvcli.resources.display_path` shows it (relative to the working folder, or
        ``configs/...`` for a shipped file).
    key : str
        Dotted key inside the file, e.g. ``design.eta``.
    message : str
        What is wrong and what is allowed.
    """

    exit_code = 2

    def __init__(self, file: str | None, key: str, message: str) -> None:
        self.file = file
        self.key = key
        self.message = message
        where = f"{_shown(file)}: " if file else ""
        keypart = f"{key}: " if key else ""
        super().__init__(f"{where}{keypart}{message}")


def _shown(file: str) -> str:
    """An absolute path as :func:`auvcli.resources.display_path` shows it; other text as given."""
    import os

    if not os.path.isabs(file):
        return file
    from auvcli.resources import display_path

    shown = display_path(file)
    return file if os.path.isabs(shown) else shown


class InfeasibleError(AuvcliError):
    """A physically infeasible request, e.g. no trim within the actuator limits (exit 3)."""

    exit_code = 3


class CheckFailed(AuvcliError):
    """One or more reproduced numbers are outside their tolerance (exit status 1)."""

    exit_code = 1


class OutputError(AuvcliError):
    """An output could not be written: full disk, read-only place, closed stream (exit status 1).

    The environment's fault rather than the request's; the message names what failed and where.
    """

    exit_code = 1


def note(text: str) -> None:
    """Tell the user something that is not an error: one line ``auvcli: note: TEXT`` on stderr.

    While a CLI command runs the note is held and shown only when the command succeeds (never
    before an error line, like warnings); outside one (a library caller) it is written at once.

    Parameters
    ----------
    text : str
        The note, one line.
    """
    if _held_notes is not None:
        if text not in _held_notes:
            _held_notes.append(text)
        return
    try:
        sys.stderr.write(f"auvcli: note: {text}\n")
    except (OSError, ValueError, AttributeError):
        pass


def hold_notes(on: bool) -> list[str]:
    """Start (``on``) or stop holding notes; return the notes held so far.

    Parameters
    ----------
    on : bool

    Returns
    -------
    list of str
    """
    global _held_notes
    held = list(_held_notes or [])
    _held_notes = [] if on else None
    return held
