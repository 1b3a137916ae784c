"""The navigator: strapdown INS + loosely coupled error-state Kalman filter aided by GPS
(position and velocity of the antenna) and baro (pressure altitude), closed loop.

The per-sample work runs in :mod:`imu_emulator.nav._kernels`; this module validates and packs
the inputs, builds the initial covariance and the process noise, and unpacks the output into a
:class:`NavSolution`.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from imu_emulator.errors import ScenarioError
from imu_emulator.flight.truth import Truth
from imu_emulator.gnss import GnssFixes
from imu_emulator.imu.samples import ImuSamples
from imu_emulator.nav import _kernels
from imu_emulator.nav import _strapdown_kernels as sk
from imu_emulator.nav._eskf_kernels import AUX_OFFSET, AUX_SIZE
from imu_emulator.nav.baro import (
    OFFSET_RW_M_PER_SQRT_S,
    VERTICAL_ACCEL_FLOOR_MPS2_PER_SQRT_HZ,
    BaroMeasurements,
)
from imu_emulator.nav.imu_errors import ImuErrorSigmas
from imu_emulator.nav.solution import NavSolution
from imu_emulator.nav.state import (
    ACCEL_BIAS,
    ACCEL_SCALE_FACTOR,
    GYRO_BIAS,
    GYRO_MISALIGNMENT,
    GYRO_SCALE_FACTOR,
    PSI,
    R_N,
    V_N,
    NavState,
    boxplus,
    extra_names,
    state_from_truth,
)
from imu_emulator.scenario import FilterConfig, NavConfig
from imu_emulator.units import URAD_TO_RAD

R_FLOOR_M2 = 1e-6  # (1 mm)^2: keeps S positive definite for a noise-free sensor
GPS_DOF = 6  # position and velocity of the antenna


def nis_gate(false_alarm_probability: float) -> np.ndarray:
    """(2,) the GPS monitor's gates: the NIS of one update against the chi-square quantile
    with 6 degrees of freedom exceeded with ``false_alarm_probability`` P by a consistent
    filter, and the NIS summed over the window of N = ``MONITOR_WINDOW_FIXES`` updates (the
    independent innovations of a consistent filter: chi-square with 6 N degrees of freedom)
    against its quantile at P / N. The window catches a slow ramp that the filter partly
    follows before one update's NIS shows it, and adds at most P / N to the false alarms."""
    window = _kernels.MONITOR_WINDOW_FIXES
    return np.array([chi2.isf(false_alarm_probability, GPS_DOF),
                     chi2.isf(false_alarm_probability / window, GPS_DOF * window)])


def initial_covariance(config: FilterConfig, sigmas: ImuErrorSigmas,
                       baro_noise_sigma_m: float) -> np.ndarray:
    """Initial error covariance, (n, n) with n = ``config.states`` + 1.

    Diagonal except for the baro offset: position sigma on N, E and D; attitude sigma on the
    two tilts, heading sigma about down; sensor sigmas from ``sigmas``. The offset is
    calibrated as the first reading minus the initial height (:func:`initial_state`), so its
    error is do = dr_D - n (n the reading's noise): var = sigma_D^2 + sigma_n^2 and
    cov(dr_D, do) = sigma_D^2.
    """
    n_imu = config.states
    p = np.zeros(n_imu + 1)
    p[R_N] = config.init_position_sigma_m
    p[V_N] = config.init_velocity_sigma_mps
    p[PSI] = np.array([config.init_attitude_sigma_urad, config.init_attitude_sigma_urad,
                       config.init_heading_sigma_urad]) * URAD_TO_RAD
    p[GYRO_BIAS] = sigmas.gyro_bias
    p[ACCEL_BIAS] = sigmas.accel_bias
    if n_imu >= 21:
        p[GYRO_SCALE_FACTOR] = sigmas.gyro_scale_factor
        p[ACCEL_SCALE_FACTOR] = sigmas.accel_scale_factor
    if n_imu >= 27:
        p[GYRO_MISALIGNMENT] = sigmas.gyro_misalignment
    P0 = np.diag(p**2)
    down = R_N.start + 2
    P0[n_imu, n_imu] = P0[down, down] + baro_noise_sigma_m**2
    P0[down, n_imu] = P0[n_imu, down] = P0[down, down]
    return P0


