"""Every channel of a log decodes with the stock readers and nothing of the project.

The log is read in a separate, isolated Python process that imports only ``mcap``,
``mcap-protobuf-support``, ``mcap-ros2-support`` and numpy, and asserts that no ``imu_emulator``
module was loaded; it hands the decoded values back in an ``.npz`` file, which this test
compares with the stage values that were written. The Rerun CLI converts the same log.
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from scipy.spatial.transform import Rotation
from support import synthetic

from imu_emulator.record import nav_error
from imu_emulator.record.timebase import epoch_ns, log_time_ns
from imu_emulator.record.writer import decimation_rows
from imu_emulator.units import RAD_TO_DEG

DURATION_S = 150.0  # 15000 IMU samples: /imu and /imu/ros span several chunks
ANGLE_TOL_DEG = 1e-9  # our Euler angles against scipy's
IMU_BLOCK = 7  # samples per /imu message: 15000 = 7 * 2142 + 6, so the last block is short
FIX_HZ = 2.0  # /truth/fix and /nav/fix, decimated from the 10 Hz states

STOCK_READER = r'''
import json, sys
from collections import defaultdict
import numpy as np
from mcap.reader import NonSeekingReader, make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoders
from mcap_ros2.decoder import DecoderFactory as Ros2Decoders

def flatten(prefix, value, out):
    """Scalar fields of a decoded message, nested names joined with '.'."""
    if hasattr(value, "DESCRIPTOR"):  # protobuf
        for field in value.DESCRIPTOR.fields:
            flatten(prefix + field.name + ".", getattr(value, field.name), out)
    elif hasattr(value, "__slots__"):  # ROS 2 dynamic message
        for name in value.__slots__:
            flatten(prefix + name + ".", getattr(value, name), out)
    elif isinstance(value, list) and value and hasattr(value[0], "__slots__"):
        for k, item in enumerate(value):  # a sequence of ROS 2 messages (TFMessage)
            flatten(f"{prefix}{k}.", item, out)
    elif isinstance(value, (list, tuple)) or type(value).__name__.startswith("Repeated"):
        out[prefix[:-1]].append(list(value))
    else:
        out[prefix[:-1]].append(value)

path, out_path = sys.argv[1], sys.argv[2]
columns = defaultdict(lambda: defaultdict(list))
log_times = defaultdict(list)
with open(path, "rb") as f:
    reader = make_reader(f, decoder_factories=[ProtobufDecoders(), Ros2Decoders()],
                         validate_crcs=True)
    for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
        flatten("", decoded, columns[channel.topic])
        log_times[channel.topic].append(message.log_time)
    summary = reader.get_summary()
    metadata = {m.name: m.metadata for m in reader.iter_metadata()}
with open(path, "rb") as f:
    streamed = sum(1 for _ in NonSeekingReader(f, validate_crcs=True).iter_messages())
arrays = {}
for topic, fields in columns.items():
    for name, values in fields.items():
        if isinstance(values[0], list) and len({len(v) for v in values}) > 1:
            arrays[topic + ":" + name] = np.concatenate([np.array(v) for v in values])
        elif isinstance(values[0], (int, float, bool, list, str)):
            arrays[topic + ":" + name] = np.array(values)
    arrays[topic + ":log_time"] = np.array(log_times[topic], np.uint64)
texts = {t: columns[t]["message"] for t in columns if "message" in columns[t]}
np.savez(out_path, **arrays)
stats = summary.statistics
print(json.dumps({
    "imported_project": sorted(m for m in sys.modules if m.startswith("imu_emulator")),
    "topics": {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()},
    "stat_counts": {summary.channels[k].topic: v
                    for k, v in stats.channel_message_counts.items()},
    "iter_counts": {t: len(v) for t, v in log_times.items()},
    "message_count": stats.message_count, "streamed": streamed,
    "chunk_count": stats.chunk_count, "chunk_indexes": len(summary.chunk_indexes),
    "start": stats.message_start_time, "end": stats.message_end_time,
    "metadata": metadata, "texts": texts,
}))
'''


@pytest.fixture(scope="module")
def stock(tmp_path_factory):
    """(flight, decoded arrays, summary JSON) of a log read by the stock readers."""
    tmp = tmp_path_factory.mktemp("stock")
    flight = synthetic.flight(DURATION_S, seed=11, extra_names=("gyro_sf_x", "gyro_sf_y",
                                                                "gyro_sf_z"))
    path = tmp / "flight.mcap"
    synthetic.write_log(path, flight, seed=11, imu_samples_per_message=IMU_BLOCK, fix_hz=FIX_HZ)
    script = tmp / "stock_reader.py"
    script.write_text(STOCK_READER)
    done = subprocess.run([sys.executable, "-I", str(script), str(path), str(tmp / "out.npz")],
                          capture_output=True, text=True, check=False, cwd=tmp)
    assert done.returncode == 0, done.stderr
    return flight, path, dict(np.load(tmp / "out.npz")), json.loads(done.stdout)


def test_the_stock_reader_imports_nothing_of_the_project(stock):
    _, _, _, summary = stock
    assert summary["imported_project"] == []


def test_every_channel_decodes_and_the_summary_counts_are_right(stock):
    flight, _, _, summary = stock
    fixes = int(DURATION_S * FIX_HZ)
    expected = {"/truth/state": 1500, "/truth/fix": fixes, "/imu": -(-15000 // IMU_BLOCK),
                "/imu/ros": len(flight.imu), "/tf_static": 1, "/gps/fix": len(flight.gps.time_s),
                "/nav/state": len(flight.nav), "/nav/fix": fixes,
                "/nav/error": len(flight.nav), "/nav/filter": len(flight.nav),
                "/nav/innovation": len(flight.nav.innovation_time_s),
                "/nav/integrity": len(flight.nav),
                "/events": len(flight.events) + 2, "/truth/pose": fixes,
                "/nav/pose": fixes, "/tf": fixes}
    assert summary["iter_counts"] == expected
    assert summary["stat_counts"] == {**expected, "/nav/alarms": 0}  # no GPS fault: no alarm
    assert set(summary["topics"]) == {*expected, "/nav/alarms"}
    assert summary["message_count"] == summary["streamed"] == sum(expected.values())
    assert summary["chunk_count"] == summary["chunk_indexes"] > len(expected)
    epoch = epoch_ns(synthetic.EPOCH_UTC)
    assert summary["start"] == epoch  # the first truth row, t = 0
    assert summary["end"] == int(log_time_ns(time_s=DURATION_S, epoch_ns=epoch))
    assert summary["metadata"]["scenario"]["seed"] == "11"
    assert summary["metadata"]["scenario"]["epoch_utc"] == synthetic.EPOCH_UTC
    assert set(summary["metadata"]["versions"]) == {"imu-emulator", "jsbsim", "numpy"}


def test_imu_channels_hold_every_sample_bit_for_bit(stock):
    flight, _, arrays, _ = stock
    imu = flight.imu
    np.testing.assert_array_equal(arrays["/imu:time_s"], imu.time_s)
    np.testing.assert_array_equal(arrays["/imu:dt_s"], imu.dt_s)
    for k, axis in enumerate("xyz"):
        np.testing.assert_array_equal(arrays[f"/imu:delta_theta_{axis}_rad"], imu.dtheta_b[:, k])
        np.testing.assert_array_equal(arrays[f"/imu:delta_v_{axis}_mps"], imu.dv_b[:, k])
        flu = (1.0, -1.0, -1.0)[k]  # REP 103: FRD x, y, z are FLU x, -y, -z
        np.testing.assert_array_equal(arrays[f"/imu/ros:angular_velocity.{axis}"],
                                      flu * imu.dtheta_b[:, k] / imu.dt_s)
        np.testing.assert_array_equal(arrays[f"/imu/ros:linear_acceleration.{axis}"],
                                      flu * imu.dv_b[:, k] / imu.dt_s)
    log_time = log_time_ns(time_s=imu.time_s, epoch_ns=epoch_ns(synthetic.EPOCH_UTC))
    block_ends = np.minimum(np.arange(IMU_BLOCK, len(imu) + IMU_BLOCK, IMU_BLOCK), len(imu)) - 1
    np.testing.assert_array_equal(arrays["/imu:log_time"], log_time[block_ends])
    stamp = (arrays["/imu/ros:header.stamp.sec"].astype(np.uint64) * np.uint64(10**9)
             + arrays["/imu/ros:header.stamp.nanosec"].astype(np.uint64))
    centre = log_time_ns(time_s=imu.time_s - 0.5 * imu.dt_s,
                         epoch_ns=epoch_ns(synthetic.EPOCH_UTC))  # each interval's middle
    np.testing.assert_array_equal(stamp, centre)
    np.testing.assert_array_equal(arrays["/imu/ros:log_time"], log_time)
    assert set(arrays["/imu/ros:header.frame_id"]) == {"imu_link"}
    assert (arrays["/imu/ros:orientation_covariance"][:, 0] == -1.0).all()


def test_tf_static_chains_body_flu_body_frd_and_the_flu_imu_link(stock):
    """REP 103/145: base_link (FLU) -> base_link_frd (the emulator's body) -> imu_link (FLU),
    each pi about x, so imu_link is base_link: level, +g up reads +g on the IMU's z."""
    _, _, arrays, _ = stock
    chain = []
    for k in range(2):
        parent = arrays[f"/tf_static:transforms.{k}.header.frame_id"][0]
        child = arrays[f"/tf_static:transforms.{k}.child_frame_id"][0]
        q = [arrays[f"/tf_static:transforms.{k}.transform.rotation.{c}"][0] for c in "xyzw"]
        chain.append((parent, child, Rotation.from_quat(q)))  # scipy: scalar-last, as ROS
    assert [(p, c) for p, c, _ in chain] == [("base_link", "base_link_frd"),
                                             ("base_link_frd", "imu_link")]
    frd_in_flu, imu_in_frd = chain[0][2], chain[1][2]
    np.testing.assert_allclose(imu_in_frd.apply([0.0, 0.0, 9.8]), [0.0, 0.0, -9.8], atol=1e-12)
    np.testing.assert_allclose(imu_in_frd.apply([0.0, 1.0, 0.0]), [0.0, -1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose((frd_in_flu * imu_in_frd).as_matrix(), np.eye(3), atol=1e-12)


def test_truth_state_and_fix_match_the_decimated_truth(stock):
    flight, _, arrays, _ = stock
    truth = flight.truth
    rows = decimation_rows(truth.time_s, truth.dt_s, flight.truth_hz)
    np.testing.assert_array_equal(arrays["/truth/state:time_s"], truth.time_s[rows])
    np.testing.assert_array_equal(arrays["/truth/state:latitude_deg"],
                                  truth.lat_rad[rows] * RAD_TO_DEG)
    fix_rows = rows[decimation_rows(truth.time_s[rows], 1.0 / flight.truth_hz, FIX_HZ)]
    assert len(fix_rows) == int(DURATION_S * FIX_HZ)
    np.testing.assert_array_equal(arrays["/truth/fix:longitude"],
                                  truth.lon_rad[fix_rows] * RAD_TO_DEG)
    np.testing.assert_array_equal(arrays["/truth/state:velocity_east_mps"], truth.v_n[rows, 1])
    # attitude against scipy: q_nb scalar-first -> scipy's scalar-last, intrinsic z-y-x
    q = truth.q_nb[rows]
    yaw, pitch, roll = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_euler("ZYX", degrees=True).T
    for name, expected in (("roll_deg", roll), ("pitch_deg", pitch),
                           ("heading_deg", np.mod(yaw, 360.0))):
        delta = np.abs(arrays[f"/truth/state:{name}"] - expected)
        delta = np.minimum(delta, 360.0 - delta)
        assert delta.max() < ANGLE_TOL_DEG, f"{name}: worst {delta.max():.3g} deg"
    heading = arrays["/truth/state:heading_deg"]
    assert ((heading >= 0.0) & (heading < 360.0)).all()
    fix_ns = (arrays["/truth/fix:timestamp.seconds"].astype(np.uint64) * np.uint64(10**9)
              + arrays["/truth/fix:timestamp.nanos"].astype(np.uint64))
    np.testing.assert_array_equal(fix_ns, arrays["/truth/fix:log_time"])


def test_gps_fix_has_the_fixes_and_their_enu_covariance(stock):
    flight, _, arrays, summary = stock
    gps = flight.gps
    np.testing.assert_array_equal(arrays["/gps/fix:latitude"], gps.lat_rad * RAD_TO_DEG)
    np.testing.assert_array_equal(arrays["/gps/fix:altitude"], gps.alt_m)
    covariance = arrays["/gps/fix:position_covariance"]
    np.testing.assert_array_equal(covariance[:, [0, 4, 8]],
                                  np.tile(gps.sigma_r_n[[1, 0, 2]] ** 2, (len(gps.time_s), 1)))
    assert (arrays["/gps/fix:position_covariance_type"] == 2).all()  # DIAGONAL_KNOWN
    start, end = gps.outages[0]
    texts = summary["texts"]["/events"]
    assert "gps_withheld" in texts and "gps_restored" in texts
    assert not ((gps.time_s > start) & (gps.time_s < end)).any()


def test_nav_integrity_decodes_to_the_protection_levels_and_flags(stock):
    """HPL = K_H d_major with K_H = sqrt(-2 ln 1e-7) and d_major the larger of the synthetic
    nav's north/east sigmas (its covariance is diagonal), HPE its horizontal error, both
    protobuf floats (the float64 values rounded to binary32); the flags bools, as the Stanford
    regions define them on the float64 values; the alert limits doubles."""
    flight, _, arrays, _ = stock
    nav, hal = flight.nav, 555.6
    hpl = np.sqrt(-2.0 * np.log(1e-7)) * np.maximum(nav.sigma_r_n[:, 0], nav.sigma_r_n[:, 1])
    np.testing.assert_array_equal(arrays["/nav/integrity:hpl_m"], hpl.astype(np.float32))
    np.testing.assert_array_equal(arrays["/nav/integrity:time_s"], nav.time_s)
    hpe = arrays["/nav/error:horizontal_m"]
    np.testing.assert_array_equal(arrays["/nav/integrity:hpe_m"], hpe.astype(np.float32))
    assert arrays["/nav/integrity:misleading"].dtype == bool
    np.testing.assert_array_equal(arrays["/nav/integrity:misleading"], hpe > hpl)
    np.testing.assert_array_equal(arrays["/nav/integrity:hazardous"], (hpe > hal) & (hpl <= hal))
    assert (arrays["/nav/integrity:hal_m"] == hal).all()


def test_nav_channels_match_the_solution_and_its_error(stock):
    flight, _, arrays, _ = stock
    nav = flight.nav
    np.testing.assert_array_equal(arrays["/nav/state:latitude_deg"], nav.lat_rad * RAD_TO_DEG)
    fix = decimation_rows(nav.time_s, float(np.median(np.diff(nav.time_s))), FIX_HZ)
    assert len(fix) == int(DURATION_S * FIX_HZ)
    np.testing.assert_array_equal(arrays["/nav/fix:altitude"], nav.alt_m[fix])
    error = nav_error(nav, flight.truth, fix_lat_rad=synthetic.FIX_LAT_RAD,
                      fix_lon_rad=synthetic.FIX_LON_RAD,
                      inbound_course_rad=flight.inbound_course_rad)
    for name, values in vars(error).items():
        np.testing.assert_array_equal(arrays[f"/nav/error:{name}"], values, err_msg=name)
    np.testing.assert_array_equal(arrays["/nav/filter:gyro_bias_y_rps"], nav.gyro_bias[:, 1])
    np.testing.assert_array_equal(arrays["/nav/filter:sigma_attitude_down_rad"],
                                  nav.sigma_att_n[:, 2])
    np.testing.assert_array_equal(arrays["/nav/filter:gps_used"], nav.gps_used)
    np.testing.assert_array_equal(arrays["/nav/filter:extra_states"], nav.extra_states)
    np.testing.assert_array_equal(arrays["/nav/filter:sigma_extra"], nav.sigma_extra)
    np.testing.assert_array_equal(arrays["/nav/innovation:velocity_east"],
                                  nav.innovation_std[:, 4])


def test_events_carry_the_flight_timeline_in_time_order(stock):
    flight, _, arrays, summary = stock
    texts = summary["texts"]["/events"]
    assert [t for t in texts if not t.startswith("gps_")] == [e.message for e in flight.events]
    assert (np.diff(arrays["/events:log_time"].astype(np.int64)) >= 0).all()


def test_rerun_converts_the_log(stock, tmp_path):
    _, path, _, _ = stock
    rerun = Path(sys.executable).parent / "rerun"
    out = tmp_path / "flight.rrd"
    done = subprocess.run([str(rerun), "mcap", "convert", str(path), "-o", str(out)],
                          capture_output=True, text=True, check=False, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    stats = subprocess.run([str(rerun), "rrd", "stats", str(out)], capture_output=True,
                           text=True, check=False, cwd=tmp_path)
    assert stats.returncode == 0, stats.stderr[-2000:]
    rows_text = stats.stdout.split("num_rows =")[1].splitlines()[0]
    rows = int("".join(c for c in rows_text if c.isdigit()))  # digits grouped by thin spaces
    assert rows >= stock[3]["message_count"], stats.stdout  # every message became a row


def test_imu_ros_at_a_lower_rate_holds_block_mean_rates(tmp_path):
    flight = synthetic.flight(20.0, seed=2)
    path = tmp_path / "ros10.mcap"
    synthetic.write_log(path, flight, imu_ros_hz=10.0)
    with open(path, "rb") as f:
        decoded = [m for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()])
                   .iter_decoded_messages(topics=["/imu/ros"])]
    imu = flight.imu
    blocks = len(imu) // 10
    mean_rate = (imu.dtheta_b.reshape(blocks, 10, 3).sum(axis=1)
                 / imu.dt_s.reshape(blocks, 10).sum(axis=1)[:, None])
    got = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z]
                    for m in decoded])
    assert got.shape == mean_rate.shape
    np.testing.assert_allclose(got, mean_rate * [1.0, -1.0, -1.0], rtol=1e-12, atol=0)  # FLU
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in decoded])
    epoch_s = epoch_ns(synthetic.EPOCH_UTC) / 1e9
    centre = 0.5 * (imu.time_s[::10] - imu.dt_s[::10] + imu.time_s[9::10])
    np.testing.assert_allclose(stamps - epoch_s, centre, atol=1e-6)


