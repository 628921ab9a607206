"""Explorers choose which DAG node to run next when gathering reward-free experience.

``greedy`` is the paper's Alg. 2: run the skill whose value ``max_a Q(s, a)`` is highest, with
probability ε a uniformly random node instead. ``random`` picks a node uniformly. With only
primitives in the DAG both are the uniform random walk. ``novelty`` counts: it runs a node
never run from the current state, else the node whose observed outcome state has been reached
least often. ``frontier`` (the default) plans: it runs a node never run from here, else heads
for the nearest state that has one. Both remember outcomes across levels."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from lash_cli.schema import explorer_settings
from lash_cli.skills.dag import SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.planner import EmpiricalModel


class Explorer(Protocol):
    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int: ...

    def observe(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, steps: int, r: float, t: bool
    ) -> None:
        """A :class:`~lash_cli.skills.execute.Walker` decision hook, during exploration."""
        ...

    def state(self) -> dict[str, np.ndarray]:
        """What it remembers, for the discover checkpoint."""
        ...

    def load_state(self, arrays: dict[str, np.ndarray]) -> None: ...


class Memoryless:
    """Explorers that learn nothing from what they see."""

    def observe(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, steps: int, r: float, t: bool
    ) -> None:
        pass

    def state(self) -> dict[str, np.ndarray]:
        return {}

    def load_state(self, arrays: dict[str, np.ndarray]) -> None:
        pass


@dataclass
class RandomExplorer(Memoryless):
    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        return int(rng.integers(dag.n_nodes))


@dataclass
class GreedyExplorer(Memoryless):
    epsilon: float = 0.1

    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        if not dag.skills or rng.random() < self.epsilon:
            return int(rng.integers(dag.n_nodes))
        values = dag.skill_values(obs)
        best = np.flatnonzero(values == values.max())
        return dag.skills[int(rng.choice(best))].node


class NoveltyExplorer:
    """Count-based exploration over DAG nodes in a deterministic world: at state ``s`` run a
    node never run from ``s``, else the node whose observed outcome ``s'`` has the fewest
    visits (ties at random). Every completed execution, sub-skills' too, counts a visit to its
    end state and remembers its outcome. On DoorKey-16x16 with 100-step episodes this opened the
    door in 5–6 of ~300 level-1 episodes in every seed, where the random walk did in 0–1
    (docs/RESULTS.md); memory is kept across levels, so new skills are tried first."""

    def __init__(self, obs_dim: int) -> None:
        self.model = EmpiricalModel(obs_dim)  # outcomes (s, node) -> (s', k) of what ran
        self.visits = np.zeros(0, np.int64)

    def observe(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, steps: int, r: float, t: bool
    ) -> None:
        self.model.add(obs, node, next_obs, steps)
        if len(self.visits) < self.model.n_states:
            self.visits = np.concatenate([self.visits, np.zeros(len(self.visits) + 64, np.int64)])
        self.visits[self.model.index[next_obs.tobytes()]] += 1

    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        state = self.model.index.get(obs.tobytes())
        if state is None:
            return int(rng.integers(dag.n_nodes))
        outcomes = self.model.outcomes
        score = np.array(
            [
                -1 if (o := outcomes.get((state, n))) is None else self.visits[o[0]]
                for n in range(dag.n_nodes)
            ]
        )
        return int(rng.choice(np.flatnonzero(score == score.min())))

    def state(self) -> dict[str, np.ndarray]:
        visits = self.visits[: self.model.n_states].copy()
        return {**self.model.arrays("explorer"), "explorer.visits": visits}

    def load_state(self, arrays: dict[str, np.ndarray]) -> None:
        self.model = EmpiricalModel.from_arrays("explorer", arrays)
        self.visits = np.array(arrays["explorer.visits"], np.int64)


class FrontierExplorer(NoveltyExplorer):
    """Directed exploration on the model of what ran (deterministic worlds): at a state with a
    node never run from it, run one of those; elsewhere head for the nearest such (state,
    node) pair by value iteration on the observed outcomes (reward 1 for running an untried
    pair, ``gamma`` per primitive step), replanned whenever a new pair was tried. The plan is
    recomputed from the model, so it needs no checkpoint of its own. On DoorKey-16x16 with
    100-step episodes it reached all 1,856 states in 30k level-1 steps, where the random walk
    reached 906–1,014 and ``novelty`` 1,182–1,255 (docs/RESULTS.md)."""

    GAMMA = 0.95
    HORIZON = 100  # value-iteration sweeps: farther pairs are worth < 0.95**100 anyway

    def __init__(self, obs_dim: int) -> None:
        super().__init__(obs_dim)
        self.nxt = np.full((0, 0), -1, np.int64)  # (S, N) outcome state, -1 untried
        self.steps = np.ones((0, 0), np.int64)
        self.q: np.ndarray | None = None
        self.stale = True

    def _grow(self, rows: int, cols: int) -> None:
        r, c = self.nxt.shape
        if rows <= r and cols <= c:
            return
        rows, cols = max(rows, 2 * r), max(cols, c)
        nxt = np.full((rows, cols), -1, np.int64)
        steps = np.ones((rows, cols), np.int64)
        nxt[:r, :c], steps[:r, :c] = self.nxt, self.steps
        self.nxt, self.steps = nxt, steps

    def observe(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, steps: int, r: float, t: bool
    ) -> None:
        super().observe(obs, node, next_obs, steps, r, t)
        s, s2 = self.model.index[obs.tobytes()], self.model.index[next_obs.tobytes()]
        self._grow(self.model.n_states, node + 1)
        if self.nxt[s, node] < 0:
            self.stale = True
        self.nxt[s, node], self.steps[s, node] = s2, steps

    def _replan(self, n_states: int, n_nodes: int) -> np.ndarray:
        self._grow(n_states, n_nodes)
        nxt, steps = self.nxt[:n_states, :n_nodes], self.steps[:n_states, :n_nodes]
        known = nxt >= 0
        safe = np.where(known, nxt, 0)
        discount = np.power(self.GAMMA, steps)
        value = np.zeros(n_states)
        q = np.ones((n_states, n_nodes))
        for _ in range(self.HORIZON):  # from 0, exact once it reaches the farthest state's pair
            q = np.where(known, discount * value[safe], 1.0)
            new = q.max(1)
            if np.array_equal(new, value):
                break
            value = new
        self.stale = False
        return q

    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        state = self.model.index.get(obs.tobytes())
        if state is None:
            return int(rng.integers(dag.n_nodes))
        self._grow(self.model.n_states, dag.n_nodes)
        untried = np.flatnonzero(self.nxt[state, : dag.n_nodes] < 0)
        if len(untried):
            return int(rng.choice(untried))
        q = self.q
        if self.stale or q is None or q.shape != (self.model.n_states, dag.n_nodes):
            q = self.q = self._replan(self.model.n_states, dag.n_nodes)
        row = q[state]
        return int(rng.choice(np.flatnonzero(row >= row.max() - 1e-12)))

    def load_state(self, arrays: dict[str, np.ndarray]) -> None:
        super().load_state(arrays)
        _, self.nxt, self.steps = self.model.tables(
            1 + max((n for _, n in self.model.outcomes), default=-1)
        )
        self.q, self.stale = None, True


def make_explorer(cfg: Mapping[str, Any], obs_dim: int) -> Explorer:
    settings = explorer_settings(cfg)
    if settings["name"] == "greedy":
        return GreedyExplorer(epsilon=settings["epsilon"])
    if settings["name"] == "novelty":
        return NoveltyExplorer(obs_dim)
    if settings["name"] == "frontier":
        return FrontierExplorer(obs_dim)
    return RandomExplorer()


def explore(
    walker: Walker,
    explorer: Explorer,
    steps: int,
    rng: np.random.Generator,
    progress: Callable[[int], None] | None = None,
) -> int:
    """Run nodes chosen by ``explorer`` for at least ``steps`` primitive steps; returns steps.
    The explorer observes every completed execution, alongside any hook the walker has."""
    start = walker.env_steps
    hook = walker.on_decision

    def observe(
        obs: np.ndarray, node: int, next_obs: np.ndarray, k: int, r: float, t: bool
    ) -> None:
        explorer.observe(obs, node, next_obs, k, r, t)
        if hook is not None:
            hook(obs, node, next_obs, k, r, t)

    walker.on_decision = observe
    try:
        while walker.env_steps - start < steps:
            before = walker.env_steps
            walker.run(explorer.select(walker.obs, walker.dag, rng))
            if progress is not None:
                progress(walker.env_steps - before)
    finally:
        walker.on_decision = hook
    walker.flush()
    return walker.env_steps - start


def coverage(walker: Walker, since_episode: int = 0) -> dict[str, int]:
    """States covered and visits since ``walker.visits`` was last cleared; for DoorKey also the
    number of episodes (since ``since_episode``) in which the key was held / the door open."""
    maxima = walker.episode_maxima[since_episode:]
    out = {
        "states_covered": len(walker.visits),
        "visits": int(sum(walker.visits.values())),
        "episodes": len(maxima),
    }
    fields = walker.dag.state_fields
    for name in ("has_key", "door_open"):
        if name in fields:
            i = fields.index(name)
            out[f"episodes_{name}"] = sum(1 for m in maxima if m[i])
            out[f"visits_{name}"] = int(sum(c for s, c in walker.visits.items() if s[i]))
    return out
