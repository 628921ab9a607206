"""The ``env`` group: which MDP to build and how it is seen. Frozen and hashable, so it can key
caches. MiniGrid ids are checked against gymnasium's registry here, before any work starts."""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

from lash_cli.config import Rule, Section, at_least, one_of
from lash_cli.core.errors import ConfigError

ENV_NAMES = ("fourrooms", "doorkey", "minigrid")
OBSERVATIONS = ("compact", "grid", "egocentric", "pixels")
ACTION_SETS = ("directional", "native")
INTERACTIONS = ("pickup", "drop", "toggle", "done")

TASKS: dict[str, tuple[str, ...]] = {
    "fourrooms": ("reach_goal",),
    "doorkey": ("open_door", "reach_goal"),
    "minigrid": ("reward", "open_door", "reach_goal", "pickup:<object>"),
}
"""The tasks each environment can pose; which a MiniGrid layout supports is checked when it is
built (a task needs its door, goal or object)."""

PICKABLE = ("key", "ball", "box")
COLOURS = ("red", "green", "blue", "purple", "yellow", "grey")

FOURROOMS_SIZE = 19
"""MiniGrid's FourRooms hard-codes a 19x19 grid."""

DOORKEY_MIN_SIZE = 5
"""MiniGrid's DoorKey fails to build below 5x5 (it draws the splitting wall from [2, size-2))."""

EPISODE = "episode"
"""``env.layout_seed=episode``: a new layout every episode, drawn from ``env.layout_range``."""

MAX_LAYOUTS = 10_000
"""The most layouts one ``env.layout_range`` holds: a pool generates each once when it is built,
to size its state."""

REFUSED = {
    "DynamicObstaclesEnv": "its obstacles move on every step, so its layout cannot be frozen",
}
"""MiniGrid classes lash cannot run as one fixed MDP, with the reason."""


def layout_seed() -> Rule:
    return Rule(
        f"an integer >= 0 or {EPISODE}",
        lambda v: v == EPISODE or (isinstance(v, int) and not isinstance(v, bool) and v >= 0),
    )


def seed_range() -> Rule:
    return Rule(
        "[first, end): two seeds with 0 <= first < end",
        lambda v: len(v) == 2 and 0 <= v[0] < v[1],
    )


