"""The outcome model: what running each DAG node from each state was seen to do.

The worlds are deterministic and nodes are frozen once their level is done, so one observed
execution of node ``n`` from state ``s`` is its outcome ``(s', k)`` for good. The model keeps
exactly what was seen, in dense tables over states (indexed in order of first sight, by
:func:`~lash_cli.core.spaces.state_key`) and nodes, and a discover checkpoint holds it once.
It answers two questions through one set of tables:

- what the run saw, in every phase (``tables()``): the planned skill learner solves its skills'
  SMDPs on it (with ``level``: only what that level saw, ``skills.memory=level``);
- what exploration has covered (``tables(explored=True)``, ``get(explored=True)``, ``visits``):
  the novelty and frontier explorers aim at the pairs exploration has not run yet. Pairs that
  only skill learning ran count as untried there (``explorer.memory=run`` counts them too; it
  measured worse on DoorKey-16, docs/RESULTS.md).

A state an episode terminated in (lava, a task's success) can never be left, so none of its
nodes can be tried: the tables show it absorbing (every node a self-loop), or the explorers would
head back to it for its "untried" nodes forever.

:func:`value_iteration` is the one dynamic-programming routine over it."""

from __future__ import annotations

import numpy as np

from lash_cli.core.spaces import ObsSpec, state_key
from lash_cli.core.state import State

_TABLES = (("_next", -1), ("_steps", 1), ("_seen_at", 0), ("_explored", 0))


