"""Synthetic stage values of realistic size and content, for the log's tests and benchmark.

An aircraft circles a fix at constant speed, height and bank (a coordinated turn), so every
channel has smooth, full-precision values: truth at the JSBSim rate, IMU increments with white
noise, GPS at 1 Hz withheld over a window, and a navigation solution that drifts off the truth.
The values are self-consistent only as far as the log needs (shapes, ranges, times); they are
not a flight.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from imu_emulator.flight.truth import FlightEvent, Truth
from imu_emulator.gps import GpsFixes
from imu_emulator.imu.samples import ImuSamples
from imu_emulator.nav.integrity import IntegrityEpochs, integrity_epochs
from imu_emulator.nav.solution import NavSolution
from imu_emulator.record.tracks import ErrorTrack
from imu_emulator.record.writer import LogWriter, package_versions
from imu_emulator.rotations import euler_to_quat_stack

FIX_LAT_RAD, FIX_LON_RAD = np.deg2rad(40.0), np.deg2rad(-105.0)
EPOCH_UTC = "2026-06-01T12:00:00Z"
_RADIUS_M, _SPEED_MPS, _ALT_M = 3000.0, 60.0, 1500.0
_M_PER_RAD = 6.37e6


def truth(duration_s: float, *, dt_s: float = 1.0 / 200.0) -> Truth:
    """Truth rows every ``dt_s`` over ``[0, duration_s)``."""
    t = np.arange(round(duration_s / dt_s)) * dt_s
    angle = _SPEED_MPS / _RADIUS_M * t
    north, east = _RADIUS_M * np.sin(angle), _RADIUS_M * (1.0 - np.cos(angle))
    lat = FIX_LAT_RAD + north / _M_PER_RAD
    lon = FIX_LON_RAD + east / (_M_PER_RAD * np.cos(FIX_LAT_RAD))
    v_n = np.stack([_SPEED_MPS * np.cos(angle), _SPEED_MPS * np.sin(angle), 0.0 * t], axis=1)
    bank = np.full_like(t, np.arctan(_SPEED_MPS**2 / (_RADIUS_M * 9.81)))
    q_nb = euler_to_quat_stack(bank, np.full_like(t, 0.02), angle)
    zeros3 = np.zeros((len(t), 3))
    return Truth(time_s=t, lat_rad=lat, lon_rad=lon, alt_m=np.full_like(t, _ALT_M), v_n=v_n,
                 q_nb=q_nb, r_i=zeros3, v_i=v_n.copy(), q_ib=q_nb.copy(), epa_rad=7.29e-5 * t,
                 w_ib_b=np.tile([0.0, 0.0, _SPEED_MPS / _RADIUS_M], (len(t), 1)),
                 f_b=np.tile([0.0, 0.0, -9.81], (len(t), 1)),
                 pressure_altitude_m=np.full_like(t, _ALT_M), tas_mps=np.full_like(t, _SPEED_MPS),
                 kias=np.full_like(t, 110.0), dt_s=dt_s, epoch_utc=EPOCH_UTC)


def rates_truth(w_ib_b: np.ndarray, f_b: np.ndarray, dt_s: float,
                    q_ib: np.ndarray | None = None, lat_rad: float = 0.0) -> Truth:
    """A Truth carrying the given body rates and specific forces; the other channels are
    placeholders of the right shape (the IMU stage reads only these, q_ib for checks)."""
    n = w_ib_b.shape[0]
    zeros = np.zeros(n)
    unit_q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    return Truth(time_s=np.arange(n) * dt_s, lat_rad=zeros + lat_rad, lon_rad=zeros,
                 alt_m=zeros, v_n=np.zeros((n, 3)), q_nb=unit_q, r_i=np.zeros((n, 3)),
                 v_i=np.zeros((n, 3)), q_ib=unit_q if q_ib is None else q_ib, epa_rad=zeros,
                 w_ib_b=w_ib_b, f_b=f_b, pressure_altitude_m=zeros, tas_mps=zeros,
                 kias=zeros, dt_s=dt_s, epoch_utc="2026-06-01T12:00:00Z")


def imu(duration_s: float, rng: np.random.Generator, *, rate_hz: float = 100.0) -> ImuSamples:
    """IMU increments at ``rate_hz`` with angle and velocity random walk, as float32 words
    (what the presets output)."""
    dt = 1.0 / rate_hz
    t = (np.arange(round(duration_s * rate_hz)) + 1) * dt
    w = np.stack([0.01 * np.sin(t / 7.0), 0.003 * np.cos(t / 3.0), 0.02 + 0.0 * t], axis=1)
    f = np.stack([0.2 * np.sin(t / 11.0), 0.1 * np.cos(t / 5.0), -9.81 + 0.0 * t], axis=1)
    dtheta = (w * dt + 2e-6 * rng.standard_normal(w.shape)).astype(np.float32).astype(float)
    dv = (f * dt + 5e-5 * rng.standard_normal(f.shape)).astype(np.float32).astype(float)
    return ImuSamples(time_s=t, dt_s=np.full_like(t, dt), dtheta_b=dtheta, dv_b=dv)


def gps(truth_rows: Truth, rng: np.random.Generator, *, outage: tuple[float, float]
        ) -> GpsFixes:
    """1 Hz noisy fixes of the truth, absent within the ``outage`` window."""
    step = round(1.0 / truth_rows.dt_s)
    rows = np.arange(0, len(truth_rows), step)
    t = truth_rows.time_s[rows]
    kept = rows[(t < outage[0]) | (t > outage[1])]
    sigma = np.array([2.0, 2.0, 3.0])
    noise = rng.standard_normal((len(kept), 3)) * sigma
    return GpsFixes(time_s=truth_rows.time_s[kept],
                     lat_rad=truth_rows.lat_rad[kept] + noise[:, 0] / _M_PER_RAD,
                     lon_rad=truth_rows.lon_rad[kept] + noise[:, 1] / _M_PER_RAD,
                     alt_m=truth_rows.alt_m[kept] - noise[:, 2],
                     v_n=truth_rows.v_n[kept] + 0.05 * rng.standard_normal((len(kept), 3)),
                     sigma_r_n=sigma, sigma_v_n=np.full(3, 0.05), lever_arm_b=np.zeros(3),
                     outages=np.array([outage]))


def nav(truth_rows: Truth, rng: np.random.Generator, *, rate_hz: float = 10.0,
        extra_names: tuple[str, ...] = ()) -> NavSolution:
    """Navigation output at ``rate_hz``: the truth plus a slowly growing position drift."""
    rows = np.arange(0, len(truth_rows), round(1.0 / (rate_hz * truth_rows.dt_s)))
    n, m, t = len(rows), len(extra_names), truth_rows.time_s[rows]
    drift_m = np.stack([1e-4 * t**2, -5e-5 * t**2, 0.01 * t], axis=1) + rng.standard_normal((n, 3))
    wobble = 1e-5 * rng.standard_normal((n, 4))
    q = truth_rows.q_nb[rows] + wobble
    innovation_rows = np.arange(0, n, 10)

    def positive(*shape: int) -> np.ndarray:
        return np.abs(rng.standard_normal(shape)) + 0.1

    return NavSolution(
        time_s=t, lat_rad=truth_rows.lat_rad[rows] + drift_m[:, 0] / _M_PER_RAD,
        lon_rad=truth_rows.lon_rad[rows] + drift_m[:, 1] / (_M_PER_RAD * np.cos(FIX_LAT_RAD)),
        alt_m=truth_rows.alt_m[rows] - drift_m[:, 2],
        v_n=truth_rows.v_n[rows] + 0.01 * rng.standard_normal((n, 3)),
        q_nb=q / np.linalg.norm(q, axis=1)[:, None],
        sigma_r_n=positive(n, 3), sigma_v_n=positive(n, 3), sigma_att_n=1e-4 * positive(n, 3),
        gyro_bias=1e-6 * rng.standard_normal((n, 3)), sigma_gyro_bias=1e-6 * positive(n, 3),
        accel_bias=1e-4 * rng.standard_normal((n, 3)), sigma_accel_bias=1e-4 * positive(n, 3),
        extra_states=1e-4 * rng.standard_normal((n, m)), sigma_extra=1e-4 * positive(n, m),
        extra_names=extra_names, gps_used=np.arange(n) % 10 == 0,
        innovation_time_s=t[innovation_rows],
        innovation_std=rng.standard_normal((len(innovation_rows), 6)),
    )


def events(duration_s: float) -> tuple[FlightEvent, ...]:
    """A hold timeline: fix crossing, direct entry, 4 segments per minute, hold exit."""
    out = [FlightEvent(60.0, "fix_crossing"), FlightEvent(60.0, "entry:direct"),
           FlightEvent(60.0, "hold_entry")]
    for k, start in enumerate(np.arange(60.0, duration_s - 60.0, 60.0), start=1):
        out.append(FlightEvent(float(start), f"segment:{k}:{'turn' if k % 2 else 'straight'}"))
    out.append(FlightEvent(duration_s - 60.0, "hold_exit"))
    return tuple(out)


@dataclass(frozen=True)
class Flight:
    """Every stage value of one synthetic flight."""

    truth: Truth
    imu: ImuSamples
    gps: GpsFixes
    nav: NavSolution
    events: tuple[FlightEvent, ...]
    truth_hz: float = 10.0
    inbound_course_rad: float = 0.0


def flight(duration_s: float, *, seed: int = 0, extra_names: tuple[str, ...] = ()) -> Flight:
    """A synthetic flight of ``duration_s``: GPS withheld over its middle third."""
    rng = np.random.default_rng(seed)
    flown = truth(duration_s)
    outage = (duration_s / 3.0, 2.0 * duration_s / 3.0)
    return Flight(truth=flown, imu=imu(duration_s, rng), gps=gps(flown, rng, outage=outage),
                  nav=nav(flown, rng, extra_names=extra_names), events=events(duration_s))


def write_log(path: str | Path, f: Flight, *, seed: int = 0, **writer_options) -> None:
    """Write a flight's log the way a run does: truth and events, IMU, GPS, nav, poses."""
    with LogWriter(path, scenario_toml=f'name = "synthetic"\nseed = {seed}\n', seed=seed,
                   epoch_utc=EPOCH_UTC, versions=package_versions(), **writer_options) as log:
        log.write_truth(f.truth, truth_hz=f.truth_hz)
        log.write_events(f.events, outages=f.gps.outages)
        log.write_imu(f.imu)
        log.write_gps(f.gps)
        error = log.write_nav(f.nav, f.truth, fix_lat_rad=FIX_LAT_RAD, fix_lon_rad=FIX_LON_RAD,
                              inbound_course_rad=f.inbound_course_rad)
        log.write_poses(f.truth, f.nav, truth_hz=f.truth_hz, fix_lat_rad=FIX_LAT_RAD,
                        fix_lon_rad=FIX_LON_RAD)
        log.write_integrity(integrity(f.nav, error), [])


def integrity(nav: NavSolution, error: ErrorTrack) -> IntegrityEpochs:
    """The synthetic nav's integrity epochs: its covariance diagonal from ``sigma_r_n``, risk
    1e-7, NPA alert limit 555.6 m, VAL 50 m."""
    cov = np.zeros((len(nav), 3, 3))
    cov[:, [0, 1, 2], [0, 1, 2]] = nav.sigma_r_n**2
    return integrity_epochs(nav.time_s, cov, error.horizontal_m, error.down_m,
                            integrity_risk=1e-7, hal_m=555.6, val_m=50.0)
