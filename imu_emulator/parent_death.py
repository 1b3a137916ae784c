"""Children that end with the process that started them, however it ends (a SIGKILL
included): prctl(2) ``PR_SET_PDEATHSIG``, Linux only."""

import ctypes
import os
from collections.abc import Callable

PR_SET_PDEATHSIG = 1  # prctl(2)


def ending_with_this_process(signum: int) -> Callable[[], None]:
    """A function for a child to call first, after the fork (a ``fork`` child's first step, or
    ``subprocess.Popen(preexec_fn=...)``): the child gets ``signum`` when this process ends,
    and exits at once if it already has. libc's ``prctl`` is looked up here, before the fork."""
    prctl = ctypes.CDLL(None, use_errno=True).prctl
    parent = os.getpid()

    def end_with_parent() -> None:
        prctl(PR_SET_PDEATHSIG, int(signum))
        if os.getppid() != parent:  # the parent ended before prctl
            os._exit(1)

    return end_with_parent
