"""Type stubs of broth's compiled module (``broth._broth``); use it through ``broth``."""

from __future__ import annotations

import os
from typing import Any, Mapping, final

import polars as pl

from ._result import RunResult

__all__ = ["__version__", "TABLES", "Scenario", "Simulation", "_ArrowTable", "run", "run_sweep", "dataset"]
__version__: str
#: The tables a run or sweep writes: runs, robots, cycles, series.
TABLES: list[str]
#: The names of a deciding robot's observation entries (``broth.env``), in order.
OBSERVATION_FIELDS: list[str]

_Path = str | os.PathLike[str]
_Set = Mapping[str, Any] | None

@final
class Scenario:
    """A complete, validated scenario: every parameter of a run.

    Make one with ``Scenario.default()``, ``Scenario.load(path)`` or
    ``Scenario.from_toml(text)``, each taking ``set=`` overrides like the
    command line's ``--set``: dotted keys to Python values, written as TOML
    (``{"world.robots": 30, "avoidance.selector": "random"}``; a ``str`` is
    a TOML string, a ``list`` an array, a ``dict`` an inline table; a single
    method for ``avoidance.actions`` is a one-entry list, as with
    ``--set``). Bad input raises ``broth.ScenarioError`` with the file,
    line, column, key and what is allowed, as the command line reports it
    (overrides are in the file ``"--set"``). A scenario does not change:
    ``with_values`` returns a new one. Scenarios compare equal when every
    parameter is equal, and pickle as their TOML text.
    """

    @staticmethod
    def default(set: _Set = None) -> Scenario:
        """The built-in default world (``scenarios/default.toml``), with overrides."""
    @staticmethod
    def load(path: _Path, set: _Set = None) -> Scenario:
        """The scenario file at ``path``, with overrides."""
    @staticmethod
    def from_toml(text: str, set: _Set = None, *, file: str = "<string>") -> Scenario:
        """A scenario from TOML text; ``file`` names it in errors."""
    def to_toml(self) -> str:
        """The scenario as a scenario file (TOML): every key, resolved.
        ``Scenario.from_toml`` of it is the same scenario."""
    def with_values(self, values: Mapping[str, Any]) -> Scenario:
        """A copy with ``values`` applied and validated again, as ``set=`` would."""
    def to_dict(self) -> dict[str, Any]:
        """Every parameter as ``{dotted key: value}``, as the ``runs`` table's
        parameter columns hold them (without ``seeds`` and ``[sweep]``)."""
    def __getitem__(self, key: str, /) -> Any:
        """The value of one dotted key, e.g. ``scenario["world.robots"]``."""
    @property
    def name(self) -> str:
        """The scenario's name."""
    @property
    def duration(self) -> float:
        """The run's length, s."""
    @property
    def warmup(self) -> float:
        """The start of the measured window, s."""
    @property
    def seed(self) -> int:
        """The seed of a run of this scenario."""
    @property
    def seeds(self) -> list[int]:
        """The seeds a sweep crosses with its axes."""
    @property
    def robots(self) -> int:
        """The number of robots."""
    @property
    def environment(self) -> str:
        """``"warehouse"``, or ``"foraging"`` for the arena (a ``[foraging]`` table)."""
    @property
    def actions(self) -> list[str]:
        """The action set: the avoidance methods, canonically written."""
    @property
    def sweep(self) -> dict[str, list[Any]]:
        """The ``[sweep]`` axes: ``{dotted key: [values]}``."""
    @property
    def hash(self) -> str:
        """The ``scenario_hash`` column: names the configuration (all but the seeds)."""
    @property
    def run_id(self) -> str:
        """The ``run_id`` column of a run of this scenario with its seed."""
    def __eq__(self, value: object, /) -> bool: ...

def run(
    scenario: Scenario,
    seed: int | None = None,
    cycles: bool = False,
    series: float | None = None,
    threads: int | None = 1,
) -> RunResult:
    """Runs ``scenario`` to its end and returns its tables.

    The tables are those ``broth run --out DIR [--cycles] [--series S]``
    writes for the same scenario and seed: the same columns, types and
    values. seed: the run's seed (default: the scenario's ``seed``).
    cycles: also the ``cycles`` table. series: also the ``series`` table,
    in bins of this many seconds. threads: threads of each step (``None``:
    all cores); the results are the same for any number. The GIL is
    released while it simulates, so runs in several Python threads go on
    at once; Ctrl-C raises ``KeyboardInterrupt`` within a fraction of a
    second.
    """

