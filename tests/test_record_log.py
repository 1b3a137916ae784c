"""The project's reader returns what the writer wrote; the writer is deterministic and leaves a
readable, finished file after an exception; a cut or damaged file reads in part, with a clear
error."""

import dataclasses

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from support import synthetic

from imu_emulator.errors import LogError, LogWriteError
from imu_emulator.flight.truth import FlightEvent
from imu_emulator.imu.samples import ImuSamples
from imu_emulator.record import (
    LogWriter,
    PartialLogError,
    info,
    load,
    nav_error,
    package_versions,
)
from imu_emulator.record.timebase import epoch_ns, log_time_ns
from imu_emulator.record.writer import decimation_rows
from imu_emulator.units import RAD_TO_DEG

DURATION_S = 150.0
EXTRA = ("gyro_sf_x", "gyro_sf_y", "gyro_sf_z", "accel_sf_x", "accel_sf_y", "accel_sf_z")


@pytest.fixture(scope="module")
def flight():
    return synthetic.flight(DURATION_S, seed=5, extra_names=EXTRA)


@pytest.fixture(scope="module")
def written(flight, tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "flight.mcap"
    synthetic.write_log(path, flight, seed=5)
    return path


def _writer(path, **options):
    return LogWriter(path, scenario_toml='name = "t"\n', seed=1, epoch_utc=synthetic.EPOCH_UTC,
                     versions=package_versions(), **options)


def test_reader_returns_every_array_bit_for_bit(flight, written):
    log = load(written)
    imu = flight.imu
    for name in ("time_s", "dt_s", "dtheta_b", "dv_b"):
        np.testing.assert_array_equal(getattr(log.imu, name), getattr(imu, name), err_msg=name)
    rows = decimation_rows(flight.truth.time_s, flight.truth.dt_s, flight.truth_hz)
    np.testing.assert_array_equal(log.truth_state.time_s, flight.truth.time_s[rows])
    np.testing.assert_array_equal(log.truth_state.latitude_deg,
                                  flight.truth.lat_rad[rows] * RAD_TO_DEG)
    nav = flight.nav
    np.testing.assert_array_equal(log.nav.longitude_deg, nav.lon_rad * RAD_TO_DEG)
    np.testing.assert_array_equal(log.nav.velocity_down_mps, nav.v_n[:, 2])
    error = nav_error(nav, flight.truth, fix_lat_rad=synthetic.FIX_LAT_RAD,
                      fix_lon_rad=synthetic.FIX_LON_RAD,
                      inbound_course_rad=flight.inbound_course_rad)
    for name, values in vars(error).items():
        np.testing.assert_array_equal(getattr(log.nav_error, name), values, err_msg=name)
    f = log.nav_filter
    np.testing.assert_array_equal(f.accel_bias_z_mps2, nav.accel_bias[:, 2])
    np.testing.assert_array_equal(f.sigma_velocity_north_mps, nav.sigma_v_n[:, 0])
    np.testing.assert_array_equal(f.extra_states, nav.extra_states)
    np.testing.assert_array_equal(f.sigma_extra, nav.sigma_extra)
    np.testing.assert_array_equal(f.gps_used, nav.gps_used)
    assert f.extra_names == EXTRA
    np.testing.assert_array_equal(log.nav_innovation.position_down, nav.innovation_std[:, 2])
    np.testing.assert_array_equal(log.gps.latitude_deg, flight.gps.lat_rad * RAD_TO_DEG)
    np.testing.assert_allclose(log.gps.time_s, flight.gps.time_s, rtol=0, atol=1e-9)


@pytest.mark.parametrize("block", [1, 7, 15_000, 20_000])
def test_imu_blocks_of_any_size_read_back_every_sample(flight, tmp_path, block):
    """One message per sample, a short last block, one block, a block longer than the
    record: the samples come back bit for bit, each message logged at its last sample."""
    path = tmp_path / "imu.mcap"
    with _writer(path, imu_samples_per_message=block) as log:
        log.write_imu(flight.imu)
    got = load(path)
    for name in ("time_s", "dt_s", "dtheta_b", "dv_b"):
        np.testing.assert_array_equal(getattr(got.imu, name), getattr(flight.imu, name))
    n = len(flight.imu)
    ends = np.minimum(np.arange(block, n + block, block), n) - 1
    with open(path, "rb") as f:
        log_ns = [m.log_time for _, _, m in make_reader(f).iter_messages(topics=["/imu"])]
    np.testing.assert_array_equal(log_ns, log_time_ns(time_s=flight.imu.time_s[ends],
                                                      epoch_ns=epoch_ns(synthetic.EPOCH_UTC)))


def test_reader_returns_events_metadata_and_counts(flight, written):
    log = load(written)
    flight_events = [e for e in log.events if not e.message.startswith("gps_")]
    assert [e.message for e in flight_events] == [e.message for e in flight.events]
    np.testing.assert_allclose([e.time_s for e in flight_events],
                               [e.time_s for e in flight.events], rtol=0, atol=1e-9)
    start, end = flight.gps.outages[0]
    assert FlightEvent(start, "gps_withheld") in log.events
    assert FlightEvent(end, "gps_restored") in log.events
    assert log.seed == 5 and log.epoch_utc == synthetic.EPOCH_UTC
    assert log.scenario_toml == 'name = "synthetic"\nseed = 5\n'
    assert log.versions == package_versions()
    assert log.message_counts["/imu/ros"] == len(flight.imu)


def test_two_writes_of_the_same_inputs_are_byte_identical(flight, written, tmp_path):
    again = tmp_path / "again.mcap"
    synthetic.write_log(again, flight, seed=5)
    assert again.read_bytes() == written.read_bytes()


def test_info_lists_channels_counts_duration_and_scenario(flight, written):
    text = info(written)
    assert "complete" in text.splitlines()[0]
    assert f"duration: {DURATION_S:.3f} s" in text
    lines = text.splitlines()
    at = next(k for k, line in enumerate(lines) if line.strip().startswith("/imu "))
    messages = -(-len(flight.imu) // 10)  # blocks of the default 10 samples, the last partial
    assert f" {messages} " in lines[at] and "imu_emulator.ImuSamples" in lines[at]
    assert f"{len(flight.imu)} IMU samples" in lines[at + 1]
    assert 'name = "synthetic"' in text and "seed: 5" in text


@pytest.mark.parametrize("fraction", [0.15, 0.5, 0.97])
def test_truncated_file_gives_a_clear_error_and_the_whole_chunks(flight, written, tmp_path,
                                                                 fraction):
    data = written.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:int(len(data) * fraction)])
    with pytest.raises(PartialLogError, match="truncated at byte") as caught:
        load(cut)
    message = str(caught.value)
    assert str(cut) in message and "read:" in message
    partial, full = caught.value.log, load(written)
    # each channel read is a prefix of what was written, and something is missing
    n = len(partial.imu)
    np.testing.assert_array_equal(partial.imu.dtheta_b, flight.imu.dtheta_b[:n])
    m = len(partial.nav_filter)
    if m:
        np.testing.assert_array_equal(partial.nav_filter.sigma_extra, flight.nav.sigma_extra[:m])
    np.testing.assert_array_equal(partial.truth_state.roll_deg,
                                  full.truth_state.roll_deg[:len(partial.truth_state)])
    assert sum(partial.message_counts.values()) < sum(full.message_counts.values())
    assert partial.scenario_toml == full.scenario_toml  # metadata comes first in the file
    assert "PARTIAL" in info(cut).splitlines()[0]


