"""Command-line interface: ``auvcli`` (also ``python -m auvcli``).

:func:`main` is the one place where the process-level rules live (README "Exit statuses"):
user errors are one line on stderr with the status of :mod:`auvcli.errors` (2 usage/config,
3 infeasible, 1 failed check or failed write); Ctrl-C and SIGTERM exit 130 with one line
"interrupted"; a closed pipe on stdout (``auvcli check | head -1``) exits 141 quietly (the
shell's convention for SIGPIPE); a full or closed stdout exits 1 with one line; warnings
raised while a command runs are shown only when it succeeds (never before a clean error);
full-width digits in numeric arguments are read as ASCII digits (NFKC).
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
import threading
import warnings
from typing import Any

from auvcli._early import PROGRAM as _PROGRAM  # noqa: E402
from auvcli._early import early_signals as _early_signals  # noqa: E402
from auvcli._early import end_early_signals as _end_early_signals  # noqa: E402

_early_signals()

import typer  # noqa: E402

from auvcli._stack import with_deep_stack  # noqa: E402
from auvcli.cli import app as _app_module  # noqa: E402  (the Typer object and the shared options)
from auvcli.cli.app import announce_config  # noqa: E402
from auvcli.errors import AuvcliError, hold_notes, note  # noqa: E402

#: Every command -> the module that defines it, in the order ``auvcli --help`` lists them. A run imports
#: the module of the command it names only (each module registers its command on the app when imported);
#: the help of the program, an unknown command or no command load them all (:func:`load_commands`).
COMMANDS: dict[str, str] = {
    "autopilot": "cmd_autopilot", "bench": "cmd_bench", "check": "cmd_check", "design": "cmd_design",
    "follow": "cmd_follow", "init": "cmd_init", "vehicles": "cmd_init", "linearize": "cmd_linearize",
    "montecarlo": "cmd_montecarlo", "plot": "cmd_plot", "reproduce-paper": "cmd_reproduce",
    "simulate": "cmd_simulate", "study": "cmd_study", "sweep": "cmd_sweep", "trim": "cmd_trim",
}

__all__ = ["COMMANDS", "load_commands", "main", "normalize_arg"]


def load_commands(args: list[str] | None = None) -> typer.Typer:
    """Register the commands a run needs on the Typer app (:data:`auvcli.cli.app.app`) and return the app.

    With ``args`` whose first word is a command (``["trim", "--speed", "0.75"]``) only that command's
    module is imported; with ``None``, no command, an unknown one or options before the command
    (``--help``, ``--version``) every command is registered, so the program's help and its "No such
    command" message are the whole program's. The commands stay in the order of :data:`COMMANDS`
    whichever were loaded first.

    Parameters
    ----------
    args : list of str, optional
        The command line after ``auvcli``.

    Returns
    -------
    typer.Typer
    """
    import importlib

    name = args[0] if args else None
    for mod in [COMMANDS[name]] if name in COMMANDS else dict.fromkeys(COMMANDS.values()):
        importlib.import_module(f"{__name__}.{mod}")
    order = {n: i for i, n in enumerate(COMMANDS)}
    _app_module.app.registered_commands.sort(key=lambda c: order.get(c.name, len(order)))
    return _app_module.app

#: After NFKC, an argument made only of these characters is a number or a number list.
_NUMERIC = re.compile(r"[0-9eE+\-.,:_ ]+|[+-]?(inf|nan|infinity)", re.IGNORECASE)


def normalize_arg(arg: str) -> str:
    """A command-line argument with full-width (compatibility) digits, signs and points made ASCII.

    Only arguments that are numbers or number lists after NFKC normalisation are changed
    (``"０.７５"`` -> ``"0.75"``, ``"0.5:２"`` -> ``"0.5:2"``); file names and other text are
    left exactly as given.

    Parameters
    ----------
    arg : str
        One command-line argument.

    Returns
    -------
    str
    """
    if arg.isascii():
        return arg
    import unicodedata

    norm = unicodedata.normalize("NFKC", arg).replace("\u2212", "-")
    return norm if _NUMERIC.fullmatch(norm) else arg


class _PipeClosed(Exception):
    """stdout's reader went away (EPIPE); not an OSError, so Typer does not turn it into exit 1."""


