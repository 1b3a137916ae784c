"""The replay in a real browser: the .rrd of a 5-cycle log is served with the Rerun web viewer
on 127.0.0.1, Debian's headless Chromium opens it (software WebGL), driven over the Chrome
DevTools protocol (:mod:`imu_emulator.playback.screenshot`); the screenshot must show every
panel of the first screen drawn, the map's tracks included, not the loading screen.

"Drawn" is measured per panel (:data:`~imu_emulator.playback.screenshot.PANELS`): the map's
truth, nav and GPS tracks (tiles stay blank offline), the 3D tracks, the horizontal error and
HAL lines, the north/east/down errors, the GPS step and the truth bank must each cover the
share of their panel that a ~2 px line gives, and the loading screen gives none of.

Needs ``chromium`` (``apt-get install -y chromium``) and ``websocket-client``.
"""

import shutil

import pytest
from support.synthetic import write_racetrack_log

from imu_emulator import playback
from imu_emulator.playback.screenshot import PANELS, panel_shortfalls, render_in_chromium
from imu_emulator.record.reader import load


@pytest.mark.browser
def test_replay_renders_in_headless_chromium(tmp_path):
    assert shutil.which("chromium"), "needs Debian's chromium: apt-get install -y chromium"
    written = write_racetrack_log(tmp_path / "hold.mcap")
    rrd = playback.save_rrd(load(written.path), tmp_path / "hold.rrd")
    loading, shot, elapsed = render_in_chromium(rrd, tmp_path,
                                                lambda png: not panel_shortfalls(png))
    (tmp_path / "replay.png").write_bytes(shot)
    (tmp_path / "loading.png").write_bytes(loading)
    print(f"rendered after {elapsed:.0f} s")
    # the metric can fail: the loading screen the page first shows has none of the colours
    assert len(panel_shortfalls(loading)) == sum(len(c) for _, c, _ in PANELS.values())
    assert not panel_shortfalls(shot), (
        f"after {elapsed:.0f} s: {panel_shortfalls(shot)}; screenshot {tmp_path / 'replay.png'}")
