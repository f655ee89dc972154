"""Shared helpers of the package's tests: the repository, the `broth` command
line built by cargo (to compare with), and small scenarios."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

import broth

REPO = Path(__file__).resolve().parents[2]


def _cli_path() -> Path:
    """The `broth` binary: $BROTH, else the newest of target/{debug,release}/broth."""
    if os.environ.get("BROTH"):
        return Path(os.environ["BROTH"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    found = [p for p in (target / "debug" / "broth", target / "release" / "broth") if p.exists()]
    if not found:
        raise RuntimeError(
            "these tests compare the package with the `broth` command line: "
            "build it first (`cargo build`) or point $BROTH at it"
        )
    return max(found, key=lambda p: p.stat().st_mtime)


@pytest.fixture(scope="session")
def cli():
    """Runs the `broth` command line from the repository root; returns the
    completed process (stdout and stderr as text)."""
    path = _cli_path()

    def call(*args: object, check: bool = True) -> subprocess.CompletedProcess[str]:
        p = subprocess.run(
            [str(path), *map(str, args)],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=600,
        )
        if check and p.returncode != 0:
            raise AssertionError(f"broth {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
        return p

    return call


@pytest.fixture
def in_repo(monkeypatch):
    """Runs the test from the repository root, so relative scenario paths
    name files as the command line (run from there) names them."""
    monkeypatch.chdir(REPO)
    return REPO


#: A short sweep: 2 selectors x 2 robot counts x 2 seeds of 20 s.
SWEEP_TOML = """
name = "py-sweep"
duration = 20.0
warmup = 5.0
seeds = 2
[world]
robots = 8
[avoidance]
actions = ["best_evade:0.02", "best_evade:2.0"]
selector = "population_mix:0.5"
[sweep]
"avoidance.selector" = ["population_mix:0.0", "individual_mix:0.5"]
"world.robots" = [6, 8]
"""


@pytest.fixture
def sweep_file(tmp_path) -> Path:
    p = tmp_path / "sweep.toml"
    p.write_text(SWEEP_TOML)
    return p


@pytest.fixture(scope="session")
def short() -> broth.Scenario:
    """The default world, 30 s long."""
    return broth.Scenario.default(set={"duration": 30.0, "warmup": 10.0})