def process_noise(n_imu: int, sigmas: ImuErrorSigmas) -> tuple[np.ndarray, ...]:
    """PSDs: (n,) on the diagonal (bias random walks, baro offset, and the vertical
    velocity's acceleration floor of :mod:`imu_emulator.nav.baro`), and the gyro and accel
    white-noise PSDs (3,) each (ARW^2, VRW^2) in body axes."""
    q = np.zeros(n_imu + 1)
    q[V_N.start + 2] = VERTICAL_ACCEL_FLOOR_MPS2_PER_SQRT_HZ**2
    q[GYRO_BIAS] = sigmas.gyro_bias_rw**2
    q[ACCEL_BIAS] = sigmas.accel_bias_rw**2
    q[n_imu] = OFFSET_RW_M_PER_SQRT_S**2
    return q, sigmas.gyro_arw**2, sigmas.accel_vrw**2


def initial_state(truth: Truth, imu: ImuSamples, baro: BaroMeasurements, config: NavConfig,
                  sigmas: ImuErrorSigmas, rng: np.random.Generator | None = None) -> NavState:
    """The navigator's initial estimate at the start of the first IMU interval.

    ``nav.init = "truth"``: the true state (all navigation errors zero). ``"drawn"``: the true
    state moved by a draw of the initial covariance's position, velocity and attitude blocks
    (``rng`` required). Sensor-error estimates start at zero in both (their true values are
    the IMU's, described by P0). The baro offset is the first reading minus the initial
    height, brought to the reading's time with the initial vertical velocity.
    """
    t0 = float(imu.time_s[0] - imu.dt_s[0])
    state = state_from_truth(truth, t0)
    if config.init == "drawn":
        if rng is None:
            raise ValueError("nav.init = 'drawn' needs a random generator")
        P0 = initial_covariance(config.filter, sigmas, 0.0)
        dx = rng.multivariate_normal(np.zeros(9), P0[:9, :9])
        state = boxplus(state, -dx)
    first = _calibration_reading(baro, t0)
    height = state.alt_m - state.v_n[2] * (baro.time_s[first] - t0)
    return NavState(state.lat_rad, state.lon_rad, state.alt_m, state.v_n, state.q_nb,
                    baro_offset_m=float(baro.pressure_altitude_m[first] - height))


def _calibration_reading(baro: BaroMeasurements, t0: float) -> int:
    """Index of the reading the baro offset is calibrated on: the first at or after t0 (the
    filter then skips it, its noise being already in the offset's error)."""
    first = int(np.searchsorted(baro.time_s, t0 - _kernels.EPOCH_TOL_S))
    if first >= baro.time_s.size:
        raise ScenarioError("baro: no reading after the navigation start; baro.rate_hz must "
                            "give at least one reading in the flight")
    return first


def _epoch_indices(imu_time_s: np.ndarray, epoch_s: np.ndarray, t0: float) -> tuple:
    """For each epoch inside (t0, t_end]: the first IMU sample ending at or after it and the
    delay tau = t_sample - t_epoch; epochs outside are dropped. Returns (keep, idx, tau)."""
    keep = (epoch_s > t0 + _kernels.EPOCH_TOL_S) & (
        epoch_s <= imu_time_s[-1] + _kernels.EPOCH_TOL_S)
    idx = np.searchsorted(imu_time_s, epoch_s[keep] - _kernels.EPOCH_TOL_S)
    return keep, idx.astype(np.int64), np.maximum(imu_time_s[idx] - epoch_s[keep], 0.0)


def output_indices(imu_time_s: np.ndarray, output_hz: float, t0: float) -> np.ndarray:
    """IMU samples whose end is output: the first at or after each multiple of 1/output_hz."""
    epochs = np.arange(np.ceil(t0 * output_hz + 1e-6), np.floor(imu_time_s[-1] * output_hz
                                                                  + 1e-6) + 1) / output_hz
    _, idx, _ = _epoch_indices(imu_time_s, epochs, t0)
    return np.unique(idx)


@dataclass(frozen=True)
class _Packed:
    """Kernel inputs shared by every run."""

    n_imu: int
    P0: np.ndarray
    q_diag: np.ndarray
    arw2: np.ndarray
    vrw2: np.ndarray
    gps_keep: np.ndarray
    gps_idx: np.ndarray
    gps_tau: np.ndarray
    gps_r: np.ndarray
    lever_b: np.ndarray
    baro_keep: np.ndarray
    baro_idx: np.ndarray
    baro_tau: np.ndarray
    baro_r: float
    cov_dt: float
    out_idx: np.ndarray
    nis_gate: np.ndarray
    reset_idx: int
    reset_state: np.ndarray