class _StdoutFailed(Exception):
    """Writing to stdout failed for another reason (full disk, I/O error)."""

    def __init__(self, err: OSError) -> None:
        super().__init__(str(err))
        self.err = err


class _Stdout:
    """sys.stdout while a command runs: write faults become :class:`_PipeClosed` / :class:`_StdoutFailed`.

    With no stdout at all (started with ``>&-``) writes are counted as dropped, so the run can
    end with exit 1 instead of reporting success for output nobody received.
    """

    def __init__(self, target: Any) -> None:
        self._target = target
        self.dropped = False

    def _call(self, name: str, *a: Any) -> Any:
        try:
            return getattr(self._target, name)(*a)
        except BrokenPipeError:
            raise _PipeClosed() from None
        except OSError as exc:
            raise _StdoutFailed(exc) from None

    def write(self, s: Any) -> int:
        if self._target is None:
            if isinstance(s, (bytes, bytearray)):
                raise TypeError("write() argument must be str")
            if s:
                self.dropped = True
            return len(s)
        return self._call("write", s)

    def flush(self) -> None:
        if self._target is not None:
            self._call("flush")

    def isatty(self) -> bool:
        return False if self._target is None else bool(self._target.isatty())

    def __getattr__(self, name: str) -> Any:
        if self._target is None:
            if name == "encoding":
                return "utf-8"
            if name == "errors":
                return "strict"
            raise AttributeError(name)
        return getattr(self._target, name)


class _NullErr:
    """sys.stderr when the process was started with stderr closed: messages are lost, statuses are not."""

    encoding = "utf-8"
    errors = "strict"

    def write(self, s: str) -> int:
        return len(s)

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False


def main(argv: list[str] | None = None) -> None:
    """Run the CLI; user errors become one line on stderr and an exit status."""
    args = sys.argv[1:] if argv is None else list(argv)
    if not args:
        args = ["--help"]
    args = [normalize_arg(a) for a in args]
    _reserve_std_fds()
    if sys.stderr is None:
        sys.stderr = _NullErr()
    _writable_config_dirs()
    real_stdout = sys.stdout
    proxy = _Stdout(real_stdout)
    sys.stdout = proxy
    restore_sigterm = _install_sigterm()
    restore_hook = _redeliver_swallowed_interrupts()
    hold_notes(True)
    try:
        with warnings.catch_warnings(record=True) as caught:
            _end_early_signals()
            code, message = with_deep_stack(_run, args)  # numba's first compile: see auvcli._stack
        if _PROGRAM:
            # the command has finished (its output is complete or it has failed cleanly): a Ctrl-C
            # or SIGTERM from here on must not turn the status into a death by signal, nor a
            # restored early handler into exit 130 after the output was written
            _ignore_signals()
        if code != 141:
            try:
                proxy.flush()
            except _PipeClosed:
                code, message = 141, None
            except _StdoutFailed as exc:
                code, message = 1, f"cannot write to standard output: {exc.err.strerror or exc.err}"
        if code == 0 and proxy.dropped:
            code, message = 1, "standard output is closed: the result could not be written"
    finally:
        restore_hook()
        if not _PROGRAM:  # a library caller (or a test) gets its own SIGTERM handler back
            restore_sigterm()
        sys.stdout = real_stdout
        notes = hold_notes(False)
    if code != 0:
        caught, notes = [], []  # a clean one-line error (or an interrupt): no warning or note lines before it
    for text in notes:
        note(text)
    for w in caught:
        with contextlib.suppress(Exception):
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    if code == 141 or (message is not None and message.startswith("cannot write to standard output")):
        _quiet_stdout()
    if message is not None:
        _fail(message, code)
    if code == 0:
        announce_config()  # issue 16: the config used, one stderr line, only when the command succeeded
    sys.exit(code)


