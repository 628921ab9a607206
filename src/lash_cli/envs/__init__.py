"""MiniGrid worlds: lash's own FourRooms and DoorKey (``minigrid_env``, LashEnv), any
registered MiniGrid env with a fixed layout (``world``, MiniGridWorld) or a new layout per
episode (``pool``, LayoutPool), their observations
(``observe``), the reachable state graph (``graph``) and :func:`make_env`, which builds an env
with everything it needs."""

from __future__ import annotations

from lash_cli.config.env import EnvConfig
from lash_cli.envs.build import World, build_world
from lash_cli.envs.graph import StateGraph, enumerate_states, visited_states
from lash_cli.envs.minigrid_env import LashEnv
from lash_cli.envs.pool import LayoutPool
from lash_cli.envs.world import MiniGridWorld

__all__ = [
    "LashEnv",
    "LayoutPool",
    "MiniGridWorld",
    "StateGraph",
    "World",
    "build_world",
    "enumerate_states",
    "make_env",
    "visited_states",
]


def make_env(
    cfg: EnvConfig,
    *,
    reward_free: bool,
    seed: int | None = None,
    max_states: int | None = None,
) -> World:
    """The env for cfg; random starts draw from its enumerated reachable states (at most
    max_states of them; None: no limit). No gymnasium wrappers: they only cost time per step."""
    starts = None
    if cfg.random_start:
        graph = enumerate_states(cfg, max_states)
        if graph is None:
            from lash_cli.core.errors import ConfigError

            raise ConfigError(
                f"env.random_start=true needs the reachable states, and {cfg.id or cfg.name} "
                f"has more than quality.max_states={max_states}: raise it or set "
                "env.random_start=false"
            )
        starts = graph.states
    return build_world(cfg, reward_free=reward_free, seed=seed, start_states=starts)