def coast_reset(imu: ImuSamples, gnss: GnssFixes, config: NavConfig, truth: Truth | None
                ) -> tuple[int, np.ndarray]:
    """(sample, nominal state) of ``nav.coast_start = "truth"``: the first IMU sample ending
    at or after the first outage's start and the true state there; (-1, zeros) for
    ``"filter"`` or a flight without an outage."""
    t0 = float(imu.time_s[0] - imu.dt_s[0])
    if config.coast_start != "truth" or len(gnss.outages) == 0:
        return -1, np.zeros(10)
    if truth is None:
        raise ValueError("nav.coast_start = 'truth' needs the truth")
    _, idx, _ = _epoch_indices(imu.time_s, np.asarray(gnss.outages)[:1, 0], t0)
    if idx.size == 0:
        return -1, np.zeros(10)
    return int(idx[0]), state_from_truth(truth, float(imu.time_s[idx[0]])).nominal()


def _pack(imu: ImuSamples, gnss: GnssFixes, baro: BaroMeasurements, config: NavConfig,
          sigmas: ImuErrorSigmas, truth: Truth | None) -> _Packed:
    n_imu = config.filter.states
    if n_imu not in (15, 21, 27):
        raise ScenarioError(f"nav.filter.states = {n_imu}: must be one of 15, 21, 27")
    t0 = float(imu.time_s[0] - imu.dt_s[0])
    q_diag, arw2, vrw2 = process_noise(n_imu, sigmas)
    gps_keep, gps_idx, gps_tau = _epoch_indices(imu.time_s, gnss.time_s, t0)
    after_calibration = np.arange(baro.time_s.size) > _calibration_reading(baro, t0)
    baro_keep, baro_idx, baro_tau = _epoch_indices(imu.time_s, np.where(
        after_calibration, baro.time_s, -np.inf), t0)
    gps_r = np.maximum(np.concatenate([gnss.sigma_r_n, gnss.sigma_v_n])**2, R_FLOOR_M2)
    reset_idx, reset_state = coast_reset(imu, gnss, config, truth)
    return _Packed(n_imu=n_imu,
                   P0=initial_covariance(config.filter, sigmas, baro.sigma_m),
                   q_diag=q_diag, arw2=arw2, vrw2=vrw2, gps_keep=gps_keep, gps_idx=gps_idx,
                   gps_tau=gps_tau, gps_r=gps_r,
                   lever_b=np.asarray(gnss.lever_arm_b, dtype=float), baro_keep=baro_keep,
                   baro_idx=baro_idx, baro_tau=baro_tau,
                   baro_r=max(baro.sigma_m**2, R_FLOOR_M2),
                   cov_dt=1.0 / config.filter.covariance_rate_hz,
                   out_idx=output_indices(imu.time_s, config.output_hz, t0),
                   nis_gate=nis_gate(config.monitor.false_alarm_probability),
                   reset_idx=reset_idx, reset_state=reset_state)


def _gps_z(gnss: GnssFixes, keep: np.ndarray) -> np.ndarray:
    return np.column_stack([gnss.lat_rad, gnss.lon_rad, gnss.alt_m, gnss.v_n])[keep]


def _solution(pk: _Packed, imu: ImuSamples, gnss: GnssFixes, out: dict) -> NavSolution:
    n_imu = pk.n_imu
    state, aux, p_diag = out["state"], out["aux"], out["P"]
    sigma = np.sqrt(np.maximum(p_diag, 0.0))
    return NavSolution(
        time_s=imu.time_s[pk.out_idx], lat_rad=state[:, 0], lon_rad=state[:, 1],
        alt_m=state[:, 2], v_n=state[:, 3:6], q_nb=state[:, 6:10], sigma_r_n=sigma[:, R_N],
        sigma_v_n=sigma[:, V_N], sigma_att_n=sigma[:, PSI], gyro_bias=aux[:, 0:3],
        sigma_gyro_bias=sigma[:, GYRO_BIAS], accel_bias=aux[:, 3:6],
        sigma_accel_bias=sigma[:, ACCEL_BIAS], extra_states=aux[:, 6:n_imu - 9],
        sigma_extra=sigma[:, 15:n_imu], extra_names=extra_names(n_imu),
        gps_used=out["gps_used"], innovation_time_s=gnss.time_s[pk.gps_keep],
        innovation_std=out["innov"], gps_applied=out["gps_applied"], cov_r_n=out["cov_r"],
        baro_offset_m=aux[:, AUX_OFFSET],
        sigma_baro_offset_m=sigma[:, n_imu])


