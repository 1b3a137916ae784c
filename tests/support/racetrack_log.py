"""A 5-cycle racetrack log written with the project's LogWriter, for the playback tests.

The log is synthetic but shaped like a flight: 120 s inbound to the fix with GPS, 5 racetrack
cycles (1-minute legs and 180-deg turns, right, inbound 360) with GPS withheld, 60 s after with
GPS back. Truth positions are placed with the small-offset geodetic formulas (independent of
the playback's ECEF-based local frame); the nav error during the coast is the paper's
Appendix B model (analysis.farrell1999) for f1 = f2 = 1e-4.
"""

import dataclasses
import math

import numpy as np

from analysis import farrell1999
from imu_emulator import earth
from imu_emulator.flight.truth import FlightEvent, Truth
from imu_emulator.gps import GpsFixes
from imu_emulator.nav.solution import NavSolution
from imu_emulator.record.writer import LogWriter
from imu_emulator.rotations import euler_to_quat_stack
from imu_emulator.scenario import from_dict, to_toml
from imu_emulator.units import DEG_TO_RAD, DPH_TO_RPS, KT_TO_MPS, UG_TO_MPS2

from .synthetic import integrity

DT_S = 0.1
APPROACH_S, LEG_S, AFTER_S = 120.0, 60.0, 60.0
SPEED_KT = 108.0