@dataclass(frozen=True)
class EnvConfig(Section):
    GROUP = "env"

    name: Annotated[str, one_of(*ENV_NAMES)]
    id: str | None
    size: int | None
    layout_seed: Annotated[int | str, layout_seed()]
    layout_range: Annotated[tuple[int, ...] | None, seed_range()]
    max_steps: Annotated[int | None, at_least(1)]
    random_start: bool
    task: str
    obs: Annotated[str, one_of(*OBSERVATIONS)]
    tile_size: Annotated[int, at_least(1)]
    actions: Annotated[str, one_of(*ACTION_SETS)]
    interactions: tuple[str, ...] | None

    def check(self, prefix: str) -> None:
        if self.layout_seed == EPISODE:
            self._check_episodes(prefix)
        if self.name == "minigrid":
            self._check_minigrid(prefix)
            return
        if self.id is not None:
            raise ConfigError(
                f"{prefix}.id={self.id!r} needs {prefix}.name=minigrid (env=minigrid); "
                f"env={self.name} is lash's own wrapper of one MiniGrid world"
            )
        if self.size is None:
            raise ConfigError(f"{prefix}.size is missing: env={self.name} needs a grid size")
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
        if self.actions != "directional" or self.interactions is not None:
            raise ConfigError(
                f"{prefix}.actions={self.actions} / {prefix}.interactions are for env=minigrid: "
                f"env={self.name} always has directional moves (for native MiniGrid actions use "
                f"env=minigrid env.id=MiniGrid-...)"
            )
        if self.name == "fourrooms" and self.obs == "egocentric":
            raise ConfigError(
                f"{prefix}.obs=egocentric needs the agent's direction, which env=fourrooms's state "
                "does not have: use env=minigrid env.id=MiniGrid-FourRooms-v0"
            )

    @property
    def return_range(self) -> tuple[float, float]:
        """The values an episode's task return can take. Every task pays once, when it ends
        the episode: a predicate task 1; MiniGrid's own reward at most 1 (1 - 0.9 t/T at the
        goal) and -1 where a world punishes (a collision in Dynamic-Obstacles)."""
        return (-1.0, 1.0) if self.task == "reward" else (0.0, 1.0)

    @property
    def per_episode(self) -> bool:
        """Whether every episode draws a new layout (``env.layout_seed=episode``)."""
        return self.layout_seed == EPISODE

    @property
    def fixed_layout(self) -> int:
        """The one layout's seed (a pool builds each of its layouts with its own)."""
        if not isinstance(self.layout_seed, int):
            raise ValueError(f"env.layout_seed={self.layout_seed}: no one layout")
        return self.layout_seed

    def _check_episodes(self, prefix: str) -> None:
        if self.name != "minigrid":
            raise ConfigError(
                f"{prefix}.layout_seed={EPISODE} needs env=minigrid: env={self.name} is one "
                f"fixed layout (e.g. env=minigrid {prefix}.id=MiniGrid-DoorKey-16x16-v0 "
                f"{prefix}.obs=grid)"
            )
        if self.layout_range is None:
            raise ConfigError(
                f"{prefix}.layout_seed={EPISODE} needs {prefix}.layout_range=[first,end], the "
                "seeds its layouts are drawn from"
            )
        first, end = self.layout_range
        if end - first > MAX_LAYOUTS:
            raise ConfigError(
                f"{prefix}.layout_range=[{first},{end}] holds {end - first:,} layouts: at most "
                f"{MAX_LAYOUTS:,} (e.g. [{first},{first + MAX_LAYOUTS}])"
            )
        if self.obs == "compact":
            raise ConfigError(
                f"{prefix}.layout_seed={EPISODE} needs an observation that shows the layout: "
                f"{prefix}.obs=compact does not (use grid, egocentric or pixels)"
            )
        if self.random_start:
            raise ConfigError(
                f"{prefix}.random_start=true needs one layout's reachable states: with "
                f"{prefix}.layout_seed={EPISODE} every episode starts at its layout's start"
            )

    def _check_minigrid(self, prefix: str) -> None:
        if self.id is None:
            raise ConfigError(
                f"{prefix}.id is missing: env=minigrid needs a MiniGrid id, e.g. "
                f"{prefix}.id=MiniGrid-KeyCorridorS3R3-v0"
            )
        resolve_id(self.id, f"{prefix}.id")
        if self.size is not None:
            raise ConfigError(
                f"{prefix}.size={self.size!r} is not used by env=minigrid: the id fixes the size "
                f"(set {prefix}.size=null)"
            )
        task = self.task
        if task.startswith("pickup:"):
            what = task.split(":", 1)[1]
            kind = what.split("_")[-1]
            colour = what[: -len(kind) - 1] if "_" in what else None
            if kind not in PICKABLE or (colour is not None and colour not in COLOURS):
                raise ConfigError(
                    f"{prefix}.task={task!r} names no object: pickup:<object> takes one of "
                    f"{', '.join(PICKABLE)}, optionally with a colour (pickup:blue_ball)"
                )
        elif task not in TASKS["minigrid"]:
            raise ConfigError(
                f"{prefix}.task={task!r} is unknown for env=minigrid: allowed "
                f"{', '.join(TASKS['minigrid'])}"
            )
        for name in self.interactions or ():
            if name not in INTERACTIONS:
                raise ConfigError(
                    f"{prefix}.interactions contains {name!r}: allowed {', '.join(INTERACTIONS)}"
                )

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any]) -> EnvConfig:
        """The config of an env spec from a DAG manifest or metrics.json (fixed starts, its
        episode length included)."""
        return cls.parse(
            {
                "name": spec["name"],
                "id": spec.get("id"),
                "size": None if spec["name"] == "minigrid" else int(spec["size"]),
                "layout_seed": spec["layout_seed"],
                "layout_range": spec.get("layout_range"),
                "max_steps": int(spec["max_steps"]),
                "random_start": False,
                "task": spec.get("task") or TASKS[spec["name"]][0],
                "obs": spec.get("obs", "compact"),
                "tile_size": int(spec.get("tile_size", 4)),
                "actions": spec.get("actions", "directional"),
                "interactions": spec.get("interactions"),
            }
        )

    @property
    def episode_length(self) -> int | None:
        """max_steps resolved for lash's own worlds (100 on FourRooms, 10*size^2 on DoorKey, as
        MiniGrid); None on env=minigrid, where the env's own default is read when it is built."""
        if self.max_steps is not None:
            return self.max_steps
        if self.name == "fourrooms":
            return 100
        if self.name == "doorkey":
            assert self.size is not None
            return 10 * self.size * self.size
        return None


