"""Integrity over a population (imu_emulator.montecarlo.integrity): the 27-state filter whose
belief is the population's 1-sigma (every gyro cross-axis term N(0, (1e-4)^2)) over one
racetrack cycle of the c172p with GPS withheld over the hold: no MI epoch, P(HMI) with its
Clopper-Pearson interval, and the units' average horizontal NEES under its 95 % upper bound at
every epoch (the filter is not overconfident). It is also under the lower bound (1.2-1.6
against 2 expected over 100 units): the filter is pessimistic. The cause is not established
(a navigation-grade unit carrying the floor's noise, initial errors drawn from P0, read 0.2-1.6
too), so "NEES inside its bounds" is not shown."""

import numpy as np
import pytest

from imu_emulator import scenario as scenario_io
from imu_emulator.flight.session import fly
from imu_emulator.montecarlo.engine import prepare
from imu_emulator.montecarlo.integrity import integrity_monte_carlo
from imu_emulator.montecarlo.population import population_from_config
from imu_emulator.montecarlo.statistics import clopper_pearson

SIGMA = 1e-4
NEES_EPOCH_STEP = 100  # every 10 s of the 10 Hz output: the check is per epoch
CROSS_AXIS = [[0.0, SIGMA, SIGMA], [SIGMA, 0.0, SIGMA], [SIGMA, SIGMA, 0.0]]


@pytest.fixture(scope="module")
def setup():
    s = scenario_io.from_dict({
        "name": "mc-integrity", "seed": 5, "hold": {"cycles": 1},
        "approach": {"minutes_to_fix": 0.5},
        "gps": {"outage": [{"start": "hold_entry", "end": "hold_exit"}]},
        "nav": {"filter": {"states": 27}},
        "montecarlo": {"population": {"gyro": {"misalignment": {
            "dist": "normal", "sigma": CROSS_AXIS}}}}})
    flight = fly(s)
    population = population_from_config(s.montecarlo, s.seed)
    return prepare(s, flight, population), flight, population


def _check(result) -> None:
    p, lo, hi = result.p_hmi_unit()
    pe, elo, ehi = result.p_hmi_epoch()
    nees = result.nees[::NEES_EPOCH_STEP]
    lo_nees, hi_nees = result.nees_bounds()
    print(f"{result.units} units: MI epochs {int(result.misleading.sum())}, P(HMI) per unit "
          f"{p:.3f} [{lo:.3f}, {hi:.3f}], per epoch {pe:.2e} [{elo:.2e}, {ehi:.2e}]; NEES "
          f"{nees.min():.2f}-{nees.max():.2f} in [{lo_nees:.2f}, {hi_nees:.2f}]; max HPE / "
          f"HPL {result.hpe_m.max():.1f} / {result.hpl_m.max():.1f} m")
    assert not result.misleading.any()
    assert (lo, hi) == clopper_pearson(int(result.hazardous.any(axis=1).sum()), result.units)
    assert lo <= p <= hi and elo <= pe <= ehi
    assert np.all(nees <= hi_nees), f"NEES up to {nees.max():.2f} over its bound {hi_nees:.2f}"


def test_twelve_units_bound_their_error(setup):
    _check(integrity_monte_carlo(*setup, runs=12))


@pytest.mark.slow
def test_hundred_units_bound_their_error(setup):
    _check(integrity_monte_carlo(*setup, runs=100))
