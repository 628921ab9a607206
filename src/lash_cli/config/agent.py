"""The ``agent`` group (the one off-policy learner, conf/agent/dqn.yaml) and the ``train``
group (the task phase's schedule and evaluation, conf/train/default.yaml)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from lash_cli.config import Section, at_least, one_of, positive, unit, widths
from lash_cli.core.errors import ConfigError

REPLAYS = ("prioritized", "uniform")
OPERATORS = ("bellman", "consistent")
TORSOS = ("auto", "mlp", "cnn", "embed")  # core.networks.TORSOS and auto; config stays torch-free


@dataclass(frozen=True)
class DQNConfig(Section):
    GROUP = "agent"

    hidden: Annotated[tuple[int, ...], widths()]
    lr: Annotated[float, positive()]
    gamma: Annotated[float, unit(low_open=True)]
    batch_size: Annotated[int, at_least(1)]
    buffer_size: Annotated[int, at_least(1)]
    learning_starts: Annotated[int, at_least(0)]
    train_freq: Annotated[int, at_least(1)]
    target_update: Annotated[int, at_least(1)]
    double: bool
    max_grad_norm: Annotated[float, positive()]
    replay: Annotated[str, one_of(*REPLAYS)]
    per_alpha: Annotated[float, unit()]
    per_beta: Annotated[float, unit()]
    log_every: Annotated[int, at_least(1)]
    torso: Annotated[str, one_of(*TORSOS)]
    clip_targets: bool
    operator: Annotated[str, one_of(*OPERATORS)]

    def check(self, prefix: str) -> None:
        if self.buffer_size < self.batch_size:
            raise ConfigError(
                f"{prefix}.buffer_size={self.buffer_size} is invalid: must be >= batch_size "
                f"({self.batch_size})"
            )


@dataclass(frozen=True)
class TrainConfig(Section):
    GROUP = "train"

    epsilon_start: Annotated[float, unit()]
    epsilon_end: Annotated[float, unit()]
    exploration_fraction: Annotated[float, unit()]
    eval_episodes: Annotated[int, at_least(0)]
    eval_epsilon: Annotated[float, unit()]
    max_node_steps: Annotated[int, at_least(1)]
