"""broth.run: the tables equal the command line's Parquet files for the same
scenario and seed, whatever the threads, and Python threads run at once."""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import polars as pl
import pytest
from polars.testing import assert_frame_equal

import broth


def cli_tables(cli, tmp_path, *args):
    """`broth run ARGS --out DIR`'s tables, read back."""
    out = tmp_path / "cli"
    cli("run", *args, "--out", out, "--json")
    return {p.stem: pl.read_parquet(p) for p in out.glob("*.parquet")}


def assert_same_tables(result: broth.RunResult, tables: dict[str, pl.DataFrame]):
    names = {"runs", "robots"} | {n for n in ("cycles", "series") if getattr(result, n) is not None}
    assert set(tables) == names
    for name, table in tables.items():
        mine = getattr(result, name)
        assert mine.schema == table.schema, name
        assert_frame_equal(mine, table, check_exact=True)


def test_default_world_equals_the_command_line(cli, tmp_path):
    s = broth.Scenario.default(set={"duration": 40.0, "warmup": 10.0})
    r = broth.run(s, seed=3, cycles=True, series=5.0)
    tables = cli_tables(
        cli, tmp_path, "--set", "duration=40", "--set", "warmup=10", "--seed", "3", "--cycles", "--series", "5"
    )
    assert_same_tables(r, tables)
    assert r.runs["seed"][0] == 3 and r.runs.height == 1
    assert r.robots.height == 20
    assert r.cycles.height > 0 and r.series.height == 8
    assert r.wall_seconds > 0
    assert "wall_seconds" not in r.runs.columns


def test_a_file_with_overrides_equals_the_command_line(cli, tmp_path, in_repo):
    path = "scenarios/paper/fig7-population-mix.toml"
    s = broth.Scenario.load(path, set={"duration": 30, "warmup": 10.0, "world.robots": 12, "avoidance.selector": "random"})
    assert s["world.robots"] == 12 and s["avoidance.selector"] == "random"
    r = broth.run(s, seed=1)
    tables = cli_tables(
        cli,
        tmp_path,
        path,
        "--set", "duration=30", "--set", "warmup=10", "--set", "world.robots=12",
        "--set", "avoidance.selector=random", "--seed", "1",
    )
    assert_same_tables(r, tables)
    assert r.cycles is None and r.series is None


def test_the_arena_equals_the_command_line(cli, tmp_path, in_repo):
    path = "scenarios/foraging/krembot.toml"
    s = broth.Scenario.load(path, set={"duration": 20.0, "warmup": 0.0})
    assert s.environment == "foraging"
    r = broth.run(s, cycles=True)
    tables = cli_tables(cli, tmp_path, path, "--set", "duration=20", "--set", "warmup=0", "--cycles")
    assert_same_tables(r, tables)
    assert "items_collected" in r.runs.columns


def test_the_seed_defaults_to_the_scenarios(short):
    seeded = short.with_values({"seed": 4})
    assert_frame_equal(broth.run(seeded).runs, broth.run(short, seed=4).runs)
    assert broth.run(short).runs["seed"][0] == short.seed == 0


def test_threads_of_a_step_do_not_change_the_tables(short):
    one = broth.run(short, seed=2, cycles=True)
    two = broth.run(short, seed=2, cycles=True, threads=2)
    for name in ("runs", "robots", "cycles"):
        assert_frame_equal(getattr(one, name), getattr(two, name), check_exact=True)


def test_runs_in_python_threads_at_once_equal_runs_one_at_a_time(short):
    seeds = [0, 1, 2, 3]
    alone = [broth.run(short, seed=s, cycles=True) for s in seeds]
    with ThreadPoolExecutor(max_workers=len(seeds)) as pool:
        together = list(pool.map(lambda s: broth.run(short, seed=s, cycles=True), seeds))
    for a, b in zip(alone, together):
        for name in ("runs", "robots", "cycles"):
            assert_frame_equal(getattr(a, name), getattr(b, name), check_exact=True)
    assert len({r.run_id for r in together}) == len(seeds)


def test_the_gil_is_released_while_it_simulates():
    # A Python thread ticks every millisecond or so; were the GIL held for
    # the whole run, it could not tick between the run's start and end.
    s = broth.Scenario.default(set={"duration": 3000.0})
    ticks: list[float] = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    time.sleep(0.01)
    start = time.perf_counter()
    r = broth.run(s)
    end = time.perf_counter()
    done.set()
    t.join()
    inside = [x for x in ticks if start < x < end]
    assert r.wall_seconds > 0.05
    gaps = [b - a for a, b in zip([start, *inside], [*inside, end])]
    assert max(gaps) < 0.5 * (end - start), f"longest stretch without a tick: {max(gaps):.3f} s of {end - start:.3f} s"


def test_bad_options_raise_clear_errors(short):
    with pytest.raises(ValueError, match="threads must be at least 1"):
        broth.run(short, threads=0)
    with pytest.raises(ValueError, match=r"threads 100000: at most \d+"):
        broth.run(short, threads=100000)
    with pytest.raises(ValueError, match="series 0.001: the bin width must be a number of seconds >= the time step"):
        broth.run(short, series=0.001)
    with pytest.raises(ValueError, match="seed -1"):
        broth.run(short, seed=-1)
    with pytest.raises(TypeError):
        broth.run("scenarios/default.toml")
