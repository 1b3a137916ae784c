"""The Appendix B port against the paper's own numbers, Appendix A's analysis, the closed forms,
a direct integration of misaligned gyros, and the linearity the model must have."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis import farrell1999, laws
from imu_emulator.errors import AnalysisError
from imu_emulator.units import KT_TO_MPS

F_MID = 1e-4  # the paper's mid-range IMU, "multiplier 10" in the program's units
SPEEDS_KT = (90.0, 120.0, 150.0, 180.0, 210.0, 240.0)
GA_TAS_KT = 108.0  # ~100 KIAS at 5,000 ft, the default scenario
PAPER_5_CYCLE_M = 600.0  # "each final component ... close to 600 meters"
CLOSE_TO_REL = 0.15  # what "close to" is taken to mean
AIM_MAX_BANK_DEG = 30.0  # AIM 5-3-8: 3 deg/s or 30 deg of bank, whichever is less


def _final_ne(result: farrell1999.Farrell1999Result) -> np.ndarray:
    return np.array([result.error_north_m[-1], result.error_east_m[-1]])


@pytest.mark.parametrize("speed_kt", SPEEDS_KT)
def test_five_cycles_each_component_close_to_600_m_and_below_half_fgt2(speed_kt):
    """Close to 600 m wherever the 3 deg/s turn needs no more than the AIM's 30 deg of bank
    (up to ~210 kt); at 240 kt (33 deg) the east component falls further below. Below the
    705.6 m of 1/2 f g t^2 at every speed."""
    result = farrell1999.run(5, speed_kt, F_MID, F_MID)
    quadratic_m = laws.racetrack_quadratic_m(F_MID, 1200.0)
    final = np.abs(_final_ne(result))
    assert result.time_s[-1] == 1200.0
    assert np.all(final < quadratic_m), (final, quadratic_m)
    if math.degrees(result.roll_rad) <= AIM_MAX_BANK_DEG:
        assert np.all(np.abs(final - PAPER_5_CYCLE_M) < CLOSE_TO_REL * PAPER_5_CYCLE_M), final


@pytest.mark.parametrize("speed_kt", (90.0, 120.0, 150.0))
def test_eight_cycles_components_above_one_km_at_the_lower_speeds(speed_kt):
    final = np.abs(_final_ne(farrell1999.run(8, speed_kt, F_MID, F_MID)))
    assert np.all(final > 1000.0), final


def test_exactly_linear_in_f_and_superposes_roll_and_pitch_terms():
    rtol = 1e-12  # relative to each history's peak
    base = farrell1999.run(5, GA_TAS_KT, 0.7e-4, 1.3e-4)
    scaled = farrell1999.run(5, GA_TAS_KT, 3.7 * 0.7e-4, 3.7 * 1.3e-4)
    roll = farrell1999.run(5, GA_TAS_KT, 0.7e-4, 0.0)
    pitch = farrell1999.run(5, GA_TAS_KT, 0.0, 1.3e-4)
    for name in ("psi_x_rad", "psi_y_rad", "verr_north_mps", "verr_east_mps", "error_north_m",
                 "error_east_m"):
        b = getattr(base, name)
        for other, want in ((getattr(scaled, name), 3.7 * b),
                            (getattr(roll, name) + getattr(pitch, name), b)):
            worst = int(np.argmax(np.abs(other - want)))
            assert abs(other[worst] - want[worst]) <= rtol * np.abs(b).max(), (
                f"{name}: worst delta {other[worst] - want[worst]:.3e} at t = "
                f"{base.time_s[worst]} s")
    offset = base.estimated_north_m - base.reference_north_m
    np.testing.assert_allclose(scaled.estimated_north_m - scaled.reference_north_m,
                               3.7 * offset, rtol=0, atol=rtol * np.abs(offset).max())


@pytest.mark.parametrize("f1, f2, grows, small", [(F_MID, 0.0, 0, 1), (0.0, F_MID, 1, 0)])
def test_one_misalignment_term_leaves_the_other_component_ten_times_smaller(f1, f2, grows,
                                                                            small):
    both = _final_ne(farrell1999.run(5, GA_TAS_KT, F_MID, F_MID))
    one = _final_ne(farrell1999.run(5, GA_TAS_KT, f1, f2))
    assert abs(one[small]) * 10.0 <= abs(one[grows]), one
    # the paper: "position errors in one axis was unchanged"
    assert one[grows] == pytest.approx(both[grows], rel=0.02)


def test_first_turn_tilts_by_2f_not_pi_f_and_a_cycle_undoes_it():
    """Appendix A: a pi rotation leaves Delta psi = [-2 f2, 2 f1] (the roll matrix scales the
    pitch term by cos(roll)); turn 3 then reverts the levelling errors to ~0."""
    dt = 0.01
    rel_tol = 3e-3  # the step sum of sin over the turn and the Schuler term
    turn_end = round(60.0 / dt) - 1
    roll_only = farrell1999.run(1, GA_TAS_KT, F_MID, 0.0, dt=dt)
    pitch_only = farrell1999.run(1, GA_TAS_KT, 0.0, F_MID, dt=dt)
    cos_roll = math.cos(pitch_only.roll_rad)
    assert roll_only.psi_y_rad[turn_end] == pytest.approx(2 * F_MID, rel=rel_tol)
    assert abs(roll_only.psi_x_rad[turn_end]) < rel_tol * 2 * F_MID
    assert pitch_only.psi_x_rad[turn_end] == pytest.approx(-2 * F_MID * cos_roll, rel=rel_tol)
    assert abs(pitch_only.psi_y_rad[turn_end]) < rel_tol * 2 * F_MID
    for result in (roll_only, pitch_only):
        # left after a cycle: only the Schuler feedback of the velocity error, < 5 % of 2 f
        assert np.hypot(result.psi_x_rad[-1], result.psi_y_rad[-1]) < 0.05 * 2 * F_MID


def _time_in_leg_s(result: farrell1999.Farrell1999Result) -> np.ndarray:
    """Mid-step time since the current leg began, s."""
    n = result.segment.size
    starts = np.r_[0, np.flatnonzero(np.diff(result.segment)) + 1]
    leg = np.searchsorted(starts, np.arange(n), side="right") - 1
    return (np.arange(n) - starts[leg] + 0.5) * result.dt_s


def _strapdown_error_ne(result: farrell1999.Farrell1999Result, gyro_scale_by_cos_roll: bool,
                        side: int = 1):
    """Nav minus truth from misaligned gyros integrated with exact rotations (flat Earth, no
    Schuler): C_nb_computed = E C_nb with E' = E [(C_nb dw_b) x]; the computed specific force
    E f_n differs from f_n by (E - I) f_n, integrated twice (trapezoid). ``side`` = -1 flies
    the racetrack with left turns (headings and bank negated)."""
    dt, turn_s = result.dt_s, result.turn_s
    seg = result.segment
    k = _time_in_leg_s(result)
    hdg = side * np.select([seg == 1, seg == 2, seg == 3],
                           [np.pi * k / turn_s, np.pi, np.pi * (k / turn_s - 1.0)], 0.0)
    turning = (seg == 1) | (seg == 3)
    roll = side * np.where(turning, abs(result.roll_rad), 0.0)
    C_nb = Rotation.from_euler("ZYX", np.c_[hdg, 0 * hdg, roll]).as_matrix()
    hdg_rate = side * np.where(turning, np.pi / turn_s, 0.0)
    # Appendix A's rate error [f1 H', f2 H', 0], or the project's M w_b with w_b's yaw part
    # H' cos(roll) in a coordinated turn
    scale = np.cos(roll) if gyro_scale_by_cos_roll else 1.0
    dw_b = np.c_[result.f1 * hdg_rate * scale, result.f2 * hdg_rate * scale, 0 * hdg]
    phi_n = np.einsum("kij,kj->ki", C_nb, dw_b) * dt
    f_n = np.einsum("kij,kj->ki", C_nb, np.c_[0 * hdg, 0 * hdg, -9.8 / np.cos(roll)])
    E, da_n = np.eye(3), np.empty_like(f_n)
    for i in range(hdg.size):
        E_mid = E @ Rotation.from_rotvec(phi_n[i] / 2).as_matrix()
        da_n[i] = (E_mid - np.eye(3)) @ f_n[i]
        E = E @ Rotation.from_rotvec(phi_n[i]).as_matrix()
    v = np.cumsum(da_n * dt, axis=0)
    r = np.cumsum((v + np.vstack([np.zeros(3), v[:-1]])) / 2 * dt, axis=0)
    return r[:, :2]


def _assert_matches_direct(result, side=1, rel_tol=0.015):
    port_ne = np.c_[result.error_north_m, result.error_east_m]
    cos_roll = math.cos(result.roll_rad)
    for scaled, want in ((False, port_ne), (True, cos_roll * port_ne)):
        direct = _strapdown_error_ne(result, scaled, side)
        delta = np.abs(want - direct)
        worst = np.unravel_index(np.argmax(delta), delta.shape)
        assert delta[worst] < rel_tol * np.abs(direct).max(), (
            f"gyro scaled by cos(roll) = {scaled}: worst delta {delta[worst]:.2f} m at "
            f"t = {result.time_s[worst[0]]} s, axis {worst[1]}")


@pytest.mark.parametrize("f1, f2", [(F_MID, F_MID), (F_MID, 0.0), (0.0, F_MID)])
def test_errors_are_nav_minus_truth_of_a_direct_misaligned_gyro_integration(f1, f2):
    """One cycle at a fine step: the port's psi formulation and sign against exact rotations.
    The residual is the Schuler term the flat-Earth integration lacks, (W t)^2 / 12 ~ 0.7 %."""
    _assert_matches_direct(farrell1999.run(1, GA_TAS_KT, f1, f2, dt=0.05))


@pytest.mark.parametrize("f1, f2", [(F_MID, 0.0), (0.0, F_MID)])
def test_slow_turns_match_the_direct_integration(f1, f2):
    """A jet-like cycle, 200 kt with 90 s turns (2 deg/s): the turn_s extension against exact
    rotations; 300 s of flat Earth leave (W t)^2 / 12 ~ 1.2 %."""
    _assert_matches_direct(farrell1999.run(1, 200.0, f1, f2, dt=0.05, turn_s=90.0))


@pytest.mark.parametrize("f1, f2", [(F_MID, F_MID), (F_MID, 0.0), (0.0, F_MID)])
def test_left_turns_match_the_direct_integration_of_the_mirrored_flight(f1, f2):
    legs = [(kind, 60.0) for kind in farrell1999.RACETRACK]
    result = farrell1999.run_legs(legs, GA_TAS_KT, f1, f2, dt=0.05, turn="left")
    assert result.roll_rad < 0.0 and result.f2 == f2
    assert result.reference_east_m.min() < 0.0  # the holding side is west of the inbound course
    _assert_matches_direct(result, side=-1)


def test_turn_s_equal_to_tleg_is_the_program_and_run_legs_flies_the_same_cycles():
    program = farrell1999.run(3, GA_TAS_KT, F_MID, 0.5 * F_MID)
    explicit = farrell1999.run(3, GA_TAS_KT, F_MID, 0.5 * F_MID, turn_s=60.0)
    legs = farrell1999.run_legs([(kind, 60.0) for _ in range(3) for kind in farrell1999.RACETRACK],
                                GA_TAS_KT, F_MID, 0.5 * F_MID)
    for other in (explicit, legs):
        np.testing.assert_array_equal(other.error_north_m, program.error_north_m)
        np.testing.assert_array_equal(other.error_east_m, program.error_east_m)
    assert legs.cycles == 3 and legs.reference_north_m.size == program.time_s.size


def test_slow_turns_tilt_by_2f_and_bank_for_their_own_rate():
    """Appendix A's 2 f per 180 deg does not depend on the turn rate; the bank follows
    tan(roll) = V (pi / turn_s) / g, the turn diameter 2 V turn_s / pi, and the path closes."""
    dt, turn_s = 0.01, 110.0
    rel_tol = 3e-3
    result = farrell1999.run(1, 280.0, F_MID, 0.0, dt=dt, turn_s=turn_s)
    turn_end = round(turn_s / dt) - 1
    assert result.psi_y_rad[turn_end] == pytest.approx(2 * F_MID, rel=rel_tol)
    v = result.speed_mps
    assert math.tan(result.roll_rad) == pytest.approx(v * np.pi / turn_s / 9.8, rel=1e-12)
    north, east = result.reference_north_m, result.reference_east_m
    assert east.max() == pytest.approx(2 * v * turn_s / np.pi, rel=1e-9)
    assert abs(north[-1]) < 1e-6 and abs(east[-1]) < 1e-6
    assert np.hypot(np.diff(north), np.diff(east)).max() < v * dt * 1.0001
    assert result.time_s[-1] == pytest.approx(2 * (60.0 + turn_s))


def test_turn_then_straight_toward_north_is_the_mirror_in_time_of_toward_south():
    """Segment 3 then 4 integrates the drift over headings (-pi, 0) instead of (0, pi): the
    tilt, hence every error, changes sign and nothing else."""
    south = farrell1999.run_turn_then_straight(10.0, GA_TAS_KT, F_MID, F_MID)
    north = farrell1999.run_turn_then_straight(10.0, GA_TAS_KT, F_MID, F_MID, toward="north")
    assert set(north.segment.tolist()) == {3, 4}
    np.testing.assert_allclose(north.error_north_m, -south.error_north_m, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(north.error_east_m, -south.error_east_m, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("legs, key", [
    ([(5, 60.0)], "must be one of 1, 2, 3, 4"),
    ([(1, 50.0), (2, 60.0)], "a turn lasts turn_s"),
    ([(1, 60.0), (2, 90.0), (3, 60.0)], "a straight lasts tleg"),
    ([], "at least one"),
])
def test_run_legs_rejects_legs_the_program_cannot_fly(legs, key):
    with pytest.raises(AnalysisError, match=key):
        farrell1999.run_legs(legs, GA_TAS_KT, F_MID, F_MID)


def test_doubling_the_step_gives_consistent_results():
    """INTERPRETATION: "rerun with time step doubled produce consistent results"."""
    rel_tol = 0.05
    one = _final_ne(farrell1999.run(5, GA_TAS_KT, F_MID, F_MID, dt=1.0))
    two = _final_ne(farrell1999.run(5, GA_TAS_KT, F_MID, F_MID, dt=2.0))
    np.testing.assert_allclose(two, one, rtol=rel_tol)


def test_turn_then_ten_minutes_straight_within_15_percent_of_3600_f_g_m2():
    law_m = laws.turn_then_straight_m(F_MID, 10.0)
    result = farrell1999.run_turn_then_straight(10.0, GA_TAS_KT, F_MID, F_MID)
    assert result.time_s[-1] == 660.0
    assert set(result.segment.tolist()) == {1, 2}
    np.testing.assert_allclose(np.abs(_final_ne(result)), law_m, rtol=0.15)


def test_turn_then_twenty_minutes_straight_within_15_percent_of_2fR_1_minus_cos():
    law_m = laws.turn_then_straight_schuler_m(F_MID, 1200.0)
    result = farrell1999.run_turn_then_straight(20.0, GA_TAS_KT, F_MID, F_MID)
    np.testing.assert_allclose(np.abs(_final_ne(result)), law_m, rtol=0.15)


def test_straight_after_the_hold_is_the_free_schuler_motion_from_the_hold_end_state():
    """Wings level on the inbound course there is no drift: north obeys v' = -g psi_y,
    psi_y' = v / R (east: v' = g psi_x, psi_x' = -v / R), whose solution from (r0, v0, a0) is
    r0 + v0 sin(W t) / W + a0 (1 - cos W t) / W^2."""
    atol_m = 0.5  # the program's 1 s step over 12 minutes (the increment is ~230 m)
    hold = farrell1999.run(5, GA_TAS_KT, F_MID, F_MID)
    result = farrell1999.run_hold_then_straight(5, 12.0, GA_TAS_KT, F_MID, F_MID)
    n0 = hold.time_s.size
    np.testing.assert_array_equal(result.error_north_m[:n0], hold.error_north_m)
    np.testing.assert_array_equal(result.error_east_m[:n0], hold.error_east_m)
    w = laws.schuler_rate_rps()
    t = result.time_s[n0 - 1:] - result.time_s[n0 - 1]
    k = n0 - 1
    for r, v, a0 in ((result.error_north_m, result.verr_north_mps, -9.8 * result.psi_y_rad[k]),
                     (result.error_east_m, result.verr_east_mps, 9.8 * result.psi_x_rad[k])):
        want = r[k] + v[k] * np.sin(w * t) / w + a0 * (1.0 - np.cos(w * t)) / w**2
        worst = int(np.argmax(np.abs(r[k:] - want)))
        assert abs(r[k:][worst] - want[worst]) < atol_m, f"worst at {t[worst]} s after the hold"


def test_reference_racetrack_is_closed_continuous_and_of_the_program_geometry():
    result = farrell1999.run(2, GA_TAS_KT, F_MID, F_MID)
    v, tleg = result.speed_mps, result.tleg_s
    north, east = result.reference_north_m, result.reference_east_m
    assert north.size == 4 * 60
    assert (north[-1], east[-1]) == (0.0, 0.0)  # back at the fix
    step_m = np.hypot(np.diff(north), np.diff(east))
    assert step_m.max() < v * result.dt_s * 1.0001  # no jump between legs
    assert east.max() == pytest.approx(2 * v * tleg / np.pi, rel=1e-12)  # turn diameter
    assert north.min() == pytest.approx(-v * tleg - v * tleg / np.pi, rel=1e-4)
    np.testing.assert_allclose(result.estimated_north_m,
                               north - result.error_north_m[-240:], rtol=1e-15)
    # the bank of a 180 deg per leg turn: tan(roll) = V (pi / tleg) / g
    assert math.tan(result.roll_rad) == pytest.approx(v * np.pi / tleg / 9.8, rel=1e-12)


def test_program_speed_conversion_agrees_with_the_exact_knot():
    assert abs(farrell1999.PROGRAM_KT_TO_MPS / KT_TO_MPS - 1.0) < 2e-5


@pytest.mark.parametrize("kwargs, key", [
    ({"cycles": 0}, "cycles"), ({"cycles": 2.5}, "cycles"), ({"speed_kts": -1.0}, "speed_kts"),
    ({"dt": 0.0}, "dt"), ({"dt": 7.0}, "tleg"), ({"f1": math.nan}, "f1"),
    ({"turn_s": -5.0}, "turn_s"), ({"turn_s": 60.5}, "turn_s"),
])
def test_bad_input_names_the_argument(kwargs, key):
    args = {"cycles": 1, "speed_kts": 100.0, "f1": F_MID, "f2": F_MID} | kwargs
    with pytest.raises(AnalysisError, match=key):
        farrell1999.run(**args)


# --- ModelTerms: what the program leaves out -------------------------------------------------

EARTH_RATE = farrell1999.ModelTerms(earth_rate_lat_deg=40.0)


def test_strapdown_drift_is_the_body_yaw_rate():
    """A strapdown gyro senses f times the body yaw rate, cos(roll) times the heading rate in a
    level turn: the first step's tilt (no Schuler term yet) is cos(roll) times the program's."""
    program = farrell1999.run_legs([(1, 60.0)], GA_TAS_KT, F_MID, 0.5 * F_MID)
    body = farrell1999.run_legs([(1, 60.0)], GA_TAS_KT, F_MID, 0.5 * F_MID,
                                terms=farrell1999.ModelTerms(strapdown_drift=True))
    c_roll = math.cos(program.roll_rad)
    for name in ("psi_x_rad", "psi_y_rad"):
        assert getattr(body, name)[0] == pytest.approx(c_roll * getattr(program, name)[0],
                                                       rel=1e-14)


@pytest.mark.parametrize("course_deg", [0.0, 90.0, 225.0])
def test_earth_rate_follows_the_continuous_error_equations_on_the_straight(course_deg):
    """Wings level after the hold (A = (0, 0, -g)), the model with the Earth rate must follow

        psi' = (-v_y, v_x, 0) / R - w_ie x psi,   v' = psi x A - 2 w_ie x (v_x, v_y, 0),  r' = v

    in the model's axes (x along the inbound course), from the hold's end state, integrated
    here by scipy's RK45 (an independent integrator)."""
    from scipy.integrate import solve_ivp

    atol_m = 0.5  # the program's 1 s step over 12 minutes (the increment is ~300 m)
    terms = farrell1999.ModelTerms(earth_rate_lat_deg=40.0, inbound_course_deg=course_deg)
    result = farrell1999.run_hold_then_straight(5, 12.0, GA_TAS_KT, F_MID, F_MID, terms=terms)
    k = farrell1999.run(5, GA_TAS_KT, F_MID, F_MID).time_s.size - 1  # the hold's last step
    lat = math.radians(40.0)
    w_ned = 7.292115e-5 * np.array([math.cos(lat), 0.0, -math.sin(lat)])  # Earth rate
    w = Rotation.from_euler("z", course_deg, degrees=True).inv().apply(w_ned)  # course axes
    g, radius = 9.8, 6378137.0  # the program's constants

    def rates(_, y):
        psi, v = y[:3], np.array([y[3], y[4], 0.0])
        a = np.array([0.0, 0.0, -g])
        dpsi = np.array([-v[1], v[0], 0.0]) / radius - np.cross(w, psi)
        dv = np.cross(psi, a) - np.cross(2.0 * w, v)
        return np.r_[dpsi, dv[:2], v[:2]]

    y0 = [result.psi_x_rad[k], result.psi_y_rad[k], result.psi_z_rad[k],
          result.verr_north_mps[k], result.verr_east_mps[k], result.error_north_m[k],
          result.error_east_m[k]]
    t = result.time_s[k:] - result.time_s[k]
    want = solve_ivp(rates, (0.0, t[-1]), y0, t_eval=t, rtol=1e-10, atol=1e-12).y
    without = farrell1999.run_hold_then_straight(5, 12.0, GA_TAS_KT, F_MID, F_MID)
    for axis, (got, reference) in enumerate(((result.error_north_m, without.error_north_m),
                                             (result.error_east_m, without.error_east_m))):
        delta = np.abs(got[k:] - want[5 + axis])
        worst = int(np.argmax(delta))
        assert delta[worst] < atol_m, f"axis {axis}: worst {delta[worst]:.3f} m at {t[worst]} s"
        assert abs(got[-1] - reference[-1]) > 20 * atol_m  # the Earth rate matters here


def test_earth_rate_has_no_mirror_image():
    with pytest.raises(AnalysisError, match="earth_rate_lat_deg"):
        farrell1999.run_legs([(1, 60.0)], GA_TAS_KT, F_MID, F_MID, turn="left",
                             terms=EARTH_RATE)
