"""The navigator's per-sample loop in numba: mechanization, covariance propagation at its own
rate, GPS and baro corrections at their epochs, closed-loop feedback and output, for one run
(:func:`navigate_run`) or many in parallel (:func:`navigate_runs`, ``prange`` over runs).

All buffers are allocated once per run, before the loop; the loop allocates nothing.

numba's on-disk cache keys a kernel on its own source file only: after editing
``_strapdown_kernels.py`` or ``_eskf_kernels.py``, delete ``imu_emulator/nav/__pycache__`` or
the cached loop keeps running the old code it inlined.
"""

import numpy as np
from numba import njit, prange

from imu_emulator.earth import radii_of_curvature
from imu_emulator.nav._eskf_kernels import (
    APPLIED,
    AUX_OFFSET,
    BA,
    NOT_POSITIVE_DEFINITE,
    R,
    V,
    accumulate_body_terms,
    compensation,
    correct,
    error_transition_integral,
    gps_model,
    inject,
    propagate_covariance,
)
from imu_emulator.nav._strapdown_kernels import quat_dcm_into, strapdown_step

EPOCH_TOL_S = 1e-9
MONITOR_WINDOW_FIXES = 10
"""Fixes of the GPS monitor's window test (the current one and the last applied ones): 10 s at
the 1 Hz default, the NPA time to alert."""


@njit(cache=True)
def _flush(P, s, C, elapsed, sums_C, dv_n_sum, sums_gyro, n_imu, q_diag, arw2, vrw2, A, Phi,
           T, W):
    """Propagate P over the accumulated interval ``elapsed[0]`` and reset the sums."""
    if elapsed[0] <= 0.0:
        return
    error_transition_integral(A, s, elapsed[0], sums_C, dv_n_sum, sums_gyro, n_imu, W)
    propagate_covariance(P, A, C, elapsed[0], q_diag, arw2, vrw2, Phi, T)
    elapsed[0] = 0.0
    sums_C[:, :, :] = 0.0
    dv_n_sum[:] = 0.0
    sums_gyro[:, :] = 0.0


