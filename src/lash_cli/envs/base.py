"""What every world lash runs shares: one fixed MDP whose reset restores the layout's start
(or a uniform random reachable state, or ``options["state"]``), seeded only for random starts
and the action space."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding

from lash_cli.config.env import EnvConfig


class FrozenWorld(gym.Env[np.ndarray, np.int64]):
    """The reset, seeding and action checks of LashEnv and MiniGridWorld. A subclass sets
    ``cfg``, ``reward_free``, ``action_names``, ``action_space`` and ``start_state``, and
    provides ``state``, ``set_state``, ``obs_of``, ``_holds`` and ``_restore_start``."""

    metadata: dict[str, Any] = {"render_modes": []}
    cfg: EnvConfig
    reward_free: bool
    action_names: tuple[str, ...]
    start_state: tuple[int, ...]
    _steps: int | None

    @staticmethod
    def _need_starts(cfg: EnvConfig, start_states: list[tuple[int, ...]] | None) -> None:
        if cfg.random_start and start_states is None:
            raise ValueError("env.random_start needs the reachable states: build it by make_env")

    def _seed_starts(self, start_states: list[tuple[int, ...]] | None, seed: int | None) -> None:
        """Random starts draw from the reachable states; in task mode not from those where
        the task already holds, so an episode never starts solved."""
        self._start_pool: list[tuple[int, ...]] | None = None
        if start_states is not None:
            self._start_pool = [s for s in start_states if self.reward_free or not self._holds(s)]
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
            self.action_space.seed(seed)

    @property
    def state(self) -> tuple[int, ...]:
        raise NotImplementedError

    def set_state(self, state: tuple[int, ...]) -> None:
        raise NotImplementedError

    def obs_of(self, state: tuple[int, ...]) -> np.ndarray:
        raise NotImplementedError

    def _holds(self, state: tuple[int, ...]) -> bool:
        raise NotImplementedError

    def _restore_start(self) -> None:
        raise NotImplementedError

    def _checked(self, action: int | np.integer[Any]) -> int:
        if self._steps is None:
            raise RuntimeError(f"{type(self).__name__}.step() called before reset()")
        action = int(action)
        if not 0 <= action < len(self.action_names):
            raise ValueError(f"action {action} is not in 0..{len(self.action_names) - 1}")
        return action

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Back to the layout's start, or a uniform random reachable state (cfg.random_start),
        or options["state"] when given."""
        super().reset(seed=seed)
        if seed is not None:
            self.action_space.seed(seed)
        self._restore_start()
        if self.cfg.random_start:
            assert self._start_pool is not None
            self.set_state(self._start_pool[int(self.np_random.integers(len(self._start_pool)))])
        if options and options.get("state") is not None:
            self.set_state(tuple(options["state"]))
        self._steps = 0
        state = self.state
        return self.obs_of(state), {"state": state, "success": self._holds(state)}
