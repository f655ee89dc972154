"""Ctrl-C (SIGINT) stops runs, simulations and sweeps promptly with
KeyboardInterrupt, and what was done is kept."""

from __future__ import annotations

import logging
import os
import signal
import threading
import time

import pytest

import broth


def interrupt_after(seconds: float) -> threading.Timer:
    """Sends this process SIGINT (as Ctrl-C does) after `seconds`."""
    t = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    t.start()
    return t


def test_ctrl_c_stops_a_run():
    s = broth.Scenario.default(set={"duration": 20000.0})
    timer = interrupt_after(0.3)
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        broth.run(s)
    timer.join()
    assert time.perf_counter() - start < 3.0


def test_ctrl_c_stops_a_simulation_where_it_got_to():
    s = broth.Scenario.default(set={"duration": 20000.0})
    sim = broth.Simulation(s)
    timer = interrupt_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        sim.run_until(s.duration)
    timer.join()
    t = sim.time
    assert 0 < t < s.duration
    assert sim.step(5) == 5 and sim.time > t


def test_ctrl_c_stops_a_sweep_after_the_runs_in_flight(tmp_path, caplog):
    path = tmp_path / "long.toml"
    path.write_text('name = "long"\nduration = 1500.0\nseeds = 12\n')
    out = tmp_path / "out"
    timer = interrupt_after(0.5)
    with pytest.raises(KeyboardInterrupt):
        broth.sweep(path, out, jobs=1)
    timer.join()
    with pytest.warns(UserWarning, match="of the 12 planned runs are not finished"):
        done = broth.scan(out, partial=True).collect().height
    assert 1 <= done < 12
    with caplog.at_level(logging.INFO, logger="broth"):
        assert broth.sweep(path, out, jobs=2).collect().height == 12
    assert f"ran {12 - done}, skipped {done} already finished" in caplog.text