OUTPUT_KEYS = ("state", "aux", "P", "cov_r", "gps_used", "innov", "gps_applied")


def _outputs(pk: _Packed, runs: int, n_gps: int) -> dict:
    m, n = pk.out_idx.size, pk.n_imu + 1
    return {"state": np.zeros((runs, m, 10)), "aux": np.zeros((runs, m, AUX_SIZE)),
            "P": np.zeros((runs, m, n)), "cov_r": np.zeros((runs, m, 3, 3)),
            "gps_used": np.zeros((runs, m), dtype=np.bool_),
            "innov": np.full((runs, n_gps, 6), np.nan),
            "gps_applied": np.zeros((runs, n_gps), dtype=np.bool_)}


def _check_imu(imu: ImuSamples, batch: bool) -> None:
    if imu.dtheta_b.ndim != (3 if batch else 2) or imu.dtheta_b.shape != imu.dv_b.shape:
        raise ValueError(f"ImuSamples dtheta_b {imu.dtheta_b.shape} / dv_b {imu.dv_b.shape}: "
                         f"expected matching {'(runs, n, 3)' if batch else '(n, 3)'} arrays")
    if np.any(imu.dt_s <= 0.0):
        raise ValueError("ImuSamples.dt_s must be positive")


def navigate(imu: ImuSamples, gnss: GnssFixes, baro: BaroMeasurements, init: NavState,
             config: NavConfig, sigmas: ImuErrorSigmas, *, use_filter: bool = True,
             truth: Truth | None = None) -> NavSolution:
    """Navigate one IMU record.

    Parameters
    ----------
    imu : one realization, (n, 3) increments, sample k covering [t_k - dt_k, t_k].
    gnss : the fixes that reach the filter (withheld epochs absent).
    baro : pressure-altitude readings.
    init : the initial estimate at ``imu.time_s[0] - imu.dt_s[0]`` (:func:`initial_state`).
    config : ``scenario.nav``.
    sigmas : the filter's IMU error assumptions (:meth:`ImuErrorSigmas.from_model`).
    use_filter : False mechanizes free-inertial (no covariance, no updates; sigmas are then
        those of P0 and meaningless).
    truth : the flown truth, needed by ``nav.coast_start = "truth"`` (:func:`coast_reset`).

    Returns
    -------
    NavSolution at ``nav.output_hz`` (IMU sample times).
    """
    _check_imu(imu, batch=False)
    return navigate_batch(ImuSamples(imu.time_s, imu.dt_s, imu.dtheta_b[None], imu.dv_b[None]),
                          [gnss], [baro], [init], config, sigmas, use_filter=use_filter,
                          truth=truth)[0]


def _batch_inputs(imu: ImuSamples, gnss: list[GnssFixes], baro: list[BaroMeasurements],
                  init: list[NavState], config: NavConfig, sigmas: ImuErrorSigmas,
                  use_filter: bool, truth: Truth | None
                  ) -> tuple[_Packed, list[GnssFixes], tuple]:
    """(packed, gnss per run, the kernel arguments before its outputs) of a batch."""
    _check_imu(imu, batch=True)
    runs = imu.dtheta_b.shape[0]

    def per_run(items: list, name: str) -> list:
        if len(items) not in (1, runs):
            raise ValueError(f"{name}: {len(items)} entries for {runs} runs")
        return items * runs if len(items) == 1 else items

    gnss, baro, init = per_run(gnss, "gnss"), per_run(baro, "baro"), per_run(init, "init")
    for g, b in zip(gnss, baro, strict=True):
        if not (np.array_equal(g.time_s, gnss[0].time_s)
                and np.array_equal(b.time_s, baro[0].time_s)):
            raise ValueError("navigate_batch: every run needs the same GPS and baro epochs")
    pk = _pack(imu, gnss[0], baro[0], config, sigmas, truth)
    gps_z = np.ascontiguousarray(np.stack([_gps_z(g, pk.gps_keep) for g in gnss]).reshape(
        runs, -1, 6))
    baro_z = np.ascontiguousarray(np.stack([b.pressure_altitude_m[pk.baro_keep] for b in baro]))
    args = (np.stack([s.nominal() for s in init]), np.stack([s.aux() for s in init]), pk.P0,
            pk.q_diag, pk.arw2, pk.vrw2, pk.n_imu, use_filter,
            np.ascontiguousarray(imu.dt_s, dtype=float),
            np.ascontiguousarray(imu.dtheta_b, dtype=float),
            np.ascontiguousarray(imu.dv_b, dtype=float), pk.gps_idx, pk.gps_tau, gps_z,
            pk.gps_r, pk.lever_b, pk.baro_idx, pk.baro_tau, baro_z, pk.baro_r, pk.cov_dt,
            pk.out_idx, pk.nis_gate, pk.reset_idx, pk.reset_state)
    return pk, gnss, args


