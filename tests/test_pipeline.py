"""The run's pipeline: the flight in a forked process handing its rows over a pipe while this
process logs, against the same run flown in-process (faults and signals on the pipeline:
tests/test_faults.py)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

from imu_emulator import scenario as scenario_io
from imu_emulator.errors import FlightError
from imu_emulator.run import execute

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "scenarios" / "default.toml"
SHORT = ["hold.cycles=1", "approach.minutes_to_fix=0.5", 'name="short"']
POST_FLIGHT = ("gnss", "imu", "imu_log", "nav", "nav_log", "close")


def messages(path: Path) -> list[tuple]:
    """Every message of a log as the stock mcap reader gives it: topic, times, sequence, data."""
    with open(path, "rb") as f:
        return [(channel.topic, message.log_time, message.publish_time, message.sequence,
                 message.data) for _, channel, message in make_reader(f).iter_messages()]


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pipeline")
    s = scenario_io.load(DEFAULT, SHORT)
    return {concurrent: (execute(s, folder / f"{concurrent}.mcap", concurrent=concurrent),
                         folder / f"{concurrent}.mcap") for concurrent in (True, False)}


def test_the_pipeline_writes_the_in_process_runs_log_byte_for_byte(both):
    (piped, piped_log), (serial, serial_log) = both[True], both[False]
    assert piped.error is None and serial.error is None
    assert messages(piped_log) == messages(serial_log)  # every channel, every message
    assert len(messages(piped_log)) > 10_000
    assert piped_log.read_bytes() == serial_log.read_bytes()


def test_the_timeline_shows_the_log_written_while_jsbsim_flies(both):
    for concurrent, (result, _) in both.items():
        line = result.timeline
        assert line["prepare"][1] == 0.0 == line["jsbsim"][0]
        assert line["run"][0] <= line["prepare"][0] < 0.0
        flight_end = line["jsbsim"][1]
        # the first part is logged once 30 simulated seconds are flown, long before the end
        assert 0.0 < line["truth_log"][0] < flight_end
        assert line["truth_log"][1] >= flight_end  # the last part comes after the last step
        starts = [line[stage][0] for stage in POST_FLIGHT]
        assert starts == sorted(starts) and starts[0] >= flight_end
        assert line["run"][1] == pytest.approx(line["close"][1], abs=0.05)
        assert result.timing["wall_s"] == pytest.approx(line["run"][1] - line["run"][0],
                                                        abs=0.01)


def test_the_flying_side_starts_no_numba(tmp_path):
    """fly_rows in a fresh interpreter: afterwards no numba function of the package has been
    compiled or loaded from the cache."""
    script = """
import sys
from numba.core.registry import CPUDispatcher
from imu_emulator import scenario
from imu_emulator.flight.session import fly_rows
s = scenario.load(sys.argv[1], ["hold.cycles=1", "approach.minutes_to_fix=0.5"])
flown = fly_rows(s, None, lambda rows, events: None)
assert flown.error is None and flown.rows > 50_000, flown
used = sorted({f"{name}.{k}" for name, m in list(sys.modules.items())
               if name.startswith("imu_emulator") for k, v in vars(m).items()
               if isinstance(v, CPUDispatcher) and v.signatures})
print(used)
"""
    done = subprocess.run([sys.executable, "-c", script, str(DEFAULT)], capture_output=True,
                          text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_a_flight_that_cannot_start_raises_in_the_run_and_leaves_no_process(tmp_path):
    s = scenario_io.from_dict({"hold": {"speed_kias": 40.0}})
    with pytest.raises(FlightError):
        execute(s, tmp_path / "slow.mcap", concurrent=True)
    with pytest.raises(ChildProcessError):  # the flying process was reaped
        os.waitpid(-1, os.WNOHANG)
