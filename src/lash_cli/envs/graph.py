"""The reachable state graph of a LashEnv, found by breadth-first search over its deterministic
dynamics. It is the ground truth for the exact Laplacian, eigenvector exports and heatmaps."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from lash_cli.config.env import EnvConfig
from lash_cli.envs.minigrid_env import LashEnv

_TASK = {"fourrooms": "reach_goal", "doorkey": "open_door"}  # any: the graph ignores it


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


def enumerate_states(cfg: EnvConfig) -> StateGraph:
    """The reachable state graph of cfg's layout. Cached on (name, size, layout_seed), the only
    fields that change the graph; each call returns its own copy, so callers may mutate it."""
    return _enumerate(cfg.name, cfg.size, cfg.layout_seed).copy()


@functools.lru_cache(maxsize=32)
def _enumerate(name: str, size: int, layout_seed: int) -> StateGraph:
    cfg = EnvConfig(name, size, layout_seed, max_steps=None, random_start=False, task=_TASK[name])
    env = LashEnv(cfg, reward_free=True)
    n_actions = len(env.action_names)
    start = env.start_state
    states = [start]
    index = {start: 0}
    rows: list[list[int]] = []
    for state in states:  # grows while we iterate: the BFS queue
        row = []
        for action in range(n_actions):
            nxt = env.successor(state, action)
            if nxt not in index:
                index[nxt] = len(states)
                states.append(nxt)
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