@dataclass(frozen=True)
class QualityConfig(Section):
    """The ``quality`` group: how large a world may be for ground truth."""

    GROUP = "quality"

    max_states: Annotated[int, at_least(1)]


def check_torso(env: EnvConfig, torso: str) -> None:
    """The cnn torso needs a grid, egocentric or pixel observation; the embed torso cells."""
    if torso == "cnn" and env.obs == "compact":
        raise ConfigError(
            "agent.torso=cnn needs env.obs=grid, egocentric or pixels: env.obs=compact is a "
            "flat vector (use agent.torso=auto or mlp)"
        )
    if torso == "embed" and env.obs not in ("grid", "egocentric"):
        raise ConfigError(
            f"agent.torso=embed needs env.obs=grid or egocentric (it looks up cell codes): "
            f"env.obs={env.obs} has none (use agent.torso=auto, mlp or cnn)"
        )


def minigrid_ids() -> list[str]:
    """Every registered MiniGrid id (MiniGrid-* of the minigrid package)."""
    import gymnasium as gym
    import minigrid  # noqa: F401  # registers its ids

    return sorted(k for k in gym.registry if k.startswith("MiniGrid-"))


def resolve_id(env_id: str, key: str = "env.id") -> None:
    """A one-line error for an id lash cannot run: unknown (with close matches), not a MiniGrid
    world, or a class lash cannot freeze."""
    import gymnasium as gym

    ids = minigrid_ids()
    if env_id not in ids:
        close = difflib.get_close_matches(env_id, ids, n=3, cutoff=0.5)
        hint = (
            f"did you mean {', '.join(close)}?"
            if close
            else f"lash runs the {len(ids)} MiniGrid-* ids of minigrid (docs/observations.md)"
        )
        other = (
            " (BabyAI levels keep mission progress outside the grid)"
            if env_id in gym.registry
            else ""
        )
        raise ConfigError(f"{key}={env_id!r} is not a MiniGrid id lash runs{other}: {hint}")
    entry = str(gym.registry[env_id].entry_point)
    cls = entry.rsplit(":", 1)[-1]
    if cls in REFUSED:
        raise ConfigError(f"{key}={env_id} cannot run in lash: {REFUSED[cls]}")
    if entry.startswith("minigrid.envs.wfc") and not wfc_available():
        raise ConfigError(
            f"{key}={env_id} cannot be built here: MiniGrid's WFC worlds need imageio and the "
            "pattern images that the minigrid wheel does not ship (minigrid/envs/wfc/patterns)"
        )


def wfc_available() -> bool:
    """Whether MiniGrid's wave-function-collapse worlds can be built in this install."""
    import importlib.util
    from pathlib import Path

    import minigrid

    patterns = Path(minigrid.__file__).parent / "envs" / "wfc" / "patterns"
    return importlib.util.find_spec("imageio") is not None and patterns.is_dir()
