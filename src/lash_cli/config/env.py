"""The ``env`` group: which MDP to build. Frozen and hashable, so it can key caches."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

from lash_cli.config import Section, at_least, one_of
from lash_cli.core.errors import ConfigError

ENV_NAMES = ("fourrooms", "doorkey")

TASKS: dict[str, tuple[str, ...]] = {
    "fourrooms": ("reach_goal",),
    "doorkey": ("open_door", "reach_goal"),
}
"""The tasks each environment can pose."""

FOURROOMS_SIZE = 19
"""MiniGrid's FourRooms hard-codes a 19x19 grid."""

DOORKEY_MIN_SIZE = 5
"""MiniGrid's DoorKey fails to build below 5x5 (it draws the splitting wall from [2, size-2))."""


@dataclass(frozen=True)
class EnvConfig(Section):
    GROUP = "env"

    name: Annotated[str, one_of(*ENV_NAMES)]
    size: int
    layout_seed: Annotated[int, at_least(0)]
    max_steps: Annotated[int | None, at_least(1)]
    random_start: bool
    task: str

    def check(self, prefix: str) -> None:
        if self.name == "fourrooms" and self.size != FOURROOMS_SIZE:
            raise ConfigError(
                f"{prefix}.size={self.size!r} is not allowed: MiniGrid's FourRooms is always "
                f"{FOURROOMS_SIZE}x{FOURROOMS_SIZE}, so {prefix}.size must be {FOURROOMS_SIZE}"
            )
        if self.name == "doorkey" and self.size < DOORKEY_MIN_SIZE:
            raise ConfigError(
                f"{prefix}.size={self.size!r} is too small: MiniGrid's DoorKey needs a size "
                f">= {DOORKEY_MIN_SIZE}"
            )
        if self.task not in TASKS[self.name]:
            raise ConfigError(
                f"{prefix}.task={self.task!r} is unknown for {prefix}.name={self.name}: "
                f"allowed {', '.join(TASKS[self.name])}"
            )

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any]) -> EnvConfig:
        """The config of an env spec from a DAG manifest or metrics.json (fixed starts, its
        episode length included)."""
        return cls.parse(
            {
                "name": spec["name"],
                "size": int(spec["size"]),
                "layout_seed": int(spec["layout_seed"]),
                "max_steps": int(spec["max_steps"]),
                "random_start": False,
                "task": spec.get("task") or TASKS[spec["name"]][0],
            }
        )

    @property
    def episode_length(self) -> int:
        """max_steps resolved; MiniGrid's defaults: 100 (FourRooms), 10*size^2 (DoorKey)."""
        if self.max_steps is not None:
            return self.max_steps
        if self.name == "fourrooms":
            return 100
        return 10 * self.size * self.size
