"""The 2-D Gaussian tail against its closed forms (Rayleigh, Rice through the noncentral
chi-square), and directional importance sampling against exact answers: unbiased (the mean of
many independent small estimates), its 95% interval covering, the largest error over epochs,
and conditioning on uniform terms."""

import math

import numpy as np
import pytest
from scipy import integrate, special, stats

from imu_emulator.montecarlo.tail import (
    chi2_tail,
    critical_radii,
    directional_estimate,
    directional_tail,
    gaussian_tail,
    unit_directions,
)

REL_TOL = 1e-8  # exact integration vs closed form, relative


def rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


@pytest.mark.parametrize("risk", [1e-2, 1e-5, 1e-7, 1e-12])
def test_circular_zero_mean_is_rayleigh(risk):
    sigma = 120.0
    r = sigma * math.sqrt(-2.0 * math.log(risk))  # Rayleigh: P(|e| > r) = exp(-r^2 / 2 s^2)
    p = gaussian_tail(np.zeros(2), sigma**2 * np.eye(2), r)
    assert p.probability == pytest.approx(risk, rel=REL_TOL)
    assert p.lower <= risk <= p.upper or abs(p.probability - risk) < REL_TOL * risk


@pytest.mark.parametrize(("offset_sigmas", "r_sigmas"), [(1.0, 3.0), (3.0, 7.0), (5.0, 10.0),
                                                         (2.0, 1.0)])
def test_circular_offset_is_rice(offset_sigmas, r_sigmas):
    """Rice: |e|^2 / s^2 is noncentral chi-square, 2 dof, noncentrality |m|^2 / s^2."""
    sigma = 50.0
    mean = rotation(0.7) @ np.array([offset_sigmas * sigma, 0.0])
    expected = stats.ncx2.sf(r_sigmas**2, 2, offset_sigmas**2)
    p = gaussian_tail(mean, sigma**2 * np.eye(2), r_sigmas * sigma)
    assert p.probability == pytest.approx(expected, rel=1e-7)
    assert p.upper - p.lower <= 1e-8 * p.probability


def test_line_gaussian_is_the_one_dimensional_tail():
    """Rank one (one term): e = m + s z a, P(|e| > r) = P(|m1 + s z| > sqrt(r^2 - m2^2))."""
    a = rotation(0.3) @ np.array([1.0, 0.0])
    m = np.array([30.0, -40.0])
    s, r = 100.0, 556.0
    m1, m2 = a @ m, a[0] * m[1] - a[1] * m[0]
    c = math.sqrt(r * r - m2 * m2)
    expected = special.ndtr((m1 - c) / s) + special.ndtr((-c - m1) / s)
    assert gaussian_tail(m, s**2 * np.outer(a, a), r).probability == pytest.approx(
        expected, rel=1e-12)


def test_elliptic_against_direct_integration():
    """An elongated, offset Gaussian: the principal-axes integral against scipy's dblquad of
    the density over the outside of the disc (in polar coordinates, r to a far radius)."""
    cov = rotation(0.4) @ np.diag([180.0**2, 60.0**2]) @ rotation(0.4).T
    mean, r = np.array([100.0, 50.0]), 556.0
    inv, det = np.linalg.inv(cov), np.linalg.det(cov)

    def density(rho, a):
        d = np.array([rho * math.cos(a), rho * math.sin(a)]) - mean
        return rho * math.exp(-0.5 * d @ inv @ d) / (2.0 * math.pi * math.sqrt(det))

    expected, _ = integrate.dblquad(density, 0.0, 2.0 * math.pi, r, 5000.0, epsabs=0.0,
                                    epsrel=1e-9)
    assert gaussian_tail(mean, cov, r).probability == pytest.approx(expected, rel=1e-6)


def elliptic_case():
    """e = m + J z, z ~ N(0, I_4), at one epoch: exact answer ~2e-9."""
    J = np.array([[[80.0, 20.0, -10.0, 5.0], [10.0, 40.0, 25.0, -5.0]]])  # (1, 2, 4)
    m = np.array([[60.0, -30.0]])
    return m, J, 556.0


