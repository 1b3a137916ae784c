"""imu-emulator run's process setup (the run itself: tests/test_run.py, tests/test_pipeline.py)."""

import subprocess
import sys

import pytest

FAULTS = """
import resource, sys
import numpy as np
from imu_emulator.run_command import reuse_freed_memory
if sys.argv[1] == "reuse":
    reuse_freed_memory()
def part():  # a truth part's arrays: eight of 1 MiB, freed together
    arrays = [np.ones(1 << 17) for _ in range(8)]
    del arrays
part()  # (the first one maps its pages in either way)
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(50):
    part()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def minor_faults(mode: str) -> int:
    out = subprocess.run([sys.executable, "-c", FAULTS, mode], check=True, text=True,
                         capture_output=True).stdout
    return int(out)


@pytest.mark.skipif(sys.platform != "linux", reason="glibc's mallopt")
def test_freed_arrays_are_reused_not_mapped_afresh():
    # 50 parts of 8 MiB: by default glibc gives the freed heap top back to the system (its
    # trim threshold grows only to twice the largest array freed), so each part faults its
    # 2,048 pages in again; kept, the parts after the first fault none
    fresh, reused = minor_faults("fresh"), minor_faults("reuse")
    assert fresh > 50 * 2048 * 0.9
    assert reused < fresh / 20
