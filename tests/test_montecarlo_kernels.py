"""The Monte Carlo's per-run deterministic IMU kernel against a NumPy reference."""

import numpy as np
import pytest

from imu_emulator.imu._kernels import to_float32_words
from imu_emulator.montecarlo import _kernels

RTOL = 1e-13  # a 3-term dot product in a loop vs einsum: rounding only


@pytest.mark.parametrize(("add", "float32_words"), [(False, False), (True, False), (True, True)])
def test_population_increments_match_einsum(add, float32_words):
    rng = np.random.default_rng(11)
    runs, n = 5, 257
    dtheta, dv = rng.normal(size=(n, 3)) * 1e-3, rng.normal(size=(n, 3)) * 0.1
    A_g, G_g, A_a = (np.eye(3) + rng.normal(size=(runs, 3, 3)) * 1e-3 for _ in range(3))
    bg_dt, ba_dt = rng.normal(size=(runs, 3)) * 1e-7, rng.normal(size=(runs, 3)) * 1e-5
    start_g, start_a = rng.normal(size=(runs, n, 3)), rng.normal(size=(runs, n, 3))
    out_g, out_a = start_g.copy(), start_a.copy()
    _kernels.population_increments(dtheta, dv, A_g, G_g, bg_dt, A_a, ba_dt, add, float32_words,
                                   out_g, out_a)
    ref_g = (np.einsum("rij,kj->rki", A_g, dtheta) + np.einsum("rij,kj->rki", G_g, dv)
             + bg_dt[:, None, :])
    ref_a = np.einsum("rij,kj->rki", A_a, dv) + ba_dt[:, None, :]
    if add:
        ref_g, ref_a = ref_g + start_g, ref_a + start_a
    for got, ref in ((out_g, ref_g), (out_a, ref_a)):
        if float32_words:  # the word kernel itself is checked in tests/test_imu_kernels.py
            assert (got.astype(np.float32) == got).all()
            words = np.array(got)
            for r in range(runs):
                words[r] = ref[r]
                to_float32_words(words[r], np.zeros(3))
            ref = words
        worst = np.unravel_index(np.argmax(np.abs(got - ref)), got.shape)
        np.testing.assert_allclose(got, ref, rtol=RTOL, atol=1e-16,
                                   err_msg=f"worst at (run, sample, axis) {worst}")
