"""Explorers choose which DAG node to run next when gathering reward-free experience.

``greedy`` is the paper's Alg. 2: run the skill whose value ``max_a Q(s, a)`` is highest, with
probability ε a uniformly random node instead. ``random`` picks a node uniformly. With only
primitives in the DAG both are the uniform random walk. ``novelty`` counts: it runs a node
never run from the current state, else the node whose observed outcome state has been reached
least often. ``frontier`` (the default) plans: it runs a node never run from here, else heads
for the nearest state that has one. Both read what the run's :class:`OutcomeModel` saw while
exploring, so they remember across levels (docs/RESULTS.md compares them). ``latent`` is the
frontier over cells of the learned Laplacian embedding: it needs no exact state key."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from lash_cli.agents.learner import LinearSchedule
from lash_cli.agents.task import TaskAgent
from lash_cli.config.discover import ExplorerConfig
from lash_cli.core.decisions import DecisionHook, Outcome
from lash_cli.core.spaces import ObsSpec
from lash_cli.core.state import State
from lash_cli.skills.cells import LatentCells, dag_cells
from lash_cli.skills.dag import SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.model import OutcomeModel, value_iteration


class Explorer(Protocol):
    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int: ...


@dataclass
class RandomExplorer:
    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        return int(rng.integers(dag.n_nodes))


@dataclass
class GreedyExplorer:
    epsilon: float

    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        if not dag.skills or rng.random() < self.epsilon:
            return int(rng.integers(dag.n_nodes))
        values = dag.skill_values(obs)
        best = np.flatnonzero(values == values.max())
        return dag.skills[int(rng.choice(best))].node


class NoveltyExplorer:
    """Count-based exploration over DAG nodes in a deterministic world: at state ``s`` run a
    node never run from ``s``, else the node whose observed outcome ``s'`` has the fewest
    visits while exploring (ties at random). ``explored``: "never run" means never run while
    exploring (``explorer.memory=exploration``), else never run at all (``run``)."""

    def __init__(self, model: OutcomeModel, explored: bool = True) -> None:
        self.model, self.explored = model, explored

    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        state = self.model.get(obs, explored=self.explored)
        if state is None:
            return int(rng.integers(dag.n_nodes))
        nxt, _ = self.model.tables(dag.n_nodes, explored=self.explored)
        row = nxt[state]
        score = np.where(row < 0, -1, self.model.visits()[np.maximum(row, 0)])
        return int(rng.choice(np.flatnonzero(score == score.min())))


class FrontierExplorer:
    """Directed exploration on the model of what ran: at a state with a node never run from
    it, run one of those; elsewhere head for the nearest such (state, node) pair by value
    iteration on the observed outcomes (an untried pair is worth 1, ``GAMMA`` per primitive
    step), replanned whenever the model learned a new pair or an outcome changed. ``explored``
    as for :class:`NoveltyExplorer`."""

    GAMMA = 0.95
    HORIZON = 100  # value-iteration sweeps: farther pairs are worth < GAMMA**HORIZON anyway

    def __init__(self, model: OutcomeModel, explored: bool = True) -> None:
        self.model, self.explored = model, explored
        self.q: np.ndarray | None = None
        self._planned_for: tuple[int, ...] | None = None  # (pairs, changes, terminals, nodes)

    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        return self.choose(obs, dag.n_nodes, rng)

    def choose(self, obs: np.ndarray, n_actions: int, rng: np.random.Generator) -> int:
        """The decision among ``n_actions`` choices, whatever they run (DAG nodes, or a
        task's action set)."""
        state = self.model.get(obs, explored=self.explored)
        if state is None:
            return int(rng.integers(n_actions))
        nxt, steps = self.model.tables(n_actions, explored=self.explored)
        untried = np.flatnonzero(nxt[state] < 0)
        if len(untried):
            return int(rng.choice(untried))
        pairs = self.model.explored_pairs if self.explored else self.model.pairs
        now = (pairs, self.model.changes, self.model.terminals, n_actions)
        if self.q is None or self._planned_for != now or state >= len(self.q):
            q, _ = value_iteration(
                nxt, steps, self.GAMMA, unknown=1.0, tol=0.0, max_iterations=self.HORIZON
            )
            self.q, self._planned_for = q[0], now
        row = self.q[state]
        return int(rng.choice(np.flatnonzero(row >= row.max() - 1e-12)))


class LatentExplorer:
    """The frontier explorer over :class:`LatentCells` of the newest DAG level's encoder, for
    observations that identify no state (aliased views) or that a table would key badly
    (pixels, changing layouts). Before the DAG has a level, the cells are an untrained
    encoder's, so level 1 explores by the same rule; the first ``calibrate`` decisions with
    each embedding are uniform and set its widths. Its own outcome model holds cells: states in
    one cell share their outcomes (the last seen). It starts afresh with each level's
    embedding, so a discover checkpoint (written between levels) needs none of its state. It
    hears exploration's decisions only (while ``run_model.exploring``)."""

    def __init__(
        self,
        run_model: OutcomeModel,
        dims: int,
        cell: float,
        first_cell: float,
        calibrate: int,
        seed: int = 0,
    ) -> None:
        self.run_model, self.dims, self.calibrate, self.seed = run_model, dims, calibrate, seed
        self.cell, self.first_cell = cell, first_cell
        self.levels = -1  # the DAG level whose encoder makes the cells (0: the untrained one)
        self.cells: LatentCells | None = None
        self.model = OutcomeModel(ObsSpec((dims,), "int64"))

    def _adopt(self, dag: SkillDAG) -> None:
        self.levels = dag.n_levels
        self.cells = dag_cells(
            dag, self.dims, self.cell, self.first_cell, self.calibrate, self.seed
        )
        self.model = OutcomeModel(self.cells.spec)
        self.frontier = FrontierExplorer(self.model)

    def select(self, obs: np.ndarray, dag: SkillDAG, rng: np.random.Generator) -> int:
        if dag.n_levels != self.levels:
            self._adopt(dag)
        assert self.cells is not None
        if self.cells.calibrating(obs):
            return int(rng.integers(dag.n_nodes))
        return self.frontier.select(self.cells.of(obs), dag, rng)

    def record(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, steps: int, r: float, t: bool
    ) -> None:
        """A decision hook, chained after the run model's."""
        cells = self.cells
        if cells is not None and cells.width is not None and self.run_model.exploring:
            self.model.record(cells.of(obs), node, cells.of(next_obs), steps, r, t)


class ExplorerAgent:
    """Discovery's frontier explorer as a task's behaviour over the primitives, learning
    nothing (``lash baseline baseline=frontier``): what the exploration alone finds, without
    the Laplacian or skills. Its "final policy" is the uniform random walk: it has none."""

    updates = 0

    def __init__(self, dag: SkillDAG, rng: np.random.Generator) -> None:
        self.dag, self.rng, self.n_actions = dag, rng, dag.n_nodes
        self.model = OutcomeModel(dag.spec)
        self.explorer = FrontierExplorer(self.model)

    def act(self, obs: np.ndarray, step: int) -> int:
        return self.explorer.select(obs, self.dag, self.rng)

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        return int(self.rng.integers(self.n_actions))

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> None:
        self.model.record(obs, action, out.obs, out.steps, out.reward, out.terminated)

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        return None

    def state_dict(self) -> State:
        return {"model": self.model.state_dict()}

    def load_state_dict(self, state: State) -> None:
        self.model.load_state_dict(state["model"])
        self.explorer = FrontierExplorer(self.model)


class DirectedAgent:
    """A task agent whose ε-share of decisions is chosen by the frontier explorer over the
    primitives instead of uniformly over the action set; the greedy decisions, the learning and
    the evaluation are ``agent``'s, which learns from every step off-policy.
    ``solve.explore=frontier``: the explorer of ``baseline=frontier``, planning on a model of
    this run's own outcomes keyed by the exact observation. ``solve.explore=latent`` (``cells``
    given): the same frontier over :class:`LatentCells` of the DAG's embedding, for views and
    frames that a table would alias or key badly; its ε-decisions are uniform until the cells
    are calibrated. (The primitives come first in the action sets it accepts, augmented and
    primitives; over the whole set the frontier spends its steps trying every skill from every
    state.) ``uniform_share`` of the ε-decisions stay uniform over the whole action set, so
    that the skills' reach is not left to the greedy decisions alone."""

    def __init__(
        self,
        agent: TaskAgent,
        spec: ObsSpec,
        n_primitives: int,
        epsilon: LinearSchedule,
        rng: np.random.Generator,
        model: OutcomeModel | None = None,
        cells: LatentCells | None = None,
        uniform_share: float = 0.0,
    ) -> None:
        """``model``: the agent's own outcome model, fed by its ``observe`` (the planned
        agent's), read here rather than recorded twice; None: a model of its own (of cells,
        with ``cells``)."""
        self.agent, self.n_primitives, self.epsilon, self.rng = agent, n_primitives, epsilon, rng
        self.n_actions, self.uniform_share = agent.n_actions, uniform_share
        self.cells = cells
        self.owns_model = model is None or cells is not None
        if self.owns_model:
            model = OutcomeModel(spec if cells is None else cells.spec)
        assert model is not None
        self.model = model
        self.explorer = FrontierExplorer(self.model)

    @property
    def updates(self) -> int:
        return self.agent.updates

    def act(self, obs: np.ndarray, step: int) -> int:
        if self.rng.random() >= self.epsilon(step):
            return self.agent.greedy(obs, 0.0)
        if self.uniform_share > 0 and self.rng.random() < self.uniform_share:
            return int(self.rng.integers(self.n_actions))
        if self.cells is None:
            return self.explorer.choose(obs, self.n_primitives, self.rng)
        if self.cells.calibrating(obs):
            return int(self.rng.integers(self.n_primitives))
        return self.explorer.choose(self.cells.of(obs), self.n_primitives, self.rng)

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        return self.agent.greedy(obs, epsilon)

    def cells_seen(self) -> dict[str, int]:
        """How coarse the latent cells were: cells reached, (cell, action) pairs run, and
        outcomes replaced by another (the aliasing a cell hides)."""
        return {
            "cells": self.model.n_states,
            "pairs": self.model.pairs,
            "changes": self.model.changes,
        }

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> None:
        if self.cells is not None:
            if self.cells.width is not None:
                c, c2 = self.cells.of(obs), self.cells.of(out.obs)
                self.model.record(c, action, c2, out.steps, out.reward, out.terminated)
        elif self.owns_model:
            self.model.record(obs, action, out.obs, out.steps, out.reward, out.terminated)
        self.agent.observe(obs, action, out, step)

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        return self.agent.values(obs)

    def state_dict(self) -> State:
        state = {"agent": self.agent.state_dict()}
        if self.cells is not None:
            state["cells"] = self.cells.state_dict()
        return {**state, "model": self.model.state_dict()} if self.owns_model else state

    def load_state_dict(self, state: State) -> None:
        self.agent.load_state_dict(state["agent"])
        if self.cells is not None:
            self.cells.load_state_dict(state["cells"])
        if self.owns_model:
            self.model.load_state_dict(state["model"])
        self.explorer = FrontierExplorer(self.model)


def explorer_hook(explorer: Explorer) -> DecisionHook | None:
    """The decision hook an explorer needs beside the run's model (only the latent explorer
    keeps a model of its own)."""
    return explorer.record if isinstance(explorer, LatentExplorer) else None


def make_explorer(cfg: ExplorerConfig, model: OutcomeModel, seed: int = 0) -> Explorer:
    if cfg.name == "greedy":
        assert cfg.epsilon is not None
        return GreedyExplorer(epsilon=cfg.epsilon)
    explored = cfg.memory == "exploration"
    if cfg.name == "novelty":
        return NoveltyExplorer(model, explored)
    if cfg.name == "frontier":
        return FrontierExplorer(model, explored)
    if cfg.name == "latent":
        assert cfg.dims and cfg.cell and cfg.first_cell and cfg.calibrate
        return LatentExplorer(model, cfg.dims, cfg.cell, cfg.first_cell, cfg.calibrate, seed)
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
    number of episodes (since ``since_episode``) in which the key was held / the door open, for
    any MiniGrid world those in which the agent carried something."""
    maxima = walker.episode_maxima[since_episode:]
    out = {
        "states_covered": len(walker.visits),
        "visits": int(sum(walker.visits.values())),
        "episodes": len(maxima),
    }
    fields = walker.dag.state_fields
    for name in ("has_key", "door_open", "carrying"):
        if name in fields:
            i = fields.index(name)
            out[f"episodes_{name}"] = sum(1 for m in maxima if m[i])
            out[f"visits_{name}"] = int(sum(c for s, c in walker.visits.items() if s[i]))
    return out
