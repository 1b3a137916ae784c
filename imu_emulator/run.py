"""One flight test end to end: fly, emulate the IMU, navigate, and log as each stage finishes.

The log is opened before JSBSim starts and every stage's values are written as soon as the
stage returns, so a fault or Ctrl-C at any point leaves a valid, closed MCAP holding all that
was computed, ending with an ``error:<reason>`` event. The run then writes
``<name>.summary.json`` (blocks ``flight``, ``nav``, ``timing``) and prints the verdict table.
"""

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from imu_emulator import scenario as scenario_io
from imu_emulator.containment import containment_rows, segment_containment
from imu_emulator.flight import Flight, flight_summary, fly
from imu_emulator.flight.approach import approach_path_ne
from imu_emulator.gnss import GnssFixes, first_outage_rows, make_fixes
from imu_emulator.imu import ImuModel, ImuSamples, ideal_increments, measure
from imu_emulator.nav.baro import make_baro
from imu_emulator.nav.imu_errors import ImuErrorSigmas
from imu_emulator.nav.navigator import initial_state, navigate
from imu_emulator.nav.solution import NavSolution
from imu_emulator.record import ErrorTrack, LogWriter, package_versions
from imu_emulator.scenario import Scenario
from imu_emulator.seeds import stage_rng, stage_seed

EXIT_FAULT = 1
EXIT_INTERRUPTED = 130


@dataclass
class RunResult:
    """Everything a run computed (``None`` for a stage not reached)."""

    scenario: Scenario
    mcap_path: Path
    flight: Flight | None = None
    imu: ImuSamples | None = None
    gnss: GnssFixes | None = None
    nav: NavSolution | None = None
    nav_error: ErrorTrack | None = None
    error: str | None = None
    timing: dict = field(default_factory=dict)


class _Clock:
    """Wall time per stage, for the summary's ``timing`` block."""

    def __init__(self, timing: dict) -> None:
        self.timing = timing
        self.start = time.perf_counter()

    def lap(self, key: str, since: float) -> float:
        now = time.perf_counter()
        self.timing[key] = self.timing.get(key, 0.0) + now - since
        return now


def _progress_bar(enabled: bool):
    """A tqdm bar over simulated seconds on a terminal; nothing when stderr is not one."""
    if not (enabled and sys.stderr.isatty()):
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=1, unit="sim s", file=sys.stderr, leave=False, mininterval=0.2)

    def update(sim_s: float, total_s: float) -> None:
        bar.total = round(max(total_s, sim_s))
        bar.update(round(sim_s) - bar.n)

    return update, bar.close


def execute(s: Scenario, mcap_path: Path, *, progress: bool = False) -> RunResult:
    """Run every stage of a validated scenario, writing the log as they finish.

    Ctrl-C at any stage ends the run with ``result.error == "interrupted"`` and a closed log
    ending in ``error:interrupted``; every stage value computed before it is kept.
    """
    result = RunResult(s, mcap_path)
    clock = _Clock(result.timing)
    with LogWriter(mcap_path, scenario_toml=scenario_io.to_toml(s), seed=s.seed,
                   epoch_utc=s.epoch_utc, versions=package_versions(),
                   imu_ros=s.record.imu_ros,
                   imu_ros_hz=s.record.imu_ros_hz or None,
                   imu_samples_per_message=s.record.imu_samples_per_message,
                   fix_hz=s.record.fix_hz) as log:
        try:
            _run_stages(s, log, result, clock, progress)
        except KeyboardInterrupt:
            if result.error is None:
                log.write_error("interrupted")
            result.error = "interrupted"
        t = time.perf_counter()
    clock.lap("record_s", t)  # closing finishes the chunks compressed in the background
    result.timing["wall_s"] = time.perf_counter() - clock.start
    return result


def _run_stages(s: Scenario, log: LogWriter, result: RunResult, clock: _Clock,
                progress: bool) -> None:
    update, close_bar = _progress_bar(progress)
    t = time.perf_counter()
    try:
        result.flight = flight = fly(s, progress=update)
    finally:
        close_bar()
    t = clock.lap("jsbsim_s", t)
    log.write_truth(flight.truth, truth_hz=s.record.truth_hz)
    log.write_events(flight.events)  # ends with error:<reason> if the flight faulted
    t = clock.lap("record_s", t)
    if flight.error is not None:
        result.error = flight.error
        return

    model = ImuModel.from_config(s.imu)
    result.imu = imu = measure(ideal_increments(flight.truth, s.imu.rate_hz), model,
                               stage_seed(s.seed, "imu"))
    t = clock.lap("imu_s", t)
    log.write_imu(imu)
    t = clock.lap("record_s", t)

    result.gnss = gnss = make_fixes(flight.truth, flight.events, s.gps,
                                    stage_rng(s.seed, "gnss"))
    baro = make_baro(flight.truth, s.baro, stage_rng(s.seed, "baro"))
    sigmas = ImuErrorSigmas.from_model(model)
    init = initial_state(flight.truth, imu, baro, s.nav, sigmas, stage_rng(s.seed, "nav_init"))
    result.nav = nav = navigate(imu, gnss, baro, init, s.nav, sigmas)
    t = clock.lap("nav_s", t)
    log.write_gps(gnss)
    hold = flight.hold
    result.nav_error = log.write_nav(
        nav, flight.truth, fix_lat_rad=hold.fix_lat_rad, fix_lon_rad=hold.fix_lon_rad,
        inbound_course_rad=hold.inbound_course_rad)
    clock.lap("record_s", t)


