"""`lash solve` and `lash baseline`: the ``solve`` section, and the validated task run both
commands hand to the task loop (conf/solve.yaml, conf/baseline.yaml)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from lash_cli.config import Section, at_least, device_name, one_of, unit
from lash_cli.config.agent import DQNConfig, TrainConfig
from lash_cli.config.baseline import BaselineConfig, DCEOConfig, RNDConfig
from lash_cli.config.discover import ExplorerConfig
from lash_cli.config.env import EnvConfig, QualityConfig, check_torso
from lash_cli.core.errors import ConfigError

ACTION_SETS = ("augmented", "options", "primitives")
MODES = ("dqn", "planned", "random_walk")
TASK_EXPLORERS = ("epsilon", "frontier", "latent")


@dataclass(frozen=True)
class SolveConfig(Section):
    actions: Annotated[str, one_of(*ACTION_SETS)]
    mode: Annotated[str, one_of(*MODES)]
    levels: Annotated[int | None, at_least(1)]
    explore: Annotated[str, one_of(*TASK_EXPLORERS)]
    uniform_share: Annotated[float, unit()]
    latent: ExplorerConfig  # the cells of solve.explore=latent (conf/explorer/latent.yaml)

    def check(self, prefix: str) -> None:
        if self.uniform_share > 0 and self.explore == "epsilon":
            raise ConfigError(
                f"{prefix}.uniform_share={self.uniform_share} leaves part of a directed ε-share "
                f"uniform, and {prefix}.explore=epsilon is uniform already: set "
                f"{prefix}.explore=frontier or latent, or leave {prefix}.uniform_share=0"
            )
        if self.explore != "epsilon" and self.mode == "random_walk":
            raise ConfigError(
                f"{prefix}.explore={self.explore} directs the ε-share of a learner's decisions; "
                f"{prefix}.mode=random_walk has none: leave {prefix}.explore=epsilon"
            )
        if self.explore != "epsilon" and self.actions == "options":
            raise ConfigError(
                f"{prefix}.explore={self.explore} explores with the primitives, which "
                f"{prefix}.actions=options leaves out: use {prefix}.actions=augmented or "
                "primitives, or leave solve.explore=epsilon"
            )
        if self.latent.name != "latent":
            raise ConfigError(
                f"{prefix}.latent.name={self.latent.name} is invalid: must be latent "
                f"({prefix}.latent holds the cells of {prefix}.explore=latent)"
            )


@dataclass(frozen=True)
class TaskCommand(Section):
    """The keys solve and baseline share."""

    command: str
    env: EnvConfig
    agent: DQNConfig
    train: TrainConfig
    quality: QualityConfig
    seed: int
    budget: Annotated[int, at_least(1)]
    torch_threads: Annotated[int, at_least(1)]
    device: Annotated[str, device_name()]
    progress: bool
    resume: bool

    def check(self, prefix: str) -> None:
        check_torso(self.env, self.agent.torso)


@dataclass(frozen=True)
class SolveCommand(TaskCommand):
    dag: str
    runs_root: str
    solve: SolveConfig


@dataclass(frozen=True)
class BaselineCommand(TaskCommand):
    baseline: BaselineConfig
    equal_total: str | int | None

    def check(self, prefix: str) -> None:
        super().check(prefix)
        if self.agent.clip_targets and self.baseline.rnd is not None:
            raise ConfigError(
                "agent.clip_targets=true bounds the task reward's return, and baseline=rnd adds "
                "a novelty bonus without a bound: leave agent.clip_targets=false for rnd"
            )


@dataclass(frozen=True)
class TaskRunConfig:
    """A validated solve or baseline run, as the task loop needs it."""

    command: str
    method: str
    env: EnvConfig
    agent: DQNConfig
    train: TrainConfig
    quality: QualityConfig
    seed: int
    budget: int
    resume: bool
    actions: str = "primitives"
    mode: str = "dqn"
    explore: str = "epsilon"
    uniform_share: float = 0.0
    """The share of a directed ε-share's decisions left uniform over the whole action set."""
    latent: ExplorerConfig | None = None
    """The cells of ``solve.explore=latent``."""
    dag_spec: str | None = None
    runs_root: Path = Path("outputs")
    dag: Path | None = None
    dag_levels: int | None = None
    rnd: RNDConfig | None = None
    dceo: DCEOConfig | None = None
    equal_total_spec: str | int | None = None
    equal_total: Path | None = None
    """The DAG whose discovery env steps ``budget`` includes (baselines at equal total steps;
    None where ``equal_total`` gave the steps as a number)."""
    discovery_steps: int = 0

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any]) -> TaskRunConfig:
        """Check every key; the DAG itself is located and checked by ``tasks.locate_dag``."""
        if m.get("command") == "baseline":
            b = BaselineCommand.parse(m)
            kind = b.baseline
            planned = kind.name == "frontier_planned"  # solve.mode=planned, explore=frontier
            explore = "frontier" if planned else "latent" if kind.latent else "epsilon"
            return cls(
                method=kind.name,
                mode="planned" if planned else "dqn",
                explore=explore,
                latent=kind.latent,
                rnd=kind.rnd,
                dceo=kind.dceo,
                equal_total_spec=b.equal_total,
                **_common(b),
            )
        s = SolveCommand.parse(m)
        return cls(
            method="lash_random_walk" if s.solve.mode == "random_walk" else "lash",
            mode=s.solve.mode,
            actions=s.solve.actions,
            explore=s.solve.explore,
            uniform_share=s.solve.uniform_share,
            latent=s.solve.latent,
            dag_spec=s.dag,
            runs_root=Path(s.runs_root),
            dag_levels=s.solve.levels,
            **_common(s),
        )

    def replace(self, **changes: Any) -> TaskRunConfig:
        return dataclasses.replace(self, **changes)


def _common(c: TaskCommand) -> dict[str, Any]:
    keys = ("command", "env", "agent", "train", "quality", "seed", "budget", "resume")
    return {k: getattr(c, k) for k in keys}