def test_directional_estimate_covers_the_exact_tail():
    m, J, r = elliptic_case()
    exact = gaussian_tail(m[0], J[0] @ J[0].T, r).probability
    assert 1e-10 < exact < 1e-7
    u = unit_directions(np.random.default_rng(3), 4000, 4)
    est = directional_estimate(chi2_tail(critical_radii(m, J, u, r), 4))
    assert est.lower <= exact <= est.upper
    reduced = directional_tail(m, J, r, np.random.default_rng(3), 4000)  # rank 2: 2-D sampler
    assert reduced.lower <= exact <= reduced.upper
    assert reduced.upper - reduced.lower < 0.05 * exact < est.upper - est.lower


def test_directional_estimator_is_unbiased():
    """The mean of 400 independent 25-direction estimates is within 4 of its standard errors
    of the exact answer, and their spread is the one the intervals claim."""
    m, J, r = elliptic_case()
    exact = gaussian_tail(m[0], J[0] @ J[0].T, r).probability
    rng = np.random.default_rng(11)
    estimates = np.array([directional_estimate(chi2_tail(critical_radii(
        m, J, unit_directions(rng, 25, 4), r), 4)) .probability for _ in range(400)])
    se = estimates.std(ddof=1) / math.sqrt(estimates.size)
    assert abs(estimates.mean() - exact) < 4.0 * se
    assert se < 0.1 * exact  # 10,000 directions in all


def test_largest_error_over_epochs():
    """Two epochs, the second twice the first: the largest error is the second's, exactly."""
    m, J, r = elliptic_case()
    m2, J2 = np.concatenate([m, 2.0 * m]), np.concatenate([J, 2.0 * J])
    exact = gaussian_tail(2.0 * m[0], 4.0 * J[0] @ J[0].T, r).probability
    u = unit_directions(np.random.default_rng(5), 4000, 4)
    est = directional_estimate(chi2_tail(critical_radii(m2, J2, u, r), 4))
    assert est.lower <= exact <= est.upper


def test_conditioning_on_a_uniform_term():
    """North N(0, s^2), east b v with v ~ U(-1, 1): P = integral of the normal tail outside
    sqrt(r^2 - (b v)^2) over v, by quad; directional sampling on the normal term with v drawn
    plainly (one v per direction) covers it."""
    s, b, r = 150.0, 400.0, 556.0

    def tail_at(v):
        c = math.sqrt(r * r - (b * v) ** 2)
        return 2.0 * special.ndtr(-c / s) / 2.0  # density of v is 1/2 on (-1, 1)

    expected, _ = integrate.quad(tail_at, -1.0, 1.0, epsabs=0.0, epsrel=1e-10)
    rng = np.random.default_rng(8)
    n = 20000
    u = unit_directions(rng, n, 1)  # +-1
    v = rng.uniform(-1.0, 1.0, (n, 1))
    J, J_cond = np.array([[[s], [0.0]]]), np.array([[[0.0], [b]]])
    est = directional_estimate(chi2_tail(critical_radii(np.zeros((1, 2)), J, u, r, J_cond, v),
                                         1))
    assert est.lower <= expected <= est.upper


def test_critical_radius_is_the_crossing():
    """rho* puts the error exactly on the circle: |m + rho* J u| = r, at the epoch that
    crosses first."""
    m, J, r = elliptic_case()
    u = unit_directions(np.random.default_rng(1), 50, 4)
    rho = critical_radii(m, J, u, r)
    e = m[0] + rho[:, None] * (u @ J[0].T)
    np.testing.assert_allclose(np.linalg.norm(e, axis=1), r, rtol=1e-12)
    assert np.all(critical_radii(np.array([[600.0, 0.0]]), J, u, r) == 0.0)


def test_nothing_normal_varies():
    """Only a uniform term: P(|b v| > r) = 1 - r / b for v ~ U(-1, 1), sampled plainly."""
    b, r = 800.0, 556.0
    rng = np.random.default_rng(4)
    n = 20000
    est = directional_tail(np.zeros((1, 2)), np.zeros((1, 2, 0)), r, rng, n,
                           np.array([[[b], [0.0]]]), rng.uniform(-1.0, 1.0, (n, 1)))
    assert est.lower <= 1.0 - r / b <= est.upper
