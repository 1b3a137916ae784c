"""What the filter assumes about the IMU: 1-sigma sizes and noise densities in SI.

The defaults follow the IMU error model of the scenario (:class:`imu_emulator.imu.model.
ImuModel`): a fixed bias of size b and a Gauss-Markov bias of 1-sigma s give an initial bias
sigma sqrt(b^2 + s^2); the Gauss-Markov bias (correlation time tau) and the rate random walk
drive a random-walk bias state with PSD 2 s^2 / tau + rrw^2 (the Gauss-Markov process's
short-term growth, Groves 2013 eq. 14.84 with tau much longer than the update interval);
scale factors and misalignments are random constants of the model's size.

Process-noise floor (:data:`NAVIGATION_GRADE_FLOOR`, :meth:`ImuErrorSigmas.with_floor`): a
belief of zero noise (the paper's classes, ``perfect``) gives zero process noise, the
covariance never grows and GPS updates get no gain. The floor is a navigation-grade unit, the
class the paper's units belong to ("navigation-quality", 0.01 deg/h gyros): the HG9900 figures
of :mod:`imu_emulator.imu.presets` (ARW 0.002 deg/sqrt(h); bias 0.0035 deg/h and 25 ug as
1-h Gauss-Markov processes, PSD 2 s^2 / tau) and, as that datasheet publishes no velocity
random walk, 20 ug/sqrt(Hz) (assumed; the order Groves 2013 sec. 4.4.3 gives for navigation
grade accelerometer noise).
"""

from dataclasses import dataclass, fields, replace

import numpy as np

from imu_emulator.imu.model import ImuModel
from imu_emulator.units import DPH_TO_RPS, DPSH_TO_RPSS, UG_TO_MPS2


def _zeros(n: int) -> np.ndarray:
    return np.zeros(n)


@dataclass(frozen=True)
class ImuErrorSigmas:
    """The filter's IMU error assumptions, SI, per sensor axis.

    Attributes
    ----------
    gyro_arw : (3,) angle random walk, rad/sqrt(s).
    accel_vrw : (3,) velocity random walk, m/s/sqrt(s).
    gyro_bias : (3,) initial 1-sigma, rad/s.
    accel_bias : (3,) initial 1-sigma, m/s^2.
    gyro_bias_rw : (3,) bias random-walk root-PSD, rad/s/sqrt(s).
    accel_bias_rw : (3,) bias random-walk root-PSD, m/s^2/sqrt(s).
    gyro_scale_factor, accel_scale_factor : (3,) initial 1-sigma, ratio (21- and 27-state
        filters).
    gyro_misalignment : (6,) initial 1-sigma of M01 M02 M10 M12 M20 M21, ratio (27 states).
    """

    gyro_arw: np.ndarray
    accel_vrw: np.ndarray
    gyro_bias: np.ndarray
    accel_bias: np.ndarray
    gyro_bias_rw: np.ndarray
    accel_bias_rw: np.ndarray
    gyro_scale_factor: np.ndarray
    accel_scale_factor: np.ndarray
    gyro_misalignment: np.ndarray

    def __post_init__(self) -> None:
        for f in fields(self):
            value = np.asarray(getattr(self, f.name), dtype=float)
            size = 6 if f.name == "gyro_misalignment" else 3
            if value.shape != (size,) or not np.all(np.isfinite(value)) or np.any(value < 0):
                raise ValueError(f"ImuErrorSigmas.{f.name} = {value!r}: must be {size} "
                                 "finite non-negative numbers")
            object.__setattr__(self, f.name, value)

    def with_floor(self, floor: "ImuErrorSigmas") -> "ImuErrorSigmas":
        """The noise densities (ARW, VRW, bias random walks) raised to at least ``floor``'s;
        initial sigmas, scale factors and misalignments unchanged."""
        return replace(self, **{name: np.maximum(getattr(self, name), getattr(floor, name))
                                for name in NOISE_FIELDS})

    @classmethod
    def perfect(cls) -> "ImuErrorSigmas":
        """All zero: the filter trusts the IMU completely."""
        return cls(*(_zeros(6 if f.name == "gyro_misalignment" else 3) for f in fields(cls)))

    @classmethod
    def from_model(cls, model: ImuModel) -> "ImuErrorSigmas":
        """Defaults derived from the scenario's IMU error model (module docstring)."""
        g, a = model.gyro, model.accel

        def bias_rw(sensor) -> np.ndarray:
            return np.sqrt(2.0 * sensor.bias_instability**2 / sensor.bias_correlation_s
                           + sensor.rate_random_walk**2)

        off = ~np.eye(3, dtype=bool)
        return cls(gyro_arw=g.random_walk, accel_vrw=a.random_walk,
                   gyro_bias=np.hypot(g.bias, g.bias_instability),
                   accel_bias=np.hypot(a.bias, a.bias_instability),
                   gyro_bias_rw=bias_rw(g), accel_bias_rw=bias_rw(a),
                   gyro_scale_factor=np.abs(g.scale_factor),
                   accel_scale_factor=np.abs(a.scale_factor),
                   gyro_misalignment=np.abs(np.asarray(g.misalignment)[off]))


NOISE_FIELDS = ("gyro_arw", "accel_vrw", "gyro_bias_rw", "accel_bias_rw")
"""The fields that set the filter's process noise."""

_FLOOR_TAU_S = 3600.0
NAVIGATION_GRADE_FLOOR = replace(
    ImuErrorSigmas.perfect(),
    gyro_arw=np.full(3, 0.002 * DPSH_TO_RPSS),
    accel_vrw=np.full(3, 20.0 * UG_TO_MPS2),  # 20 ug/sqrt(Hz) = m/s^2/sqrt(Hz) = m/s/sqrt(s)
    gyro_bias_rw=np.full(3, np.sqrt(2.0 / _FLOOR_TAU_S) * 0.0035 * DPH_TO_RPS),
    accel_bias_rw=np.full(3, np.sqrt(2.0 / _FLOOR_TAU_S) * 25.0 * UG_TO_MPS2))
"""The navigation-grade process-noise floor (module docstring)."""
