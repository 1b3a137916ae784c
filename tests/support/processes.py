"""Processes as /proc shows them (``/proc/<pid>/stat``: pid (comm) state ppid ...)."""

from pathlib import Path


def _state_ppid(stat: Path) -> tuple[str, int] | None:
    try:
        state, ppid = stat.read_text().rsplit(")", 1)[1].split()[:2]
    except (OSError, ValueError):  # gone meanwhile
        return None
    return state, int(ppid)


def children(pid: int) -> set[int]:
    """The children of ``pid``, zombies included."""
    return {int(stat.parent.name) for stat in Path("/proc").glob("[0-9]*/stat")
            if (_state_ppid(stat) or ("", -1))[1] == pid}


def ended(pid: int) -> bool:
    """Whether ``pid`` has exited (gone, or a zombie not yet reaped)."""
    found = _state_ppid(Path(f"/proc/{pid}/stat"))
    return found is None or found[0] in ("Z", "X")
