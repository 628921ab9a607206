"""Running DAG nodes in an environment.

A :class:`Walker` owns one environment episode stream: it executes a node to completion (a
primitive is one step; a skill makes ``option_length`` greedy decisions, each running a node of
its action set), resets at episode ends, and reports every completed node execution at every
depth, so learners can use the transitions from inside executed sub-skills too."""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from lash_cli.buffers import TrajectoryBuffer
from lash_cli.core.decisions import DecisionHook, Outcome
from lash_cli.envs.build import World
from lash_cli.skills.dag import SkillDAG


class Walker:
    """Executes DAG nodes on one environment, tracking episodes, visitation and trajectories."""

    def __init__(
        self,
        env: World,
        dag: SkillDAG,
        *,
        max_node_steps: int,
        gamma: float = 1.0,
        trajectories: TrajectoryBuffer | None = None,
        on_decision: DecisionHook | None = None,
    ) -> None:
        self.env, self.dag = env, dag
        self.max_node_steps = max_node_steps
        self.gamma = gamma
        self.trajectories = trajectories
        self.on_decision = on_decision
        self.env_steps = 0
        self.episodes = 0
        self.visits: Counter[tuple[int, ...]] = Counter()
        self.episode_maxima: list[tuple[int, ...]] = []  # per finished episode: max of each field
        # per finished episode: (env steps at its end, undiscounted return, length)
        self.episode_log: list[tuple[int, float, int]] = []
        self._return, self._length = 0.0, 0
        self._episode_obs: list[np.ndarray] = []
        self._episode_max: tuple[int, ...] = ()
        self.obs, self.state = self._reset()

    def _reset(self) -> tuple[np.ndarray, tuple[int, ...]]:
        obs, info = self.env.reset()
        self._episode_obs = [obs]
        self._episode_max = info["state"]
        self.visits[info["state"]] += 1
        return obs, info["state"]

    def _end_episode(self) -> None:
        if self.trajectories is not None and len(self._episode_obs) > 1:
            self.trajectories.add_episode(np.stack(self._episode_obs))
        self.episodes += 1
        self.episode_maxima.append(self._episode_max)
        self.episode_log.append((self.env_steps, self._return, self._length))
        self._return, self._length = 0.0, 0
        self.obs, self.state = self._reset()

    def teleport(self, state: tuple[int, ...]) -> None:
        """Start a fresh episode from ``state`` (for evaluating skills from chosen starts)."""
        self.env.reset()
        self.env.set_state(state)
        self.obs, self.state = self.env.obs_of(state), state
        self._episode_obs = [self.obs]
        self._episode_max = state
        self._return, self._length = 0.0, 0

    def state_dict(self) -> dict[str, Any]:
        """Counters, visits, the episode in progress and the env's RNG, for a checkpoint. With a
        trajectory buffer only at an episode start (after :meth:`flush`)."""
        if self.trajectories is not None and len(self._episode_obs) != 1:
            raise RuntimeError("a walker with trajectories is saved at the start of an episode")
        return {
            "state": list(self.state),
            "episode": [self.env._steps, self._return, self._length, list(self._episode_max)],
            "env_steps": self.env_steps,
            "episodes": self.episodes,
            "visits": [[list(s), n] for s, n in self.visits.items()],
            "episode_maxima": [list(m) for m in self.episode_maxima],
            "episode_log": [list(e) for e in self.episode_log],
            "env_rng": self.env.np_random.bit_generator.state,
        }

    def load_state_dict(self, snap: dict[str, Any]) -> None:
        self.teleport(tuple(snap["state"]))
        self.env.np_random.bit_generator.state = snap["env_rng"]  # after teleport's reset
        steps, self._return, self._length, episode_max = snap["episode"]
        self.env._steps = int(steps)
        self._episode_max = tuple(episode_max)
        self.env_steps, self.episodes = int(snap["env_steps"]), int(snap["episodes"])
        self.visits = Counter({tuple(s): int(n) for s, n in snap["visits"]})
        self.episode_maxima = [tuple(m) for m in snap["episode_maxima"]]
        self.episode_log = [(int(a), float(b), int(c)) for a, b, c in snap["episode_log"]]

    def flush(self) -> None:
        """Hand the unfinished episode's states to the trajectory buffer and start a new one."""
        self._end_episode()

    def run(self, node: int) -> Outcome:
        """Execute ``node`` from the current state; the episode resets lazily on the next call."""
        out = self._run(node, self.max_node_steps)
        if out.ended:
            self._end_episode()
        return out

    def _run(self, node: int, budget: int) -> Outcome:
        start_obs = self.obs
        if self.dag.is_primitive(node):
            obs, reward, terminated, truncated, info = self.env.step(node)
            self.env_steps += 1
            self._return += float(reward)
            self._length += 1
            self.obs, self.state = obs, info["state"]
            self.visits[self.state] += 1
            self._episode_max = tuple(map(max, self._episode_max, self.state))
            self._episode_obs.append(obs)
            out = Outcome(
                obs, self.state, 1, float(reward), bool(terminated), bool(terminated or truncated)
            )
        else:
            skill = self.dag.skill(node)
            steps, reward, discount = 0, 0.0, 1.0
            terminated = ended = False
            for made in range(skill.option_length):
                if steps >= budget:
                    break
                choice = self.dag.greedy_action(node, self.obs, skill.option_length - made)
                sub = self._run(choice, budget - steps)
                reward += discount * sub.reward
                discount *= self.gamma**sub.steps
                steps += sub.steps
                terminated, ended = sub.terminated, sub.ended
                if ended:
                    break
            out = Outcome(self.obs, self.state, steps, reward, terminated, ended)
        # A node cut short by a time limit is not a sample of its outcome; a primitive always is.
        complete = self.dag.is_primitive(node) or not out.ended or out.terminated
        if self.on_decision is not None and complete:
            self.on_decision(start_obs, node, out.obs, out.steps, out.reward, out.terminated)
        return out
