"""broth.Simulation: stepped to its end in any pieces it gives broth.run's
tables; its robots, metrics and picture show the run as it stands."""

from __future__ import annotations

import polars as pl
import pytest
from polars.testing import assert_frame_equal

import broth


def assert_same_result(a: broth.RunResult, b: broth.RunResult):
    for name in ("runs", "robots", "cycles", "series"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert_frame_equal(x, y, check_exact=True)


def test_stepped_to_the_end_in_pieces_it_is_broth_run(short):
    whole = broth.run(short, seed=5, cycles=True, series=5.0)
    sim = broth.Simulation(short, seed=5, cycles=True, series=5.0)
    assert (sim.time, sim.steps, sim.finished) == (0.0, 0, False)
    assert sim.step() == 1 and sim.steps == 1
    assert sim.step(250) == 250
    sim.run_until(12.5)
    assert 12.5 <= sim.time < 12.7
    assert sim.run_until(3.0) == 0
    sim.run_until(short.duration + 100)
    assert sim.finished and sim.time >= short.duration
    assert sim.step(10) == 0
    assert_same_result(sim.result(), whole)
    assert sim.seed == 5 and sim.scenario == short.with_values({"seed": 5})


def test_the_arena_steps_to_broth_runs_tables(in_repo):
    s = broth.Scenario.load("scenarios/foraging/krembot.toml", set={"duration": 20.0, "warmup": 0.0})
    sim = broth.Simulation(s, cycles=True)
    sim.run_until(7.0)
    robots = sim.robots()
    assert robots.height == s.robots
    assert set(robots["task"]) <= {"wander", "go_home"} and robots["stage"].null_count() == robots.height
    sim.run_until(1e9)
    assert_same_result(sim.result(), broth.run(s, cycles=True))


def test_robots_are_a_table_of_the_robots_now(short):
    sim = broth.Simulation(short.with_values({"avoidance.actions": ["best_evade:0.02", "best_evade:2.0"], "avoidance.selector": "random"}))
    first = sim.robots()
    assert first.schema == pl.Schema(
        {
            "id": pl.UInt32, "x": pl.Float64, "y": pl.Float64, "heading": pl.Float64, "speed": pl.Float64,
            "mode": pl.String, "blocked": pl.Boolean, "task": pl.String, "stage": pl.String,
            "action": pl.UInt32, "method": pl.String, "loaded": pl.Boolean,
        }
    )
    assert first["id"].to_list() == list(range(20))
    assert set(first["mode"]) == {"program"} and first["speed"].max() == 0.0
    seen_avoiding = False
    for _ in range(40):
        sim.step(25)
        r = sim.robots()
        avoiding = r.filter(pl.col("mode") == "avoidance")
        assert avoiding["method"].null_count() == 0
        assert r.filter(pl.col("mode") == "program")["method"].null_count() == r.height - avoiding.height
        assert set(avoiding["method"]) <= {"best_evade:0.02", "best_evade:2.0"}
        assert all(sim.scenario.actions[a] == m for a, m in zip(avoiding["action"], avoiding["method"]))
        assert set(r["task"]) <= {"deliver", "refill", "store", "park", "idle"}
        seen_avoiding |= avoiding.height > 0
        # Robots never overlap.
        xy = list(zip(r["x"], r["y"]))
        assert len(set(xy)) == len(xy)
    assert seen_avoiding
    assert sim.robots()["speed"].max() > 0 and sim.robots()["loaded"].any()


def test_metrics_so_far_are_the_runs_tables_metrics(short):
    sim = broth.Simulation(short)
    sim.run_until(15.0)
    half = sim.metrics()
    assert half["conflicts"] >= 0 and "wall_seconds" not in half
    sim.run_until(short.duration)
    end = sim.metrics()
    assert end["letters_placed"] >= half["letters_placed"]
    row = broth.run(short).runs.row(0, named=True)
    assert set(end) <= set(row)
    for k, v in end.items():
        assert v == row[k] or (v != v and row[k] != row[k]), k


def test_the_picture_is_broth_snapshots(cli, tmp_path, short):
    sim = broth.Simulation(short, seed=2)
    sim.run_until(11.0)
    out = tmp_path / "still.svg"
    cli("snapshot", "--set", "duration=30", "--set", "warmup=10", "--seed", "2", "--at", "11", "--out", out)
    assert sim._repr_svg_() == out.read_text()
    cli("snapshot", "--set", "duration=30", "--set", "warmup=10", "--seed", "2", "--at", "11", "--scale", "5", "--out", out)
    assert sim.svg(scale=5) == out.read_text()
    assert "Simulation" in repr(sim) and "t = 11.0" in repr(sim).replace("11.01", "11.0")


def test_the_arenas_picture_is_broth_snapshots(cli, tmp_path, in_repo):
    path = "scenarios/foraging/krembot.toml"
    s = broth.Scenario.load(path, set={"duration": 20.0, "warmup": 0.0})
    sim = broth.Simulation(s)
    sim.step(round(6.0 / s["dt"]))
    out = tmp_path / "arena.svg"
    cli("snapshot", path, "--set", "duration=20", "--set", "warmup=0", "--at", "6", "--out", out)
    assert sim.svg() == out.read_text()


def test_bad_use_raises_value_errors(short):
    sim = broth.Simulation(short)
    with pytest.raises(ValueError, match="n -1: the number of steps is >= 0"):
        sim.step(-1)
    with pytest.raises(ValueError, match="t is NaN"):
        sim.run_until(float("nan"))
    for scale in (0, -1, 51):
        with pytest.raises(ValueError, match=rf"scale {scale}(\.0)?: allowed 0 < scale <= 50"):
            sim.svg(scale=scale)
    with pytest.raises(ValueError, match="threads must be at least 1"):
        broth.Simulation(short, threads=0)
    assert sim.steps == 0