def test_a_damaged_chunk_is_skipped_and_named(flight, written, tmp_path):
    data = bytearray(written.read_bytes())
    with written.open("rb") as fh:  # the chunk nearest the file's middle, as the stock reader
        chunks = make_reader(fh).get_summary().chunk_indexes  # indexes them
    chunk = min(chunks, key=lambda c: abs(c.chunk_start_offset + c.chunk_length // 2
                                          - len(data) // 2))
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[middle:middle + 16] = bytes(16)
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    with pytest.raises(PartialLogError, match="corrupt chunk") as caught:
        load(damaged)
    partial = caught.value.log
    # the damage is in the IMU chunks (the middle of the file): the channels before and after
    # it read whole, /imu loses one chunk and keeps the rest
    rows = decimation_rows(flight.truth.time_s, flight.truth.dt_s, flight.truth_hz)
    np.testing.assert_array_equal(partial.truth_state.latitude_deg,
                                  flight.truth.lat_rad[rows] * RAD_TO_DEG)
    np.testing.assert_array_equal(partial.nav_filter.gyro_bias_x_rps, flight.nav.gyro_bias[:, 0])
    full = load(written).message_counts
    short = {t: full[t] - n for t, n in partial.message_counts.items() if n != full[t]}
    assert len(short) == 1, short  # one chunk of one channel lost, the rest of it read
    ((topic, lost),) = short.items()
    assert 0 < lost < full[topic]


def test_exception_mid_write_leaves_a_finished_log_ending_with_its_error(flight, tmp_path):
    path = tmp_path / "crash.mcap"
    with pytest.raises(RuntimeError), _writer(path) as log:
        log.write_truth(flight.truth, truth_hz=10.0)
        log.write_events(flight.events)
        raise RuntimeError("stalled at 40 KIAS")
    read = load(path)  # a finished file: no PartialLogError
    assert read.events[-1].message == "error:RuntimeError: stalled at 40 KIAS"
    assert read.events[-1].time_s == pytest.approx(flight.truth.time_s[-1 - 19], abs=1e-9)
    assert len(read.imu) == 0 and len(read.truth_state.time_s) == DURATION_S * 10


def test_ctrl_c_while_chunks_compress_still_leaves_them_and_an_interrupted_event(flight,
                                                                                 tmp_path):
    path = tmp_path / "interrupted.mcap"
    with pytest.raises(KeyboardInterrupt), _writer(path) as log:
        log.write_truth(flight.truth, truth_hz=10.0)
        log.write_imu(flight.imu)  # handed to the writer thread, maybe not yet on disk
        raise KeyboardInterrupt
    read = load(path)
    assert read.events[-1].message == "error:interrupted"
    assert read.events[-1].time_s == flight.imu.time_s[-1]
    np.testing.assert_array_equal(read.imu.dv_b, flight.imu.dv_b)


def test_a_write_failing_half_way_is_cut_back_and_the_file_left_unfinished(flight, tmp_path):
    """A chunk half on disk when the write fails (disk full): the file is cut back to its last
    whole record, every later write fails at once, and no summary or footer is written, so no
    reader takes it for a whole log; the error reaches the caller."""
    path = tmp_path / "disk_full.mcap"
    with pytest.raises(LogWriteError, match="cannot write: No space"), _writer(path) as log:
        log.write_truth(flight.truth, truth_hz=10.0)
        log._out.wait()
        whole = path.stat().st_size
        stream, real_write = log._file, log._file.write

        def half_then_fail(data):
            real_write(bytes(data)[:len(data) // 2])
            raise OSError(28, "No space left on device")

        stream.write = half_then_fail
        log.write_imu(flight.imu)  # /imu fails at its first chunk
        log._out.wait()
    assert path.stat().st_size == whole
    with pytest.raises(PartialLogError, match="no footer") as cut:
        load(path)
    assert len(cut.value.log.imu) == 0
    assert len(cut.value.log.truth_state) == DURATION_S * 10


def test_write_error_is_an_error_event_at_the_given_time(tmp_path):
    path = tmp_path / "error.mcap"
    with _writer(path) as log:
        log.write_error("nan in\nattitude", time_s=12.5)
    (event,) = load(path).events
    assert event == FlightEvent(12.5, "error:nan in attitude")


def test_no_ros_channel_when_not_asked(flight, tmp_path):
    path = tmp_path / "no_ros.mcap"
    synthetic.write_log(path, flight, imu_ros=False)
    log = load(path)
    assert "/imu/ros" not in log.message_counts
    np.testing.assert_array_equal(log.imu.dv_b, flight.imu.dv_b)


@pytest.mark.parametrize("compression", ["lz4", ""])
def test_other_compressions_read_back(flight, tmp_path, compression):
    path = tmp_path / "c.mcap"
    synthetic.write_log(path, flight, compression=compression)
    np.testing.assert_array_equal(load(path).imu.dtheta_b, flight.imu.dtheta_b)


def test_bad_inputs_are_one_line_errors(flight, tmp_path):
    with pytest.raises(LogError, match="epoch_utc"):
        LogWriter(tmp_path / "x.mcap", scenario_toml="", seed=0, epoch_utc="noon",
                  versions={})
    with pytest.raises(LogError, match="compression"):
        _writer(tmp_path / "x.mcap", compression="gzip")
    with pytest.raises(LogError, match="imu_ros_hz"):
        _writer(tmp_path / "x.mcap", imu_ros_hz=0.0)
    with pytest.raises(LogError, match="fix_hz"):
        _writer(tmp_path / "x.mcap", fix_hz=-1.0)
    with pytest.raises(LogError, match="imu_samples_per_message"):
        _writer(tmp_path / "x.mcap", imu_samples_per_message=0)
    assert not (tmp_path / "x.mcap").exists()
    batch = ImuSamples(time_s=flight.imu.time_s, dt_s=flight.imu.dt_s,
                       dtheta_b=np.stack([flight.imu.dtheta_b] * 2),
                       dv_b=np.stack([flight.imu.dv_b] * 2))
    with _writer(tmp_path / "y.mcap") as log:
        with pytest.raises(LogError, match="one IMU realization"):
            log.write_imu(batch)
        bad_nav = dataclasses.replace(flight.nav, extra_names=("only_one",))
        with pytest.raises(LogError, match="extra_names"):
            log.write_nav(bad_nav, flight.truth, fix_lat_rad=0.0, fix_lon_rad=0.0,
                          inbound_course_rad=0.0)
    with pytest.raises(LogError, match="cannot read"):
        load(tmp_path / "missing.mcap")
    (tmp_path / "text.mcap").write_text("hello")
    with pytest.raises(LogError, match="not an MCAP file"):
        load(tmp_path / "text.mcap")


def test_a_log_rewritten_by_the_stock_writer_reads_the_same(written, tmp_path):
    """The stock writer mixes channels in chunks and puts schemas and channels inside them:
    the reader's per-record path returns the same arrays as its fixed-width path."""
    rewritten = tmp_path / "stock.mcap"
    with open(written, "rb") as f, open(rewritten, "wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        writer = Writer(out)
        writer.start()
        schemas = {k: writer.register_schema(s.name, s.encoding, s.data)
                   for k, s in summary.schemas.items()}
        channels = {k: writer.register_channel(c.topic, c.message_encoding, schemas[c.schema_id])
                    for k, c in summary.channels.items()}
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, record.metadata)
        for _, channel, message in reader.iter_messages(log_time_order=True):
            writer.add_message(channels[channel.id], message.log_time, message.data,
                               message.publish_time)
        writer.finish()
    ours, theirs = load(written), load(rewritten)
    assert theirs.message_counts == ours.message_counts
    np.testing.assert_array_equal(theirs.imu.dtheta_b, ours.imu.dtheta_b)
    np.testing.assert_array_equal(theirs.nav_filter.extra_states, ours.nav_filter.extra_states)
    np.testing.assert_array_equal(theirs.nav_error.cross_track_m, ours.nav_error.cross_track_m)
    assert theirs.events == ours.events