def _run(args: list[str]) -> tuple[int, str | None]:
    """Run the Typer app; return (exit status, one-line message or None)."""
    try:
        rv = load_commands(args)(args=args, standalone_mode=False, prog_name="auvcli")
    except AuvcliError as exc:
        from auvcli.cli.app import _VEHICLE

        infeasible = exc.exit_code == 3 and _VEHICLE and not str(exc).startswith(_VEHICLE[1])
        return exc.exit_code, f"{_VEHICLE[1]}: {exc}" if infeasible else str(exc)  # the vehicle it is infeasible for
    except typer.Exit as exc:
        if isinstance(exc.__cause__, KeyboardInterrupt):  # Typer turns Ctrl-C into Exit(130)
            return 130, "interrupted"
        return exc.exit_code, None
    except (typer.Abort, KeyboardInterrupt):
        return 130, "interrupted"
    except (_PipeClosed, BrokenPipeError):
        # stdout closed early (e.g. `auvcli check | head -1`): not an error of ours, no message.
        return 141, None
    except _StdoutFailed as exc:
        return 1, f"cannot write to standard output: {exc.err.strerror or exc.err}"
    except MemoryError:
        return 1, "out of memory; lower the request (see [limits] in the config and the estimate options)"
    except OSError as exc:
        # an environmental fault outside the output helpers: name what failed and where
        where = f" {os.fsdecode(exc.filename)!r}" if exc.filename is not None else ""
        return 1, f"cannot access{where}: {exc.strerror or exc}"
    except typer.TyperException as exc:
        # Typer's usage errors (bad option value, missing option, unknown command ...)
        if type(exc).__name__ == "NoArgsIsHelpError":
            return 0, None
        message = " ".join(exc.format_message().split())
        value = _bad_value(exc, args)
        return 2, message if value is None else f"{message} (got {value!r})"
    except Exception as exc:
        # a Ctrl-C or SIGTERM that landed inside a library's C code (an extension module's
        # initialisation, a callback) comes back as another exception, e.g. ImportError
        # "initialization failed", with the KeyboardInterrupt as its cause or context
        if _from_interrupt(exc):
            return 130, "interrupted"
        raise
    if rv == 130:  # Typer (standalone_mode=False) turns Ctrl-C into a return value of 130
        return 130, "interrupted"
    return (rv if isinstance(rv, int) else 0), None


def _from_interrupt(exc: BaseException) -> bool:
    """True when ``exc`` was raised while handling (or because of) a KeyboardInterrupt."""
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ if e.__cause__ is not None else e.__context__
    return False


def _ignore_signals() -> None:
    """Ignore Ctrl-C and SIGTERM (the program, once its command has finished)."""
    for name in ("SIGINT", "SIGTERM"):
        with contextlib.suppress(ValueError, OSError, AttributeError):
            signal.signal(getattr(signal, name), signal.SIG_IGN)


#: Seconds after a swallowed interrupt until its signal comes again (out of the C callback by then).
REDELIVER_AFTER_S = 0.05


def _redeliver_swallowed_interrupts():
    """A Ctrl-C or SIGTERM whose exception a C callback swallowed comes again, shortly after.

    Python runs a signal handler wherever the interpreter is, also inside a callback from C
    (numba's cache loader calls one through ctypes). The KeyboardInterrupt raised there cannot
    leave the callback: CPython prints "Exception ignored on calling ctypes callback function"
    and the command went on as if nothing had happened (exit 0 after a SIGTERM). While the
    program runs its command, such an interrupt is not printed and its signal is sent again
    after :data:`REDELIVER_AFTER_S`, when the callback has returned: the command then stops as
    for any interrupt (exit 130, one line), or, if it has finished by then, the late signal is
    ignored like any signal after the command (its complete output, its own status).

    Returns
    -------
    callable
        Restores the previous ``sys.unraisablehook``.
    """
    if not _PROGRAM:
        return lambda: None
    from auvcli.output.signals import Terminated

    previous = sys.unraisablehook

    def hook(unraisable: Any) -> None:
        exc = getattr(unraisable, "exc_value", None)
        if not isinstance(exc, KeyboardInterrupt):
            previous(unraisable)
            return
        sig = signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT
        timer = threading.Timer(REDELIVER_AFTER_S, os.kill, (os.getpid(), sig))
        timer.daemon = True
        timer.start()

    sys.unraisablehook = hook

    def restore() -> None:
        sys.unraisablehook = previous

    return restore


