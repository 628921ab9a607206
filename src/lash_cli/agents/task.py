"""Agents that solve a task over an action set of DAG nodes, one SMDP decision at a time.

The task loop (:mod:`lash_cli.tasks`) asks an agent for an action index, runs that node, and
hands back the :class:`~lash_cli.core.decisions.Outcome`. :class:`DQNAgent` is `lash solve`
and the dqn and rnd baselines (the off-policy learner with the task reward, or with RND's
bonus); :class:`~lash_cli.agents.dceo.DCEOAgent` is DCEO; :class:`RandomAgent` the random
walk."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from lash_cli.agents.learner import (
    Critic,
    Head,
    LinearSchedule,
    LogFn,
    OffPolicyLearner,
    Relabel,
    TaskReward,
    make_replay,
)
from lash_cli.config.agent import DQNConfig, TrainConfig
from lash_cli.core.decisions import Outcome
from lash_cli.core.spaces import ObsSpec
from lash_cli.core.state import State


class TaskAgent(Protocol):
    n_actions: int

    def act(self, obs: np.ndarray, step: int) -> int:
        """Behaviour: an index into the action set, at ``step`` env steps into the task."""
        ...

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        """The learned policy, ε-greedy, for evaluation."""
        ...

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> None:
        """Learn from one decision."""
        ...

    @property
    def updates(self) -> int:
        """Gradient steps of its learner so far."""
        ...

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        """``V(s) = max_a Q(s, a)`` of a batch of observations; None for agents without Q."""
        ...

    def state_dict(self) -> State: ...

    def load_state_dict(self, state: State) -> None: ...


def task_schedule(train: TrainConfig, budget: int) -> LinearSchedule:
    """The task phase's ε: ``epsilon_start`` → ``epsilon_end`` over ``exploration_fraction`` of
    the budget."""
    return LinearSchedule(
        train.epsilon_start, train.epsilon_end, train.exploration_fraction * budget
    )


class RandomAgent:
    """Uniform over the action set: the primitive random walk, or the walk over primitives ∪
    skills of the paper's Sec. 5.2."""

    updates = 0

    def __init__(self, n_actions: int, rng: np.random.Generator) -> None:
        self.n_actions, self.rng = n_actions, rng

    def act(self, obs: np.ndarray, step: int) -> int:
        return int(self.rng.integers(self.n_actions))

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        return self.act(obs, 0)

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> None:
        pass

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        return None

    def state_dict(self) -> State:
        return {}

    def load_state_dict(self, state: State) -> None:
        pass


class DQNAgent:
    """ε-greedy double DQN over the action set as an SMDP, on the task reward (or with a
    ``relabel`` such as RND's bonus)."""

    def __init__(
        self,
        spec: ObsSpec,
        n_actions: int,
        cfg: DQNConfig,
        train: TrainConfig,
        budget: int,
        seed: int,
        rng: np.random.Generator,
        relabel: Relabel | None = None,
        log: LogFn | None = None,
        value_range: tuple[float, float] | None = None,
        consistent: bool = False,
    ) -> None:
        self.n_actions = n_actions
        critic = Critic(
            spec, n_actions, 1, cfg, seed, value_range=value_range, consistent=consistent
        )
        head = Head(critic, relabel or TaskReward())
        self.learner = OffPolicyLearner(
            {"main": head},
            make_replay(cfg, spec),
            cfg,
            task_schedule(train, budget),
            budget,
            rng,
            log,
        )

    @property
    def updates(self) -> int:
        return self.learner.updates

    def act(self, obs: np.ndarray, step: int) -> int:
        return self.learner.act(obs, step)

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        return self.learner.greedy(obs, epsilon)

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> None:
        self.learner.observe(obs, action, out.reward, out.obs, out.terminated, out.steps, step)

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        return self.learner.critic.q_values(obs)[:, 0].max(-1)

    def state_dict(self) -> State:
        return self.learner.state_dict()

    def load_state_dict(self, state: State) -> None:
        self.learner.load_state_dict(state)
