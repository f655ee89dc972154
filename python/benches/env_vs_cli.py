"""Wall time of an episode of the PettingZoo environment driven by a
trivial Python policy, against `broth run` of the same run.

    python python/benches/env_vs_cli.py target/release/broth [--reps 10] [--actions 2]

The scenario is the default world (20 robots, 600 s) with every robot's
selector `external`; the policy answers every deciding robot with action
0, so the run is the one `broth run --set avoidance.selector=fixed:0`
makes (the same conflicts, the same decisions). With `--actions 2` the
action set is BE20 and BE2000 (`best_evade:0.02`, `best_evade:2.0`)
instead of the default `original`. Alternates the two, REPS times each,
after a warm-up episode, and prints medians (and minima): the `broth run`
process, the simulation time it prints, and the episode (`reset` to the
end, every step's dictionaries built), with the decisions and steps.
Build both in release first (`cargo build --release`, `pip install
'./python[env]'`).
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import time

import broth
from broth.env import parallel_env


def episode(s: broth.Scenario) -> tuple[float, int, int]:
    env = parallel_env(s, seed=0)
    t = time.perf_counter()
    obs, infos = env.reset()
    steps = 0
    while env.agents:
        obs, rewards, terms, truncs, infos = env.step({a: 0 for a in env.deciding})
        steps += 1
    return time.perf_counter() - t, env.decisions, steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cli", help="the broth binary")
    ap.add_argument("--reps", type=int, default=10)
    ap.add_argument("--actions", type=int, choices=(1, 2), default=1)
    a = ap.parse_args()
    sets = {"seed": 0}
    cli = ["--seed", "0", "--set", "avoidance.selector=fixed:0"]
    if a.actions == 2:
        sets["avoidance.actions"] = ["best_evade:0.02", "best_evade:2.0"]
        cli += ["--set", 'avoidance.actions=["best_evade:0.02", "best_evade:2.0"]']
    s = broth.Scenario.default(set={**sets, "avoidance.selector": "external"})
    episode(s)
    cli_proc, cli_sim, env_wall = [], [], []
    decisions = steps = 0
    for _ in range(a.reps):
        t = time.perf_counter()
        out = subprocess.run([a.cli, "run", *cli], capture_output=True, text=True, check=True).stdout
        cli_proc.append(time.perf_counter() - t)
        cli_sim.append(float(re.search(r"\(([0-9.]+) s wall\)", out).group(1)))
        w, decisions, steps = episode(s)
        env_wall.append(w)
    med = statistics.median
    print(f"default world, {a.actions} action(s), external selector: {decisions} decisions in {steps} steps; "
          f"{a.reps} runs each, alternating; median (min), s")
    for name, xs in [
        ("broth run, process", cli_proc),
        ("broth run, simulation", cli_sim),
        ("episode (reset to end)", env_wall),
    ]:
        print(f"  {name:24} {med(xs):.4f} ({min(xs):.4f})")
    print(f"  episode / process        {med(env_wall) / med(cli_proc):.2f}")
    print(f"  episode / simulation     {med(env_wall) / med(cli_sim):.2f}")


if __name__ == "__main__":
    main()
