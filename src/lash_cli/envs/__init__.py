"""MiniGrid worlds with a fixed layout, directional actions, a tabular state and the exact
reachable state graph: ``minigrid_env`` (LashEnv), ``graph`` (StateGraph, enumerate_states)
and :func:`make_env`, which builds an env with everything it needs."""

from __future__ import annotations

from lash_cli.config.env import EnvConfig
from lash_cli.envs.graph import StateGraph, enumerate_states
from lash_cli.envs.minigrid_env import LashEnv

__all__ = ["LashEnv", "StateGraph", "enumerate_states", "make_env"]


def make_env(cfg: EnvConfig, *, reward_free: bool, seed: int | None = None) -> LashEnv:
    """The env for cfg; random starts draw from its enumerated reachable states. No gymnasium
    wrappers: they only cost time per step."""
    starts = enumerate_states(cfg).states if cfg.random_start else None
    return LashEnv(cfg, reward_free=reward_free, seed=seed, start_states=starts)