def racetrack_ne_m(time_s: np.ndarray, speed_mps: float, leg_s: float) -> tuple:
    """North, east (m from the fix), heading (rad) and turn sign (+1 right turn, 0 straight) of
    a right-hand racetrack entered at the fix heading north, at times from hold entry."""
    omega = math.pi / leg_s  # 180 deg in one leg time
    radius, length = speed_mps / omega, speed_mps * leg_s
    tau = np.mod(time_s, 4 * leg_s)
    segment = np.minimum((tau // leg_s).astype(int), 3)
    s = tau - segment * leg_s
    north = np.select([segment == 0, segment == 1, segment == 2],
                      [radius * np.sin(omega * s), -speed_mps * s,
                       -length - radius * np.sin(omega * s)], -length + speed_mps * s)
    east = np.select([segment == 0, segment == 1, segment == 2],
                     [radius * (1 - np.cos(omega * s)), 2 * radius + 0 * s,
                      radius * (1 + np.cos(omega * s))], 0 * s)
    heading = np.select([segment == 0, segment == 1, segment == 2],
                        [omega * s, math.pi + 0 * s, math.pi + omega * s], 0 * s)
    return north, east, heading, np.where(segment % 2 == 0, 1.0, 0.0)


def _geodetic(fix_lat: float, fix_lon: float, alt_m: float, north: np.ndarray,
              east: np.ndarray) -> tuple:
    """Small-offset geodetic formulas: dlat = dN / (R_N + h), dlon = dE / ((R_E + h) cos lat)."""
    r_n, r_e = earth.radii_of_curvature(fix_lat)
    return (fix_lat + north / (r_n + alt_m),
            fix_lon + east / ((r_e + alt_m) * math.cos(fix_lat)))


@dataclasses.dataclass(frozen=True)
class RacetrackLog:
    """The written log, its hold window (s), its racetrack (m, 2) north/east m from the fix
    sampled each second, and its height (m)."""

    path: object
    hold_entry_s: float
    hold_exit_s: float
    reference_ne_m: np.ndarray
    alt_m: float


def write_racetrack_log(path, *, cycles: int = 5, extra_events: tuple = ()) -> RacetrackLog:
    """A log of the flight described in the module docstring, written with LogWriter."""
    scenario = from_dict({"hold": {"cycles": cycles}})
    hold = scenario.hold
    fix_lat, fix_lon = hold.fix_lat_deg * DEG_TO_RAD, hold.fix_lon_deg * DEG_TO_RAD
    speed, alt = SPEED_KT * KT_TO_MPS, 1500.0
    entry, exit_ = APPROACH_S, APPROACH_S + cycles * 4 * LEG_S
    t = np.arange(round((exit_ + AFTER_S) / DT_S) + 1) * DT_S
    north, east, heading, turning = racetrack_ne_m(t - entry, speed, LEG_S)
    before, after = t < entry, t > exit_
    north = np.where(before, -speed * (entry - t), np.where(after, speed * (t - exit_), north))
    east = np.where(before | after, 0.0, east)
    heading = np.where(before | after, 0.0, heading)
    roll = np.where(before | after, 0.0, turning * np.arctan(speed * math.pi / LEG_S / 9.81))
    lat, lon = _geodetic(fix_lat, fix_lon, alt, north, east)
    q_nb = euler_to_quat_stack(roll, np.full_like(t, 0.03), heading)
    v_n = speed * np.stack([np.cos(heading), np.sin(heading), 0 * t], axis=1)
    z3 = np.zeros((len(t), 3))
    truth = Truth(time_s=t, lat_rad=lat, lon_rad=lon, alt_m=np.full_like(t, alt), v_n=v_n,
                  q_nb=q_nb, r_i=z3, v_i=v_n, q_ib=q_nb, epa_rad=0 * t, w_ib_b=z3, f_b=z3,
                  pressure_altitude_m=np.full_like(t, alt), tas_mps=np.full_like(t, speed),
                  kias=np.full_like(t, 100.0), dt_s=DT_S, epoch_utc=scenario.epoch_utc)

    model = farrell1999.run(cycles, SPEED_KT, 1e-4, 1e-4, dt=DT_S, tleg=LEG_S)
    coast = (t > entry) & (t <= exit_)
    err_n, err_e = np.zeros_like(t), np.zeros_like(t)
    err_n[coast] = np.interp(t[coast] - entry, model.time_s, model.error_north_m)
    err_e[coast] = np.interp(t[coast] - entry, model.time_s, model.error_east_m)
    decay = np.exp(-(t - exit_) / 20.0)
    err_n = np.where(after, model.error_north_m[-1] * decay, err_n)
    err_e = np.where(after, model.error_east_m[-1] * decay, err_e)
    nav_lat, nav_lon = _geodetic(fix_lat, fix_lon, alt, north + err_n, east + err_e)
    t_coast = np.clip(t - entry, 0.0, None) * coast
    sigma_h = 2.0 + 4e-4 * t_coast**2
    n = len(t)
    converge = (1 - np.exp(-t / 200.0))[:, None]
    nav = NavSolution(
        time_s=t, lat_rad=nav_lat, lon_rad=nav_lon, alt_m=np.full_like(t, alt) + 0.5,
        v_n=v_n, q_nb=q_nb, sigma_r_n=np.stack([sigma_h, 1.5 * sigma_h, 3 + 0 * t], axis=1),
        sigma_v_n=np.full((n, 3), 0.05), sigma_att_n=np.full((n, 3), 1e-4),
        gyro_bias=converge * np.array([1.0, -0.5, 0.2]) * DPH_TO_RPS,
        sigma_gyro_bias=np.full((n, 3), 0.1 * DPH_TO_RPS),
        accel_bias=converge * np.array([50.0, -30.0, 20.0]) * UG_TO_MPS2,
        sigma_accel_bias=np.full((n, 3), 5 * UG_TO_MPS2), extra_states=np.zeros((n, 0)),
        sigma_extra=np.zeros((n, 0)), extra_names=(), gps_used=(np.arange(n) % 10 == 0) & ~coast,
        innovation_time_s=t[::10], innovation_std=np.zeros((len(t[::10]), 6)))
    gps_rows = np.flatnonzero((np.arange(n) % 10 == 0) & ((t < entry) | (t > exit_)))
    gps = GpsFixes(time_s=t[gps_rows], lat_rad=lat[gps_rows], lon_rad=lon[gps_rows],
                    alt_m=np.full(len(gps_rows), alt), v_n=v_n[gps_rows],
                    sigma_r_n=np.array([2.0, 2.0, 3.0]), sigma_v_n=np.full(3, 0.05),
                    lever_arm_b=np.zeros(3), outages=np.array([[entry, exit_]]))
    events = [FlightEvent(entry, "fix_crossing"), FlightEvent(entry, "entry:direct"),
              FlightEvent(entry, "hold_entry")]
    for k in range(4 * cycles):
        events.append(FlightEvent(entry + k * LEG_S, f"segment:{k + 1}:"
                                  + ("turn" if k % 2 == 0 else "straight")))
    events += [FlightEvent(exit_, "hold_exit"), *extra_events]
    with LogWriter(path, scenario_toml=to_toml(scenario), seed=scenario.seed,
                   epoch_utc=scenario.epoch_utc, versions={"test": "1"}, imu_ros=False) as out:
        out.write_truth(truth, truth_hz=1.0 / DT_S)
        out.write_events(events, outages=gps.outages)
        out.write_gps(gps)
        error = out.write_nav(nav, truth, fix_lat_rad=fix_lat, fix_lon_rad=fix_lon,
                              inbound_course_rad=hold.inbound_course_deg * DEG_TO_RAD)
        out.write_integrity(integrity(nav, error), [])
    ref_t = np.arange(0.0, 4 * LEG_S + DT_S, 1.0)
    ref_n, ref_e, _, _ = racetrack_ne_m(ref_t, speed, LEG_S)
    return RacetrackLog(path, entry, exit_, np.stack([ref_n, ref_e], axis=1), alt)
