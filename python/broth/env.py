"""broth as a PettingZoo environment: your policy picks each robot's
avoidance method at every conflict.

``parallel_env(scenario, seed=None, render_mode=None)`` returns a
PettingZoo ``ParallelEnv`` over a broth run whose robots with the
``external`` selector (``avoidance.selector = "external"``, or a group's)
are the agents, ``robot_<id>``.

* **A step** answers the deciding robots with their actions and runs the
  simulation on until at least one robot meets a conflict, or the run
  ends. The robots that met a conflict are the ones that must act next:
  their ``infos[agent]["deciding"]`` is True and their
  ``infos[agent]["action_mask"]`` allows every action. Every agent stays
  in ``env.agents`` until the end (PettingZoo's API has an agent present
  until it is done); a robot that is not deciding gets a zero
  observation and a mask that allows nothing, and an action given for it
  is ignored (``strict=True`` refuses it instead).
* **The action** is an index into the scenario's ``avoidance.actions``
  (``Discrete(len(actions))``).
* **The observation** of a deciding robot is a ``Box`` of
  ``len(OBSERVATION_FIELDS)`` float32 numbers, what it senses at its
  conflict (``OBSERVATION_FIELDS`` names them; the package README says
  what each is).
* **The reward** reaches a robot in the step in which a cycle of its
  closes (its next conflict, or a collision that cuts its method short),
  and is that cycle's reward under the scenario's ``learning.reward`` (EI,
  or AEI-hat with its A0), computed by the code broth's built-in learners
  use: ``-cost``, so higher is better; 0 in other steps.
* **infos** carry ``deciding``, ``action_mask``, the cycle that closed in
  the step (``cycle``: action, a, p, n_a, preempted, start, end, ei, aei,
  reward; None if none closed), the simulated time ``t`` and
  ``delivered`` (letters placed so far, items in the arena).
* **The end**: when the run reaches its duration every agent is truncated
  (``truncations`` True, ``terminations`` False), and ``env.agents`` is
  empty.

The same seed and the same actions give the same run, bit for bit: a
run driven with the actions a built-in selector took is that selector's
run.
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
except ImportError as e:  # pragma: no cover - the message is the point
    raise ImportError(
        "broth.env needs PettingZoo and Gymnasium: pip install './python[env]'"
    ) from e

from . import _broth
from ._broth import Scenario

OBSERVATION_FIELDS: tuple[str, ...] = tuple(_broth.OBSERVATION_FIELDS)
"""The names of an observation's entries, in order."""


def _agent(robot: int) -> str:
    return f"robot_{robot}"


