"""A tactical-grade IMU drawn by hand (random-constant biases, white noise, optional gyro
misalignment), independent of the imu stage, for the navigation filter's tests."""

import dataclasses

import numpy as np

from imu_emulator.imu.samples import ImuSamples
from imu_emulator.nav import ImuErrorSigmas
from imu_emulator.units import DPH_TO_RPS, DPSH_TO_RPSS, FT_TO_M, MPSSH_TO_MPSSS, UG_TO_MPS2


@dataclasses.dataclass(frozen=True)
class Tactical:
    """HG1700-class figures (as the imu stage's ``tactical`` preset): gyro bias 1 deg/h, ARW
    0.125 deg/sqrt(h), accel bias 1 mg, VRW 0.065 ft/s/sqrt(h)."""

    gyro_bias: float = 1.0 * DPH_TO_RPS
    gyro_arw: float = 0.125 * DPSH_TO_RPSS
    accel_bias: float = 1000.0 * UG_TO_MPS2
    accel_vrw: float = 0.065 * FT_TO_M * MPSSH_TO_MPSSS

    def sigmas(self, misalignment: float = 0.0) -> ImuErrorSigmas:
        three = np.ones(3)
        return ImuErrorSigmas(
            gyro_arw=self.gyro_arw * three, accel_vrw=self.accel_vrw * three,
            gyro_bias=self.gyro_bias * three, accel_bias=self.accel_bias * three,
            gyro_bias_rw=np.zeros(3), accel_bias_rw=np.zeros(3), gyro_scale_factor=1e-9 * three,
            accel_scale_factor=1e-9 * three, gyro_misalignment=np.full(6, misalignment))

    def measure(self, ideal: ImuSamples, rng: np.random.Generator, runs: int = 1,
                misalignment: np.ndarray | None = None) -> tuple[ImuSamples, np.ndarray]:
        """Random-constant biases (drawn per run), white ARW/VRW and an optional gyro
        misalignment matrix (runs, 3, 3): w_meas = (I + M) w + b + n. Returns the samples
        (runs, n, 3) and the true biases (runs, 6)."""
        n, dt = len(ideal), ideal.dt_s[:, None]
        bias = rng.standard_normal((runs, 6)) * np.repeat([self.gyro_bias, self.accel_bias], 3)
        dtheta = ideal.dtheta_b[None] + bias[:, None, :3] * dt[None] + rng.standard_normal(
            (runs, n, 3)) * self.gyro_arw * np.sqrt(dt)[None]
        if misalignment is not None:
            dtheta += np.einsum("rij,kj->rki", misalignment, ideal.dtheta_b)
        dv = ideal.dv_b[None] + bias[:, None, 3:] * dt[None] + rng.standard_normal(
            (runs, n, 3)) * self.accel_vrw * np.sqrt(dt)[None]
        return ImuSamples(ideal.time_s, ideal.dt_s, dtheta, dv), bias
