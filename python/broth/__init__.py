"""broth from Python: warehouse order-picking simulations for heterogeneous
robot swarms, with runs and sweeps as polars DataFrames.

- ``Scenario.default()``, ``Scenario.load(path, set={...})``,
  ``Scenario.from_toml(text)``: validated scenarios (``ScenarioError``
  otherwise, with the command line's file, line, column and key).
- ``run(scenario, seed=None, cycles=False, series=None, threads=1)``: one
  run; its ``runs``, ``robots``, ``cycles`` and ``series`` tables, equal to
  the Parquet files ``broth run --out`` writes.
- ``sweep(scenario_or_path, out, ...)``: ``broth sweep`` into a folder;
  ``scan(out, table)``: a LazyFrame over a finished folder.
- ``Simulation(scenario, seed)``: a run stepped from a notebook, with
  ``robots()``, ``metrics()`` and its picture.
- ``broth.env.parallel_env(scenario, seed)``: a PettingZoo environment in
  which your policy picks the avoidance method of every robot whose
  selector is ``external``, at each of its conflicts (``pip install
  './python[env]'``).

The simulation is broth's Rust library; this package releases the GIL
while it runs. See the package's README for more.
"""

from ._broth import TABLES, Scenario, Simulation, __version__, run
from ._errors import BrothError, Problem, ScenarioError, SweepError
from ._result import RunResult
from ._sweep import scan, sweep

__all__ = [
    "TABLES",
    "BrothError",
    "Problem",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "SweepError",
    "__version__",
    "run",
    "scan",
    "sweep",
]