@njit(cache=True)
def navigate_run(s0, aux0, P0, q_diag, arw2, vrw2, n_imu, use_filter, dt_imu, dtheta, dv,
                 gps_idx, gps_tau, gps_z, gps_r, lever_b, baro_idx, baro_tau, baro_z, baro_r,
                 cov_dt, out_idx, nis_gate, reset_idx, reset_state, out_state, out_aux, out_P,
                 out_cov_r, out_gps_used, out_innov, out_gps_applied):
    """Navigate one run.

    Parameters
    ----------
    s0 : (10,) initial nominal state at the first interval's start; aux0 : (19,) initial
        sensor-error and baro-offset estimates (``AUX_SIZE``, layout in
        :mod:`._eskf_kernels`); P0 : (n, n) initial error covariance.
    q_diag : (n,) random-walk PSDs of the error states (zeros on r, v, psi); arw2, vrw2 : (3,)
        gyro and accel white-noise PSDs, rad^2/s and m^2/s^3.
    n_imu : 15, 21 or 27; n = n_imu + 1 (baro offset last). use_filter : False mechanizes only.
    dt_imu : (N,); dtheta, dv : (N, 3) raw increments.
    gps_idx : (k,) sample at whose end fix j is applied, ``gps_tau`` (k,) how long after the fix
        time that is, s; gps_z : (k, 6) lat, lon, alt, v_N, v_E, v_D; gps_r : (6,) variances.
    baro_idx, baro_tau, baro_z (kb,) likewise, baro_r its variance, m^2.
    cov_dt : covariance propagation interval, s. out_idx : (m,) samples whose end is output.
    nis_gate : (2,) a GPS update is rejected (not applied) if its NIS exceeds ``nis_gate[0]``
        or, once ``MONITOR_WINDOW_FIXES - 1`` updates were applied, if its NIS plus theirs
        exceeds ``nis_gate[1]`` (inf: none is).
    reset_idx : sample at whose end the nominal state is set to ``reset_state`` (10,) and the
        sensor-error estimates to zero (the paper's perfect calibration at the coast start);
        -1 for none.
    out_state (m, 10), out_aux (m, 19), out_P (m, n) diagonal of P, out_cov_r (m, 3, 3) its
    position block, out_gps_used (m,) bool,
    out_innov (k, 6) standardized GPS innovations (NaN if S was not positive definite),
    out_gps_applied (k,) bool, the fix passed the innovation test and was applied.
    """
    n = P0.shape[0]
    s = s0.copy()
    aux = aux0.copy()
    P = P0.copy()
    Kg = np.eye(3)
    Ka = np.ones(3)
    compensation(aux, Kg, Ka)
    prev = np.empty(6)
    th = np.empty(3)
    dvc = np.empty(3)
    C = np.empty((3, 3))
    dv_n = np.empty(3)
    w_b = np.empty(3)
    elapsed = np.zeros(1)
    sums_C = np.zeros((3, 3, 3))
    dv_n_sum = np.zeros(3)
    sums_gyro = np.zeros((3, 9))
    A = np.zeros((n, n))
    Phi = np.zeros((n, n))
    T = np.zeros((n, n))
    T2 = np.zeros((n, n))
    W = np.zeros((4, 3, 3))
    dx = np.zeros(n)
    h_pred = np.zeros(6)
    # one measurement buffer for both sensors: GPS uses 6 rows, baro 1
    H = np.zeros((6, n))
    z = np.zeros(6)
    R_gps = np.diag(gps_r)
    R_baro = np.full((1, 1), baro_r)
    # GPS corrects every state; the baro only the vertical channel (height, vertical velocity,
    # the z accelerometer bias, the baro offset), so the horizontal channels stay
    # free-inertial without GPS (an aircraft INS's separate baro-inertial loop)
    all_states = np.ones(n)
    vertical = np.zeros(n)
    vertical[R + 2] = vertical[V + 2] = vertical[BA + 2] = vertical[n_imu] = 1.0
    nu = np.zeros(6)
    work6 = np.zeros(6)
    Kn6 = np.zeros((n, 6))
    L6 = np.zeros((6, 6))
    work9 = np.zeros(9)
    work10 = np.zeros(10)
    v_before = np.zeros(3)
    window = np.zeros(MONITOR_WINDOW_FIXES - 1)  # NIS of the last applied GPS updates (ring)
    window_n, window_i = 0, 0
    gi, bi, oi = 0, 0, 0
    n_gps, n_baro, n_out = gps_idx.shape[0], baro_idx.shape[0], out_idx.shape[0]
    gps_since_output = False
    for k in range(dt_imu.shape[0]):
        dt = dt_imu[k]
        for i in range(3):
            dvc[i] = (dv[k, i] - aux[3 + i] * dt) * Ka[i]
            w_b[i] = dtheta[k, i] - aux[i] * dt
        for i in range(3):
            th[i] = Kg[i, 0] * w_b[0] + Kg[i, 1] * w_b[1] + Kg[i, 2] * w_b[2]
        if k == 0:
            prev[:3] = th
            prev[3:] = dvc
        v_before[:] = s[3:6]
        strapdown_step(s, prev, th, dvc, dt, C, dv_n)
        if k == reset_idx:
            s[:] = reset_state
            aux[:AUX_OFFSET] = 0.0
            compensation(aux, Kg, Ka)
        gps_now = gi < n_gps and gps_idx[gi] == k
        baro_now = bi < n_baro and baro_idx[bi] == k
        out_now = oi < n_out and out_idx[oi] == k
        if use_filter:
            accumulate_body_terms(C, Kg, Ka, th, dvc, dv_n, dt, sums_C, dv_n_sum, sums_gyro,
                                  n_imu)
            elapsed[0] += dt
            if elapsed[0] >= cov_dt - EPOCH_TOL_S or gps_now or baro_now or out_now:
                _flush(P, s, C, elapsed, sums_C, dv_n_sum, sums_gyro, n_imu, q_diag, arw2,
                       vrw2, A, Phi, T, W)
            corrected = False
            while gps_now or baro_now:
                if gps_now:
                    m = 6
                    tau = gps_tau[gi]
                    quat_dcm_into(s[6], s[7], s[8], s[9], C)
                    for i in range(3):
                        w_b[i] = th[i] / dt
                    gps_model(s, C, Kg, w_b, lever_b, n_imu, h_pred, H)
                    r_n, r_e = radii_of_curvature(s[0])
                    # innovation at the fix time: position back by v tau, velocity by a tau
                    z[0] = (gps_z[gi, 0] - h_pred[0]) * (r_n + s[2]) + s[3] * tau
                    z[1] = (gps_z[gi, 1] - h_pred[1]) * (r_e + s[2]) * np.cos(s[0]) \
                        + s[4] * tau
                    z[2] = -(gps_z[gi, 2] - h_pred[2]) + s[5] * tau
                    for i in range(3):
                        z[3 + i] = gps_z[gi, 3 + i] - h_pred[3 + i] \
                            + (s[3 + i] - v_before[i]) / dt * tau
                    Rm = R_gps
                    mask = all_states
                    gate = nis_gate[0]
                    if window_n == window.shape[0]:  # sum over the window <= nis_gate[1]
                        gate = min(gate, nis_gate[1] - window.sum())
                else:
                    m = 1
                    # pressure altitude = h + offset (+ noise); h at the reading time
                    z[0] = baro_z[bi] - (s[2] + s[5] * baro_tau[bi] + aux[AUX_OFFSET])
                    H[0, :] = 0.0
                    H[0, R + 2] = -1.0
                    H[0, n_imu] = 1.0
                    Rm = R_baro
                    mask = vertical
                    gate = np.inf
                result = correct(dx, P, z[:m], H[:m], Rm, mask, nu[:m], work6[:m], Kn6[:, :m],
                                 L6[:m, :m], T, T2, gate)
                ok = result == APPLIED
                if ok:
                    inject(s, aux, dx, n_imu, work9, work10)
                    corrected = True
                if gps_now:
                    for i in range(6):
                        out_innov[gi, i] = np.nan if result == NOT_POSITIVE_DEFINITE else nu[i]
                    out_gps_applied[gi] = ok
                    if ok and window.shape[0] > 0:
                        window[window_i] = np.sum(nu * nu)
                        window_i = (window_i + 1) % window.shape[0]
                        window_n = min(window_n + 1, window.shape[0])
                    gps_since_output = True
                    gi += 1
                else:
                    bi += 1
                gps_now = gi < n_gps and gps_idx[gi] == k
                baro_now = (not gps_now) and bi < n_baro and baro_idx[bi] == k
            if corrected and n_imu > 15:
                compensation(aux, Kg, Ka)
        while oi < n_out and out_idx[oi] == k:
            out_state[oi, :] = s
            out_aux[oi, :] = aux
            for i in range(n):
                out_P[oi, i] = P[i, i]
            out_cov_r[oi, :, :] = P[R:R + 3, R:R + 3]
            out_gps_used[oi] = gps_since_output
            gps_since_output = False
            oi += 1


