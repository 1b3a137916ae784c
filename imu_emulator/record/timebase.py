"""The log's one time base: ``time_s`` from scenario start <-> MCAP ``log_time`` in integer
nanoseconds since the Unix epoch, counted from the scenario's UTC epoch (docs/architecture.md,
Conventions).

Every message time of the log goes through :func:`log_time_ns`; its arguments are keyword-only so
that a time in seconds and an epoch in nanoseconds cannot be swapped.
"""

from datetime import UTC, datetime

import numpy as np

from ..errors import LogError

NS_PER_S = 1_000_000_000
_UNIX_EPOCH = datetime(1970, 1, 1, tzinfo=UTC)


def epoch_ns(epoch_utc: str) -> int:
    """Nanoseconds since the Unix epoch of an ISO-8601 UTC time such as ``2026-06-01T12:00:00Z``.

    Raises
    ------
    LogError
        If the text is not ISO-8601 with a time zone, or falls before 1970.
    """
    try:
        moment = datetime.fromisoformat(epoch_utc)
    except (TypeError, ValueError):
        moment = None
    if moment is None or moment.tzinfo is None:
        raise LogError(f"epoch_utc = {epoch_utc!r}: expected ISO-8601 UTC time such as "
                       f"'2026-06-01T12:00:00Z'")
    since = moment - _UNIX_EPOCH
    if since.days < 0:
        raise LogError(f"epoch_utc = {epoch_utc!r}: must not be before 1970-01-01T00:00:00Z")
    return (since.days * 86400 + since.seconds) * NS_PER_S + since.microseconds * 1000


def log_time_ns(*, time_s: np.ndarray | float, epoch_ns: int) -> np.ndarray:
    """MCAP log time of scenario times: ``epoch_ns + round(time_s * 1e9)``.

    Parameters
    ----------
    time_s : (n,) or scalar, seconds from scenario start; finite, and not before the epoch.
    epoch_ns : nanoseconds since the Unix epoch of ``time_s = 0`` (:func:`epoch_ns`).

    Returns
    -------
    (n,) or scalar uint64 nanoseconds.
    """
    t = np.asarray(time_s, dtype=np.float64)
    if not np.isfinite(t).all():
        raise LogError(f"message time_s must be finite; got {t[~np.isfinite(t)].ravel()[:3]}")
    ns = np.int64(epoch_ns) + np.rint(t * NS_PER_S).astype(np.int64)
    if (ns < 0).any():
        raise LogError(f"message time_s {t.min()} falls before 1970 on this epoch")
    return ns.astype(np.uint64)


def time_s_of(*, log_time_ns: np.ndarray, epoch_ns: int) -> np.ndarray:
    """Scenario time in s of MCAP log times (the inverse of :func:`log_time_ns`, to 1 ns)."""
    return (np.asarray(log_time_ns, dtype=np.int64) - np.int64(epoch_ns)) / NS_PER_S