class OutcomeModel:
    """Observed SMDP outcomes ``(s, node) → (s', k)``; ``-1`` marks a pair never run.

    ``level`` and ``exploring`` describe the phase now running; every outcome recorded is
    stamped with them."""

    def __init__(self, spec: ObsSpec) -> None:
        self.spec = spec
        self.index: dict[bytes, int] = {}
        self.n_states = 0
        self.n_nodes = 0  # columns in use: 1 + the largest node seen
        self.pairs = 0  # distinct (s, node) pairs seen
        self.explored_pairs = 0  # of those, the ones exploration ran: grows when it learns
        # outcomes replaced by a different one: never in a deterministic world seen through
        # states, but where observations alias states (egocentric views, latent cells)
        self.changes = 0
        self.level = 0
        self.exploring = True
        self._obs = spec.zeros(0)
        self._next = np.full((0, 0), -1, np.int64)
        self._steps = np.ones((0, 0), np.int64)
        self._seen_at = np.zeros((0, 0), np.int64)  # level of each pair's last sighting
        self._explored = np.zeros((0, 0), np.int64)  # 1 where exploration ran the pair
        self._known = np.zeros(0, bool)  # the state took part in an exploration decision
        self._terminal = np.zeros(0, bool)  # an episode terminated on arriving there
        self.terminals = 0
        self._visits = np.zeros(0, np.int64)  # arrivals during exploration
        self._view: tuple[tuple[int, ...], np.ndarray] | None = None  # explored tables

    def _grow(self, rows: int, cols: int) -> None:
        r, c = self._next.shape
        if rows <= r and cols <= c:
            return
        rows = r if rows <= r else max(rows, 2 * r, 64)  # amortised: rows double, columns
        cols = max(cols, c)  # grow by a level's nodes
        for name, fill in _TABLES:
            new = np.full((rows, cols), fill, np.int64)
            new[:r, :c] = getattr(self, name)
            setattr(self, name, new)
        for name in ("_obs", "_known", "_visits", "_terminal"):
            old = getattr(self, name)
            new = np.zeros((rows, *old.shape[1:]), old.dtype)
            new[:r] = old
            setattr(self, name, new)

    def get(self, obs: np.ndarray, explored: bool = False) -> int | None:
        """The model's index of the state ``obs`` shows, None if never seen (``explored``:
        never seen while exploring)."""
        i = self.index.get(state_key(obs))
        return None if i is None or (explored and not self._known[i]) else i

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
        elif self._next[s, node] != s2:
            self.changes += 1
        self._next[s, node], self._steps[s, node] = s2, steps
        self._seen_at[s, node] = self.level
        if self.exploring:
            if not self._explored[s, node]:
                self.explored_pairs += 1
                self._explored[s, node] = 1
            self._known[s] = self._known[s2] = True
            self._visits[s2] += 1

    def next_of(self, state: int, node: int) -> int:
        """The index of the state running ``node`` from ``state`` led to, -1 if never run."""
        return int(self._next[state, node]) if node < self.n_nodes else -1

    def record(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, steps: int, _r: float, t: bool
    ) -> None:
        """A :class:`~lash_cli.skills.execute.Walker` decision hook."""
        self.add(obs, node, next_obs, steps)
        if t:
            s2 = self.index[state_key(next_obs)]
            if not self._terminal[s2]:
                self._terminal[s2] = True
                self.terminals += 1

    def observations(self) -> np.ndarray:
        """``(S, *shape)``: the states in index order."""
        return self._obs[: self.n_states]

    def visits(self) -> np.ndarray:
        """``(S,)``: completed explorations that ended in each state."""
        return self._visits[: self.n_states]

    def tables(
        self, n_nodes: int, level: int | None = None, explored: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(next (S, N), steps (S, N))`` over nodes ``0..n_nodes-1``, with ``-1`` where the
        pair was never run (given ``level``: not run during that level; ``explored``: not
        run while exploring). Terminal states are absorbing."""
        self._grow(self.n_states, n_nodes)
        s = self.n_states
        nxt = self._next[:s, :n_nodes]
        if explored:
            key = (self.explored_pairs, self.changes, self.terminals, s, n_nodes)  # kept
            if self._view is None or self._view[0] != key:
                view = np.where(self._explored[:s, :n_nodes] == 1, nxt, -1)
                self._view = key, self._absorbing(view)
            nxt = self._view[1]
        if level is not None:
            nxt = np.where(self._seen_at[:s, :n_nodes] == level, nxt, -1)
        if level is not None or not explored:
            nxt = self._absorbing(nxt)
        return nxt, self._steps[:s, :n_nodes]

    def _absorbing(self, nxt: np.ndarray) -> np.ndarray:
        """``nxt`` with every terminal state's row a self-loop (unchanged without any)."""
        if not self.terminals:
            return nxt
        s = len(nxt)
        terminal = self._terminal[:s, None]
        return np.where(terminal, np.arange(s)[:, None], nxt)

    def state_dict(self) -> State:
        s, n = self.n_states, self.n_nodes
        return {
            "obs": self._obs[:s],
            **{name[1:]: getattr(self, name)[:s, :n] for name, _ in _TABLES},
            "known": self._known[:s],
            "visits": self._visits[:s],
            "terminal": self._terminal[:s],
            "level": self.level,
            "exploring": self.exploring,
            "changes": self.changes,
        }

    def load_state_dict(self, state: State) -> None:
        self._obs = np.array(state["obs"], self.spec.dtype)
        for name, _ in _TABLES:
            setattr(self, name, np.array(state[name[1:]], np.int64))
        self._known = np.array(state["known"], bool)
        self._visits = np.array(state["visits"], np.int64)
        self.n_states, self.n_nodes = self._next.shape
        self._terminal = np.array(state.get("terminal", np.zeros(self.n_states, bool)), bool)
        self.terminals = int(self._terminal.sum())
        self.level, self.exploring = int(state["level"]), bool(state["exploring"])
        self.index = {state_key(o): i for i, o in enumerate(self._obs)}
        self.pairs = int((self._next >= 0).sum())
        self.explored_pairs = int(self._explored.sum())
        # a plan's cache key: the task's planned policy keeps its plan across a resume
        self.changes = int(state.get("changes", 0))
        self._view = None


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
