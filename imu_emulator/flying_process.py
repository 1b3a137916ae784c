"""The flight in a process of its own, so the run's other stages work while JSBSim flies.

:func:`fly_rows_in_child` forks; the child flies (:func:`~imu_emulator.flight.session.fly_rows`:
no numba there) and sends each part of recorded rows, with its events, over a pipe; the parent
hands them to the same ``stream`` callback the in-process flight calls, then gets the
:class:`~imu_emulator.flight.session.Flown`. The parent's log, truth assembly and later
stages run on the other core meanwhile, and the child's rows are the same numbers the
in-process flight records, so the log is the same byte for byte. A thread of the parent takes
the parts in as they come, so the child never waits on the parent (busy importing what the
later stages need, say).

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
import queue
import signal
import sys
import threading
import traceback
from collections.abc import Callable
from multiprocessing.connection import Connection, Pipe

from imu_emulator import stopping
from imu_emulator.flight.session import Flown, RowPart, fly_rows
from imu_emulator.flight.truth import FlightEvent
from imu_emulator.progress import Stage, shown
from imu_emulator.scenario_schema import Scenario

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


def fly_rows_in_child(scenario: Scenario, progress: bool, stream: Stream,
                      meanwhile: Callable[[], None] | None = None) -> Flown:
    """:func:`fly_with_bar` in a forked child, ``stream`` called here with each part;
    ``meanwhile`` called here once while the child flies, after the first part (work the
    later stages need)."""
    reader, writer = Pipe(duplex=False)
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # the child: never returns
        reader.close()
        _fly_and_exit(scenario, progress, writer, parent)
    writer.close()
    try:
        return _receive(reader, pid, stream, meanwhile)
    finally:
        reader.close()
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


def _receive(reader: Connection, pid: int, stream: Stream,
             meanwhile: Callable[[], None] | None) -> Flown:
    inbox: queue.SimpleQueue = queue.SimpleQueue()
    receiver = threading.Thread(target=_take_in, args=(reader, pid, inbox), daemon=True,
                                name="flight-rows")
    receiver.start()
    try:
        return _hand_on(inbox, pid, stream, meanwhile)
    finally:
        if receiver.is_alive():  # the parent leaves early: the flight goes no further
            os.kill(pid, signal.SIGKILL)  # (its pipe end closes: the receiver ends)
        receiver.join()


def _take_in(reader: Connection, pid: int, inbox: queue.SimpleQueue) -> None:
    """The receiving thread: each message of the child into ``inbox`` as it comes (the child
    never waits while this process works), and a stop the run notes passed on to the child
    (within :data:`POLL_S`, whatever the main thread is doing)."""
    passed_on = False
    try:
        while True:
            while not reader.poll(POLL_S):
                stop = stopping.received()
                if stop is not None and not passed_on:
                    os.kill(pid, stop.exit_status - 128)
                    passed_on = True
            message = reader.recv()
            inbox.put(message)
            if message[0] != "part":
                return
    except (EOFError, OSError):
        inbox.put(("ended",))


def _hand_on(inbox: queue.SimpleQueue, pid: int, stream: Stream,
             meanwhile: Callable[[], None] | None) -> Flown:
    """The child's parts to ``stream`` in order, until its Flown (or its exception);
    ``meanwhile`` after the first part (on disk first: a run stopped early holds it)."""
    interrupt: KeyboardInterrupt | None = None
    while True:
        try:
            kind, *body = inbox.get(timeout=POLL_S)
        except queue.Empty:
            continue
        except KeyboardInterrupt as exc:  # Ctrl-C outside signals_stop_run
            interrupt = exc
            os.kill(pid, signal.SIGINT)
            continue
        if kind == "part":
            stream(*body)
            if meanwhile is not None:
                meanwhile, later = None, meanwhile
                later()
        elif kind == "raised":
            raise body[0]
        elif kind == "ended":
            raise RuntimeError("the flying process ended without handing over its flight")
        else:
            flown = body[0]
            if interrupt is not None and flown.error is None:  # it came after the flight
                raise interrupt
            return flown
