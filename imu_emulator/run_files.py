"""The files of one run in its output folder, and how they replace a previous run's.

A run named ``<name>`` writes ``<name>.partial.mcap`` and ``<name>.partial.summary.json`` while
it runs. Only a run that ends without an error replaces ``<name>.mcap`` and
``<name>.summary.json`` with them (``os.replace``: readers see the old file or the new one,
never a mix); any other run leaves the previous log and summary byte-identical and its own
files under the partial names. ``<name>.lock`` is locked with ``fcntl.flock`` for the whole
run, so a second run on the same folder and name is refused, naming the holder; the kernel
drops the lock when the holder exits, however it ends (SIGKILL included), so no stale lock
is left behind.
"""

import contextlib
import fcntl
import os
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from .errors import RunLockedError


@dataclass(frozen=True)
class RunFiles:
    """File names of the run ``name`` in the folder ``out``."""

    out: Path
    name: str

    @property
    def log(self) -> Path:
        return self.out / f"{self.name}.mcap"

    @property
    def summary(self) -> Path:
        return self.out / f"{self.name}.summary.json"

    @property
    def partial_log(self) -> Path:
        return self.out / f"{self.name}.partial.mcap"

    @property
    def partial_summary(self) -> Path:
        return self.out / f"{self.name}.partial.summary.json"

    @property
    def lock(self) -> Path:
        return self.out / f"{self.name}.lock"

    @contextmanager
    def locked(self) -> Iterator[None]:
        """Hold the lock for the block; :class:`RunLockedError` naming the holder (pid, host,
        start time) if another run holds it."""
        while True:
            fd = os.open(self.lock, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 256, 0).decode(errors="replace").strip()
                os.close(fd)
                raise RunLockedError(
                    f"{self.log}: another run is writing it ({holder or 'holder unknown'}); "
                    "wait for it to end, or choose another --out or name") from None
            if os.path.exists(self.lock) and os.stat(self.lock).st_ino == os.fstat(fd).st_ino:
                break
            os.close(fd)  # the holder removed the file between our open and our lock
        started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}, started {started}\n"
                  .encode(), 0)
        try:
            yield
        finally:
            with contextlib.suppress(FileNotFoundError):  # still holding it: a later open
                os.unlink(self.lock)  # makes a new file, which the inode check tells apart
            os.close(fd)

    def publish(self) -> None:
        """Replace the previous log, then its summary, with this run's."""
        os.replace(self.partial_log, self.log)
        os.replace(self.partial_summary, self.summary)