@final
class Simulation:
    """A run in progress, advanced from Python.

    Built at time 0 exactly as ``broth.run`` builds the run (the same
    arguments); ``step`` and ``run_until`` advance it with the GIL released
    (Ctrl-C stops them between slices of about 50 ms, leaving the run where
    it got to, able to go on). Stepped to its end, ``result()`` holds the
    tables ``broth.run`` returns. In Jupyter it shows itself as the
    snapshot ``broth snapshot`` draws. Warehouse and arena scenarios.
    """

    def __new__(
        cls,
        scenario: Scenario,
        seed: int | None = None,
        *,
        cycles: bool = False,
        series: float | None = None,
        threads: int | None = 1,
    ) -> Simulation: ...
    def step(self, n: int = 1) -> int:
        """Takes ``n`` steps (fewer at the end of the run); returns how many."""
    def run_until(self, t: float) -> int:
        """Steps until simulated time ``t``, s (or the end of the run);
        returns the steps taken. A time already passed takes none."""
    @property
    def time(self) -> float:
        """Simulated time, s."""
    @property
    def steps(self) -> int:
        """Steps taken."""
    @property
    def finished(self) -> bool:
        """Whether the run has reached its duration."""
    @property
    def duration(self) -> float:
        """The run's length, s."""
    @property
    def seed(self) -> int:
        """The run's seed."""
    @property
    def scenario(self) -> Scenario:
        """The run's scenario (with its seed)."""
    @property
    def wall_seconds(self) -> float:
        """Wall time spent stepping so far, s."""
    def robots(self) -> pl.DataFrame:
        """One row per robot, now.

        ``id`` (UInt32), ``x``, ``y`` (u; cm in the arena), ``heading``
        (rad, from +x), ``speed`` (per s), ``mode`` (``"program"`` or
        ``"avoidance"``), ``blocked`` (standing after a physical collision),
        ``task`` (``"deliver"``, ``"refill"``, ``"store"``, ``"park"``,
        ``"idle"``; in the arena ``"wander"`` or ``"go_home"``), ``stage``
        (the warehouse task's stage, e.g. ``"to bucket"``; null in the
        arena), ``action`` (UInt32) and ``method`` (the running avoidance
        method's index in the action set and its text; null in program
        mode), ``loaded`` (carrying a bucket; in the arena an item).
        """
    def metrics(self) -> dict[str, int | float | bool | str]:
        """The run's metrics so far: the metric columns of the ``runs``
        table, over the measured window up to now."""
    def open_cycles(self) -> list[tuple[int, float, int]]:
        """The cycles still open now, as (robot, start, action): each robot's
        last conflict, whose P still runs (at the end of a run, the actions
        the ``cycles`` table does not hold)."""
    def result(self) -> RunResult:
        """The run's tables now, as ``broth.run`` returns them at the end."""
    def svg(self, scale: float | None = None) -> str:
        """The snapshot ``broth snapshot`` draws, as SVG text, at ``scale``
        px per unit (default 3 in the warehouse, 6 in the arena; at most 50)."""
    def _repr_svg_(self) -> str: ...

@final
class _ArrowTable:
    """A table on its way to polars, read once through the Arrow PyCapsule protocol."""

    def __arrow_c_stream__(self, requested_schema: object | None = None) -> object: ...

def run_sweep(
    scenario: Scenario,
    out: str,
    jobs: int | None = None,
    shard: str | tuple[int, int] | None = None,
    *,
    threads_per_run: int = 1,
    cycles: bool = False,
    series: float | None = None,
    force: bool = False,
) -> dict[str, Any]:
    """``broth sweep`` into ``out``; ``broth.sweep`` wraps it."""

def dataset(out: str, table: str, partial: bool = False) -> dict[str, Any]:
    """What ``broth.scan`` reads of a result folder; ``broth.scan`` wraps it."""

class DecisionRun:
    """A run whose ``external`` robots take their actions from Python, one
    call per decision point; ``broth.env`` builds the PettingZoo
    environment on it. Raises ``ValueError`` if no selector is
    ``external``."""

    def __init__(self, scenario: Scenario, seed: int | None = None) -> None: ...
    def advance(self) -> bool:
        """Runs on (GIL released) to the next decision point with robots
        waiting, or to the end; True when robots wait."""
    def decision(self) -> tuple[list[int], bytes]:
        """The waiting robots' ids and their observations: float32, row by
        row, ``len(OBSERVATION_FIELDS)`` per robot."""
    def rewards(self) -> tuple[list[int], list[float], list[dict[str, Any]]]:
        """The external robots that closed cycles since the last call, the
        sum of those cycles' rewards, and the last of them."""
    def answer(self, actions: list[int]) -> None:
        """The waiting robots' actions, in the order ``decision`` listed
        them; ``ValueError`` (changing nothing) for a wrong count or an
        action out of range."""
    @property
    def external(self) -> list[int]: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def actions(self) -> list[str]: ...
    @property
    def time(self) -> float: ...
    @property
    def finished(self) -> bool: ...
    @property
    def decisions(self) -> int: ...
    @property
    def delivered(self) -> int: ...
    def result(self) -> RunResult: ...
    def svg(self, scale: float | None = None) -> str: ...
