"""/imu streamed block by block as the flight goes: the same messages as the whole record
written at once."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from imu_emulator.imu import ImuSamples
from imu_emulator.record import LogWriter

RATE_HZ = 100.0
N = 1234  # not a multiple of a message's samples: the last message is short


def record() -> ImuSamples:
    rng = np.random.default_rng(3)
    dt = np.full(N, 1.0 / RATE_HZ)
    return ImuSamples(time_s=np.cumsum(dt), dt_s=dt, dtheta_b=rng.normal(0, 1e-4, (N, 3)),
                      dv_b=rng.normal(0, 1e-2, (N, 3)))


def imu_messages(path, blocks: list[slice] | None, **options) -> list[tuple]:
    imu = record()
    with LogWriter(path, scenario_toml="", seed=0, epoch_utc="2026-01-01T00:00:00Z",
                   versions={}, **options) as log:
        if blocks is None:
            log.write_imu(imu)
        else:
            for b in blocks:
                log.write_imu(imu.rows(b.start, b.stop), more=True)
            log.end_imu()
    with open(path, "rb") as f:
        return [(c.topic, m.log_time, m.sequence, m.data)
                for _, c, m in make_reader(f).iter_messages()
                if c.topic.startswith(("/imu", "/tf"))]


@settings(max_examples=25, deadline=None)
@given(cuts=st.lists(st.integers(0, N), max_size=12), per_message=st.sampled_from([1, 7, 10]),
       ros_hz=st.sampled_from([None, 10.0, 30.0]))
def test_streamed_blocks_log_the_whole_records_messages(tmp_path_factory, cuts, per_message,
                                                        ros_hz):
    folder = tmp_path_factory.mktemp("imu")
    bounds = [0, *sorted(cuts), N]
    blocks = [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    options = {"imu_samples_per_message": per_message, "imu_ros_hz": ros_hz}
    whole = imu_messages(folder / "whole.mcap", None, **options)
    streamed = imu_messages(folder / "streamed.mcap", blocks, **options)
    assert streamed == whole
    topics = {m[0] for m in whole}
    assert topics == {"/imu", "/imu/ros", "/tf_static"}
    assert sum(m[0] == "/imu" for m in whole) == -(-N // per_message)
