"""LashEnv: lash's own wrapper of FourRooms and DoorKey: a layout frozen by `layout_seed`,
directional actions, a small tabular state and, with env.obs=compact, the float vector the
published results used (other observations come from :mod:`lash_cli.envs.observe`).

The dynamics act directly on MiniGrid's own grid objects (`can_overlap`, `can_pickup`,
`Door.toggle`) instead of calling `MiniGridEnv.step`, which builds an egocentric image on every
step that we never read. tests/test_envs.py checks this against MiniGrid's step action by action.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from minigrid.core.world_object import Door, Goal, Key, WorldObj
from minigrid.envs import DoorKeyEnv, FourRoomsEnv
from minigrid.minigrid_env import MiniGridEnv

from lash_cli.config.env import EnvConfig
from lash_cli.core.spaces import ObsSpec
from lash_cli.envs.base import FrozenWorld
from lash_cli.envs.observe import Layout, Scene, make_observer

DIRECTION_NAMES = ("right", "down", "left", "up")
"""Actions 0..3, in MiniGrid's direction order (0=E, 1=S, 2=W, 3=N)."""
PICKUP = 4
TOGGLE = 5
_DX = (1, 0, -1, 0)
_DY = (0, 1, 0, -1)

_NEVER = 2**62
"""MiniGrid's own max_steps: large enough that it never truncates; we count steps ourselves."""


def _build_minigrid(cfg: EnvConfig) -> MiniGridEnv:
    if cfg.name == "fourrooms":
        return FourRoomsEnv(max_steps=_NEVER)
    assert cfg.size is not None
    return DoorKeyEnv(size=cfg.size, max_steps=_NEVER)


def _find(env: MiniGridEnv, kind: type[WorldObj]) -> tuple[WorldObj, tuple[int, int]]:
    """The one object of this kind on the grid and its cell."""
    grid = env.grid
    for y in range(grid.height):
        for x in range(grid.width):
            cell = grid.get(x, y)
            if isinstance(cell, kind):
                return cell, (x, y)
    raise RuntimeError(f"MiniGrid built a layout without a {kind.__name__}")


