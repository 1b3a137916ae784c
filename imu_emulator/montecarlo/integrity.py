"""Integrity over a population of units: every unit navigated by the filter (whole
NavSolutions, :func:`imu_emulator.nav.navigate_batch`), its coast epochs judged against the
filter's own protection level (:mod:`imu_emulator.nav.integrity`), and P(HMI) per unit (a unit
with at least one HMI epoch) and per epoch, each with its Clopper-Pearson interval; the
horizontal NEES e^T P_NE^-1 e averaged over the units at each coast epoch, whose 95 % bounds
for u units are chi2.ppf([0.025, 0.975], 2 u) / u (Bar-Shalom et al. 2001 sec. 5.4).

The belief is the engine's: the filter assumes the population's RMS terms
(:func:`imu_emulator.montecarlo.engine.prepare`), so a consistent filter is one whose HPL
bounds HPE at the integrity risk and whose average NEES stays inside its bounds.
"""

from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from imu_emulator.flight.flown import Flight
from imu_emulator.montecarlo.engine import Shared, batch_imu, outage_north_east
from imu_emulator.montecarlo.population import Population, run_models
from imu_emulator.montecarlo.statistics import clopper_pearson
from imu_emulator.nav import navigate_batch
from imu_emulator.nav.integrity import integrity_epochs


@dataclass(frozen=True)
class IntegrityMonteCarlo:
    """Per unit and coast epoch (u, w): true horizontal error ``hpe_m``, ``hpl_m``, the flags;
    ``nees`` (w,) the units' average horizontal NEES."""

    hpe_m: np.ndarray
    hpl_m: np.ndarray
    misleading: np.ndarray
    hazardous: np.ndarray
    nees: np.ndarray

    @property
    def units(self) -> int:
        return self.hpe_m.shape[0]

    def p_hmi_unit(self) -> tuple[float, float, float]:
        """(estimate, lower, upper): units with an HMI epoch over units."""
        k = int(self.hazardous.any(axis=1).sum())
        return (k / self.units, *clopper_pearson(k, self.units))

    def p_hmi_epoch(self) -> tuple[float, float, float]:
        """(estimate, lower, upper): HMI epochs over all coast epochs of all units (epochs of
        one unit are correlated, so the interval is optimistic)."""
        k, n = int(self.hazardous.sum()), self.hazardous.size
        return (k / n, *clopper_pearson(k, n))

    def nees_bounds(self) -> tuple[float, float]:
        lo, hi = chi2.ppf([0.025, 0.975], 2 * self.units) / self.units
        return float(lo), float(hi)


def integrity_monte_carlo(shared: Shared, flight: Flight, population: Population, runs: int,
                          batch: int = 8) -> IntegrityMonteCarlo:
    """Navigate units 0 .. runs-1 of ``population`` over the flight, ``batch`` at a time."""
    s = shared.scenario
    c = s.containment
    parts = []
    for start in range(0, runs, batch):
        ids = np.arange(start, min(start + batch, runs))
        values = population.draw(ids)
        imu = batch_imu(shared, ids, run_models(s.imu, values, len(ids)))
        navs = navigate_batch(imu, [shared.gps], [shared.baro], [shared.init], s.nav,
                              shared.sigmas, use_filter=True, truth=flight.truth)
        north, east = outage_north_east(shared, navs)
        cov = np.stack([nav.cov_r_n[shared.rows] for nav in navs])  # (B, w, 3, 3)
        for b in range(len(ids)):
            epochs = integrity_epochs(shared.out_time_s[shared.rows], cov[b],
                                      np.hypot(north[b], east[b]), np.zeros_like(north[b]),
                                      integrity_risk=c.integrity_risk, hal_m=c.hal_m,
                                      val_m=c.val_m)
            e = np.stack([north[b], east[b]], axis=1)
            nees = np.einsum("wi,wi->w", e, np.linalg.solve(cov[b][:, :2, :2], e[..., None])[
                ..., 0])
            parts.append((epochs.hpe_m, epochs.hpl_m, epochs.misleading, epochs.hazardous,
                          nees))
    hpe, hpl, mi, hmi, nees = (np.stack(x) for x in zip(*parts, strict=True))
    return IntegrityMonteCarlo(hpe_m=hpe, hpl_m=hpl, misleading=mi, hazardous=hmi,
                               nees=nees.mean(axis=0))