@njit(cache=True, parallel=True)
def navigate_runs(s0, aux0, P0, q_diag, arw2, vrw2, n_imu, use_filter, dt_imu, dtheta, dv,
                  gps_idx, gps_tau, gps_z, gps_r, lever_b, baro_idx, baro_tau, baro_z, baro_r,
                  cov_dt, out_idx, nis_gate, reset_idx, reset_state, out_state, out_aux,
                  out_P, out_cov_r, out_gps_used, out_innov, out_gps_applied):
    """:func:`navigate_run` over a leading runs axis, in parallel: s0 (runs, 10), aux0
    (runs, 19), dtheta and dv (runs, N, 3), gps_z (runs, k, 6), baro_z (runs, kb) and every
    output with a leading runs axis; the rest is shared."""
    for r in prange(dtheta.shape[0]):
        navigate_run(s0[r], aux0[r], P0, q_diag, arw2, vrw2, n_imu, use_filter, dt_imu,
                     dtheta[r], dv[r], gps_idx, gps_tau, gps_z[r], gps_r, lever_b, baro_idx,
                     baro_tau, baro_z[r], baro_r, cov_dt, out_idx, nis_gate, reset_idx,
                     reset_state, out_state[r], out_aux[r], out_P[r], out_cov_r[r],
                     out_gps_used[r], out_innov[r], out_gps_applied[r])
