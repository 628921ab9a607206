"""Learning one level's skills (Alg. 3, inner loop): one behaviour loop, two learners.

Behaviour (:func:`learn_skills`): with probability ``explore_mix`` run a node the explorer
picks, otherwise follow a uniformly chosen new skill ε-greedily for ``option_length``
decisions. Every completed decision, those made inside executed sub-skills too, reaches the
learner, and (through the walker's hook) the run's outcome model. Two classes share the small
:class:`SkillLearner` protocol:

- :class:`DQNSkills` (``skills.learner=dqn``, the paper's): the off-policy learner on the
  eigen-purpose of every head, relabelled on each replayed batch; with ``skills.learner=timed``
  its critic is time-aware, ``Q(s, node, decisions left)``, undiscounted over the option's
  ``option_length`` decisions: the exact structure of a skill's objective;
- :class:`~lash_cli.skills.planner.PlannedSkills` (``skills.learner=planned``, the default):
  value iteration on the outcome model, its plan kept in the DAG."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from lash_cli.agents.learner import (
    Critic,
    Head,
    LinearSchedule,
    LogFn,
    OffPolicyLearner,
)
from lash_cli.buffers import ReplayBuffer
from lash_cli.config.agent import DQNConfig
from lash_cli.core.decisions import chain
from lash_cli.core.networks import QNetwork
from lash_cli.core.spaces import ObsSpec
from lash_cli.core.state import State
from lash_cli.skills.dag import PlanTable
from lash_cli.skills.execute import Walker
from lash_cli.skills.explore import Explorer
from lash_cli.skills.purpose import EigenPurpose, PurposeReward


@dataclass
class LevelSkills:
    """What a level's skill phase leaves in the DAG."""

    networks: list[QNetwork]
    plans: list[PlanTable] = field(default_factory=list)


class SkillLearner(Protocol):
    def greedy(self, skill: int, obs: np.ndarray, left: int) -> int:
        """The behaviour's greedy node for ``skill`` at ``obs`` with ``left`` decisions left."""
        ...

    def observe(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, k: int, r: float, t: bool
    ) -> None:
        """A completed decision during the phase (a walker decision hook)."""
        ...

    def after(self, done: int) -> None:
        """``done`` primitive steps of the phase have run."""
        ...

    def finish(self) -> LevelSkills: ...


class Experience:
    """Every decision the run made, exploration included, in one replay: what the DQN skill
    learners train on. The eigen-purpose is relabelled on each batch, so a decision made
    while exploring trains every later skill; without it a skill learns from its own phase
    alone, whose episodes all start at the layout's start, and never meets the far states
    exploration reached. ``skills.memory=level`` clears it at each level's start, ``phase``
    at each skill phase's start (the skill phase's own decisions alone). With
    ``skills.hierarchy=flat`` only primitive decisions are kept (no skill acts over skills)."""

    def __init__(
        self, replay: ReplayBuffer, memory: str = "run", nodes_below: int | None = None
    ) -> None:
        self.replay, self.memory, self.nodes_below = replay, memory, nodes_below

    def begin(self, phase: str) -> None:
        """A level's ``explore`` or ``skills`` phase starts: forget what ``memory`` drops."""
        if (self.memory, phase) in (("level", "explore"), ("phase", "skills")):
            self.replay.clear()

    def record(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, k: int, r: float, t: bool
    ) -> None:
        """A walker decision hook."""
        if self.nodes_below is None or node < self.nodes_below:
            self.replay.add(obs, node, 0.0, next_obs, t, k)

    def state_dict(self) -> State:
        return self.replay.state_dict()

    def load_state_dict(self, state: State) -> None:
        self.replay.load_state_dict(state)


def level_critics(
    spec: ObsSpec,
    n_actions: int,
    n_skills: int,
    network: str,
    cfg: DQNConfig,
    seed: int,
    horizon: int = 0,
) -> list[Critic]:
    """One critic with a head per skill (``multihead``), or one per skill (``separate``);
    ``horizon=L``: ``L`` heads per skill, one per decisions left (see :class:`Critic`)."""
    per_skill = max(1, horizon)
    if network == "multihead":
        return [Critic(spec, n_actions, n_skills * per_skill, cfg, seed, horizon)]
    return [Critic(spec, n_actions, per_skill, cfg, seed + i, horizon) for i in range(n_skills)]


