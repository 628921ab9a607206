"""`lash discover`: the ``explorer`` group, the ``skills`` section and the command itself
(conf/discover.yaml)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from lash_cli.config import Section, at_least, device_name, one_of, positive, unit
from lash_cli.config.agent import DQNConfig
from lash_cli.config.env import EnvConfig, QualityConfig, check_torso
from lash_cli.config.laplacian import LaplacianConfig
from lash_cli.core.errors import ConfigError

EXPLORERS = ("frontier", "greedy", "latent", "novelty", "random")
EXPLORER_MEMORIES = ("exploration", "run")
SKILL_LEARNERS = ("planned", "dqn", "timed")
SKILL_MEMORIES = ("run", "level", "phase")
SKILL_NETWORKS = ("multihead", "separate")
PURPOSES = ("laplacian", "random", "position")
HIERARCHIES = ("dag", "flat")
REWARD_UNITS = ("decision", "step")


@dataclass(frozen=True)
class ExplorerConfig(Section):
    GROUP = "explorer"

    name: Annotated[str, one_of(*EXPLORERS)]
    epsilon: Annotated[float | None, unit()]
    memory: Annotated[str | None, one_of(*EXPLORER_MEMORIES)]
    dims: Annotated[int | None, at_least(1)]
    cell: Annotated[float | None, positive()]
    first_cell: Annotated[float | None, positive()]
    calibrate: Annotated[int | None, at_least(2)]

    def check(self, prefix: str) -> None:
        if self.name == "greedy" and self.epsilon is None:
            raise ConfigError(f"{prefix}.epsilon is missing: explorer=greedy needs it")
        if self.name in ("frontier", "novelty") and self.memory is None:
            raise ConfigError(f"{prefix}.memory is missing: explorer={self.name} needs it")
        if self.name == "latent":
            for key in ("dims", "cell", "first_cell", "calibrate"):
                if getattr(self, key) is None:
                    raise ConfigError(f"{prefix}.{key} is missing: explorer=latent needs it")


@dataclass(frozen=True)
class SkillsConfig(Section):
    steps: Annotated[int, at_least(0)]
    network: Annotated[str, one_of(*SKILL_NETWORKS)]
    explore_mix: Annotated[float, unit()]
    epsilon_start: Annotated[float, unit()]
    epsilon_end: Annotated[float, unit()]
    epsilon_fraction: Annotated[float, unit()]
    learner: Annotated[str, one_of(*SKILL_LEARNERS)]
    replans: Annotated[int, at_least(1)]
    fit_steps: Annotated[int, at_least(0)]
    memory: Annotated[str, one_of(*SKILL_MEMORIES)]
    purpose: Annotated[str, one_of(*PURPOSES)]
    hierarchy: Annotated[str, one_of(*HIERARCHIES)]
    reward_unit: Annotated[str, one_of(*REWARD_UNITS)]

    @classmethod
    def of(cls, option: str = "discover", **overrides: object) -> SkillsConfig:
        from lash_cli.config import defaults

        return cls.parse({**defaults(option, "skills"), **overrides}, "skills")


@dataclass(frozen=True)
class DiscoverConfig(Section):
    command: str
    env: EnvConfig
    laplacian: LaplacianConfig
    explorer: ExplorerConfig
    agent: DQNConfig
    quality: QualityConfig
    skills: SkillsConfig
    seed: int
    levels: Annotated[int, at_least(1)]
    skills_per_level: Annotated[int, at_least(1)]
    option_length: Annotated[int, at_least(1)]
    explore_steps: Annotated[int, at_least(0)]
    max_node_steps: Annotated[int, at_least(2)]
    max_correlation: Annotated[float, unit()]
    trajectory_capacity: Annotated[int, at_least(2)]
    eval_starts: Annotated[int, at_least(0)]
    torch_threads: Annotated[int, at_least(1)]
    device: Annotated[str, device_name()]
    progress: bool
    resume: bool
    budget: int | None  # an experiment preset's task budget, for solve and baseline; unused here

    def check(self, prefix: str) -> None:
        check_torso(self.env, self.agent.torso)
        if self.agent.operator != "bellman" or self.agent.clip_targets:
            raise ConfigError(
                "agent.operator and agent.clip_targets set the task critic of lash solve and "
                "lash baseline; discover's skill critics do not use them: leave them unset"
            )
        if self.skills.purpose == "position" and self.env.obs != "compact":
            raise ConfigError(
                f"skills.purpose=position needs env.obs=compact (it reads the agent's x, y "
                f"entries of the state vector), got env.obs={self.env.obs}"
            )
        if self.skills.memory == "phase" and self.skills.learner == "planned":
            raise ConfigError(
                "skills.memory=phase needs skills.learner=dqn or timed (the replay of the skill "
                "phase alone); the planned learner takes run or level"
            )
        d = self.laplacian.d
        if self.skills_per_level > 2 * (d - 1):
            raise ConfigError(
                f"skills_per_level={self.skills_per_level} is invalid: must be in "
                f"1..{2 * (d - 1)} (2 signs × the d-1={d - 1} non-constant eigenvectors of "
                f"laplacian.d={d})"
            )
        dims = self.explorer.dims
        if self.explorer.name == "latent" and dims is not None and dims > d - 1:
            raise ConfigError(
                f"explorer.dims={dims} is invalid: must be in 1..{d - 1} (the d-1 non-constant "
                f"eigenvectors of laplacian.d={d})"
            )
