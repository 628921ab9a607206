"""The outcome model: what running each DAG node from each state was seen to do.

The worlds are deterministic and nodes are frozen once their level is done, so one observed
execution of node ``n`` from state ``s`` is its outcome ``(s', k)`` for good. The model keeps
exactly what was seen, in dense tables over states (indexed in order of first sight, by
:func:`~lash_cli.core.spaces.state_key`) and nodes, with how often each state was reached. The
planned skill learner solves its skills' SMDPs on it, the novelty and frontier explorers read
it to choose where to go, and a discover checkpoint holds it once. :func:`value_iteration` is
the one dynamic-programming routine over it."""

from __future__ import annotations

import numpy as np

from lash_cli.core.spaces import state_key
from lash_cli.core.state import State


class OutcomeModel:
    """Observed SMDP outcomes ``(s, node) → (s', k)``; ``-1`` marks a pair never run."""

    def __init__(self, obs_dim: int) -> None:
        self.obs_dim = obs_dim
        self.index: dict[bytes, int] = {}
        self.n_states = 0
        self.n_nodes = 0  # columns in use: 1 + the largest node seen
        self.pairs = 0  # distinct (s, node) pairs seen: grows exactly when the model learns
        self.level = 0  # stamped on every outcome seen from now on (skills.memory=level)
        self._obs = np.zeros((0, obs_dim), np.float32)
        self._next = np.full((0, 0), -1, np.int64)
        self._steps = np.ones((0, 0), np.int64)
        self._seen_at = np.zeros((0, 0), np.int64)  # level of each pair's last sighting
        self._visits = np.zeros(0, np.int64)

    def _grow(self, rows: int, cols: int) -> None:
        r, c = self._next.shape
        if rows <= r and cols <= c:
            return
        rows = r if rows <= r else max(rows, 2 * r, 64)  # amortised: rows double, columns
        cols = max(cols, c)  # grow by a level's nodes
        for name, fill in (("_next", -1), ("_steps", 1), ("_seen_at", 0)):
            old = getattr(self, name)
            new = np.full((rows, cols), fill, np.int64)
            new[:r, :c] = old
            setattr(self, name, new)
        obs = np.zeros((rows, self.obs_dim), np.float32)
        obs[:r] = self._obs
        visits = np.zeros(rows, np.int64)
        visits[:r] = self._visits
        self._obs, self._visits = obs, visits

    def get(self, obs: np.ndarray) -> int | None:
        """The model's index of the state ``obs`` shows, None if never seen."""
        return self.index.get(state_key(obs))

    def intern(self, obs: np.ndarray) -> int:
        """The model's index of the state ``obs`` shows, added if new."""
        key = state_key(obs)
        i = self.index.get(key)
        if i is None:
            i = self.index[key] = self.n_states
            self._grow(i + 1, self.n_nodes)
            self._obs[i] = obs
            self.n_states += 1
        return i

    def add(self, obs: np.ndarray, node: int, next_obs: np.ndarray, steps: int) -> None:
        s, s2 = self.intern(obs), self.intern(next_obs)
        if node >= self.n_nodes:
            self.n_nodes = node + 1
            self._grow(self.n_states, self.n_nodes)
        if self._next[s, node] < 0:
            self.pairs += 1
        self._next[s, node], self._steps[s, node] = s2, steps
        self._seen_at[s, node] = self.level
        self._visits[s2] += 1

    def next_of(self, state: int, node: int) -> int:
        """The index of the state running ``node`` from ``state`` led to, -1 if never run."""
        return int(self._next[state, node]) if node < self.n_nodes else -1

    def record(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, steps: int, _r: float, _t: bool
    ) -> None:
        """A :class:`~lash_cli.skills.execute.Walker` decision hook."""
        self.add(obs, node, next_obs, steps)

    def observations(self) -> np.ndarray:
        """``(S, obs_dim)``: the states in index order."""
        return self._obs[: self.n_states]

    def visits(self) -> np.ndarray:
        """``(S,)``: completed executions that ended in each state."""
        return self._visits[: self.n_states]

    def tables(self, n_nodes: int, level: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(next (S, N), steps (S, N))`` over nodes ``0..n_nodes-1``, with ``-1`` where the
        pair was never run (or, given ``level``, not run during that level)."""
        self._grow(self.n_states, n_nodes)
        nxt = self._next[: self.n_states, :n_nodes]
        if level is not None:
            nxt = np.where(self._seen_at[: self.n_states, :n_nodes] == level, nxt, -1)
        return nxt, self._steps[: self.n_states, :n_nodes]

    def state_dict(self) -> State:
        s, n = self.n_states, self.n_nodes
        return {
            "obs": self._obs[:s],
            "next": self._next[:s, :n],
            "steps": self._steps[:s, :n],
            "seen_at": self._seen_at[:s, :n],
            "visits": self._visits[:s],
            "level": self.level,
        }

    def load_state_dict(self, state: State) -> None:
        self._obs = np.array(state["obs"], np.float32)
        self._next = np.array(state["next"], np.int64)
        self._steps = np.array(state["steps"], np.int64)
        self._seen_at = np.array(state["seen_at"], np.int64)
        self._visits = np.array(state["visits"], np.int64)
        self.n_states, self.n_nodes = self._next.shape
        self.level = int(state["level"])
        self.index = {state_key(o): i for i, o in enumerate(self._obs)}
        self.pairs = int((self._next >= 0).sum())


def value_iteration(
    nxt: np.ndarray,
    steps: np.ndarray,
    gamma: float,
    *,
    reward: np.ndarray | None = None,
    unknown: float = -np.inf,
    tol: float = 0.0,
    max_iterations: int = 100,
) -> tuple[np.ndarray, int]:
    """Q values ``(H, S, N)`` of one or more SMDPs on a model's tables, and the sweeps taken.

    A known pair earns ``reward[h, s, n]`` (0 if None) and bootstraps from ``V(s')`` with
    ``gamma**k``; a pair never run is worth ``unknown``. ``V(s) = max_n Q(s, n)``, and 0 where
    nothing is known from ``s`` (like a time limit). Starts from ``V = 0`` and stops once no
    value moves by more than ``tol`` (``tol=0``: exactly converged) or after
    ``max_iterations`` sweeps."""
    known = nxt >= 0
    safe = np.where(known, nxt, 0)
    discount = np.power(gamma, steps)
    heads = 1 if reward is None else reward.shape[0]
    value = np.zeros((heads, nxt.shape[0]))
    q = np.full((heads, *nxt.shape), unknown)
    iterations = 0
    while iterations < max(1, max_iterations):
        iterations += 1
        backup = discount * np.take(value, safe, axis=1)  # (H, S, N); faster than value[:, safe]
        if reward is not None:
            backup += reward
        q = np.where(known[None], backup, unknown)
        new = q.max(-1) if q.shape[-1] else np.zeros_like(value)
        if np.isneginf(unknown):
            new[np.isneginf(new)] = 0.0
        if tol == 0.0:
            done = np.array_equal(new, value)
        else:
            done = (float(np.abs(new - value).max()) if new.size else 0.0) <= tol
        value = new
        if done:
            break
    return q, iterations
