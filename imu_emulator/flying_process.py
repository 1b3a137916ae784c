"""The flight in a process of its own, so the run's other stages work while JSBSim flies.

:func:`fly_rows_in_child` forks; the child flies (:func:`~imu_emulator.flight.session.fly_rows`:
no numba there) and sends each part of recorded rows, with its events, over a pipe; the parent
hands them to the same ``stream`` callback the in-process flight calls, then gets the
:class:`~imu_emulator.flight.session.Flown`. The parent's log, truth assembly and later
stages run on the other core meanwhile, and the child's rows are the same numbers the
in-process flight records, so the log is the same byte for byte.

Faults: SIGTERM or SIGINT noted by the parent (:mod:`imu_emulator.stopping`) is passed on to
the child, whose flight ends as an in-process one does (the last part, then the
``error:<reason>`` event); the stop stays noted for the parent's next check. The child dies
with the parent (``PR_SET_PDEATHSIG``): a SIGKILL leaves the log as far as the parent wrote
it. An exception in the child (invalid input, a failed trim) is raised in the parent; if the
parent leaves early (a failed write) the child is killed.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import traceback
from collections.abc import Callable
from multiprocessing.connection import Connection, Pipe
from typing import TYPE_CHECKING

from imu_emulator import stopping
from imu_emulator.flight.session import Flown, RowPart, fly_rows
from imu_emulator.flight.truth import FlightEvent
from imu_emulator.progress import Stage, shown

if TYPE_CHECKING:
    from imu_emulator.scenario import Scenario

Stream = Callable[[RowPart | None, tuple[FlightEvent, ...]], None]
POLL_S = 0.05  # how often the waiting parent looks for a noted signal
PR_SET_PDEATHSIG = 1  # prctl(2)


def fly_with_bar(scenario: Scenario, progress: bool, stream: Stream) -> Flown:
    """:func:`fly_rows` under the flight's progress bar (drawn if ``progress`` and stderr is a
    terminal)."""
    with Stage("flight", "sim s", show=progress and shown()) as bar:
        return fly_rows(scenario, bar, stream)


def concurrent() -> bool:
    """Whether a second core is there for the flying process (else the run flies in-process:
    on one core the two processes would only take turns)."""
    return sys.platform == "linux" and len(os.sched_getaffinity(0)) > 1


def fly_rows_in_child(scenario: Scenario, progress: bool, stream: Stream) -> Flown:
    """:func:`fly_with_bar` in a forked child, ``stream`` called here with each part."""
    reader, writer = Pipe(duplex=False)
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # the child: never returns
        reader.close()
        _fly_and_exit(scenario, progress, writer, parent)
    writer.close()
    flown = None
    try:
        flown = _receive(reader, pid, stream)
        return flown
    finally:
        reader.close()
        if flown is None:  # the parent leaves early: the flight goes no further
            os.kill(pid, signal.SIGKILL)  # (a zombie until reaped: the pid is still its)
        os.waitpid(pid, 0)


def _fly_and_exit(scenario: Scenario, progress: bool, writer: Connection, parent: int) -> None:
    status = 0
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != parent:  # the parent died before prctl
            os._exit(1)
        flown = fly_with_bar(scenario, progress,
                             lambda rows, events: writer.send(("part", rows, events)))
        writer.send(("done", flown))
    except BaseException as exc:  # (sent to the parent, raised there)
        status = 1
        try:
            writer.send(("raised", exc))
        except Exception:  # not picklable: its traceback as text
            writer.send(("raised", RuntimeError("".join(traceback.format_exception(exc)))))
    finally:
        sys.stderr.flush()
        os._exit(status)


def _receive(reader: Connection, pid: int, stream: Stream) -> Flown:
    passed_on: int | None = None  # the signal handed to the child
    interrupt: KeyboardInterrupt | None = None
    while True:
        try:
            while not reader.poll(POLL_S):
                stop = stopping.received()
                if stop is not None and passed_on is None:
                    passed_on = stop.exit_status - 128
                    os.kill(pid, passed_on)
            message = reader.recv()
        except KeyboardInterrupt as exc:  # Ctrl-C outside signals_stop_run
            interrupt, passed_on = exc, signal.SIGINT
            os.kill(pid, signal.SIGINT)
            continue
        except EOFError:
            raise RuntimeError("the flying process ended without handing over its flight"
                               ) from None
        kind, *body = message
        if kind == "part":
            stream(*body)
        elif kind == "raised":
            raise body[0]
        else:
            flown = body[0]
            if interrupt is not None and flown.error is None:  # it came after the flight
                raise interrupt
            return flown
