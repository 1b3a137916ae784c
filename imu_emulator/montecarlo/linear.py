"""The linear risk engine's map: the nav error over the outage as a linear function of the
population's standard draws, built from a few navigations of the full engine over one flight.

The full engine is linear in the IMU's error terms (the coast error is the response of the
INS error equations, linear to first order, to the sensor errors; measured R^2 = 1.0000 over
a 1000-unit population of the default hold), so for the horizontal error at every outage
output row k,

    e_k(z, n) = m_k + J_k z + n_k

with z the unit's standard draws of the varying elements (N(0, 1) for ``normal``, U(-1, 1)
for ``uniform``: element value = center + spread z), m_k the error of the center unit (every
term at its population center, the scenario's other terms, the scenario's one GPS, baro and
initial-state draw), and n_k the part driven by the IMU's random processes.

- **Sensitivity** J_k,j: central differences on the full engine, one navigation at z_j = +1
  and one at z_j = -1, (e(+1) - e(-1)) / 2 (exact for a linear error; the second difference
  (e(+1) + e(-1) - 2 m) / 2, reported as ``curvature_m``, is the quadratic part at 1 sigma).
- **Noise**: the IMU's random processes (ARW/VRW, Gauss-Markov bias instability, rate random
  walks) are navigated by the full engine itself over ``noise_runs`` realizations of the
  center unit; n^(i) = e^(i) - m are zero-mean draws of the noise-driven error at every row,
  jointly over the rows, and the noise part is represented by the columns n^(i) / sqrt(K) with
  K standard normal draws: a Gaussian with the ensemble covariance (1/K) sum n n^T at every
  row and between rows (the covariance is known to mean zero, so no mean is subtracted). This
  is the navigator's own propagation of the noise, not a separate covariance model: it
  includes whatever the filter does with GPS before the outage. Its covariance is a sample
  estimate: relative standard error sqrt(2 / K) on a variance. GPS, baro and initial-state
  noise are the scenario's single draw shared by every unit (as in the full engine's
  population), so they are part of m.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np

from imu_emulator.montecarlo.engine import Shared, batch_imu, outage_north_east
from imu_emulator.montecarlo.population import Population, run_models
from imu_emulator.nav import navigate_batch

NOISE_RUNS = 64  # realizations of the random processes (variance to sqrt(2/64) = 18%)
NOISE_RUN_OFFSET = 1 << 40  # run indices of the noise ensemble, apart from any Monte Carlo's
BATCH_RUNS = 16  # navigations held at once (6 MB of increments each for the default hold)


@dataclass(frozen=True)
class LinearMap:
    """e_k = center_k + J_k z + noise_k x over the outage rows (module docstring).

    Attributes
    ----------
    time_s : (w,) outage output times, s; ``end_row`` the row of the outage end.
    center : (w, 2) north, east error of the center unit, m.
    J : (w, 2, D) error per standard draw of each varying element, m.
    names : (D,) element names (``gyro.misalignment[0][2]``); dists (D,) ``normal`` or
        ``uniform``.
    noise : (w, 2, K) noise columns (K standard normal draws), m; K = 0 without random
        processes.
    curvature_m : (D,) largest |e(+1) + e(-1) - 2 m| / 2 over the rows, m.
    navigations : full-engine navigations it took.
    """

    time_s: np.ndarray
    end_row: int
    center: np.ndarray
    J: np.ndarray
    names: tuple[str, ...]
    dists: tuple[str, ...]
    noise: np.ndarray
    curvature_m: np.ndarray
    navigations: int

    @property
    def all_normal(self) -> bool:
        """Every varying element normal: each epoch's error is a 2-D Gaussian."""
        return all(d == "normal" for d in self.dists)

    def errors(self, z: np.ndarray, x: np.ndarray | None = None) -> np.ndarray:
        """(B, w, 2) errors of units with standard draws z (B, D) and noise draws x (B, K)."""
        e = self.center + np.einsum("wcd,bd->bwc", self.J, z)
        return e if x is None else e + np.einsum("wck,bk->bwc", self.noise, x)

    def covariance(self, row: int) -> np.ndarray:
        """(2, 2) covariance of the error at a row when every element is normal, m^2."""
        J, n = self.J[row], self.noise[row]
        return J @ J.T + n @ n.T