RUN_AXIS_ARGS = (0, 1, 9, 10, 13, 18)  # kernel arguments with a leading runs axis
OUT_IDX_ARG = 21  # position of out_idx among the kernel arguments


def batch_kernel_inputs(imu: ImuSamples, gnss: list[GnssFixes], baro: list[BaroMeasurements],
                        init: list[NavState], config: NavConfig, sigmas: ImuErrorSigmas, *,
                        use_filter: bool = True,
                        coast: tuple[int, np.ndarray] = (-1, np.zeros(10))) -> tuple:
    """The arguments of :func:`._kernels.navigate_runs` before its outputs (s0 ..
    reset_state), for callers that reduce each run's output in their own kernel; as
    :func:`navigate_batch`, with the coast start's (sample, state) of :func:`coast_reset`
    given instead of the truth."""
    args = _batch_inputs(imu, gnss, baro, init, dataclasses.replace(config, coast_start="filter"),
                         sigmas, use_filter, None)[2]
    return (*args[:-2], *coast)


def navigate_batch(imu: ImuSamples, gnss: list[GnssFixes], baro: list[BaroMeasurements],
                   init: list[NavState], config: NavConfig, sigmas: ImuErrorSigmas, *,
                   use_filter: bool = True, truth: Truth | None = None) -> list[NavSolution]:
    """Navigate a batch of realizations over one flight, in parallel (numba ``prange``).

    ``imu`` holds (runs, n, 3) increments; ``gnss``, ``baro`` and ``init`` one entry per run
    (a single entry is shared by every run). GPS and baro epochs must be the same in every
    run (their values may differ). ``truth`` as :func:`navigate`. Returns one NavSolution per
    run.
    """
    pk, gnss, args = _batch_inputs(imu, gnss, baro, init, config, sigmas, use_filter, truth)
    runs = imu.dtheta_b.shape[0]
    out = _outputs(pk, runs, int(pk.gps_keep.sum()))
    # single runs call the per-run kernel: no thread pool, and one kernel less to compile
    kernel = _kernels.navigate_run if runs == 1 else _kernels.navigate_runs
    if runs == 1:
        args = tuple(a[0] if i in RUN_AXIS_ARGS else a for i, a in enumerate(args))
        out_args = tuple(out[key][0] for key in OUTPUT_KEYS)
    else:
        out_args = tuple(out[key] for key in OUTPUT_KEYS)
    kernel(*args, *out_args)
    return [_solution(pk, imu, gnss[r], {k: v[r] for k, v in out.items()})
            for r in range(runs)]


def mechanize(imu: ImuSamples, init: NavState) -> np.ndarray:
    """Free-inertial mechanization of one record at every sample (no filter, no baro).

    Returns
    -------
    ndarray, shape (n, 10)
        Row k: [lat_rad, lon_rad, alt_m, v_N, v_E, v_D, q_nb] at ``imu.time_s[k]``.
    """
    _check_imu(imu, batch=False)
    out = np.empty((len(imu), 10))
    sk.free_inertial(init.nominal(), np.ascontiguousarray(imu.dtheta_b, dtype=float),
                     np.ascontiguousarray(imu.dv_b, dtype=float),
                     np.ascontiguousarray(imu.dt_s, dtype=float), out)
    return out
