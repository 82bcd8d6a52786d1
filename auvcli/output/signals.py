"""Ctrl-C and SIGTERM around the renames of an output: :class:`Terminated` and the deferral of signals."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from typing import Any

#: Signals held back while a folder is swapped into place or a temporary one removed.
_DEFERRED_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM") if hasattr(signal, n))


class Terminated(KeyboardInterrupt):
    """SIGTERM received inside an :class:`OutputDir` block: handled like Ctrl-C (exit 130)."""


def _raise_terminated(signum: int, frame: Any) -> None:
    raise Terminated(f"terminated by signal {signum}")


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Delay Ctrl-C (SIGINT) and SIGTERM until the block has finished, so a rename pair is not cut in half.

    Only possible in the main thread; elsewhere the block runs unprotected. The first signal
    received is delivered to its previous handler afterwards (Ctrl-C with the default
    handler raises KeyboardInterrupt).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[Any] = []
    olds: dict[int, Any] = {}
    try:
        for sig in _DEFERRED_SIGNALS:
            olds[sig] = signal.signal(sig, lambda signum, frame: received.append((signum, frame)))
    except (ValueError, OSError):  # pragma: no cover - signals unavailable
        for sig, old in olds.items():
            signal.signal(sig, old)
        yield
        return
    try:
        yield
    finally:
        for sig, old in olds.items():
            signal.signal(sig, old)
        if received:
            signum, frame = received[0]
            old = olds.get(signum)
            if callable(old):
                old(signum, frame)
            elif old == signal.SIG_DFL:
                signal.raise_signal(signum)  # the default action, now that the block is done