class DQNSkills:
    """The level's skills as DQN on the eigen-purpose: every replayed batch is relabelled with
    every head's purpose, so each decision trains every skill off-policy.

    ``horizon=0`` is the paper's discounted skill; ``horizon=option_length`` the time-aware one
    (``skills.learner=timed``). A discounted critic with γ per primitive step all but ignores
    what comes after a long sub-skill (γ^k for k steps), so higher levels learn one-decision
    greedy skills; the skill is scored on ``f(s_L) − f(s_0)`` after ``L`` decisions, which is
    exactly what the time-aware critic learns."""

    def __init__(
        self,
        walker: Walker,
        purpose: EigenPurpose,
        n_skills: int,
        n_actions: int,
        network: str,
        cfg: DQNConfig,
        epsilon: LinearSchedule,
        steps: int,
        seed: int,
        rng: np.random.Generator,
        replay: ReplayBuffer,
        log: LogFn | None = None,
        horizon: int = 0,
    ) -> None:
        dag = walker.dag
        self.walker, self.start, self.n_actions = walker, walker.env_steps, n_actions
        self.horizon = horizon
        self.critics = level_critics(dag.spec, n_actions, n_skills, network, cfg, seed, horizon)
        if len(self.critics) == 1:
            heads = {"skills": Head(self.critics[0], PurposeReward(purpose, slice(None)))}
        else:
            heads = {
                f"skill{i}": Head(c, PurposeReward(purpose, slice(i, i + 1)))
                for i, c in enumerate(self.critics)
            }
        self.learner = OffPolicyLearner(heads, replay, cfg, epsilon, steps, rng, log)
        self.learner.log_offset = self.start

    def greedy(self, skill: int, obs: np.ndarray, left: int) -> int:
        offset = left - 1 if self.horizon else 0
        if len(self.critics) == 1:
            head = skill * max(1, self.horizon) + offset
            return int(self.critics[0].q_values(obs)[0, head].argmax())
        return int(self.critics[skill].q_values(obs)[0, offset].argmax())

    def observe(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, k: int, r: float, t: bool
    ) -> None:
        if node < self.n_actions:  # the run's experience holds it already (Experience)
            self.learner.heard(next_obs)
            if self.learner.due():
                self.learner.learn(self.walker.env_steps - self.start)

    def after(self, done: int) -> None:
        pass

    def finish(self) -> LevelSkills:
        return LevelSkills([c.q for c in self.critics])


def learn_skills(
    learner: SkillLearner,
    walker: Walker,
    explorer: Explorer,
    n_skills: int,
    n_actions: int,
    option_length: int,
    epsilon: LinearSchedule,
    steps: int,
    explore_mix: float,
    rng: np.random.Generator,
    progress: Callable[[int], None] | None = None,
) -> LevelSkills:
    """Run the behaviour for ``steps`` primitive steps, feeding ``learner``; returns what the
    level keeps. The followed skill picks among nodes ``0..n_actions-1``."""
    dag = walker.dag
    start = walker.env_steps
    hook = walker.on_decision
    walker.on_decision = chain(hook, learner.observe)
    try:
        while (done := walker.env_steps - start) < steps:
            before = walker.env_steps
            if dag.skills and rng.random() < explore_mix:
                walker.run(explorer.select(walker.obs, dag, rng))
            else:
                skill = int(rng.integers(n_skills))
                eps = epsilon(done)
                for made in range(option_length):
                    if rng.random() < eps:
                        node = int(rng.integers(n_actions))
                    else:
                        node = learner.greedy(skill, walker.obs, option_length - made)
                    if walker.run(node).ended:
                        break
            if progress is not None:
                progress(walker.env_steps - before)
            learner.after(walker.env_steps - start)
    finally:
        walker.on_decision = hook
    walker.flush()
    return learner.finish()