def _install_sigterm():
    """SIGTERM raises KeyboardInterrupt-like :class:`~auvcli.output.signals.Terminated` for every command (exit 130)."""
    from auvcli.output.signals import _raise_terminated

    if not hasattr(signal, "SIGTERM") or threading.current_thread() is not threading.main_thread():
        return lambda: None
    try:
        old = signal.signal(signal.SIGTERM, _raise_terminated)
    except (ValueError, OSError):  # pragma: no cover
        return lambda: None

    def restore() -> None:
        with contextlib.suppress(ValueError, OSError, TypeError):
            signal.signal(signal.SIGTERM, old)

    return restore


def _reserve_std_fds() -> None:
    """Put /dev/null on a closed fd 0, 1 or 2, so no file the run opens lands there."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            try:
                nul = os.open(os.devnull, os.O_RDWR)
                if nul != fd:
                    os.dup2(nul, fd)
                    os.close(nul)
            except OSError:
                pass


def _writable_config_dirs() -> None:
    """With an unwritable HOME, point matplotlib at a private temporary folder (no warnings about it)."""
    if os.environ.get("MPLCONFIGDIR"):
        return
    from auvcli.output.paths import writable_dir

    home = os.path.expanduser("~")
    xdg = os.environ.get("XDG_CONFIG_HOME") or os.path.join(home, ".config")
    mpl = os.path.join(xdg, "matplotlib")
    if not os.path.islink(mpl) and os.path.isdir(mpl) and os.access(mpl, os.W_OK | os.X_OK):
        return  # the usual case, decided without writing a probe file (nor loading tempfile)
    if writable_dir(mpl) is not None:
        return
    import tempfile

    tmp = writable_dir(os.path.join(tempfile.gettempdir(), f"auvcli-mpl-{os.getuid() if hasattr(os, 'getuid') else 0}"))
    if tmp is not None:
        os.environ["MPLCONFIGDIR"] = tmp


def _fail(message: str, code: int) -> None:
    one_line = " ".join(part.strip() for part in str(message).splitlines() if part.strip())
    with contextlib.suppress(Exception):  # stderr closed or full: the exit status still tells
        sys.stderr.write(f"auvcli: error: {one_line}\n")
        sys.stderr.flush()
    if code == 130 and _PROGRAM:
        # Interrupted: end now. A Ctrl-C that landed inside a library's import can leave CPython's
        # "unhandled KeyboardInterrupt" flag set although we caught it; at a normal exit the
        # interpreter would then kill itself with SIGINT (status -2 instead of 130).
        with contextlib.suppress(Exception):
            sys.stdout.flush()
        os._exit(130)
    sys.exit(code)


def _bad_value(exc: Exception, args: list[str]) -> str | None:
    """The command-line value behind a Typer "Invalid value for '--opt'" error (last occurrence)."""
    opts = getattr(getattr(exc, "param", None), "opts", None) or []
    if type(exc).__name__ != "BadParameter" or not opts:
        return None
    found = None
    for i, a in enumerate(args):
        for o in opts:
            if a == o and i + 1 < len(args):
                found = args[i + 1]
            elif o.startswith("--") and a.startswith(o + "="):
                found = a[len(o) + 1:]
    return found


def _quiet_stdout() -> None:
    try:
        sys.stdout.flush()
    except Exception:  # noqa: BLE001 - the buffer cannot be written; drop it below
        pass
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass
