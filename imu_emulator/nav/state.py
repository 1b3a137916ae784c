"""The navigator's state: the nominal navigation state, the error-state layout, and the
(+) / (-) maps between them.

Error state (true minus estimated), in this order (the offsets are those of
:mod:`imu_emulator.nav.layout`, which the kernels read; a test keeps this table equal to them):

========================  ======  ==============================================
block                     size    meaning
========================  ======  ==============================================
``dr_n``                  3       position error N, E, D, m
``dv_n``                  3       velocity error, m/s
``psi``                   3       attitude error, C_nb,true = exp([psi x]) C_nb,est
``gyro_bias``             3       rad/s
``accel_bias``            3       m/s^2
``gyro_scale_factor``     3       ratio (21- and 27-state filters)
``accel_scale_factor``    3       ratio (21- and 27-state filters)
``gyro_misalignment``     6       M01 M02 M10 M12 M20 M21, ratio (27 states)
``baro_offset``           1       pressure altitude minus geodetic height, m
========================  ======  ==============================================

``nav.filter.states`` (15, 21, 27) counts the IMU error states; the baro offset always follows
them, so the filter carries 16, 22 or 28 states. Six states take 15 to 21, so the "scale
factor" augmentation holds both triads' scale factors (gyro, then accel).
"""

from dataclasses import dataclass, field

import numpy as np

from imu_emulator.flight.truth import Truth
from imu_emulator.nav import _strapdown_kernels as sk
from imu_emulator.nav import layout

# the error-state blocks of :mod:`.layout` as slices
R_N = slice(layout.R, layout.R + 3)
V_N = slice(layout.V, layout.V + 3)
PSI = slice(layout.PSI, layout.PSI + 3)
GYRO_BIAS = slice(layout.BG, layout.BG + 3)
ACCEL_BIAS = slice(layout.BA, layout.BA + 3)
GYRO_SCALE_FACTOR = slice(layout.SG, layout.SG + 3)
ACCEL_SCALE_FACTOR = slice(layout.SA, layout.SA + 3)
GYRO_MISALIGNMENT = slice(layout.MG, layout.MG + 6)
AXES = "xyz"
MISALIGNMENT_NAMES = tuple(f"gyro_misalignment_{AXES[i]}{AXES[j]}"
                           for i in range(3) for j in range(3) if i != j)


def extra_names(n_imu: int) -> tuple[str, ...]:
    """Names of the augmented IMU states beyond the 15 (columns of ``extra_states``)."""
    names = tuple(f"{sensor}_scale_factor_{a}" for sensor in ("gyro", "accel")
                  for a in AXES) if n_imu >= 21 else ()
    return names + (MISALIGNMENT_NAMES if n_imu >= 27 else ())


def _vec(*values: float) -> np.ndarray:
    return np.array(values, dtype=float)


@dataclass(frozen=True)
class NavState:
    """A nominal navigation state with its sensor-error and baro-offset estimates.

    Attributes
    ----------
    lat_rad, lon_rad, alt_m : WGS-84 geodetic position.
    v_n : (3,) NED velocity, m/s.
    q_nb : (4,) attitude body -> NED.
    gyro_bias : (3,) rad/s; accel_bias : (3,) m/s^2.
    gyro_scale_factor, accel_scale_factor : (3,) ratio; gyro_misalignment : (6,) M01 M02
        M10 M12 M20 M21.
    baro_offset_m : pressure altitude minus geodetic height, m.
    """

    lat_rad: float
    lon_rad: float
    alt_m: float
    v_n: np.ndarray
    q_nb: np.ndarray
    gyro_bias: np.ndarray = field(default_factory=lambda: np.zeros(3))
    accel_bias: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gyro_scale_factor: np.ndarray = field(default_factory=lambda: np.zeros(3))
    accel_scale_factor: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gyro_misalignment: np.ndarray = field(default_factory=lambda: np.zeros(6))
    baro_offset_m: float = 0.0

    def nominal(self) -> np.ndarray:
        """(10,) kernel layout [lat, lon, alt, v_n, q_nb]."""
        return np.concatenate([_vec(self.lat_rad, self.lon_rad, self.alt_m), self.v_n,
                               self.q_nb]).astype(float)

    def aux(self) -> np.ndarray:
        """(19,) kernel layout [gyro bias, accel bias, gyro and accel scale factors, gyro
        misalignment, baro offset] (the error-state order)."""
        return np.concatenate([self.gyro_bias, self.accel_bias, self.gyro_scale_factor,
                               self.accel_scale_factor, self.gyro_misalignment,
                               [self.baro_offset_m]]).astype(float)

    @classmethod
    def from_arrays(cls, nominal: np.ndarray, aux: np.ndarray) -> "NavState":
        """Inverse of :meth:`nominal` and :meth:`aux`."""
        def block(values: np.ndarray, start: int, size: int) -> np.ndarray:
            return np.array(values[start:start + size])

        return cls(float(nominal[layout.LAT]), float(nominal[layout.LON]),
                   float(nominal[layout.ALT]), block(nominal, layout.VEL, 3),
                   block(nominal, layout.QUAT, 4), block(aux, layout.AUX_BG, 3),
                   block(aux, layout.AUX_BA, 3), block(aux, layout.AUX_SG, 3),
                   block(aux, layout.AUX_SA, 3), block(aux, layout.AUX_MG, 6),
                   float(aux[layout.AUX_BARO]))


def state_from_truth(truth: Truth, time_s: float) -> NavState:
    """The true navigation state at ``time_s`` (interpolated between Truth rows), with zero
    sensor-error estimates: the paper's "perfect calibration" start.

    ``time_s`` is normally the start of the first IMU interval, ``imu.time_s[0] -
    imu.dt_s[0]``.
    """
    if not truth.time_s[0] - 1e-9 <= time_s <= truth.time_s[-1] + 1e-9:
        raise ValueError(f"time_s = {time_s} is outside the truth record "
                         f"[{truth.time_s[0]}, {truth.time_s[-1]}]")
    lat, lon, alt, v_n, q_nb, _ = truth.at(np.array([time_s]))
    return NavState(float(lat[0]), float(lon[0]), float(alt[0]), v_n[0], q_nb[0])


def boxplus(state: NavState, dx: np.ndarray) -> NavState:
    """``state (+) dx`` for an error vector in the layout above (length 16, 22 or 28, or 9
    for the navigation part only): the state whose error relative to ``state`` is ``dx``."""
    nominal = np.empty(10)
    sk.boxplus(state.nominal(), np.ascontiguousarray(dx[:9], dtype=float), nominal)
    aux = state.aux()
    if len(dx) > 9:
        n_imu = len(dx) - 1
        aux[layout.AUX_BG:layout.AUX_BG + n_imu - layout.NAV] += dx[layout.BG:n_imu]
        aux[layout.AUX_BARO] += dx[n_imu]
    return NavState.from_arrays(nominal, aux)


def boxminus(a: NavState, b: NavState, n_imu: int = 15) -> np.ndarray:
    """``a (-) b``: the error vector (n_imu + 1,) with ``b (+) (a (-) b) = a``."""
    dx = np.zeros(n_imu + 1)
    sk.boxminus(a.nominal(), b.nominal(), dx[:9])
    dx[9:n_imu] = (a.aux() - b.aux())[: n_imu - 9]
    dx[n_imu] = a.baro_offset_m - b.baro_offset_m
    return dx
