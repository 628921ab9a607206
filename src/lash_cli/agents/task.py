"""Agents that solve a task over an action set of DAG nodes, one SMDP decision at a time.

The task loop (:mod:`lash_cli.tasks`) asks an agent for an action index, runs that node, and
hands back the :class:`~lash_cli.skills.execute.Outcome`. :class:`DQNAgent` is `lash solve` and
the dqn/rnd baselines (through the one DQN core); :class:`RandomAgent` is the random walk."""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from lash_cli.agents.dqn import DQN
from lash_cli.buffers import Batch, PrioritizedReplayBuffer
from lash_cli.schema import DQNConfig, TrainConfig
from lash_cli.skills.execute import Outcome


class TaskAgent(Protocol):
    n_actions: int

    def act(self, obs: np.ndarray, step: int) -> int:
        """Behaviour: an index into the action set, at ``step`` env steps into the task."""
        ...

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        """The learned policy, ε-greedy, for evaluation."""
        ...

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> dict[str, float]:
        """Learn from one decision; returns the losses of an update when one happened."""
        ...

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        """``V(s) = max_a Q(s, a)`` of a batch of observations; None for agents without Q."""
        ...

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Everything it learned and counts, for a checkpoint (the shared rng is saved apart)."""
        ...

    def load_state(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None: ...


class Bonus(Protocol):
    """An intrinsic reward added to the extrinsic one at update time (RND)."""

    def observe(self, next_obs: np.ndarray) -> None: ...

    def reward(self, batch: Batch) -> np.ndarray: ...

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]: ...

    def load_state(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None: ...


class RandomAgent:
    """Uniform over the action set: the primitive random walk, or the walk over primitives ∪
    skills of the paper's Sec. 5.2."""

    def __init__(self, n_actions: int, rng: np.random.Generator) -> None:
        self.n_actions, self.rng = n_actions, rng

    def act(self, obs: np.ndarray, step: int) -> int:
        return int(self.rng.integers(self.n_actions))

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        return self.act(obs, 0)

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> dict[str, float]:
        return {}

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        return None

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return {}, {}

    def load_state(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        pass


class DQNAgent:
    """ε-greedy double DQN over the action set as an SMDP: a decision that took ``k`` steps
    stores ``Σ γ^t r_t`` and bootstraps with ``γ^k``; a time limit is not a terminal."""

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        cfg: DQNConfig,
        train: TrainConfig,
        budget: int,
        seed: int,
        rng: np.random.Generator,
        bonus: Bonus | None = None,
    ) -> None:
        self.n_actions, self.cfg, self.train, self.budget = n_actions, cfg, train, budget
        self.rng = rng
        self.dqn = DQN(obs_dim, n_actions, 1, cfg, seed)
        self.replay = cfg.make_replay(obs_dim)
        self.bonus = bonus
        self.stored = 0

    def act(self, obs: np.ndarray, step: int) -> int:
        return self.dqn.act(obs, 0, self.train.epsilon(step, self.budget), self.rng)

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        return self.dqn.act(obs, 0, epsilon, self.rng)

    def store(self, obs: np.ndarray, action: int, out: Outcome) -> None:
        self.replay.add(obs, action, out.reward, out.obs, out.terminated, out.steps)
        if self.bonus is not None:
            self.bonus.observe(out.obs)
        self.stored += 1

    def due(self) -> bool:
        """Whether this decision triggers a gradient step (``train_freq``, ``learning_starts``)."""
        return self.stored >= self.cfg.learning_starts and self.stored % self.cfg.train_freq == 0

    def sample(self, step: int) -> Batch:
        if isinstance(self.replay, PrioritizedReplayBuffer):  # β anneals to 1 over the budget
            self.replay.beta = self.cfg.per_beta + min(1.0, step / self.budget) * (
                1.0 - self.cfg.per_beta
            )
        return self.replay.sample(self.cfg.batch_size, self.rng)

    def learn(self, batch: Batch) -> dict[str, float]:
        if self.bonus is not None:
            batch.reward = batch.reward + self.bonus.reward(batch)[:, None]
        stats = self.dqn.update(batch)
        self.replay.update_priorities(batch.indices, self.dqn.td_errors)
        return stats

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> dict[str, float]:
        self.store(obs, action, out)
        return self.learn(self.sample(step)) if self.due() else {}

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        return self.dqn.q_values(obs)[:, 0].max(-1)

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        arrays, dqn_meta = self.dqn.state("dqn")
        arrays.update(self.replay.arrays("replay"))
        meta: dict[str, Any] = {"dqn": dqn_meta, "stored": self.stored}
        if self.bonus is not None:
            bonus_arrays, meta["bonus"] = self.bonus.state()
            arrays.update(bonus_arrays)
        return arrays, meta

    def load_state(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        self.dqn.load_state("dqn", arrays, meta["dqn"])
        self.replay.load_arrays("replay", arrays)
        self.stored = int(meta["stored"])
        if self.bonus is not None:
            self.bonus.load_state(arrays, meta["bonus"])
