"""Regenerate the README's figures from the default scenario: ``make figures``.

Flies ``scenarios/default.toml`` once (through ``paper_tests.py --only default --docs docs``:
``docs/fig2.png``, ``docs/fig3.png``, ``docs/paper_comparison.md``), saves its Rerun recording
and captures the web viewer in headless Chromium once every panel of the first screen is drawn
(``docs/replay.png``; needs ``apt-get install -y chromium``). ``docs/figures.json`` records the
SHA-256 of the files each figure shows (the scenario and the code that draws it), and a test
fails when any of them has changed since: the figure is older than what it shows.
"""

import hashlib
import json
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MANIFEST = ROOT / "docs" / "figures.json"
_REPORT = ["scenarios/default.toml", "analysis/report.py", "analysis/plots.py",
           "analysis/comparison.py"]
FIGURE_INPUTS = {
    "docs/replay.png": ["scenarios/default.toml", "imu_emulator/playback/blueprint.py",
                        "imu_emulator/playback/recording.py"],
    "docs/fig2.png": _REPORT, "docs/fig3.png": _REPORT, "docs/paper_comparison.md": _REPORT,
}
"""Each figure -> the files whose content it shows."""


def input_hashes(figure: str) -> dict[str, str]:
    """SHA-256 of each input of ``figure`` as it is now."""
    return {path: hashlib.sha256((ROOT / path).read_bytes()).hexdigest()
            for path in FIGURE_INPUTS[figure]}


def main(argv: Sequence[str] | None = None) -> int:
    sys.path.insert(0, str(ROOT / "scenarios"))
    import paper_tests

    from imu_emulator.playback import save_rrd
    from imu_emulator.playback.screenshot import panel_shortfalls, render_in_chromium
    from imu_emulator.record import load

    with tempfile.TemporaryDirectory(prefix="imu-emulator-figures-") as folder:
        out = Path(folder)
        status = paper_tests.main(["--only", "default", "--docs", str(ROOT / "docs"),
                                   "--out", str(out), "--no-reports", *(argv or [])])
        if status:
            return status
        rrd = save_rrd(load(out / "default.mcap"), out / "default.rrd")
        _, shot, elapsed = render_in_chromium(rrd, out, lambda png: not panel_shortfalls(png))
        if panel_shortfalls(shot):
            print(f"replay not drawn after {elapsed:.0f} s: {panel_shortfalls(shot)}",
                  file=sys.stderr)
            return 1
        (ROOT / "docs" / "replay.png").write_bytes(shot)
    MANIFEST.write_text(json.dumps({f: input_hashes(f) for f in FIGURE_INPUTS}, indent=2)
                        + "\n")
    print(f"figures: {', '.join(FIGURE_INPUTS)}; manifest {MANIFEST.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
