"""Replay storage, numpy and preallocated: SMDP transitions for DQN (uniform or prioritized),
state trajectories for the Laplacian. All are ring buffers, so a long run never grows memory
past its capacity."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lash_cli.core.spaces import ObsSpec


@dataclass
class Batch:
    """A minibatch of SMDP transitions: ``reward`` has one column per Q head, ``steps`` is the
    number of primitive steps the decision took (the bootstrap is discounted by gamma**steps)."""

    obs: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_obs: np.ndarray
    done: np.ndarray
    steps: np.ndarray
    weights: np.ndarray | None = None  # importance-sampling weights (prioritized replay)
    indices: np.ndarray | None = None  # buffer slots, to update their priorities


class ReplayBuffer:
    """Uniform replay of SMDP decisions ``(s, a, r[heads], s', done, k)``."""

    def __init__(self, capacity: int, spec: ObsSpec, n_heads: int = 1) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.capacity = capacity
        self.obs = spec.zeros(capacity)
        self.next_obs = spec.zeros(capacity)
        self.action = np.zeros(capacity, np.int64)
        self.reward = np.zeros((capacity, n_heads), np.float32)
        self.done = np.zeros(capacity, np.float32)
        self.steps = np.ones(capacity, np.float32)
        self._next = 0
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def clear(self) -> None:
        """Forget every stored decision (the arrays are reused)."""
        self._next = self._size = 0

    def add(
        self,
        obs: np.ndarray,
        action: int,
        reward: np.ndarray | float,
        next_obs: np.ndarray,
        done: bool,
        steps: int = 1,
    ) -> None:
        i = self._next
        self.obs[i] = obs
        self.action[i] = action
        self.reward[i] = reward
        self.next_obs[i] = next_obs
        self.done[i] = float(done)
        self.steps[i] = steps
        self._next = (i + 1) % self.capacity
        self._size = min(self._size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        if self._size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return self._gather(rng.integers(0, self._size, size=batch_size))

    def _gather(self, idx: np.ndarray) -> Batch:
        return Batch(
            obs=self.obs[idx],
            action=self.action[idx],
            reward=self.reward[idx],
            next_obs=self.next_obs[idx],
            done=self.done[idx],
            steps=self.steps[idx],
            indices=idx,
        )

    def update_priorities(self, indices: np.ndarray | None, td_errors: np.ndarray) -> None:
        """Uniform replay ignores priorities; the prioritized buffer overrides this."""

    FIELDS = ("obs", "next_obs", "action", "reward", "done", "steps")

    def state_dict(self) -> dict[str, Any]:
        """The filled part and the ring position, for a checkpoint."""
        n = self._size
        return {
            **{k: getattr(self, k)[:n] for k in self.FIELDS},
            "position": [self._next, self._size],
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self._next, self._size = (int(v) for v in state["position"])
        for k in self.FIELDS:
            getattr(self, k)[: self._size] = state[k]


class SumTree:
    """Binary tree over ``capacity`` leaves whose inner nodes hold the sum of their children:
    O(log n) priority updates and proportional sampling, vectorised over a batch."""

    def __init__(self, capacity: int) -> None:
        self.leaves = 1 << max(0, capacity - 1).bit_length()
        self.tree = np.zeros(2 * self.leaves, np.float64)

    @property
    def total(self) -> float:
        return float(self.tree[1])

    def get(self, slots: np.ndarray) -> np.ndarray:
        return self.tree[self.leaves + np.asarray(slots)]

    def set(self, slots: np.ndarray, values: np.ndarray) -> None:
        if len(slots) == 1:  # one new decision per env step: plain Python beats numpy here
            node = self.leaves + int(slots[0])
            tree = self.tree
            tree[node] = values[0]
            node //= 2
            while node >= 1:
                tree[node] = tree[2 * node] + tree[2 * node + 1]
                node //= 2
            return
        nodes = self.leaves + np.asarray(slots, np.int64)
        self.tree[nodes] = values
        nodes = np.unique(nodes // 2)
        while nodes[0] >= 1:
            self.tree[nodes] = self.tree[2 * nodes] + self.tree[2 * nodes + 1]
            if nodes[0] == 1:
                break
            nodes = np.unique(nodes // 2)

    def find(self, mass: np.ndarray) -> np.ndarray:
        """The leaf slot whose prefix-sum interval holds each value of ``mass``."""
        nodes = np.ones(len(mass), np.int64)
        mass = np.asarray(mass, np.float64).copy()
        while nodes[0] < self.leaves:
            left = 2 * nodes
            go_right = mass >= self.tree[left]
            mass -= np.where(go_right, self.tree[left], 0.0)
            nodes = left + go_right
        return nodes - self.leaves


class PrioritizedReplayBuffer(ReplayBuffer):
    """Proportional prioritized replay (Schaul et al. 2016): ``P(i) ∝ p_i^α`` with
    ``p_i = |δ_i| + ε``, new decisions at the largest priority so far, stratified sampling, and
    importance weights ``(N·P(i))^-β`` divided by the batch's largest weight."""

    def __init__(
        self,
        capacity: int,
        spec: ObsSpec,
        n_heads: int = 1,
        *,
        alpha: float = 0.6,
        beta: float = 0.4,
        eps: float = 1e-6,
    ) -> None:
        super().__init__(capacity, spec, n_heads)
        self.alpha, self.beta, self.eps = alpha, beta, eps
        self.tree = SumTree(capacity)
        self.max_priority = 1.0  # of p^α

    def clear(self) -> None:
        super().clear()
        self.tree = SumTree(self.capacity)
        self.max_priority = 1.0

    def add(
        self,
        obs: np.ndarray,
        action: int,
        reward: np.ndarray | float,
        next_obs: np.ndarray,
        done: bool,
        steps: int = 1,
    ) -> None:
        slot = self._next
        super().add(obs, action, reward, next_obs, done, steps)
        self.tree.set(np.array([slot]), np.array([self.max_priority]))

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        if self._size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        total = self.tree.total
        segment = total / batch_size
        mass = (np.arange(batch_size) + rng.random(batch_size)) * segment
        idx = np.minimum(self.tree.find(np.minimum(mass, total * (1 - 1e-12))), self._size - 1)
        probs = self.tree.get(idx) / total
        weights = (self._size * probs) ** -self.beta
        batch = super()._gather(idx)
        batch.weights = (weights / weights.max()).astype(np.float32)
        return batch

    def state_dict(self) -> dict[str, Any]:
        return {
            **super().state_dict(),
            "tree": self.tree.tree,
            "per": [self.max_priority, self.beta],
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.tree.tree[:] = state["tree"]
        self.max_priority, self.beta = (float(v) for v in state["per"])

    def update_priorities(self, indices: np.ndarray | None, td_errors: np.ndarray) -> None:
        if indices is None:
            raise ValueError("prioritized replay needs the sampled indices to update priorities")
        priority = (np.abs(td_errors) + self.eps) ** self.alpha
        self.tree.set(indices, priority)
        self.max_priority = max(self.max_priority, float(priority.max()))


class TrajectoryBuffer:
    """Primitive-step state trajectories for the Laplacian objective.

    States are stored in arrival order together with the position of their episode's last state,
    so a pair ``(s_t, s_{t+k})`` is drawn from within one episode: ``k = 1 + Geometric`` with
    ``P(k) ∝ λ^(k-1)`` (Wu et al.), truncated at the episode's end; ``λ = 0``: one-step pairs."""

    def __init__(self, capacity: int, spec: ObsSpec) -> None:
        if capacity < 2:
            raise ValueError(f"trajectory capacity must be >= 2, got {capacity}")
        self.capacity = capacity
        self.spec = spec
        self.obs = spec.zeros(capacity)
        self.episode_end = np.zeros(
            capacity, np.int64
        )  # global position of the episode's last state
        self._total = 0  # states ever added; the global position of a state is its arrival number

    def __len__(self) -> int:
        return min(self._total, self.capacity)

    def add_episode(self, obs: np.ndarray) -> None:
        """Append one trajectory ``(T+1, *shape)`` of consecutive states."""
        obs = np.asarray(obs, self.spec.dtype)
        if obs.shape[1:] != self.spec.shape:
            raise ValueError(f"expected states of shape (T, *{self.spec.shape}), got {obs.shape}")
        start = self._total + max(0, len(obs) - self.capacity)
        obs = obs[-self.capacity :]
        slots = (start + np.arange(len(obs))) % self.capacity
        self.obs[slots] = obs
        self.episode_end[slots] = start + len(obs) - 1
        self._total = start + len(obs)

    def state_dict(self) -> dict[str, Any]:
        """The stored states, for a checkpoint (only the filled part)."""
        n = len(self)
        return {"obs": self.obs[:n], "episode_end": self.episode_end[:n], "total": self._total}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        n = len(state["obs"])
        self.obs[:n] = state["obs"]
        self.episode_end[:n] = state["episode_end"]
        self._total = int(state["total"])

    def sample_states(self, batch_size: int, rng: np.random.Generator) -> np.ndarray:
        return self.obs[rng.integers(0, len(self), size=batch_size)]

    def sample_pairs(
        self, batch_size: int, rng: np.random.Generator, offset_lambda: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """States ``u`` and ``v`` where ``v`` follows ``u`` by the sampled offset in one episode."""
        if len(self) < 2:
            raise ValueError("need at least two stored states to sample pairs")
        oldest = self._total - len(self)
        u = oldest + rng.integers(0, len(self), size=batch_size)
        offset = (
            np.ones(batch_size, np.int64)
            if offset_lambda <= 0
            else rng.geometric(1.0 - offset_lambda, size=batch_size)
        )
        v = np.minimum(u + offset, self.episode_end[u % self.capacity])
        return self.obs[u % self.capacity], self.obs[v % self.capacity]