def _element_slots(population: Population) -> list[tuple[str, tuple[int, ...], str, str]]:
    """(term, index, name, dist) of every varying element, in the population's order."""
    out = []
    for t in population.terms:
        for index, name in zip(zip(*np.nonzero(t.varying), strict=True), t.element_names(),
                               strict=True):
            out.append((t.term, tuple(int(i) for i in index), name, t.dist))
    return out


def unit_values(population: Population, z: np.ndarray) -> dict[str, np.ndarray]:
    """Term -> (B, *shape) values of units with standard draws z (B, D) over the varying
    elements (:func:`_element_slots` order); the others at their centers."""
    slots = _element_slots(population)
    out = {t.term: np.broadcast_to(t.center, (len(z), *t.center.shape)).copy()
           for t in population.terms}
    for j, (term, index, _, _) in enumerate(slots):
        spread = population.term(term).spread[index]
        out[term][(slice(None), *index)] += spread * z[:, j]
    return out


def outage_errors(shared: Shared, values: dict[str, np.ndarray], count: int,
                  runs: np.ndarray | None = None) -> np.ndarray:
    """(B, w, 2) north, east error over the outage rows of ``count`` units (term values
    ``values``, (B, *shape)) navigated by the full engine; ``runs`` (B,) seed their random
    processes (None: navigated without them)."""
    s = shared if runs is not None else dataclasses.replace(shared, noise_model=None)
    runs = np.arange(count) if runs is None else runs
    out = []
    for i in range(0, count, BATCH_RUNS):
        part = slice(i, min(count, i + BATCH_RUNS))
        chunk = {k: v[part] for k, v in values.items()}
        models = run_models(s.scenario.imu, chunk, len(runs[part]))
        imu = batch_imu(s, runs[part], models)
        navs = navigate_batch(imu, [s.gps], [s.baro], [s.init], s.scenario.nav, s.sigmas,
                              use_filter=s.use_filter)
        out.append(np.stack(outage_north_east(s, navs), axis=2))
    return np.concatenate(out)


def linear_map(shared: Shared, population: Population, *, noise_runs: int = NOISE_RUNS
               ) -> LinearMap:
    """The map of ``population`` over the prepared flight (module docstring): 1 + 2 D
    navigations, plus ``noise_runs`` if the IMU has random processes."""
    slots = _element_slots(population)
    D = len(slots)
    z = np.zeros((1 + 2 * D, D))
    for j in range(D):
        z[1 + 2 * j, j], z[2 + 2 * j, j] = 1.0, -1.0
    e = outage_errors(shared, unit_values(population, z), len(z))
    center, plus, minus = e[0], e[1::2], e[2::2]
    J = np.moveaxis(0.5 * (plus - minus), 0, 2) if D else np.zeros((*center.shape, 0))
    curvature = (np.abs(0.5 * (plus + minus) - center).max(axis=(1, 2)) if D
                 else np.zeros(0))
    navigations = len(z)
    if shared.noise_model is not None and noise_runs > 0:
        runs = NOISE_RUN_OFFSET + np.arange(noise_runs)
        centers = unit_values(population, np.zeros((noise_runs, D)))
        n = outage_errors(shared, centers, noise_runs, runs) - center
        noise = np.moveaxis(n, 0, 2) / np.sqrt(noise_runs)
        navigations += noise_runs
    else:
        noise = np.zeros((*center.shape, 0))
    return LinearMap(time_s=shared.out_time_s[shared.rows], end_row=shared.end_row,
                     center=center, J=J, names=tuple(s[2] for s in slots),
                     dists=tuple(s[3] for s in slots), noise=noise, curvature_m=curvature,
                     navigations=navigations)


__all__ = ["LinearMap", "linear_map", "outage_errors", "unit_values"]
