"""The reachable state graph of a world, found by breadth-first search over its deterministic
dynamics. It is the ground truth for the exact Laplacian, eigenvector exports and heatmaps."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from lash_cli.config.env import EnvConfig
from lash_cli.envs.build import World, build_world

_TASK = {"fourrooms": "reach_goal", "doorkey": "open_door", "minigrid": "reward"}
"""A task per env name: the graph ignores it, so one value keys the cache."""


@dataclass
class StateGraph:
    """Every state reachable from the layout's start, with its successor under every action."""

    states: list[tuple[int, ...]]
    """BFS order from the start state."""
    index: dict[tuple[int, ...], int]
    """state -> position in `states`."""
    next_state: np.ndarray
    """(n_states, n_actions) int64: index of the state each action leads to."""
    obs: np.ndarray
    """(n_states, obs_dim) float32: the observation of each state."""
    fields: tuple[str, ...]
    """Names of the state tuple's entries."""
    start: int
    """Index of the start state (always 0: BFS begins there)."""
    exact: bool = True
    """False for :func:`visited_states`: the states a run saw, with no successors."""

    @property
    def n_states(self) -> int:
        return len(self.states)

    def sparse_adjacency(self) -> sp.csr_matrix:
        """`adjacency()` as a sparse matrix: the dense one needs 8*n^2 bytes (700 MB at n=9,400,
        DoorKey-32x32), while each state has at most 2*n_actions neighbours."""
        n, n_actions = self.next_state.shape
        rows = np.repeat(np.arange(n), n_actions)
        cols = self.next_state.ravel()
        moved = rows != cols
        both = (
            np.concatenate([rows[moved], cols[moved]]),
            np.concatenate([cols[moved], rows[moved]]),
        )
        adj = sp.csr_matrix((np.ones(both[0].size), both), shape=(n, n))
        adj.sum_duplicates()
        adj.data[:] = 1.0  # an edge found by several actions (or both ways) still counts once
        return adj

    def adjacency(self) -> np.ndarray:
        """(n, n) float64 symmetric 0/1: i~j if some action leads i->j or j->i; no self loops."""
        return np.asarray(self.sparse_adjacency().toarray(), dtype=np.float64)

    def sparse_laplacian(self) -> sp.csr_matrix:
        """`laplacian()` as a sparse matrix (for scipy.sparse.linalg.eigsh on large graphs)."""
        adj = self.sparse_adjacency()
        return sp.csr_matrix(sp.diags(np.asarray(adj.sum(axis=1)).ravel()) - adj)

    def laplacian(self) -> np.ndarray:
        """The combinatorial graph Laplacian L = D - A."""
        adj = self.adjacency()
        return np.diag(adj.sum(axis=1)) - adj

    def table(self) -> np.ndarray:
        """(n_states, len(fields)) int64 array of the states, e.g. for CSV export."""
        return np.asarray(self.states, dtype=np.int64).reshape(self.n_states, len(self.fields))

    def copy(self) -> StateGraph:
        return dataclasses.replace(
            self,
            states=list(self.states),
            index=dict(self.index),
            next_state=self.next_state.copy(),
            obs=self.obs.copy(),
        )


def enumerate_states(cfg: EnvConfig, max_states: int | None = None) -> StateGraph | None:
    """The reachable state graph of cfg's layout, or None when it has more than max_states
    states. Cached on the fields that change the graph or its observations; each call returns
    its own copy, so callers may mutate it. A state where discovery's episode ends (lava, a
    wrong object) is absorbing: every action leaves it where it is. None for a pool of layouts
    (``env.layout_seed=episode``): it has no one start to search from."""
    if cfg.per_episode:
        return None
    key = cfg.replace(max_steps=None, random_start=False, task=_TASK[cfg.name])
    graph = _enumerate(key, max_states)
    return None if graph is None else graph.copy()


@functools.lru_cache(maxsize=32)
def _enumerate(cfg: EnvConfig, max_states: int | None) -> StateGraph | None:
    env = build_world(cfg, reward_free=True)
    n_actions = len(env.action_names)
    start = env.start_state
    states = [start]
    index = {start: 0}
    rows: list[list[int]] = []
    terminal: set[int] = set()
    for i, state in enumerate(states):  # grows while we iterate: the BFS queue
        if i in terminal:
            rows.append([i] * n_actions)
            continue
        row = []
        for action in range(n_actions):
            nxt, ended = env.transition(state, action)
            if nxt not in index:
                if max_states is not None and len(states) >= max_states:
                    return None
                index[nxt] = len(states)
                states.append(nxt)
            if ended:
                terminal.add(index[nxt])
            row.append(index[nxt])
        rows.append(row)
    return StateGraph(
        states=states,
        index=index,
        next_state=np.asarray(rows, dtype=np.int64),
        obs=np.stack([env.obs_of(s) for s in states]),
        fields=env.state_fields,
        start=0,
    )


def visited_states(env: World, visits: Mapping[tuple[int, ...], int]) -> StateGraph:
    """The states a run visited, as a graph without edges: what per-state exports and figures
    show where the world is too large to enumerate."""
    states = sorted(visits, key=lambda s: -visits[s])  # most visited first
    start = env.start_state
    if start in visits:
        states.remove(start)
    states.insert(0, start)
    return StateGraph(
        states=states,
        index={s: i for i, s in enumerate(states)},
        next_state=np.zeros((len(states), 0), np.int64),
        obs=np.stack([env.obs_of(s) for s in states]),
        fields=env.state_fields,
        start=0,
        exact=False,
    )