class BrothParallelEnv(ParallelEnv):
    """A broth run as a PettingZoo ``ParallelEnv``; see the module docs."""

    metadata = {"name": "broth_v0", "render_modes": ["svg"], "is_parallelizable": True}

    def __init__(
        self,
        scenario: Scenario | str,
        seed: int | None = None,
        render_mode: str | None = None,
        strict: bool = False,
    ) -> None:
        if isinstance(scenario, str):
            scenario = Scenario.load(scenario)
        if not isinstance(scenario, Scenario):
            raise TypeError(
                f"scenario: expected a broth.Scenario or a path, got {type(scenario).__name__}"
            )
        if render_mode not in (None, "svg"):
            raise ValueError(f"render_mode {render_mode!r}: allowed None or 'svg'")
        self.scenario = scenario
        self.render_mode = render_mode
        self._seed = seed
        self._run = _broth.DecisionRun(scenario, seed)
        self._ids = {_agent(i): i for i in self._run.external}
        self.possible_agents = list(self._ids)
        self._n_actions = self._run.n_actions
        self._observation_space = spaces.Box(
            low=-np.inf, high=np.inf, shape=(len(OBSERVATION_FIELDS),), dtype=np.float32
        )
        self._action_space = spaces.Discrete(self._n_actions)
        self.strict = strict
        self._zero = np.zeros(len(OBSERVATION_FIELDS), dtype=np.float32)
        self._zero.flags.writeable = False
        self._idle = np.zeros(self._n_actions, dtype=np.int8)
        self._idle.flags.writeable = False
        self._open = np.ones(self._n_actions, dtype=np.int8)
        self._open.flags.writeable = False
        self.agents: list[str] = []
        self._deciding: list[str] = []
        self._done = True

    def observation_space(self, agent: str) -> spaces.Box:
        self._check_agent(agent)
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Discrete:
        self._check_agent(agent)
        return self._action_space

    def _check_agent(self, agent: str) -> None:
        if agent not in self._ids:
            raise ValueError(
                f"{agent!r} is not an agent of this environment; its agents are robot_<id> for the "
                f"robots with the external selector ({len(self._ids)} of them)"
            )

    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        """Starts the run again (with ``seed``, or the seed given before) and
        runs it to its first decision point."""
        if seed is not None:
            self._seed = seed
        self._run = _broth.DecisionRun(self.scenario, self._seed)
        self._done = False
        obs, _, _, _, infos = self._next()
        return obs, infos

    def _next(self):
        """Runs on to the next decision point (or the end) and builds the
        step's dictionaries, an entry for every agent."""
        run = self._run
        deciding = run.advance()
        agents = self.possible_agents
        rewards = dict.fromkeys(agents, 0.0)
        t, delivered = run.time, run.delivered
        infos = {a: {"deciding": False, "action_mask": self._idle, "cycle": None} for a in agents}
        ids, gained, cycles = run.rewards()
        for i, r, c in zip(ids, gained, cycles):
            a = _agent(i)
            rewards[a] = r
            infos[a]["cycle"] = c
        obs = dict.fromkeys(agents, self._zero)
        if deciding:
            ids, buf = run.decision()
            rows = np.frombuffer(buf, dtype=np.float32).reshape(len(ids), -1).copy()
            self._deciding = [_agent(i) for i in ids]
            for k, a in enumerate(self._deciding):
                obs[a] = rows[k]
                info = infos[a]
                info["deciding"] = True
                info["action_mask"] = self._open
                info["t"] = t
                info["delivered"] = delivered
            self.agents = list(agents)
            done = False
        else:
            self._deciding = []
            self.agents = []
            self._done = True
            done = True
        for a in agents:
            infos[a]["t"] = t
            infos[a]["delivered"] = delivered
        return (
            obs,
            rewards,
            dict.fromkeys(agents, False),
            dict.fromkeys(agents, done),
            infos,
        )

    def step(self, actions: dict[str, Any]):
        """Answers every deciding robot (``actions[agent]``, an index into the
        action set) and runs on to the next decision point. Actions of
        robots not deciding are ignored (refused with ``strict=True``)."""
        if self._done:
            raise ValueError("the run is over (or was never started): call reset() first")
        unknown = sorted(set(actions) - set(self._ids))
        if unknown:
            raise ValueError(f"{unknown} are not agents of this environment")
        missing = [a for a in self._deciding if a not in actions]
        if missing:
            raise ValueError(
                f"{missing} are deciding and were given no action; the deciding agents are {self._deciding}"
            )
        if self.strict:
            idle = sorted(set(actions) - set(self._deciding))
            if idle:
                raise ValueError(
                    f"{idle} are not deciding now (strict=True); the deciding agents are {self._deciding}"
                )
        chosen = []
        for a in self._deciding:
            chosen.append(self._action(a, actions[a]))
        for a, x in actions.items():
            if a not in self._deciding:
                self._action(a, x)
        self._run.answer(chosen)
        return self._next()

    def _action(self, agent: str, x: Any) -> int:
        try:
            k = int(x)
        except (TypeError, ValueError):
            raise ValueError(f"{agent}: action {x!r} is not an integer") from None
        if k != x or not 0 <= k < self._n_actions:
            raise ValueError(
                f"{agent}: action {x!r} does not exist; allowed 0..{self._n_actions - 1} "
                f"(the action set {self._run.actions})"
            )
        return k

    @property
    def deciding(self) -> list[str]:
        """The agents that must act in the next step."""
        return list(self._deciding)

    def render(self) -> str | None:
        """With ``render_mode="svg"``, the snapshot of the world now as SVG."""
        if self.render_mode is None:
            return None
        return self._run.svg()

    def close(self) -> None:
        pass

    def result(self):
        """The run's tables so far (a ``broth.RunResult``), as ``broth.run``
        returns them."""
        return self._run.result()

    @property
    def decisions(self) -> int:
        """Decisions answered so far in this run."""
        return self._run.decisions


def parallel_env(
    scenario: Scenario | str,
    seed: int | None = None,
    render_mode: str | None = None,
    strict: bool = False,
) -> BrothParallelEnv:
    """The PettingZoo parallel environment of ``scenario``'s run (see the
    module docs); ``seed`` overrides the scenario's."""
    return BrothParallelEnv(scenario, seed=seed, render_mode=render_mode, strict=strict)
