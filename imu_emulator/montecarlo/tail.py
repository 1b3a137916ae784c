"""Tail probabilities of a horizontal error that is linear in its error terms: P(|e| > r).

The error e (north, east) is ``m + J z`` with z standard draws (:mod:`.linear`). Two answers:

- **Exact, every term normal**: e ~ N(m, C), C = J J^T, a 2-D Gaussian. In its principal axes
  (C = R diag(s1^2, s2^2) R^T, R^T m = (m1, m2)),

      P(|e| > r) = P(|x1| >= r) + integral_{-r}^{r} phi_1(x1) P(|x2| > sqrt(r^2 - x1^2)) dx1

  with phi_1 the N(m1, s1^2) density and the inner probability two normal tails (scipy's
  ``ndtr``, accurate far out in the tail). The substitution x1 = r sin(a) makes the integrand
  smooth on (-pi/2, pi/2) (the square root's derivative is singular at x1 = +-r), and
  ``scipy.integrate.quad`` returns its absolute error estimate beside the value. Closed forms
  for the circular case: Rayleigh P = exp(-r^2 / 2 s^2) at m = 0, Rice (Marcum Q) otherwise.
- **Directional importance sampling** (Ditlevsen & Madsen 1996, "Structural Reliability
  Methods", ch. 9; Bjerager 1988): for z ~ N(0, I_D) write z = rho u, u uniform on the unit
  sphere, rho^2 ~ chi^2_D independent of u. Along u, e(rho) = m + rho J u leaves the disc of
  radius r at one rho*(u) (|m| < r: the quadratic |m + rho a|^2 = r^2 has one positive root),
  so

      P(|e| > r) = E_u[ P(chi^2_D > rho*(u)^2) ],

  an unbiased estimator whose every sample is an exact conditional probability: at 1e-7 a few
  thousand directions give a few percent. The same holds for the largest error over many
  epochs (rho* the smallest over the epochs of each epoch's root), and, by conditioning, with
  non-normal terms (uniform bounds, noise draws) sampled plainly and added to m. The 95%
  interval is the normal one of the mean, +-1.96 standard errors.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy import integrate, special, stats

from imu_emulator.montecarlo import _risk_kernels

Z95 = 1.959963984540054  # two-sided 95% normal quantile
QUAD_EPSREL = 1e-10
RANK_TOLERANCE = 1e-12  # s2 / s1 below this: the Gaussian lies on a line
RANK_FRACTION = 0.05  # directional sampling in the singular directions above this share


@dataclass(frozen=True)
class TailProbability:
    """P(|e| > r) with its uncertainty.

    Attributes
    ----------
    probability : the estimate.
    lower, upper : exact: value -+ the integration error bound; sampled: the 95% interval.
    method : ``"exact"`` (2-D Gaussian integration), ``"directional"`` (sampled) or
        ``"importance"`` (the full engine's units, :mod:`.risk`).
    samples : directions or units sampled (0 for exact).
    """

    probability: float
    lower: float
    upper: float
    method: str
    samples: int = 0

    def text(self) -> str:
        kind = {"exact": "integration error bound",
                "directional": f"95%, {self.samples} directions"}.get(
                    self.method, f"95%, {self.samples} units")
        return f"{self.probability:.4g} [{self.lower:.4g}, {self.upper:.4g}] ({kind})"


def _two_sided_normal_tail(c: np.ndarray | float, mean: float, sigma: float):
    """P(|x| > c) for x ~ N(mean, sigma^2), as two tails (no cancellation)."""
    return special.ndtr((mean - c) / sigma) + special.ndtr((-c - mean) / sigma)


def gaussian_tail(mean: np.ndarray, cov: np.ndarray, r: float) -> TailProbability:
    """Exact P(|e| > r) for e ~ N(mean, cov) in 2-D (module docstring).

    Parameters
    ----------
    mean : (2,) m.  cov : (2, 2) symmetric positive semi-definite, m^2.  r : radius, m.
    """
    mean, cov = np.asarray(mean, dtype=float), np.asarray(cov, dtype=float)
    if not (r > 0.0 and mean.shape == (2,) and cov.shape == (2, 2)):
        raise ValueError(f"gaussian_tail: r = {r}, mean {mean.shape}, cov {cov.shape}: need "
                         "r > 0, mean (2,), cov (2, 2)")
    var, R = np.linalg.eigh(0.5 * (cov + cov.T))  # ascending: var[1] is the major axis
    s1, s2 = math.sqrt(max(var[1], 0.0)), math.sqrt(max(var[0], 0.0))
    m1, m2 = R[:, 1] @ mean, R[:, 0] @ mean
    if s1 == 0.0:  # nothing varies
        p = float(math.hypot(m1, m2) > r)
        return TailProbability(p, p, p, "exact")
    if s2 <= RANK_TOLERANCE * s1:  # on the line x2 = m2: |x1| > sqrt(r^2 - m2^2)
        if abs(m2) >= r:
            return TailProbability(1.0, 1.0, 1.0, "exact")
        p = float(_two_sided_normal_tail(math.sqrt(r * r - m2 * m2), m1, s1))
        return TailProbability(p, p, p, "exact")

    def integrand(a: float) -> float:  # x1 = r sin a, dx1 = r cos a da
        x1, c = r * math.sin(a), r * math.cos(a)
        density = math.exp(-0.5 * ((x1 - m1) / s1) ** 2) / (s1 * math.sqrt(2.0 * math.pi))
        return density * float(_two_sided_normal_tail(c, m2, s2)) * c

    outside = float(_two_sided_normal_tail(r, m1, s1))
    inside, err = integrate.quad(integrand, -0.5 * math.pi, 0.5 * math.pi, epsabs=0.0,
                                 epsrel=QUAD_EPSREL, limit=200)
    p = outside + inside
    return TailProbability(p, max(p - err, 0.0), p + err, "exact")


def unit_directions(rng: np.random.Generator, count: int, dims: int) -> np.ndarray:
    """(count, dims) directions uniform on the unit sphere (normalized standard normals)."""
    g = rng.standard_normal((count, dims))
    return g / np.linalg.norm(g, axis=1, keepdims=True)


def critical_radii(m: np.ndarray, J: np.ndarray, u: np.ndarray, r: float,
                   J_cond: np.ndarray | None = None, v: np.ndarray | None = None
                   ) -> np.ndarray:
    """rho*(u) per direction: the smallest rho >= 0 at which the largest error over the epochs,
    max_k |m_k + J_cond,k v + rho J_k u|, reaches r (0 if already there at rho = 0, inf if
    never).

    Parameters
    ----------
    m : (w, 2) errors of the center unit, m.  J : (w, 2, D) error per standard draw, m.
    u : (N, D) directions.  r : radius, m.
    J_cond, v : (w, 2, C) error per conditioned draw and (N, C) the draws of each direction
        (terms sampled plainly, :func:`directional_estimate`), or None.
    """
    w, N = len(m), len(u)
    if J_cond is None:
        J_cond, v = np.zeros((w, 2, 0)), np.zeros((N, 0))
    # rows by increasing lower bound of their root, (r - |m_k|) / |J_k|_2 (any unit u has
    # |J_k u| <= |J_k|_2), so the kernel stops at the first row that cannot cross first;
    # conditioned terms move m_k by an amount the bound does not know: no stopping then
    if J_cond.shape[2] == 0:
        lower = (r - np.linalg.norm(m, axis=1)) / np.maximum(_spectral_norms(J), 1e-300)
    else:
        lower = np.full(w, -np.inf)
    order = np.argsort(lower, kind="stable")
    out = np.empty(N)
    _risk_kernels.critical_radii(*(np.ascontiguousarray(x, dtype=float) for x in (
        m[order], J[order], u, J_cond[order], v)), float(r), lower[order], out)
    return out


def _spectral_norms(J: np.ndarray) -> np.ndarray:
    """(w,) largest singular value of each (2, D) J_k: the root of the larger eigenvalue of
    the 2x2 J_k J_k^T."""
    G = np.einsum("wid,wjd->wij", J, J)
    half_trace = 0.5 * (G[:, 0, 0] + G[:, 1, 1])
    det = G[:, 0, 0] * G[:, 1, 1] - G[:, 0, 1] ** 2
    return np.sqrt(half_trace + np.sqrt(np.maximum(half_trace**2 - det, 0.0)))


def chi2_tail(rho: np.ndarray, dims: int) -> np.ndarray:
    """P(chi^2_dims > rho^2) (1 at rho = 0, 0 at rho = inf)."""
    return stats.chi2.sf(np.square(rho), dims)


def directional_estimate(conditional: np.ndarray, *, paired: bool = False
                         ) -> TailProbability:
    """Mean of per-direction conditional probabilities with its 95% normal interval.

    ``paired``: samples 2i and 2i + 1 come from neighbouring strata (:func:`_directions`);
    the variance of the mean is then estimated from the pair differences, sum (f_2i -
    f_2i+1)^2 / N^2 (the collapsed-strata estimator, Cochran 1977 sec. 5A.12: biased upward
    by the strata's mean differences, so conservative), else as independent samples.
    """
    n = conditional.size
    p = float(np.mean(conditional))
    if paired and n >= 4:
        pairs = conditional[:n - n % 2].reshape(-1, 2)
        se = float(np.sqrt(np.sum((pairs[:, 0] - pairs[:, 1]) ** 2)) / n)
    else:
        se = float(np.std(conditional, ddof=1) / math.sqrt(n)) if n > 1 else math.inf
    return TailProbability(p, max(p - Z95 * se, 0.0), p + Z95 * se, "directional", n)


def _directions(rng: np.random.Generator, count: int, dims: int) -> np.ndarray:
    """Directions for the sampler: +-1 in one dimension, stratified angles (one uniform draw
    in each of ``count`` equal sectors) in two, uniform on the sphere above."""
    if dims == 1:
        return np.where(np.arange(count) % 2 == 0, 1.0, -1.0)[:, None]
    if dims == 2:
        a = 2.0 * math.pi * (np.arange(count) + rng.uniform(size=count)) / count
        return np.column_stack([np.cos(a), np.sin(a)])
    return unit_directions(rng, count, dims)


def principal_axes(J: np.ndarray) -> tuple[np.ndarray, int]:
    """(D, D) right singular vectors of the stacked J (w, 2, D) (columns, by decreasing
    singular value) and q, how many have a singular value above :data:`RANK_FRACTION` of the
    largest (at least 1)."""
    w, _, D = J.shape
    # eigenvectors of the (D, D) Gram matrix J^T J: the right singular vectors without the
    # (2w, 2w) left ones (24,000 rows over a 20-min outage at 10 Hz)
    flat = J.reshape(2 * w, D)
    lam, V = np.linalg.eigh(flat.T @ flat)
    order = np.argsort(lam)[::-1]
    s = np.sqrt(np.maximum(lam[order], 0.0))
    return V[:, order], max(1, int(np.count_nonzero(s > RANK_FRACTION * s[0])))


def directional_tail(m: np.ndarray, J: np.ndarray, r: float, rng: np.random.Generator,
                     count: int, J_cond: np.ndarray | None = None,
                     v: np.ndarray | None = None) -> TailProbability:
    """P(max over epochs |m_k + J_k z + J_cond,k v| > r), z ~ N(0, I_D), v the given plain
    draws (one row per direction), by directional sampling (module docstring).

    z is first rotated onto the right singular vectors of the stacked J (a rotation leaves
    N(0, I) unchanged): the directions are sampled in the q leading ones (singular value
    above :data:`RANK_FRACTION` of the largest), the rest are drawn plainly with v, so a rank-2
    epoch costs a 2-D sampler. The interval assumes independent directions (conservative for
    the stratified 1-D and 2-D ones).
    """
    if J.shape[2] == 0:  # nothing normal varies: the conditioned draws alone, plainly
        J = np.zeros((*J.shape[:2], 1))
    V, q = principal_axes(J)
    J_dir, J_rest = J @ V[:, :q], J @ V[:, q:]
    rest = rng.standard_normal((count, J_rest.shape[2]))
    if J_cond is not None:
        J_rest, rest = np.concatenate([J_rest, J_cond], axis=2), np.hstack([rest, v])
    rho = critical_radii(m, J_dir, _directions(rng, count, q), r, J_rest, rest)
    return directional_estimate(chi2_tail(rho, q), paired=q <= 2)


__all__ = ["TailProbability", "chi2_tail", "critical_radii", "directional_estimate",
           "directional_tail", "gaussian_tail", "principal_axes",
           "unit_directions"]
