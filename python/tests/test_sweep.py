"""broth.sweep runs the command line's sweep (the same folder, resumable,
refused on another plan) and broth.scan reads finished folders."""

from __future__ import annotations

import logging

import polars as pl
import pytest
from polars.testing import assert_frame_equal

import broth


def by_run(frame: pl.LazyFrame | pl.DataFrame) -> pl.DataFrame:
    if isinstance(frame, pl.LazyFrame):
        frame = frame.collect()
    return frame.sort("run_id")


def test_a_sweep_is_the_command_lines_sweep(cli, sweep_file, tmp_path):
    mine = broth.sweep(sweep_file, tmp_path / "py", jobs=2)
    assert isinstance(mine, pl.LazyFrame)
    runs = by_run(mine)
    assert runs.height == 8
    cli("sweep", sweep_file, "--out", tmp_path / "cli", "--jobs", "2")
    theirs = by_run(broth.scan(tmp_path / "cli"))
    assert_frame_equal(runs, theirs, check_exact=True)
    # The same files, part for part.
    names = lambda d: sorted(p.relative_to(d).as_posix() for p in d.rglob("*.parquet"))  # noqa: E731
    assert names(tmp_path / "py") == names(tmp_path / "cli")
    for table in ("robots",):
        assert_frame_equal(
            by_run(broth.scan(tmp_path / "py", table)).sort("run_id", "robot"),
            by_run(broth.scan(tmp_path / "cli", table)).sort("run_id", "robot"),
            check_exact=True,
        )


def test_a_sweeps_rows_are_the_rows_of_broth_run(sweep_file, tmp_path):
    runs = by_run(broth.sweep(sweep_file, tmp_path / "out"))
    s = broth.Scenario.load(sweep_file, set={"world.robots": 6, "avoidance.selector": "individual_mix:0.5"})
    single = broth.run(s, seed=1).runs
    row = runs.filter(pl.col("run_id") == single["run_id"][0])
    assert row.height == 1
    # The swept keys come from the folder names, with the runs table's types.
    assert row.schema["world.robots"] == pl.Int64 and row.schema["avoidance.selector"] == pl.String
    assert_frame_equal(row.select(single.columns), single, check_exact=True)


def test_a_sweep_resumes_and_the_command_line_goes_on_with_it(cli, sweep_file, tmp_path, caplog):
    out = tmp_path / "out"
    broth.sweep(sweep_file, out, shard="0/2")
    with pytest.raises(broth.SweepError, match=r"4 of the 8 planned runs are not finished \(4 missing: "):
        broth.scan(out)
    with pytest.warns(UserWarning, match="reading the 4 finished"):
        assert broth.scan(out, partial=True).collect().height == 4
    with caplog.at_level(logging.INFO, logger="broth"):
        broth.sweep(sweep_file, out, shard=(1, 2))
    assert "ran 4, skipped 0" in caplog.text
    with caplog.at_level(logging.INFO, logger="broth"):
        assert broth.sweep(sweep_file, out).collect().height == 8
    assert "ran 0, skipped 8 already finished" in caplog.text
    p = cli("sweep", sweep_file, "--out", out)
    assert "ran 0, skipped 8 already finished" in p.stderr
    # More seeds extend the plan.
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="broth"):
        assert broth.sweep(sweep_file, out, set={"seeds": 3}).collect().height == 12
    assert "extending the sweep" in caplog.text and "ran 4, skipped 8" in caplog.text


def test_another_plan_is_refused_and_nothing_is_run(cli, sweep_file, tmp_path):
    out = tmp_path / "out"
    cli("sweep", sweep_file, "--out", out)
    before = sorted(out.rglob("*"))
    with pytest.raises(broth.SweepError, match=r"holds a different sweep: duration = 20\.0 → 30\.0") as caught:
        broth.sweep(sweep_file, out, set={"duration": 30.0})
    assert caught.value.refused
    assert sorted(out.rglob("*")) == before
    p = cli("sweep", sweep_file, "--out", out, "--set", "duration=30", check=False)
    assert p.returncode == 2 and str(caught.value) in p.stderr
    # force starts over.
    assert broth.sweep(sweep_file, out, set={"duration": 30.0}, force=True).collect()["duration"].unique().to_list() == [30.0]


def test_a_sweep_of_a_scenario_object_with_overrides(sweep_file, tmp_path):
    s = broth.Scenario.load(sweep_file)
    runs = broth.sweep(s, tmp_path / "out", set={"seeds": 1}, cycles=True, series=5.0).collect()
    assert runs.height == 4
    assert broth.scan(tmp_path / "out", "cycles").collect().height > 0
    series = broth.scan(tmp_path / "out", "series").collect()
    assert series.height == 4 * 4


def test_scan_names_the_folder_and_what_is_missing(cli, sweep_file, tmp_path, short):
    with pytest.raises(FileNotFoundError, match="no such folder"):
        broth.scan(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(broth.SweepError, match=r"empty: .*holds no results \(no manifest.json\)"):
        broth.scan(tmp_path / "empty")
    out = tmp_path / "out"
    broth.sweep(sweep_file, out)
    with pytest.raises(broth.SweepError, match=r"out: this sweep has no cycles dataset \(its runs write robots, runs\); sweep it again with cycles=True"):
        broth.scan(out, "cycles")
    with pytest.raises(ValueError, match='table "run": one of runs, robots, cycles, series'):
        broth.scan(out, "run")
    # A damaged part is named.
    part = sorted((out / "runs").rglob("*.parquet"))[0]
    part.write_bytes(part.read_bytes()[:-20])
    with pytest.raises(broth.SweepError, match=r"1 of the 8 planned runs are not finished \(1 damaged: "):
        broth.scan(out)
    # A run folder of the command line scans too.
    cli("run", "--set", "duration=20", "--out", tmp_path / "run", "--cycles")
    assert broth.scan(tmp_path / "run").collect().height == 1
    assert broth.scan(tmp_path / "run", "cycles").collect().height > 0
    with pytest.raises(broth.SweepError, match="this run folder has no series table"):
        broth.scan(tmp_path / "run", "series")


def test_bad_sweep_arguments(sweep_file, tmp_path):
    with pytest.raises(ValueError, match="shard: `2/2` is not a shard"):
        broth.sweep(sweep_file, tmp_path / "out", shard="2/2")
    with pytest.raises(ValueError, match="jobs must be at least 1"):
        broth.sweep(sweep_file, tmp_path / "out", jobs=0)
    with pytest.raises(broth.ScenarioError, match="--set: world.robtos: unknown key"):
        broth.sweep(sweep_file, tmp_path / "out", set={"world.robtos": 3})
    assert not (tmp_path / "out").exists()
