"""The navigator's array layouts are defined once (imu_emulator.nav.layout) and every user
agrees with them: the state module's table and slices, NavState's packing, and the kernels
that write the estimates (inject) and read them (compensation)."""

import re

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from imu_emulator.nav import _eskf_kernels as ek
from imu_emulator.nav import layout, state

BLOCKS = (("dr_n", layout.R, 3), ("dv_n", layout.V, 3), ("psi", layout.PSI, 3),
          ("gyro_bias", layout.BG, 3), ("accel_bias", layout.BA, 3),
          ("gyro_scale_factor", layout.SG, 3), ("accel_scale_factor", layout.SA, 3),
          ("gyro_misalignment", layout.MG, 6))


def test_error_state_blocks_tile_the_27_imu_states():
    ends = [offset + size for _, offset, size in BLOCKS]
    assert [offset for _, offset, _ in BLOCKS] == [0, *ends[:-1]]
    assert ends[-1] == max(layout.IMU_STATE_COUNTS) == 27
    assert layout.NAV == layout.BG


def test_state_module_table_lists_the_layout():
    """The table in imu_emulator.nav.state's docstring: blocks in the layout's order and sizes,
    the baro offset last."""
    rows = re.findall(r"^``(\w+)``\s+(\d+)\s", state.__doc__, re.M)
    assert rows[:-1] == [(name, str(size)) for name, _, size in BLOCKS]
    assert rows[-1] == ("baro_offset", "1")


def test_state_slices_are_the_layout_blocks():
    slices = (state.R_N, state.V_N, state.PSI, state.GYRO_BIAS, state.ACCEL_BIAS,
              state.GYRO_SCALE_FACTOR, state.ACCEL_SCALE_FACTOR, state.GYRO_MISALIGNMENT)
    assert [(s.start, s.stop - s.start) for s in slices] == [(o, n) for _, o, n in BLOCKS]


def _distinct_state() -> state.NavState:
    v = np.arange(1.0, 30.0)
    return state.NavState(0.7, -1.3, 1500.0, v[0:3], np.array([0.5, 0.5, 0.5, 0.5]),
                          gyro_bias=v[3:6], accel_bias=v[6:9], gyro_scale_factor=v[9:12],
                          accel_scale_factor=v[12:15], gyro_misalignment=v[15:21],
                          baro_offset_m=99.0)


def test_navstate_packs_the_kernel_arrays_in_the_layout():
    x = _distinct_state()
    s, aux = x.nominal(), x.aux()
    assert s.shape == (layout.NOMINAL_SIZE,) and aux.shape == (layout.AUX_SIZE,)
    assert (s[layout.LAT], s[layout.LON], s[layout.ALT]) == (0.7, -1.3, 1500.0)
    assert_array_equal(s[layout.VEL:layout.VEL + 3], x.v_n)
    assert_array_equal(s[layout.QUAT:layout.QUAT + 4], x.q_nb)
    for name, offset, size in BLOCKS[3:]:
        start = offset - layout.NAV
        assert_array_equal(aux[start:start + size], getattr(x, name))
    assert aux[layout.AUX_BARO] == 99.0
    back = state.NavState.from_arrays(s, aux)
    assert_array_equal(back.aux(), aux)
    assert_array_equal(back.nominal(), s)


@pytest.mark.parametrize("n_imu", layout.IMU_STATE_COUNTS)
def test_inject_adds_each_error_state_to_its_estimate(n_imu):
    """dx[BG + i] lands in aux[AUX_BG + i] for every IMU error state the filter carries, the
    baro offset dx[n_imu] in aux[AUX_BARO]; the states it does not carry stay untouched."""
    s = _distinct_state().nominal()
    aux = np.zeros(layout.AUX_SIZE)
    dx = np.zeros(n_imu + 1)
    dx[layout.NAV:] = np.arange(1.0, n_imu - layout.NAV + 2)
    expected = np.zeros(layout.AUX_SIZE)
    expected[:n_imu - layout.NAV] = dx[layout.NAV:n_imu]
    expected[layout.AUX_BARO] = dx[n_imu]
    ek.inject(s, aux, dx, n_imu, np.zeros(9), np.zeros(10))
    assert_array_equal(aux, expected)


def test_compensation_reads_scale_factors_and_misalignments_from_the_layout():
    """Kg = (I + diag(sg) + M)^-1 with M[row, col] of MISALIGNMENT_ROWS/COLS, the order the
    state module names them in; Ka = 1 / (1 + sa)."""
    rng = np.random.default_rng(4)
    aux = np.zeros(layout.AUX_SIZE)
    aux[layout.AUX_SG:layout.AUX_SG + 3] = sg = rng.normal(size=3) * 1e-2
    aux[layout.AUX_SA:layout.AUX_SA + 3] = sa = rng.normal(size=3) * 1e-2
    aux[layout.AUX_MG:layout.AUX_MG + 6] = mg = rng.normal(size=6) * 1e-2
    M = np.zeros((3, 3))
    M[layout.MISALIGNMENT_ROWS, layout.MISALIGNMENT_COLS] = mg
    Kg, Ka = np.zeros((3, 3)), np.zeros(3)
    ek.compensation(aux, Kg, Ka)
    assert_allclose(Kg, np.linalg.inv(np.eye(3) + np.diag(sg) + M), rtol=1e-13)
    assert_allclose(Ka, 1.0 / (1.0 + sa), rtol=1e-15)
    axes = "xyz"
    names = tuple(f"gyro_misalignment_{axes[r]}{axes[c]}"
                  for r, c in zip(layout.MISALIGNMENT_ROWS, layout.MISALIGNMENT_COLS, strict=True))
    assert names == state.MISALIGNMENT_NAMES
