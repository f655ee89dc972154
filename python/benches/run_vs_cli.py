"""Wall time of one run: `broth run` (the command line) against `broth.run`.

    python python/benches/run_vs_cli.py target/release/broth [--reps 20] [--set duration=6000 ...]

Alternates the two, REPS times each, after one warm-up run in Python, and
prints medians (and minima) of: the `broth run` process, the simulation
time it prints, the `broth.run` call (simulation and tables into polars)
and the simulation time inside it (`RunResult.wall_seconds`). Build both in
release first (`cargo build --release`, `pip install ./python`).
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import time

import broth


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cli", help="the broth binary")
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a numeric override")
    a = ap.parse_args()
    sets = {k: float(v) for k, v in (kv.split("=", 1) for kv in a.set)}
    s = broth.Scenario.default(set=sets or None)
    cli_args = [x for kv in a.set for x in ("--set", kv)]
    broth.run(s)
    cli_proc, cli_sim, py_call, py_sim = [], [], [], []
    for _ in range(a.reps):
        t = time.perf_counter()
        out = subprocess.run([a.cli, "run", *cli_args], capture_output=True, text=True, check=True).stdout
        cli_proc.append(time.perf_counter() - t)
        cli_sim.append(float(re.search(r"\(([0-9.]+) s wall\)", out).group(1)))
        t = time.perf_counter()
        r = broth.run(s)
        py_call.append(time.perf_counter() - t)
        py_sim.append(r.wall_seconds)
    med = statistics.median
    print(f"default scenario {sets or ''}: {a.reps} runs each, alternating; median (min), s")
    for name, xs in [
        ("broth run, process", cli_proc),
        ("broth run, simulation", cli_sim),
        ("broth.run, call", py_call),
        ("broth.run, simulation", py_sim),
    ]:
        print(f"  {name:24} {med(xs):.4f} ({min(xs):.4f})")
    print(f"  call / process           {med(py_call) / med(cli_proc):.3f}")
    print(f"  simulation / simulation  {med(py_sim) / med(cli_sim):.3f}")


if __name__ == "__main__":
    main()
