"""The navigator's array layouts, defined once: the error state of the filter, the nominal
state ``s`` and the sensor-error estimates ``aux`` the kernels carry. Plain integers, so the
numba kernels read them as compile-time constants and :mod:`imu_emulator.nav.state` builds its
slices from them.

Error state (true minus estimated), block offsets in this order (sizes in brackets):
``R`` position error N, E, D, m [3]; ``V`` velocity error, m/s [3]; ``PSI`` attitude error,
C_nb,true = exp([psi x]) C_nb,est, rad [3]; ``BG`` gyro bias, rad/s [3]; ``BA`` accel bias,
m/s^2 [3]; ``SG``, ``SA`` gyro and accel scale factors, ratio [3 + 3] (21 and 27 states);
``MG`` gyro misalignments M01 M02 M10 M12 M20 M21, ratio [6] (27 states); then the baro offset
(pressure altitude minus geodetic height, m) at index ``n_imu``, after the 15, 21 or 27 IMU
error states.
"""

R, V, PSI, BG, BA, SG, SA, MG = 0, 3, 6, 9, 12, 15, 18, 21
NAV = 9  # navigation error states (dr, dv, psi); the rest are random walks
IMU_STATE_COUNTS = (15, 21, 27)
MISALIGNMENT_ROWS = (0, 0, 1, 1, 2, 2)  # (row, column) of M of each MG state
MISALIGNMENT_COLS = (1, 2, 0, 2, 0, 1)

# Nominal state s (10,): geodetic position, NED velocity, q_nb (Hamilton, scalar first).
LAT, LON, ALT, VEL, QUAT = 0, 1, 2, 3, 6
NOMINAL_SIZE = 10

# Sensor-error estimates aux (19,): the error-state blocks from BG on, in their order
# (aux[i] is the estimate of error state BG + i), then the baro offset.
AUX_BG, AUX_BA, AUX_SG, AUX_SA, AUX_MG = BG - NAV, BA - NAV, SG - NAV, SA - NAV, MG - NAV
AUX_BARO = MG + 6 - NAV
AUX_SIZE = AUX_BARO + 1
