"""The PettingZoo environment: PettingZoo's own API and seed tests, the
same run for the same actions (a built-in learner's actions fed back give
its tables), rewards that are the cycles' rewards, and bad use refused."""

import numpy as np
import polars as pl
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import broth
from broth.env import OBSERVATION_FIELDS, parallel_env

ACTIONS = ["best_evade:0.02", "best_evade:2.0"]


def scenario(selector="external", duration=60, **more):
    return broth.Scenario.default(
        set={"duration": duration, "avoidance.actions": ACTIONS, "avoidance.selector": selector, **more}
    )


def arena(selector="external", duration=30):
    return broth.Scenario.from_toml(
        f'duration = {duration}.0\ndt = 0.05\n\n[avoidance]\nactions = ["best_evade:0.5", "best_evade:2.0"]\n'
        f'selector = "{selector}"\n\n[foraging]\nrobots = 8\n'
    )


def play(env, policy, seed=None):
    """An episode to its end with `policy(agent, observation)` for the
    deciding agents; returns the summed rewards per agent and the number of
    steps and of decisions."""
    obs, infos = env.reset(seed=seed)
    total = dict.fromkeys(env.possible_agents, 0.0)
    steps = decisions = 0
    while env.agents:
        actions = {a: policy(a, obs[a]) for a in env.agents if infos[a]["deciding"]}
        decisions += len(actions)
        obs, rewards, terms, truncs, infos = env.step(actions)
        for a, r in rewards.items():
            total[a] += r
        steps += 1
    assert all(truncs.values()) and set(truncs) == set(env.possible_agents)
    assert not any(terms.values())
    return total, steps, decisions


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("make", [lambda: scenario(duration=20), lambda: arena(duration=10)])
def test_pettingzoo_api(make):
    parallel_api_test(parallel_env(make(), seed=1), num_cycles=100_000)


def test_pettingzoo_seed():
    parallel_seed_test(lambda: parallel_env(scenario(duration=20)), num_cycles=500)


def test_observations_are_what_the_deciding_robot_senses():
    env = parallel_env(scenario())
    obs, infos = env.reset(seed=2)
    space = env.observation_space(env.possible_agents[0])
    assert space.shape == (len(OBSERVATION_FIELDS),)
    seen = 0
    for _ in range(300):
        if not env.agents:
            break
        deciding = [a for a in env.agents if infos[a]["deciding"]]
        assert deciding == env.deciding and deciding
        for a in env.agents:
            assert space.contains(obs[a])
            mask = infos[a]["action_mask"]
            if a not in deciding:
                assert not obs[a].any() and not mask.any()
                continue
            assert mask.all()
            o = dict(zip(OBSERVATION_FIELDS, obs[a]))
            assert o["n_a"] >= 0 and o["speed"] >= 0 and o["since_last_conflict"] >= 0
            assert sum(o[k] for k in OBSERVATION_FIELDS if k.startswith("occasion_")) == 1
            c = infos[a]["cycle"]
            if c is not None:
                seen += 1
                assert o["previous_action"] == c["action"]
                assert o["previous_a"] == pytest.approx(c["a"], rel=1e-6)
        obs, _, _, _, infos = env.step({a: 1 for a in deciding})
    assert seen > 10


def test_rewards_are_the_cycles_rewards():
    env = parallel_env(scenario())
    total, steps, decisions = play(env, lambda a, o: 0, seed=4)
    cycles = env.result().cycles
    assert len(cycles) > 50 and decisions >= steps - 1
    by_robot = dict(cycles.group_by("robot").agg(pl.col("reward").sum()).iter_rows())
    for a, r in total.items():
        assert r == pytest.approx(by_robot.get(int(a.split("_")[1]), 0.0), abs=1e-9), a


def test_the_actions_of_a_builtin_learner_fed_back_give_its_run():
    for s_inside, s_outside in [
        (scenario("ei_adaptation", 120), scenario("external", 120)),
        (arena("ei_adaptation", 60), arena("external", 60)),
    ]:
        inside = broth.Simulation(s_inside, seed=7, cycles=True)
        inside.run_until(inside.duration)
        a = inside.result()
        took = {(c["robot"], c["start"]): c["action"] for c in a.cycles.iter_rows(named=True)}
        took.update({(r, start): k for r, start, k in inside.open_cycles()})
        env = parallel_env(s_outside, seed=7)
        obs, infos = env.reset()
        while env.agents:
            obs, _, _, _, infos = env.step(
                {x: took[(int(x.split("_")[1]), infos[x]["t"])] for x in env.deciding}
            )
        b = env.result()
        assert len(a.cycles) > 30
        # What differs is what names the selector (and the Q-values only a
        # learning selector keeps); every measure is the same.
        differ = {"selector", "avoidance.selector", "scenario_hash", "run_id"}
        differ |= {"wall_seconds", "sim_seconds_per_wall_second"}
        for name in ("cycles", "runs", "robots"):
            x, y = getattr(a, name), getattr(b, name)
            keep = [c for c in x.columns if c not in differ and not c.endswith("_q")]
            assert x.select(keep).equals(y.select(keep)), name


def test_bad_use_is_refused_and_changes_nothing():
    def stepped(refusals):
        env = parallel_env(scenario(), strict=True)
        if refusals:
            with pytest.raises(ValueError, match="reset"):
                env.step({})
        obs, infos = env.reset(seed=3)
        first = True
        while env.agents:
            good = {a: 1 for a in env.deciding}
            if refusals and first:
                first = False
                d = env.deciding
                idle = next(a for a in env.possible_agents if a not in d)
                for bad, match in [
                    ({**good, d[0]: 2}, "does not exist"),
                    ({**good, d[0]: -1}, "does not exist"),
                    ({**good, d[0]: 0.5}, "does not exist"),
                    ({**good, idle: 0}, "not deciding"),
                    ({**good, "robot_999": 0}, "not agents"),
                    (dict(list(good.items())[1:]), "given no action"),
                ]:
                    with pytest.raises(ValueError, match=match):
                        env.step(bad)
                    assert env.deciding == d
            env.step(good)
        with pytest.raises(ValueError, match="over"):
            env.step({})
        return env.result()

    a, b = stepped(True), stepped(False)
    assert a.cycles.equals(b.cycles) and a.runs.equals(b.runs)
    with pytest.raises(ValueError, match="not an agent"):
        parallel_env(scenario()).action_space("robot_999")
    with pytest.raises(ValueError, match="external"):
        parallel_env(scenario("random"))


def test_a_group_of_external_robots_among_builtin_ones():
    s = scenario("random", 60, **{"avoidance.groups": [{"robots": 5, "selector": "external"}]})
    env = parallel_env(s)
    assert env.possible_agents == [f"robot_{i}" for i in range(5)]
    total, steps, decisions = play(env, lambda a, o: 0, seed=1)
    assert decisions > 0


def test_render_draws_the_world_as_svg():
    for s in (scenario(duration=5), arena(duration=5)):
        env = parallel_env(s, render_mode="svg")
        env.reset(seed=0)
        assert "<svg" in env.render()
        assert parallel_env(s).render() is None
    with pytest.raises(ValueError, match="render_mode"):
        parallel_env(scenario(), render_mode="human")
