"""The filter's correction step as a plain function of arrays (pyins ``correct`` style), for
analysis and tests; the navigator calls the same kernel inside its sample loop."""

import numpy as np

from imu_emulator.nav import _eskf_kernels as ek


def correct(x: np.ndarray, P: np.ndarray, z: np.ndarray, H: np.ndarray, R: np.ndarray,
            gain_mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kalman correction in Joseph form with a Cholesky solve.

    Parameters
    ----------
    x : (n,) state; P : (n, n) its covariance.
    z : (m,) measurement; H : (m, n) its Jacobian; R : (m, m) its noise covariance.
    gain_mask : (n,) ones (default) for the optimal update; zeros leave those states
        uncorrected (the Joseph form keeps P exact for such a gain).

    Returns
    -------
    x, P : the corrected state and covariance (new arrays).
    nu_std : (m,) standardized innovation L^-1 (z - H x), S = H P H^T + R = L L^T.

    Raises
    ------
    ValueError
        Shapes do not match, or S is not positive definite.
    """
    x, P = np.array(x, dtype=float), np.array(P, dtype=float)
    z, H, R = (np.ascontiguousarray(a, dtype=float) for a in (z, H, R))
    n, m = x.shape[0], z.shape[0]
    if P.shape != (n, n) or H.shape != (m, n) or R.shape != (m, m):
        raise ValueError(f"correct: x {x.shape}, P {P.shape}, z {z.shape}, H {H.shape}, "
                         f"R {R.shape}: need (n,), (n, n), (m,), (m, n), (m, m)")
    mask = np.ones(n) if gain_mask is None else np.asarray(gain_mask, dtype=float)
    nu = np.empty(m)
    if ek.correct(x, P, z, H, R, mask, nu, np.empty(m), np.empty((n, m)), np.empty((m, m)),
                  np.empty((n, max(n, m))), np.empty((n, max(n, m))), np.inf) != ek.APPLIED:
        raise ValueError("correct: innovation covariance H P H^T + R is not positive definite")
    return x, P, nu
