"""LayoutPool: a MiniGrid world whose layout changes every episode (``env.layout_seed=episode``).

Each reset draws a layout seed uniformly from ``env.layout_range`` and runs that layout as the
fixed MDP :class:`~lash_cli.envs.world.MiniGridWorld` builds from it, so every step is still
MiniGrid's own. The pool is one MDP whose state is the layout's state with the layout seed
appended (``state_fields`` end in ``layout``). Layouts of one id may differ in their number of
doors and objects (KeyCorridor's rooms): the state has room for the most any layout of the
range has, a missing door -1 and a missing object off the grid, and objects are named by place
(``object0_x``), not type. A state names its layout, so teleporting, ground truth by teleport
and resuming a run all work as on one layout. What the agent sees is the
drawn layout's observation (grid, egocentric or pixels: ``compact`` does not show the layout).
There is no enumerable state graph, so no exact eigenvectors; discover on one range of seeds and
solve on another (``env.layout_range``) to ask whether skills transfer to unseen layouts.
"""

from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym
import numpy as np
from minigrid.minigrid_env import MiniGridEnv

from lash_cli.config.env import EnvConfig
from lash_cli.core.errors import ConfigError
from lash_cli.envs.base import FrozenWorld
from lash_cli.envs.observe import Layout, Scene
from lash_cli.envs.world import OFF, MiniGridWorld, layout_objects


@functools.lru_cache(maxsize=16)
def _counts(env_id: str, first: int, end: int) -> tuple[int, int]:
    """The most doors and carriable objects any layout of the range has (each layout is
    generated once, hence ``MAX_LAYOUTS`` in the env config)."""
    mg = gym.make(env_id, disable_env_checker=True).unwrapped
    assert isinstance(mg, MiniGridEnv)
    doors = objects = 0
    for seed in range(first, end):
        mg.reset(seed=seed)
        d, _, m = layout_objects(mg)
        doors, objects = max(doors, len(d)), max(objects, len(m))
    return doors, objects


