"""The ``imu-emulator montecarlo | spec | sweep`` commands: validate everything, fly, run, write
the files, print the report. Each returns the exit status (0 done, 1 the flight ended early);
bad input raises ScenarioError / ImuEmulatorError before anything flies.

Files written to ``out_dir``:

- ``montecarlo``: ``<name>.montecarlo.parquet`` (one row per run) and ``<name>.montecarlo.json``
  (the report);
- ``spec``: ``<name>.spec.json`` (the answer, the classes) and ``<name>.spec.parquet`` (each
  run's critical sigma);
- ``sweep``: ``<grid>.sweep.parquet`` (one row per cell).
"""

import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from imu_emulator import scenario as scenario_io
from imu_emulator.errors import ScenarioError
from imu_emulator.flight import Flight, fly
from imu_emulator.montecarlo import study, sweep
from imu_emulator.montecarlo.engine import prepare
from imu_emulator.montecarlo.population import (
    Population,
    check_quantization,
    population_from_config,
)
from imu_emulator.montecarlo.spec import invert_spec, spec_text
from imu_emulator.scenario import Scenario


def _progress(label: str):
    """A one-line progress printer on a terminal's stderr, else None."""
    if not sys.stderr.isatty():
        return None

    def show(done: int, total: int) -> None:
        print(f"\r{label}: {done}/{total}", end="\n" if done == total else "", file=sys.stderr,
              flush=True)

    return show


def _load(path: str, overrides: Sequence[str], navigator: str | None
          ) -> tuple[Scenario, Population]:
    """The validated scenario and its population (ScenarioError before anything runs)."""
    extra = [f'montecarlo.navigator="{navigator}"'] if navigator is not None else []
    s = scenario_io.load(path, list(overrides) + extra)
    population = population_from_config(s.montecarlo, s.seed, path)
    check_quantization(s.imu, path)
    return s, population


def _fly(s: Scenario) -> Flight | None:
    flight = fly(s)
    if flight.error is not None:
        print(f"flight ended early: {flight.error}; no Monte Carlo over a partial flight",
              file=sys.stderr)
        return None
    return flight


def _check_runs(runs: int | None, key: str) -> None:
    if runs is not None and runs < 1:
        raise ScenarioError(f"{key} = {runs}: must be an integer >= 1")


def montecarlo_command(path: str, *, runs: int | None = None, dask: str | None = None,
                       overrides: Sequence[str] = (), out_dir: str = "runs",
                       navigator: str | None = None) -> int:
    """``imu-emulator montecarlo SCENARIO --runs N [--dask ADDRESS|local]``.

    Parameters
    ----------
    path : scenario file; its ``[montecarlo]`` table defines the population.
    runs : None = ``montecarlo.runs``.
    dask : None (in-process), ``"local"`` or a scheduler address.
    overrides : ``--set key=value`` strings.
    out_dir : output folder.
    navigator : None = ``montecarlo.navigator``; ``"filter"`` or ``"free_inertial"``.
    """
    _check_runs(runs, "--runs")
    s, population = _load(path, overrides, navigator)
    flight = _fly(s)
    if flight is None:
        return 1
    result = study.monte_carlo(prepare(s, flight, population), population,
                               runs or s.montecarlo.runs, dask=dask,
                               on_batch=_progress("runs"))
    doc = study.report(result, s.containment.hal_m)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table, summary = out / f"{s.name}.montecarlo.parquet", out / f"{s.name}.montecarlo.json"
    result.write_parquet(table)
    summary.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    print(study.report_text(doc))
    print(f"runs: {table}\nreport: {summary}")
    return 0


def spec_command(path: str, *, hal_m: float | None = None, risk: float = 1e-3,
                 runs: int | None = None, dask: str | None = None, overrides: Sequence[str] = (),
                 out_dir: str = "runs", navigator: str | None = None) -> int:
    """``imu-emulator spec SCENARIO --hal 556 --risk 1e-3 [--runs N] [--dask ADDRESS|local]``.

    Parameters
    ----------
    hal_m : horizontal alert limit, m; None = ``containment.hal_m``.
    risk : allowed probability of exceeding it.
    runs : None = ceil(10 / risk). The rest as :func:`montecarlo_command`.
    """
    _check_runs(runs, "--runs")
    s, _ = _load(path, overrides, navigator)
    hal = s.containment.hal_m if hal_m is None else hal_m
    flight = _fly(s)
    if flight is None:
        return 1
    r = invert_spec(s, flight, hal_m=hal, risk=risk, runs=runs, dask=dask,
                    on_batch=_progress("runs"))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"scenario": s.name, "hal_m": hal, "risk": risk, "confidence": r.confidence,
           "runs": r.runs, "navigator": "filter" if r.use_filter else "free_inertial",
           "sigma_estimate": r.sigma_estimate, "sigma_interval": list(r.sigma_interval),
           "sigma_bound": r.sigma_bound, "allowed_exceedances": r.allowed_exceedances,
           "refined_runs": int(r.refined.sum()), "iterations": r.iterations,
           "converged": r.converged, "ranking_checked": r.ranking_checked,
           "classes": [{"name": c.name, "f": c.f, "unit_max_error_m": c.unit_error_m,
                        "p_exceed": vars(c.population)} for c in r.classes],
           "wall_s": r.wall_s}
    summary, table = out / f"{s.name}.spec.json", out / f"{s.name}.spec.parquet"
    summary.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table({"run": np.arange(r.runs), "critical_sigma": r.critical_sigma,
                             "refined": r.refined}), table)
    print(spec_text(r, s.name))
    print(f"spec: {summary}\nper-run critical sigma: {table}")
    return 0


def sweep_command(path: str, *, dask: str | None = None, out_dir: str = "runs") -> int:
    """``imu-emulator sweep GRID.toml [--dask ADDRESS|local]``: one table out."""
    def show(done: int, total: int, row: dict) -> None:
        print(f"cell {done}/{total} done: {row.get('p_exceed', row['error'])}",
              file=sys.stderr)

    rows = sweep.run_sweep(path, dask=dask, on_cell=show if sys.stderr.isatty() else None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = out / f"{Path(path).stem}.sweep.parquet"
    sweep.write_table(rows, table)
    print(sweep.sweep_text(rows, sweep.grid_axes(rows)))
    print(f"table: {table}")
    return 1 if any(row["error"] for row in rows) else 0


__all__ = ["montecarlo_command", "spec_command", "sweep_command"]
