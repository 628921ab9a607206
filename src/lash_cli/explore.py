"""Explorers choose which DAG node to run next when gathering reward-free experience.

``greedy`` is the paper's Alg. 2: run the skill whose value ``max_a Q(s, a)`` is highest, with
probability ε a uniformly random node instead. ``random`` picks a node uniformly. With only
primitives in the DAG both are the uniform random walk."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from lash_cli.schema import explorer_settings
from lash_cli.skills.dag import SkillDAG
from lash_cli.skills.execute import Walker


class Explorer(Protocol):
    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int: ...


@dataclass
class RandomExplorer:
    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        return int(rng.integers(dag.n_nodes))


@dataclass
class GreedyExplorer:
    epsilon: float = 0.1

    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        if not dag.skills or rng.random() < self.epsilon:
            return int(rng.integers(dag.n_nodes))
        values = dag.skill_values(obs)
        best = np.flatnonzero(values == values.max())
        return dag.skills[int(rng.choice(best))].node


def make_explorer(cfg: Mapping[str, Any]) -> Explorer:
    settings = explorer_settings(cfg)
    if settings["name"] == "greedy":
        return GreedyExplorer(epsilon=settings["epsilon"])
    return RandomExplorer()


def explore(
    walker: Walker,
    explorer: Explorer,
    steps: int,
    rng: np.random.Generator,
    progress: Callable[[int], None] | None = None,
) -> int:
    """Run nodes chosen by ``explorer`` for at least ``steps`` primitive steps; returns steps."""
    start = walker.env_steps
    while walker.env_steps - start < steps:
        before = walker.env_steps
        walker.run(explorer.select(walker.obs, walker.dag, rng))
        if progress is not None:
            progress(walker.env_steps - before)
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
