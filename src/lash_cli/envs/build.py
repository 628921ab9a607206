"""Which class runs a config: lash's own FourRooms and DoorKey, any MiniGrid id with one fixed
layout, or a pool of layouts drawn per episode."""

from __future__ import annotations

from lash_cli.config.env import EnvConfig
from lash_cli.envs.minigrid_env import LashEnv
from lash_cli.envs.pool import LayoutPool
from lash_cli.envs.world import MiniGridWorld

World = LashEnv | MiniGridWorld | LayoutPool
"""Every env lash runs; each has a tabular state, `obs_of`, `set_state`, `transition` and
`spec_dict`."""


def build_world(
    cfg: EnvConfig,
    *,
    reward_free: bool,
    seed: int | None = None,
    start_states: list[tuple[int, ...]] | None = None,
) -> World:
    """The env class for cfg."""
    cls: type[World] = MiniGridWorld if cfg.name == "minigrid" else LashEnv
    if cfg.per_episode:
        cls = LayoutPool
    return cls(cfg, reward_free=reward_free, seed=seed, start_states=start_states)
