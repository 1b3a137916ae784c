"""Monte Carlo over IMU error populations: the containment risk of a spec, and the spec for a
risk (the paper's closing question, "what are the statistics?").

The flight is flown once; N realizations of the IMU are drawn from a population (each error
term a distribution over units: :mod:`.population`) and navigated over it, vectorized over the
run axis in memory-bounded batches (:mod:`.engine`), in this process or on Dask
(:mod:`.batches`); each run leaves one summary row, and the study reports the error
distribution, P(error > HAL) with its Clopper-Pearson interval and each term's share of the
error (:mod:`.study`, :mod:`.statistics`). :mod:`.spec` inverts it: the largest 1-sigma gyro
misalignment whose risk of exceeding the HAL stays below a given probability. :mod:`.sweep`
runs a grid of scenarios. :mod:`.commands` are the CLI entry points. Those two fly, so this
package's ``__init__`` imports neither and loads no JSBSim.

The linear risk engine answers down to certification risks (1e-7) in seconds: the error is
linear in the population's terms, so a few full navigations give its map (:mod:`.linear`),
whose tail is integrated exactly or sampled by directions (:mod:`.tail`, :mod:`.risk`);
:mod:`.linear_spec` inverts it for the spec, and the full engine checks it by importance
sampling around the failure region (:func:`.risk.full_importance`).

Run i of a scenario with seed s is the same unit and the same noise wherever and in whatever
batch it runs: its term values come from ``run_seed(stage_seed(s, "population"), i)``, its
random processes from ``run_seed(stage_seed(s, "imu"), i)`` (``trial(seed)`` semantics).
"""

from imu_emulator.montecarlo.engine import Shared, prepare, run_batch
from imu_emulator.montecarlo.population import Population, population_from_config
from imu_emulator.montecarlo.spec import SpecResult, invert_spec, spec_text
from imu_emulator.montecarlo.study import MonteCarloResult, monte_carlo, report, report_text

__all__ = ["MonteCarloResult", "Population", "Shared", "SpecResult", "invert_spec",
           "monte_carlo", "population_from_config", "prepare", "report", "report_text",
           "run_batch", "spec_text"]