class LayoutPool(FrozenWorld):
    """MiniGrid layouts ``env.layout_range`` drawn per episode; one built world per seed drawn,
    kept for the run."""

    def __init__(
        self,
        cfg: EnvConfig,
        *,
        reward_free: bool,
        seed: int | None = None,
        start_states: list[tuple[int, ...]] | None = None,
    ) -> None:
        if start_states is not None:
            raise ValueError("a layout pool has no random starts")
        assert cfg.layout_range is not None
        self.cfg, self.reward_free = cfg, reward_free
        self.first, self.end = cfg.layout_range
        self._doors, self._things = _counts(str(cfg.id), self.first, self.end)
        self._worlds: dict[int, MiniGridWorld] = {}
        self._current = self._build(self.first)
        self._layout = self.first
        self.action_names = self._current.action_names
        self.action_space = self._current.action_space
        self.state_fields: tuple[str, ...] = (
            "x",
            "y",
            "dir",
            "carrying",
            *(f"door{i}" for i in range(self._doors)),
            *(f"object{i}_{c}" for i in range(self._things) for c in "xy"),
            "layout",
        )
        self.obs_spec = self._current.obs_spec
        self.obs_dim = self._current.obs_dim
        self.observation_space = self._current.observation_space
        self._steps = None
        self._seed_starts(None, seed)

    def _build(self, layout: int) -> MiniGridWorld:
        world = MiniGridWorld(
            self.cfg.replace(layout_seed=layout, layout_range=None),
            reward_free=self.reward_free,
        )
        if self._worlds:
            self._check_alike(world, layout)
        self._worlds[layout] = world
        return world

    def _check_alike(self, world: MiniGridWorld, layout: int) -> None:
        """Every layout of a pool must have the first's actions and observation shape, so that
        one network serves them all."""
        first = self._worlds[self.first]
        for what, mine, theirs in (
            ("actions", world.action_names, first.action_names),
            ("observation shape", world.obs_spec, first.obs_spec),
        ):
            if mine != theirs:
                raise ConfigError(
                    f"{self.cfg.id} layout {layout} has other {what} than layout {self.first} "
                    f"({mine} against {theirs}): env.layout_seed=episode needs layouts of one "
                    "shape; narrow env.layout_range"
                )

    def _pooled(self, inner: tuple[int, ...], layout: int) -> tuple[int, ...]:
        """A layout's state in the pool's fields: missing doors -1, missing objects off the
        grid, the layout seed last."""
        world = self.world(layout)
        nd, nm = len(world.door_cells), len(world.codes)
        doors = (*inner[4 : 4 + nd], *[-1] * (self._doors - nd))
        things = (*inner[4 + nd : 4 + nd + 2 * nm], *OFF * (self._things - nm))
        return (*inner[:4], *doors, *things, layout)

    def _inner(self, state: tuple[int, ...]) -> tuple[MiniGridWorld, tuple[int, ...]]:
        world = self.world(int(state[-1]))
        nd, nm = len(world.door_cells), len(world.codes)
        things = state[4 + self._doors : 4 + self._doors + 2 * nm]
        return world, (*state[:4], *state[4 : 4 + nd], *things)

    def world(self, layout: int) -> MiniGridWorld:
        """The fixed MDP of one layout seed (built on first use)."""
        found = self._worlds.get(layout)
        return found if found is not None else self._build(layout)

    # -- what a figure draws: the current layout -----------------------------------------

    @property
    def layout(self) -> Layout:
        return self._current.layout

    @property
    def start_state(self) -> tuple[int, ...]:  # type: ignore[override]
        return self._pooled(self._current.start_state, self._layout)

    def scene(self, state: tuple[int, ...]) -> Scene:
        world, inner = self._inner(state)
        return world.scene(inner)

    def walls(self) -> np.ndarray:
        return self._current.walls()

    # -- state ----------------------------------------------------------------------------

    @property
    def state(self) -> tuple[int, ...]:
        return self._pooled(self._current.state, self._layout)

    def set_state(self, state: tuple[int, ...]) -> None:
        if len(state) != len(self.state_fields):
            raise ValueError(f"state {state} does not match the fields {self.state_fields}")
        world, inner = self._inner(state)
        self._current, self._layout = world, int(state[-1])
        world.set_state(inner)

    def obs_of(self, state: tuple[int, ...]) -> np.ndarray:
        world, inner = self._inner(state)
        return world.obs_of(inner)

    def _holds(self, state: tuple[int, ...]) -> bool:
        world, inner = self._inner(state)
        return world._holds(inner)

    def transition(self, state: tuple[int, ...], action: int) -> tuple[tuple[int, ...], bool]:
        world, inner = self._inner(state)
        nxt, ended = world.transition(inner, action)
        return self._pooled(nxt, int(state[-1])), ended

    def successor(self, state: tuple[int, ...], action: int) -> tuple[int, ...]:
        return self.transition(state, action)[0]

    # -- dynamics ---------------------------------------------------------------------------

    def _restore_start(self) -> None:
        """A new episode: a layout drawn uniformly from the range, at its start."""
        layout = int(self.np_random.integers(self.first, self.end))
        self._current, self._layout = self.world(layout), layout
        self._current._restore_start()  # its step counter is set from the pool's on each step

    def step(
        self, action: int | np.integer[Any]
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = self._checked(action)
        assert self._steps is not None
        self._current._steps = self._steps
        obs, reward, terminated, truncated, info = self._current.step(action)
        self._steps += 1
        info["state"] = self._pooled(info["state"], self._layout)
        return obs, reward, terminated, truncated, info

    def spec_dict(self) -> dict[str, Any]:
        """The first layout's spec, with what differs between layouts (start, goal, mission)
        left out: a DAG from one range fits a pool over another."""
        spec = self._worlds[self.first].spec_dict()
        spec.update(
            layout_seed=self.cfg.layout_seed,
            layout_range=[self.first, self.end],
            start=None,
            goal=None,
            mission=None,
            state_fields=list(self.state_fields),
        )
        return spec
