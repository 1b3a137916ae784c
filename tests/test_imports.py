"""The package's import graph: the scenario, the log, the analysis and every package's
``__init__`` load without JSBSim or the flight stage's loop, so reading a scenario or a log
costs no flight simulator."""

import subprocess
import sys

import pytest

HEAVY = ("jsbsim", "imu_emulator.flight.flying", "imu_emulator.flight.session",
         "imu_emulator.flight.fdm")


@pytest.mark.parametrize("module", ["imu_emulator.scenario", "imu_emulator.record", "analysis",
                                    "imu_emulator.playback", "imu_emulator.flight",
                                    "imu_emulator.imu", "imu_emulator.nav",
                                    "imu_emulator.montecarlo"])
def test_importing_leaves_jsbsim_and_the_flight_loop_unloaded(module):
    code = (f"import sys, {module}\n"
            f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "", f"importing {module} loaded {out}"


def test_the_flight_stage_does_load_jsbsim():
    """The check above can fail: importing the flying loop does bring JSBSim in."""
    code = "import sys, imu_emulator.flight.flying\nprint('jsbsim' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "True"