def nav_summary(result: RunResult) -> dict:
    """The ``nav`` block of summary.json, judged over the first GPS outage on the
    ``/nav/error`` rows the log holds (none if the run ended before they were written)."""
    nav, err, hal_m = result.nav, result.nav_error, result.scenario.containment.hal_m
    if err is None:
        return {"hal_m": hal_m}
    out = {"hal_m": hal_m, "outages": result.gnss.outages.tolist()}
    rows, end_row, window = first_outage_rows(nav.time_s, result.gnss)
    start, end, k_end = float(window[0]), float(window[1]), rows[end_row]
    horizontal = err.horizontal_m
    out.update({
        "outage_start_s": start,
        "outage_end_s": end,
        "outage_duration_s": end - start,
        "horizontal_error_m_at_outage_end": float(horizontal[k_end]),
        "horizontal_error_m_max_in_outage": float(horizontal[rows].max()),
        "north_error_m_at_outage_end": float(err.north_m[k_end]),
        "east_error_m_at_outage_end": float(err.east_m[k_end]),
        "hal_exceeded": bool(horizontal[rows].max() > hal_m),
    })
    if result.flight.vertical is not None:
        out["approach_containment"] = segment_containment(
            result.flight, nav.time_s, horizontal, result.scenario.approach_procedure.containment)
    return out


def summary(result: RunResult) -> dict:
    """summary.json: ``flight``, ``nav`` and ``timing`` blocks, plus the error if any."""
    return {
        "scenario": result.scenario.name,
        "seed": result.scenario.seed,
        "log": result.mcap_path.name,
        "error": result.error,
        "flight": flight_summary(result.flight) if result.flight is not None else {},
        "nav": nav_summary(result),
        "timing": {k: round(v, 4) for k, v in result.timing.items()},
    }


def verdict_table(summary_doc: dict) -> str:
    """The final table printed after a run."""
    nav = summary_doc["nav"]
    if "horizontal_error_m_at_outage_end" not in nav:
        return f"run ended early: {summary_doc['error']}"
    verdict = "FAIL (HAL exceeded)" if nav["hal_exceeded"] else "PASS"
    rows = [
        ("outage", f"{nav['outage_start_s']:.1f} s to {nav['outage_end_s']:.1f} s "
                   f"({nav['outage_duration_s'] / 60:.1f} min)"),
        ("horizontal error at outage end",
         f"{nav['horizontal_error_m_at_outage_end']:.1f} m (N "
         f"{nav['north_error_m_at_outage_end']:+.1f}, E {nav['east_error_m_at_outage_end']:+.1f})"),
        ("max horizontal error in outage", f"{nav['horizontal_error_m_max_in_outage']:.1f} m"),
        ("horizontal alert limit", f"{nav['hal_m']:.1f} m"),
        ("verdict", verdict),
        *containment_rows(nav.get("approach_containment", [])),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def save_recording(result: RunResult, rrd_path: str | Path) -> Path:
    """The Rerun recording of a run's log, with the racetrack the run planned."""
    from imu_emulator.playback import save_rrd
    from imu_emulator.record import load

    reference = None
    if result.flight is not None:
        reference = np.stack(result.flight.hold.racetrack_ne(), axis=1)
        if result.flight.vertical is not None:  # the racetrack ends at the IAF
            reference = np.vstack([reference, approach_path_ne(result.flight.path)])
    return save_rrd(load(result.mcap_path), rrd_path, reference_ne_m=reference,
                    hal_m=result.scenario.containment.hal_m)


def run_scenario(path: str, *, overrides: list[str], out_dir: str, progress: bool,
                 rerun: str | None = None) -> int:
    """``imu-emulator run``: validate, run, write the summary, print the table, and with
    ``rerun`` write the Rerun recording of the log. Returns the exit status."""
    s = scenario_io.load(path, overrides)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    mcap_path = out / f"{s.name}.mcap"
    result = execute(s, mcap_path, progress=progress)
    doc = summary(result)
    summary_path = out / f"{s.name}.summary.json"
    summary_path.write_text(json.dumps(doc, indent=2) + "\n")
    print(verdict_table(doc))
    print(f"log: {mcap_path}\nsummary: {summary_path}")
    if rerun:
        print(f"recording: {save_recording(result, rerun)}")
    if result.error == "interrupted":
        print(f"interrupted: {mcap_path} holds what was computed", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_FAULT if result.error else 0
