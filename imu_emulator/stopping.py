"""Signals that end a run as Ctrl-C does, at points where the run can stop cleanly.

SIGTERM is what ``timeout``, batch schedulers and container stops send; by default it kills
Python at once, leaving a log without a footer and no summary. Inside :func:`signals_stop_run`
SIGTERM, and SIGINT unless the process was started with it ignored, only note the signal;
:func:`check` raises it as :class:`Stopped` (a ``KeyboardInterrupt``) where the run calls it:
at every guidance update of the flight and between stages. A handler that raised at once could
do so anywhere, inside a write of the log or inside a garbage collector's finalizer, which
swallows it (measured: numba's LLVM objects are finalized during a run). The run then closes
its log with ``error:terminated`` or ``error:interrupted``, writes its summary and exits with
128 + the signal number (143, 130), the status a shell reports for a process ended by it.
Later signals are ignored while the run closes its files.
"""

import signal
from collections.abc import Iterator
from contextlib import contextmanager

REASONS = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated"}


class Stopped(KeyboardInterrupt):
    """The run was stopped by a signal; ``reason`` names it, ``exit_status`` is 128 + it."""

    def __init__(self, signum: int) -> None:
        super().__init__(REASONS[signum])
        self.reason = REASONS[signum]
        self.exit_status = 128 + signum


def reason_of(exc: KeyboardInterrupt) -> str:
    """``terminated`` or ``interrupted`` (a plain KeyboardInterrupt is Ctrl-C)."""
    return exc.reason if isinstance(exc, Stopped) else "interrupted"


def exit_status(reason: str) -> int | None:
    """128 + the signal of a stop reason, None for any other reason."""
    return next((128 + int(s) for s, r in REASONS.items() if r == reason), None)


class _Received:
    signum: int | None = None
    raised = False


def _note(signum: int, _frame: object) -> None:
    _Received.signum = _Received.signum or signum


def check() -> None:
    """Raise :class:`Stopped` for the first signal noted, once."""
    if _Received.signum is not None and not _Received.raised:
        _Received.raised = True
        raise Stopped(_Received.signum)


def received() -> Stopped | None:
    """The stop a signal asked for, raised or not (None without a signal)."""
    return Stopped(_Received.signum) if _Received.signum is not None else None


@contextmanager
def signals_stop_run() -> Iterator[None]:
    """Note SIGTERM (and SIGINT unless ignored) for :func:`check` inside the block (main thread
    only); the previous handlers come back afterwards."""
    wanted = [signal.SIGTERM]
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        wanted.append(signal.SIGINT)
    _Received.signum, _Received.raised = None, False
    previous = {s: signal.signal(s, _note) for s in wanted}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        _Received.signum = None  # a later fly() outside a run is not stopped by this one's
