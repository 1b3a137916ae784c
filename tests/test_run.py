"""`imu-emulator run` end to end, as a user runs it: a real JSBSim flight, a real MCAP log read
back by the project's reader, the summary, determinism, bad input and Ctrl-C."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from imu_emulator import scenario as scenario_io
from imu_emulator.cli import main
from imu_emulator.record import load
from imu_emulator.run import execute, summary

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "scenarios" / "default.toml"
SHORT = ["hold.cycles=1", "approach.minutes_to_fix=0.5", 'name="short"']

NAV_KEYS = {"horizontal_error_m_at_outage_end", "horizontal_error_m_max_in_outage",
            "north_error_m_at_outage_end", "east_error_m_at_outage_end", "hal_m",
            "hal_exceeded"}
TIMING_KEYS = {"wall_s", "jsbsim_s", "imu_s", "nav_s", "record_s"}


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    argv = ["run", str(DEFAULT), "--out", str(out), "--quiet"]
    for item in SHORT:
        argv += ["--set", item]
    assert main(argv) == 0
    return out


def test_run_writes_log_and_summary_with_contract_blocks(short_run):
    doc = json.loads((short_run / "short.summary.json").read_text())
    assert doc["nav"].keys() >= NAV_KEYS
    assert doc["timing"].keys() >= TIMING_KEYS
    assert doc["flight"]["cycles_flown"] == 1
    assert doc["error"] is None
    log = load(short_run / "short.mcap")
    messages = [e.message for e in log.events]
    assert messages.index("hold_entry") < messages.index("hold_exit")
    assert "gps_withheld" in messages and "gps_restored" in messages


def test_log_holds_every_imu_sample_as_float32_words(short_run):
    """The default scenario's paper-mid IMU outputs float32 words at 100 Hz: /imu holds every
    sample, in blocks of record.imu_samples_per_message, each word exact in float32."""
    log = load(short_run / "short.mcap")
    imu = log.imu
    assert imu.dtheta_b.shape == imu.dv_b.shape == (len(imu), 3)
    assert np.allclose(imu.dt_s, 0.01, rtol=1e-9, atol=0.0)
    assert np.allclose(np.diff(imu.time_s), 0.01, rtol=1e-6, atol=0.0)  # no sample missing
    for words in (imu.dtheta_b, imu.dv_b):
        assert (words.astype(np.float32) == words).all()
    assert log.message_counts["/imu"] == -(-len(imu) // 10)


def test_summary_numbers_are_the_logs_nav_error(short_run):
    """The verdict is computed from the same errors the log's /nav/error carries."""
    doc = json.loads((short_run / "short.summary.json").read_text())
    log = load(short_run / "short.mcap")
    err = log.nav_error
    end = doc["nav"]["outage_end_s"]
    k = int((err.time_s <= end + 1e-9).nonzero()[0][-1])
    assert err.horizontal_m[k] == pytest.approx(doc["nav"]["horizontal_error_m_at_outage_end"],
                                                rel=1e-12)
    inside = (err.time_s >= doc["nav"]["outage_start_s"]) & (err.time_s <= end)
    assert err.horizontal_m[inside].max() == pytest.approx(
        doc["nav"]["horizontal_error_m_max_in_outage"], rel=1e-12)


def test_same_scenario_and_seed_give_byte_identical_logs(tmp_path):
    s = scenario_io.load(DEFAULT, SHORT)
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    execute(s, a)
    execute(s, b)
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("override, fragment", [
    ("hold.cycles=-1", "hold.cycles = -1: must be an integer >= 1"),
    ("hold.speed_kias=250", "must be <= 200 KIAS at 5000 ft"),
    ("hold.max_bank_deg=50", "hold.max_bank_deg = 50: must be a number >= 5 and <= 45"),
    ("hold.altitude_ft=20000", "must be <= 13500"),
    ("hold.bogus=1", "hold.bogus: unknown key"),
    ('hold.turn="up"', "hold.turn = 'up': must be one of 'right', 'left'"),
    ("imu.rate_hz=300", "imu.rate_hz = 300: must divide flight.rate_hz"),
])
def test_bad_input_stops_before_any_work_with_one_line(tmp_path, capsys, override, fragment):
    out = tmp_path / "out"
    assert main(["run", str(DEFAULT), "--out", str(out), "--set", override]) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err
    assert len(err.splitlines()) == 1
    assert str(DEFAULT) in err
    assert not out.exists()