def test_foxglove_poses_are_the_body_flu_in_enu_at_the_fix(stock):
    """/truth/pose read by the stock decoder against the /truth/state rows it was made of
    (those of /truth/fix): the
    position from WGS-84 radii at the fix with the second-order convergence of the parallel
    (good to 0.1 % over the 6 km synthetic circle), the attitude as FLU in ENU: yaw = 90 deg
    - heading, pitch = -pitch (nose up is a negative rotation about FLU's left y), roll
    unchanged."""
    _, _, arrays, _ = stock
    flight, _, _, _ = stock
    at_fixes = decimation_rows(arrays["/truth/state:time_s"], 1.0 / flight.truth_hz, FIX_HZ)
    state = {k.split(":")[1]: v[at_fixes] for k, v in arrays.items()
             if k.startswith("/truth/state:") and k != "/truth/state:log_time"}
    lat0, lon0 = synthetic.FIX_LAT_RAD, synthetic.FIX_LON_RAD
    a, e2 = 6378137.0, 6.69437999014e-3
    w = 1.0 - e2 * np.sin(lat0) ** 2
    r_north, r_east = a * (1.0 - e2) / w ** 1.5, a / np.sqrt(w)
    h = state["altitude_m"]
    east = np.radians(state["longitude_deg"] - np.degrees(lon0)) * (r_east + h) * np.cos(lat0)
    north = np.radians(state["latitude_deg"] - np.degrees(lat0)) * (r_north + h)
    north += east**2 * np.tan(lat0) / (2.0 * r_east)  # the parallel curves off the plane
    pose = "/truth/pose:pose."
    np.testing.assert_allclose(arrays[pose + "position.x"], east, rtol=1e-3, atol=0.5)
    np.testing.assert_allclose(arrays[pose + "position.y"], north, rtol=1e-3, atol=0.5)
    q = np.stack([arrays[pose + f"orientation.{c}"] for c in "xyzw"], axis=1)
    yaw, pitch, roll = Rotation.from_quat(q).as_euler("ZYX", degrees=True).T
    np.testing.assert_allclose(np.mod(yaw - (90.0 - state["heading_deg"]) + 180.0, 360.0),
                               180.0, atol=1e-9)
    np.testing.assert_allclose(pitch, -state["pitch_deg"], atol=1e-9)
    np.testing.assert_allclose(roll, state["roll_deg"], atol=1e-9)
    assert set(arrays["/truth/pose:frame_id"]) == set(arrays["/nav/pose:frame_id"]) == {"map"}
    assert set(arrays["/tf:child_frame_id"]) == {"base_link"}
    np.testing.assert_array_equal(arrays["/tf:translation.x"], arrays[pose + "position.x"])
