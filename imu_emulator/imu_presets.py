"""IMU presets: named bases for ``[imu]``; keys given explicitly in a scenario override them.

Values use the scenario's own keys and units (see :mod:`imu_emulator.scenario`). This module is
data only, so the scenario loader can resolve a preset before any stage runs.

How a datasheet maps onto the keys
----------------------------------
A datasheet's bias figure is a 1-sigma spread over units and turn-ons, not a value with a sign.
It goes into the first-order Gauss-Markov bias (``bias_instability_*``), whose initial state is
drawn from N(0, sigma^2): every realization starts with its own random bias of the datasheet's
size, drifting with ``bias_correlation_s`` (no datasheet gives it; 1 h is assumed). The fixed
``bias_*`` keys stay zero. A single scale-factor or cross-axis figure is applied to every axis
(every off-diagonal entry of ``misalignment``), i.e. the datasheet's bound on each. What a
datasheet does not publish stays zero, and the comment says so.
"""

from imu_emulator.units import DPS_RTHZ_TO_DEG_RTH, FT_TO_M, UG_RTHZ_TO_MPS_RTH


# The paper's three classes (Farrell et al. 1999, "three IMU classes"): gyro cross-axis
# misalignment only, roll and pitch gyros sensing a fraction f of the yaw rate, all else perfect.
def _paper_class(f: float) -> dict:
    return {"gyro": {"misalignment": [[0.0, 0.0, f], [0.0, 0.0, f], [0.0, 0.0, 0.0]]}}


def _each_axis(value: float) -> list:
    return [value, value, value]


def _cross_axis(value: float) -> list:
    return [[0.0, value, value], [value, 0.0, value], [value, value, 0.0]]


# Honeywell HG9900 (ring-laser navigation-grade IMU), brochure N61-1638-000-000, 1-sigma figures
# as read by NavToolkit's hg9900_model (is4s.github.io/NavToolkit): gyro bias 0.0035 deg/h,
# ARW 0.002 deg/sqrt(h), scale factor 5 ppm; accel bias 25 ug, scale factor 100 ppm. No VRW,
# misalignment or g-sensitivity is published, so they are zero: the gap the paper warns about
# (add imu.gyro.misalignment on top of this preset to study it).
_NAVIGATION = {
    "gyro": {"scale_factor_ppm": _each_axis(5.0), "bias_instability_deg_h": _each_axis(0.0035),
             "bias_correlation_s": 3600.0, "random_walk_deg_rh": _each_axis(0.002)},
    "accel": {"scale_factor_ppm": _each_axis(100.0), "bias_instability_ug": _each_axis(25.0),
              "bias_correlation_s": 3600.0},
}

# Honeywell HG1700 (ring-laser tactical-grade IMU, higher-end variants), brochure
# N61-1619-000-001, 1-sigma figures as read by NavToolkit's hg1700_model: gyro bias 1 deg/h,
# ARW 0.125 deg/sqrt(h); accel bias 1 mg, VRW 0.065 ft/s/sqrt(h). Scale factor, misalignment
# and g-sensitivity are not in the brochure: zero.
_TACTICAL = {
    "gyro": {"bias_instability_deg_h": _each_axis(1.0), "bias_correlation_s": 3600.0,
             "random_walk_deg_rh": _each_axis(0.125)},
    "accel": {"bias_instability_ug": _each_axis(1000.0), "bias_correlation_s": 3600.0,
              "random_walk_mps_rh": _each_axis(0.065 * FT_TO_M)},
}

# InvenSense MPU-9250 (consumer MEMS), product specification PS-MPU-9250A-01 rev 1.1, tables
# of gyroscope and accelerometer specifications: gyro rate noise spectral density
# 0.01 deg/s/sqrt(Hz), sensitivity scale factor tolerance +-3 %, cross-axis sensitivity +-2 %,
# linear acceleration sensitivity 0.1 deg/s/g (taken on the sensing axis); accel noise power
# spectral density 300 ug/sqrt(Hz), initial calibration tolerance +-3 %, cross-axis
# sensitivity +-2 %. Turn-on offsets (ZRO +-5 deg/s, zero-g +-60 mg) are removed by any user's
# power-up calibration and are left out; no bias instability is published: zero.
_CONSUMER_MEMS = {
    "gyro": {"scale_factor_ppm": _each_axis(30000.0), "misalignment": _cross_axis(0.02),
             "random_walk_deg_rh": _each_axis(0.01 * DPS_RTHZ_TO_DEG_RTH),
             "g_sensitivity_deg_h_g": [[360.0, 0.0, 0.0], [0.0, 360.0, 0.0],
                                       [0.0, 0.0, 360.0]]},
    "accel": {"scale_factor_ppm": _each_axis(30000.0), "misalignment": _cross_axis(0.02),
              "random_walk_mps_rh": _each_axis(300.0 * UG_RTHZ_TO_MPS_RTH)},
}

# Every preset but perfect outputs its increments as float32 words, as real units' digital
# interfaces do (VectorNav VN-100/200/300 and Xsens MTi delta-theta / delta-v are IEEE-754
# single precision); perfect keeps float64 words, error-free to the bit.
_FLOAT32_WORDS = {"output_word": "float32"}

PRESETS: dict[str, dict] = {
    "perfect": {},
    "paper-high": {**_paper_class(1e-5), **_FLOAT32_WORDS},
    "paper-mid": {**_paper_class(1e-4), **_FLOAT32_WORDS},
    "paper-low": {**_paper_class(1e-3), **_FLOAT32_WORDS},
    "navigation": {**_NAVIGATION, **_FLOAT32_WORDS},
    "tactical": {**_TACTICAL, **_FLOAT32_WORDS},
    "consumer-mems": {**_CONSUMER_MEMS, **_FLOAT32_WORDS},
}

# What each preset's datasheet publishes, the navigator's default belief (``[nav.assumed_imu]``
# preset "datasheet"): the paper's classes are defined by the cross-axis misalignment that
# their datasheets omit ("manufacturers' specifications ... do not address" it, Farrell et al.
# 1999), so they publish nothing beyond perfect; the real units' presets are their datasheets.
DATASHEETS: dict[str, dict] = {
    name: ({} if name.startswith("paper-") else preset) for name, preset in PRESETS.items()}