def test_missing_scenario_file_is_one_line(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.toml")]) == 2
    assert "no such scenario file" in capsys.readouterr().err


def test_sigint_mid_flight_leaves_a_valid_log_ending_in_interrupted(tmp_path):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "imu_emulator.cli", "run", str(DEFAULT), "--out", str(tmp_path),
         "--quiet", "--set", "hold.cycles=8"], env=env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE)
    log_path = tmp_path / "default.mcap"
    deadline = time.monotonic() + 120
    while not log_path.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(2.0)  # past JSBSim's set-up (~0.5 s), well inside the ~6 s of flying
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr.decode()
    log = load(log_path)
    assert log.events[-1].message == "error:interrupted"
    assert len(log.truth_state.time_s) > 0
    doc = json.loads((tmp_path / "default.summary.json").read_text())
    assert doc["error"] == "interrupted"


def test_flight_fault_ends_with_error_event_and_closed_log(tmp_path):
    """A forced low speed stalls the aircraft: the log holds the flight up to the fault."""
    s = scenario_io.load(DEFAULT, ["hold.speed_kias=50", "hold.cycles=1",
                                   "approach.minutes_to_fix=1"])
    result = execute(s, tmp_path / "stall.mcap")
    assert result.error == "stall"
    assert result.nav is None
    log = load(tmp_path / "stall.mcap")
    assert log.events[-1].message == "error:stall"
    assert log.truth_state.time_s[-1] == pytest.approx(result.flight.truth.time_s[-1], abs=0.1)
    assert summary(result)["error"] == "stall"


def test_info_describes_a_log_and_a_cut_one(short_run, tmp_path, capsys):
    log_path = short_run / "short.mcap"
    assert main(["info", str(log_path)]) == 0
    text = capsys.readouterr().out
    assert "/imu " in text and "/nav/error" in text and 'name = "short"' in text
    cut = tmp_path / "cut.mcap"
    data = log_path.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    assert main(["info", str(cut)]) == 1
    assert "PARTIAL: truncated" in capsys.readouterr().out.splitlines()[0]


def test_info_into_a_closed_pipe_ends_quietly(short_run):
    """`imu-emulator info LOG | head`: the reader is gone before the text is written."""
    read_end, write_end = os.pipe()
    os.close(read_end)  # every write now fails with EPIPE
    try:
        done = subprocess.run([sys.executable, "-m", "imu_emulator.cli", "info",
                               str(short_run / "short.mcap")], stdout=write_end,
                              stderr=subprocess.PIPE, text=True, timeout=60, check=False)
    finally:
        os.close(write_end)
    assert done.returncode == 141, done.stderr
    assert done.stderr == ""


def test_info_on_a_file_that_is_not_mcap_is_one_line(tmp_path, capsys):
    bogus = tmp_path / "bogus.mcap"
    bogus.write_text("not a log")
    assert main(["info", str(bogus)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_replay_save_and_run_rerun_write_the_same_recording_content(short_run, tmp_path):
    """The CLI wiring: `replay --save` and `run --rerun` both give a recording whose
    horizontal-error series is the log's /nav/error."""
    import pyarrow as pa
    import rerun as rr

    log_path = short_run / "short.mcap"
    saved = tmp_path / "replay.rrd"
    assert main(["replay", str(log_path), "--save", str(saved)]) == 0
    argv = ["run", str(DEFAULT), "--out", str(tmp_path / "run"), "--quiet",
            "--rerun", str(tmp_path / "run.rrd")]
    for item in SHORT:
        argv += ["--set", item]
    assert main(argv) == 0
    want = load(log_path).nav_error.horizontal_m
    for rrd in (saved, tmp_path / "run.rrd"):
        table = rr.chunk.RrdReader(rrd).stream().collect().reader(
            index="flight_time", contents="/nav/error/horizontal").to_arrow_table()
        column = "/nav/error/horizontal:Scalars:scalars"
        rows = table.filter(pa.compute.is_valid(table[column]))
        got = [v[0] for v in rows[column].to_pylist()]
        assert got == want.tolist()


def test_report_command_writes_the_figures_and_table(short_run, tmp_path, capsys):
    assert main(["report", str(short_run / "short.mcap"), "--out", str(tmp_path)]) == 0
    written = capsys.readouterr().out.split()
    assert [Path(p).name for p in written] == ["fig2.png", "fig3.png", "stanford.png",
                                               "integrity.png", "report.md"]
    assert all(Path(p).stat().st_size > 0 for p in written)
    # the integrity table is the run's summary: coast and whole-run epoch counts
    block = json.loads((short_run / "short.summary.json").read_text())["integrity"]
    text = (tmp_path / "report.md").read_text()
    assert (f"| coast | {block['coast_epochs']} | {block['coast_mi_epochs']} | "
            f"{block['coast_hmi_epochs']} |") in text
    assert f"| whole run | {block['epochs']} | {block['mi_epochs']} |" in text
    assert f"{block['coast_availability_s']:.1f} s." in text
    assert "coast start: `" in text