class LashEnv(FrozenWorld):
    """One fixed MiniGrid MDP. `seed` drives only random starts and the action space; the layout
    comes from `cfg.layout_seed` and every reset restores it exactly.

    reward_free=True (discovery): reward 0, never terminated, truncated at cfg.episode_length.
    reward_free=False (tasks): reward 1 and terminated on the step where cfg.task first holds.
    """

    def __init__(
        self,
        cfg: EnvConfig,
        *,
        reward_free: bool,
        seed: int | None = None,
        start_states: list[tuple[int, ...]] | None = None,
    ) -> None:
        self._need_starts(cfg, start_states)
        self.cfg = cfg
        self.reward_free = reward_free
        self._doorkey = cfg.name == "doorkey"
        assert cfg.size is not None
        self._size: int = cfg.size
        self._scale = 1.0 / (self._size - 1)
        assert cfg.episode_length is not None
        self._episode_length = cfg.episode_length
        self._steps: int | None = None  # None until the first reset()

        self.action_names: tuple[str, ...] = DIRECTION_NAMES
        self.state_fields: tuple[str, ...] = ("x", "y")
        if self._doorkey:
            self.action_names += ("pickup", "toggle")
            self.state_fields += ("dir", "has_key", "door_open")
        self.action_space = spaces.Discrete(len(self.action_names))
        self._mg = _build_minigrid(cfg)
        self._build_layout()
        self.layout = Layout(self._mg, [self._key, self._door] if self._doorkey else [])
        if cfg.obs == "compact":
            self._observe = None
            self.obs_spec = ObsSpec.vector(8 if self._doorkey else 2)
            low = np.zeros(self.obs_spec.dim, dtype=np.float32)
            high = np.ones(self.obs_spec.dim, dtype=np.float32)
            low[:2], high[:2] = -0.5, 0.5
            self.observation_space = spaces.Box(low, high, dtype=np.float32)
        else:
            self._observe = make_observer(cfg.obs, self.layout, cfg.tile_size)
            self.obs_spec = self._observe.spec
            self.observation_space = spaces.Box(0, 255, self.obs_spec.shape, dtype=np.uint8)
        self.obs_dim = self.obs_spec.dim
        self.start_state: tuple[int, ...] = self.state
        """The layout's fixed start (MiniGrid's start cell and, for DoorKey, its start dir)."""
        self._start_dir = self._mg.agent_dir
        self.goal: tuple[int, int] = _find(self._mg, Goal)[1]
        self._seed_starts(start_states, seed)

    # -- layout ---------------------------------------------------------------------------------

    def _build_layout(self) -> None:
        """Let MiniGrid generate the grid from layout_seed, once. Later resets restore the start
        state instead of regenerating (MiniGrid's reset costs as much as ~100 of our steps): only
        the agent, the key and the door ever change, and set_state restores all three."""
        mg = self._mg
        mg.reset(seed=self.cfg.fixed_layout)
        x, y = mg.agent_pos
        mg.agent_pos = (int(x), int(y))
        mg.agent_dir = int(mg.agent_dir)
        self._cells = mg.grid.grid  # row-major list, index y * width + x
        if self._doorkey:
            key, self.key_pos = _find(mg, Key)
            door, self.door_pos = _find(mg, Door)
            assert isinstance(key, Key) and isinstance(door, Door)
            self._key, self._door = key, door

    @property
    def minigrid(self) -> MiniGridEnv:
        """The underlying MiniGrid env, kept in sync with our state (e.g. for `get_frame`)."""
        return self._mg

    def walls(self) -> np.ndarray:
        """(size, size) bool mask indexed [y, x]: True where a wall stands (for heatmaps)."""
        grid = self._mg.grid
        mask = np.zeros((grid.height, grid.width), dtype=bool)
        for y in range(grid.height):
            for x in range(grid.width):
                cell = grid.get(x, y)
                mask[y, x] = cell is not None and cell.type == "wall"
        return mask

    # -- state ----------------------------------------------------------------------------------

    @property
    def state(self) -> tuple[int, ...]:
        """The tabular state: (x, y), or (x, y, dir, has_key, door_open) on DoorKey."""
        mg = self._mg
        x, y = mg.agent_pos
        if not self._doorkey:
            return (x, y)
        return (x, y, mg.agent_dir, int(mg.carrying is not None), int(self._door.is_open))

    def scene(self, state: tuple[int, ...]) -> Scene:
        """What a state shows. FourRooms' state has no direction (its moves make it irrelevant):
        the agent is drawn facing right."""
        if not self._doorkey:
            return Scene(state[0], state[1], 0, None, ())
        key = self._key.encode()
        door = (self._door.encode()[0], self._door.encode()[1], 0 if state[4] else 2)
        objects = [(*self.door_pos, door)]
        if not state[3]:
            objects.append((*self.key_pos, key))
        return Scene(state[0], state[1], state[2], key if state[3] else None, tuple(objects))

    def obs_of(self, state: tuple[int, ...]) -> np.ndarray:
        """The observation of a tabular state, without touching the env."""
        if self._observe is not None:
            return self._observe(self.scene(state))
        obs = np.zeros(self.obs_dim, dtype=np.float32)
        obs[0] = state[0] * self._scale - 0.5
        obs[1] = state[1] * self._scale - 0.5
        if self._doorkey:
            obs[2 + state[2]] = 1.0
            obs[6] = state[3]
            obs[7] = state[4]
        return obs

    def set_state(self, state: tuple[int, ...]) -> None:
        """Put the env in this tabular state. On DoorKey has_key=1 means the key is carried (off
        the grid) and door_open=1 means open and unlocked; door_open=0 is a locked door, which
        behaves exactly like MiniGrid's closed-unlocked door once the key is carried (there is no
        drop action, so a carried key is carried for good)."""
        state = tuple(int(v) for v in state)
        if len(state) != len(self.state_fields):
            raise ValueError(f"state {state} does not match the fields {self.state_fields}")
        x, y = state[0], state[1]
        if not (0 <= x < self._size and 0 <= y < self._size):
            raise ValueError(f"state {state} lies outside the {self._size}x{self._size} grid")
        mg = self._mg
        if self._doorkey:
            direction, has_key, door_open = state[2], state[3], state[4]
            if direction not in (0, 1, 2, 3) or has_key not in (0, 1) or door_open not in (0, 1):
                raise ValueError(f"state {state}: dir must be 0..3, has_key and door_open 0/1")
            if (x, y) == self.key_pos and not has_key:
                raise ValueError(f"state {state} puts the agent on the key")
            if (x, y) == self.door_pos and not door_open:
                raise ValueError(f"state {state} puts the agent inside the closed door")
            self._check_enterable(state)
            kx, ky = self.key_pos
            if has_key:
                mg.carrying = self._key  # type: ignore[assignment]  # MiniGrid annotates None
                self._key.cur_pos = (-1, -1)
                mg.grid.set(kx, ky, None)
            else:
                mg.carrying = None
                self._key.cur_pos = (kx, ky)
                mg.grid.set(kx, ky, self._key)
            self._door.is_open = bool(door_open)
            self._door.is_locked = not door_open
            mg.agent_dir = direction
        else:
            self._check_enterable(state)
        mg.agent_pos = (x, y)

    def _check_enterable(self, state: tuple[int, ...]) -> None:
        """Walls (and any other solid object) cannot hold the agent; the key and door cells were
        checked against has_key / door_open by the caller."""
        cell = self._cells[state[1] * self._size + state[0]]
        if cell is None or cell.can_overlap() or isinstance(cell, (Key, Door)):
            return
        raise ValueError(f"state {state} puts the agent inside a {cell.type}")

    def successor(self, state: tuple[int, ...], action: int) -> tuple[int, ...]:
        """The deterministic next state of (state, action); the env's own state is left as it was
        and no step is counted (used by enumeration and planning)."""
        if not 0 <= action < len(self.action_names):
            raise ValueError(f"action {action} is not in 0..{len(self.action_names) - 1}")
        saved = self.state
        self.set_state(state)
        self._apply(action)
        nxt = self.state
        self.set_state(saved)
        return nxt

    def transition(self, state: tuple[int, ...], action: int) -> tuple[tuple[int, ...], bool]:
        """(next state, whether discovery's episode ends there): these worlds never end one."""
        return self.successor(state, action), False

    # -- dynamics -------------------------------------------------------------------------------

    def _apply(self, action: int) -> None:
        """One primitive action with MiniGrid's semantics on the faced cell."""
        mg = self._mg
        x, y = mg.agent_pos
        if action < 4:
            mg.agent_dir = action
            fx, fy = x + _DX[action], y + _DY[action]
            cell = self._cells[fy * self._size + fx]
            if cell is None or cell.can_overlap():
                mg.agent_pos = (fx, fy)
            return
        d = mg.agent_dir
        fx, fy = x + _DX[d], y + _DY[d]
        cell = self._cells[fy * self._size + fx]
        if cell is None:
            return
        if action == PICKUP:
            if cell.can_pickup() and mg.carrying is None:
                mg.carrying = cell  # type: ignore[assignment]  # MiniGrid annotates None
                cell.cur_pos = (-1, -1)
                mg.grid.set(fx, fy, None)
        else:
            cell.toggle(mg, (fx, fy))

    def _success(self) -> bool:
        """Whether cfg.task holds now (reported in info also in reward-free mode)."""
        if self.cfg.task == "open_door":
            return self._door.is_open
        return self._mg.agent_pos == self.goal

    def _restore_start(self) -> None:
        self.set_state(self.start_state)
        self._mg.agent_dir = self._start_dir

    def _holds(self, state: tuple[int, ...]) -> bool:
        if self.cfg.task == "open_door":
            return bool(state[4])
        return (state[0], state[1]) == self.goal

    def step(
        self, action: int | np.integer[Any]
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = self._checked(action)
        self._apply(action)
        assert self._steps is not None
        self._steps += 1
        state = self.state
        success = self._success()
        terminated = success and not self.reward_free
        reward = 1.0 if terminated else 0.0
        truncated = self._steps >= self._episode_length
        info = {"state": state, "success": success}
        return self.obs_of(state), reward, terminated, truncated, info

    def spec_dict(self) -> dict[str, Any]:
        """A JSON-serialisable description of the MDP, for manifests and metrics."""
        spec: dict[str, Any] = {
            "name": self.cfg.name,
            "id": None,
            "size": self.cfg.size,
            "layout_seed": self.cfg.layout_seed,
            "max_steps": self._episode_length,
            "task": self.cfg.task,
            "random_start": self.cfg.random_start,
            "start": list(self.start_state),
            "goal": list(self.goal),
            "n_actions": len(self.action_names),
            "action_names": list(self.action_names),
            "state_fields": list(self.state_fields),
            "obs": self.cfg.obs,
            "actions": "directional",
            "interactions": None,
            "tile_size": self.cfg.tile_size,
            "markov": True,
            "obs_spec": self.obs_spec.to_dict(),
            "obs_dim": self.obs_dim,
        }
        if self._doorkey:
            spec["key"] = list(self.key_pos)
            spec["door"] = list(self.door_pos)
        return spec
