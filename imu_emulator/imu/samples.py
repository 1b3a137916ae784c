"""What a strapdown IMU outputs: integrated increments over each sample interval."""

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class ImuSamples:
    """Increments of one IMU, or of a batch of realizations over the same Truth.

    Sample ``k`` covers ``[time_s[k] - dt_s[k], time_s[k]]`` (the time stamp is the interval's
    end, when a real IMU emits it). Axes are the IMU's sensing axes, which the navigator takes
    as body FRD.

    Attributes
    ----------
    time_s : (n,) end of each interval, s from scenario start.
    dt_s : (n,) interval length, s.
    dtheta_b : (n, 3) or (runs, n, 3) angle increment, rad (integral of the measured w_ib_b).
    dv_b : (n, 3) or (runs, n, 3) velocity increment, m/s (integral of the measured f_b).
    """

    time_s: np.ndarray
    dt_s: np.ndarray
    dtheta_b: np.ndarray
    dv_b: np.ndarray

    @property
    def w_ib_b(self) -> np.ndarray:
        """Mean measured angular rate over each interval, rad/s."""
        return self.dtheta_b / self.dt_s[:, None]

    @property
    def f_b(self) -> np.ndarray:
        """Mean measured specific force over each interval, m/s^2."""
        return self.dv_b / self.dt_s[:, None]

    @property
    def runs(self) -> int:
        """Number of realizations (1 for an unbatched record)."""
        return 1 if self.dtheta_b.ndim == 2 else self.dtheta_b.shape[0]

    def __len__(self) -> int:
        return self.time_s.shape[0]

    def rows(self, start: int, stop: int | None = None) -> "ImuSamples":
        """Samples ``start .. stop - 1`` of an unbatched record."""
        return ImuSamples(self.time_s[start:stop], self.dt_s[start:stop],
                          self.dtheta_b[start:stop], self.dv_b[start:stop])


def joined(parts: Sequence[ImuSamples]) -> ImuSamples:
    """Consecutive unbatched records as one."""
    return ImuSamples(*(np.concatenate([getattr(p, f.name) for p in parts])
                        for f in fields(ImuSamples)))
