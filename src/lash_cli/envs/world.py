"""MiniGridWorld: any registered MiniGrid env as one fixed MDP (``env=minigrid env.id=...``).

MiniGrid generates a layout from ``env.layout_seed`` once; every reset restores that layout.
Each step is MiniGrid's own ``step`` (so every env's special rules, rewards and terminations
hold), with MiniGrid's egocentric observation switched off: lash builds the observation it
was asked for from what the step changed (:mod:`lash_cli.envs.observe`).

The state is a tuple of ints: the agent's x, y, direction and what it carries, then each door's
state (MiniGrid's 0 open, 1 closed, 2 locked) and each carriable object's cell ((-1, -1) when
it is carried or not on the grid: a box's contents before the box is opened, an opened box).
Only the cell the agent faces can change besides the agent, so the step updates the state
from that cell alone; tests/test_world.py checks this against MiniGrid for every id.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from minigrid.core.actions import Actions
from minigrid.core.constants import COLOR_TO_IDX, OBJECT_TO_IDX
from minigrid.core.world_object import Box, Door, WorldObj
from minigrid.minigrid_env import MiniGridEnv

from lash_cli.config.env import EnvConfig
from lash_cli.core.errors import ConfigError
from lash_cli.core.spaces import ObsSpec
from lash_cli.envs.base import FrozenWorld
from lash_cli.envs.observe import Code, Layout, Scene, make_observer

DIRECTIONS = ("right", "down", "left", "up")
"""Directional moves, in MiniGrid's direction order (0=E, 1=S, 2=W, 3=N)."""
_DX = (1, 0, -1, 0)
_DY = (0, 1, 0, -1)
OFF = (-1, -1)

USES_DONE = ("GoToDoorEnv", "GoToObjectEnv")
"""Classes whose step reads MiniGrid's `done` action (elsewhere it does nothing)."""


def _door_state(door: Door) -> int:
    return 0 if door.is_open else (2 if door.is_locked else 1)


def layout_objects(mg: MiniGridEnv) -> tuple[list[Door], list[tuple[int, int]], list[WorldObj]]:
    """The doors, their cells and the carriable objects of the layout, box contents included,
    in grid order (x, then y)."""
    doors: list[Door] = []
    cells: list[tuple[int, int]] = []
    movables: list[WorldObj] = []
    for x in range(mg.grid.width):
        for y in range(mg.grid.height):
            cell = mg.grid.get(x, y)
            if isinstance(cell, Door):
                doors.append(cell)
                cells.append((x, y))
            while cell is not None and cell.can_pickup():
                movables.append(cell)
                cell = cell.contains if isinstance(cell, Box) else None
    return doors, cells, movables


class MiniGridWorld(FrozenWorld):
    """One fixed MiniGrid MDP. `seed` drives only random starts and the action space.

    reward_free=True (discovery): reward 0; a termination that comes with a positive reward
    (the env's own task solved) does not end the episode, every other one (lava, a wrong
    object, a wrong door) does. reward_free=False (tasks): env.task=reward gives MiniGrid's
    reward and terminations; a predicate task (open_door, reach_goal, pickup:<object>) gives
    reward 1 and ends the episode when it first holds, or when MiniGrid ends it without reward.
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
        assert cfg.id is not None
        self.cfg, self.reward_free = cfg, reward_free
        mg = gym.make(cfg.id, disable_env_checker=True).unwrapped
        assert isinstance(mg, MiniGridEnv)
        self._mg = mg
        mg.reset(seed=cfg.fixed_layout)
        mg.max_steps = cfg.max_steps if cfg.max_steps is not None else int(mg.max_steps)
        self._episode_length = int(mg.max_steps)
        mg.gen_obs = lambda: None  # type: ignore[method-assign]
        self._doors, self._door_cells, self._movables = layout_objects(mg)
        self._index = {id(o): i for i, o in enumerate(self._movables)}
        self._codes: list[Code] = [o.encode() for o in self._movables]
        self.layout = Layout(mg, [*self._doors, *self._movables])
        self._pos: list[tuple[int, int]] = [OFF] * len(self._movables)
        self._at: dict[tuple[int, int], int] = {}
        for x in range(mg.grid.width):
            for y in range(mg.grid.height):
                i = self._index.get(id(mg.grid.get(x, y)))
                if i is not None:
                    self._pos[i] = (x, y)
                    self._at[(x, y)] = i
        self._size = (mg.grid.width, mg.grid.height)
        self._actions = self._action_table(mg)
        self.action_names: tuple[str, ...] = tuple(a[0] for a in self._actions)
        self.state_fields: tuple[str, ...] = ("x", "y", "dir", "carrying", *self._fields())
        self.action_space = spaces.Discrete(len(self.action_names))
        self.start_state: tuple[int, ...] = self.state
        self._goals = {
            (x, y)
            for x in range(mg.grid.width)
            for y in range(mg.grid.height)
            if (c := mg.grid.get(x, y)) is not None and c.type == "goal"
        }
        self._check_task()
        if cfg.obs == "compact":
            self.obs_spec = ObsSpec.vector(6 + 2 * len(self._doors) + 4 * len(self._movables))
            self._observe = None
        else:
            self._observe = make_observer(cfg.obs, self.layout, cfg.tile_size)
            self.obs_spec = self._observe.spec
        self.obs_dim = self.obs_spec.dim
        low, high = (0, 255) if self.obs_spec.dtype == "uint8" else (-0.5, 1.0)
        dtype = np.dtype(self.obs_spec.dtype)
        self.observation_space = spaces.Box(low, high, self.obs_spec.shape, dtype=dtype)
        self._steps = None
        self._seed_starts(start_states, seed)

    # -- what the layout offers -------------------------------------------------------------

    def _action_table(self, mg: MiniGridEnv) -> list[tuple[str, int, int | None]]:
        """(name, MiniGrid action, direction to face first or None) per lash action."""
        cls = type(mg).__name__
        used = []
        if self._movables:
            used += ["pickup", "drop"]
        if self._doors or any(isinstance(o, Box) for o in self._movables):
            used.append("toggle")
        if cls in USES_DONE:
            used.append("done")
        if self.cfg.interactions is not None:
            used = list(self.cfg.interactions)
        names = {"pickup": Actions.pickup, "drop": Actions.drop, "toggle": Actions.toggle}
        names["done"] = Actions.done
        table: list[tuple[str, int, int | None]]
        if self.cfg.actions == "directional":
            table = [(n, int(Actions.forward), d) for d, n in enumerate(DIRECTIONS)]
        else:
            table = [(a.name, int(a), None) for a in (Actions.left, Actions.right, Actions.forward)]
        n_native = int(mg.action_space.n)  # type: ignore[attr-defined]
        for name in used:
            if int(names[name]) >= n_native:
                continue  # the env declares fewer actions (e.g. only turning and moving)
            table.append((name, int(names[name]), None))
        return table

    def _fields(self) -> list[str]:
        fields = [f"door{i}" for i in range(len(self._doors))]
        for i, o in enumerate(self._movables):
            fields += [f"{o.type}{i}_x", f"{o.type}{i}_y"]
        return fields

    def _check_task(self) -> None:
        task = self.cfg.task
        missing = None
        if task == "open_door" and not self._doors:
            missing = "a door"
        elif task == "reach_goal" and not self._goals:
            missing = "a goal"
        elif task.startswith("pickup:") and not any(self._matches(c) for c in self._codes):
            missing = f"a {task.split(':', 1)[1].replace('_', ' ')}"
        if missing:
            raise ConfigError(
                f"env.task={task} needs {missing}, and {self.cfg.id} (layout_seed="
                f"{self.cfg.layout_seed}) has none: use env.task=reward"
            )

    def _matches(self, code: Code) -> bool:
        """Whether an object's code is what env.task=pickup:<object> names."""
        what = self.cfg.task.split(":", 1)[1]
        kind = what.split("_")[-1]
        if code[0] != OBJECT_TO_IDX[kind]:
            return False
        return "_" not in what or code[1] == COLOR_TO_IDX[what.rsplit("_", 1)[0]]

    @property
    def door_cells(self) -> list[tuple[int, int]]:
        return self._door_cells

    @property
    def codes(self) -> list[Code]:
        """Each carriable object's MiniGrid code, in state order."""
        return self._codes

    @property
    def minigrid(self) -> MiniGridEnv:
        return self._mg

    def walls(self) -> np.ndarray:
        """(height, width) bool mask indexed [y, x]: True where a wall stands."""
        return (self.layout.codes[..., 0] == 2).T.copy()

    # -- state ------------------------------------------------------------------------------

    @property
    def state(self) -> tuple[int, ...]:
        mg = self._mg
        x, y = mg.agent_pos
        carrying = 0 if mg.carrying is None else 1 + self._index[id(mg.carrying)]
        flat = [v for p in self._pos for v in p]
        doors = [_door_state(d) for d in self._doors]
        return (int(x), int(y), int(mg.agent_dir), carrying, *doors, *flat)

    def scene(self, state: tuple[int, ...]) -> Scene:
        nd = len(self._doors)
        objects = [
            (x, y, (4, self._doors[i].encode()[1], state[4 + i]))
            for i, (x, y) in enumerate(self._door_cells)
        ]
        for i, code in enumerate(self._codes):
            x, y = state[4 + nd + 2 * i], state[5 + nd + 2 * i]
            if x >= 0:
                objects.append((x, y, code))
        carrying = self._codes[state[3] - 1] if state[3] else None
        return Scene(state[0], state[1], state[2], carrying, tuple(objects))

    def obs_of(self, state: tuple[int, ...]) -> np.ndarray:
        """The observation of a state, without touching the env."""
        if self._observe is not None:
            return self._observe(self.scene(state))
        w, h = self._size
        nd = len(self._doors)
        obs = np.zeros(self.obs_spec.shape, np.float32)
        obs[0] = state[0] / (w - 1) - 0.5
        obs[1] = state[1] / (h - 1) - 0.5
        obs[2 + state[2]] = 1.0
        for i in range(nd):
            obs[6 + 2 * i] = state[4 + i] == 0
            obs[7 + 2 * i] = state[4 + i] == 2
        base = 6 + 2 * nd
        for i in range(len(self._movables)):
            x, y = state[4 + nd + 2 * i], state[5 + nd + 2 * i]
            k = base + 4 * i
            if x >= 0:
                obs[k : k + 3] = (1.0, x / (w - 1) - 0.5, y / (h - 1) - 0.5)
            obs[k + 3] = state[3] == i + 1
        return obs

    def set_state(self, state: tuple[int, ...]) -> None:
        """Put the env in this state: the agent, every door and every carriable object."""
        state = tuple(int(v) for v in state)
        if len(state) != len(self.state_fields):
            raise ValueError(f"state {state} does not match the fields {self.state_fields}")
        mg, grid, nd = self._mg, self._mg.grid, len(self._doors)
        for cell in list(self._at):
            grid.set(*cell, None)
        self._at.clear()
        for i, obj in enumerate(self._movables):
            x, y = state[4 + nd + 2 * i], state[5 + nd + 2 * i]
            self._pos[i] = (x, y)
            if x >= 0:
                grid.set(x, y, obj)
                obj.cur_pos = (x, y)
                self._at[(x, y)] = i
        for door, code in zip(self._doors, state[4 : 4 + nd], strict=True):
            door.is_open, door.is_locked = code == 0, code == 2
        mg.carrying = self._movables[state[3] - 1] if state[3] else None  # type: ignore[assignment]
        mg.agent_pos = (state[0], state[1])
        mg.agent_dir = state[2]

    def transition(self, state: tuple[int, ...], action: int) -> tuple[tuple[int, ...], bool]:
        """(next state, whether the step ends the episode in discovery) of (state, action);
        the env is left as it was (for enumeration)."""
        saved, steps = self.state, self._mg.step_count
        self.set_state(state)
        _, _, ended = self._apply(action)
        nxt = self.state
        self.set_state(saved)
        self._mg.step_count = steps
        return nxt, ended

    def successor(self, state: tuple[int, ...], action: int) -> tuple[int, ...]:
        return self.transition(state, action)[0]

    # -- dynamics ---------------------------------------------------------------------------

    def _apply(self, action: int) -> tuple[float, bool, bool]:
        """One lash action through MiniGrid's step: (MiniGrid's reward, terminated, whether
        discovery ends here: a termination without reward)."""
        name, native, direction = self._actions[action]
        mg = self._mg
        if direction is not None:
            mg.agent_dir = direction
        d = mg.agent_dir
        x, y = mg.agent_pos
        front = (int(x) + _DX[d], int(y) + _DY[d])
        _, reward, terminated, _, _ = mg.step(native)
        x, y = mg.agent_pos
        mg.agent_pos = (int(x), int(y))
        if native in (Actions.pickup, Actions.drop, Actions.toggle):
            self._refresh(front)
        r = float(reward)
        return r, bool(terminated), bool(terminated) and r <= 0

    def _refresh(self, cell: tuple[int, int]) -> None:
        """Which carriable object the faced cell holds after an interaction."""
        prev = self._at.pop(cell, None)
        if prev is not None:
            self._pos[prev] = OFF
        i = self._index.get(id(self._mg.grid.get(*cell)))
        if i is not None:
            self._pos[i] = cell
            self._at[cell] = i

    def _holds(self, state: tuple[int, ...]) -> bool:
        """Whether a predicate task holds in a state (never for task=reward: its success is
        MiniGrid's reward on a step)."""
        task = self.cfg.task
        if task == "open_door":
            return any(s == 0 for s in state[4 : 4 + len(self._doors)])
        if task == "reach_goal":
            return (state[0], state[1]) in self._goals
        if task.startswith("pickup:"):
            return state[3] > 0 and self._matches(self._codes[state[3] - 1])
        return False

    def _restore_start(self) -> None:
        self.set_state(self.start_state)
        self._mg.step_count = 0

    def step(
        self, action: int | np.integer[Any]
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = self._checked(action)
        assert self._steps is not None
        self._mg.step_count = self._steps
        reward, terminated, failed = self._apply(action)
        self._steps += 1
        state = self.state
        success = reward > 0 if self.cfg.task == "reward" else self._holds(state)
        if self.reward_free:
            reward, terminated = 0.0, failed
        elif self.cfg.task != "reward":
            reward, terminated = float(success), success or failed
        truncated = self._steps >= self._episode_length
        info = {"state": state, "success": success}
        return self.obs_of(state), reward, terminated, truncated, info

    def spec_dict(self) -> dict[str, Any]:
        """A JSON-serialisable description of the MDP, for manifests and metrics."""
        mg = self._mg
        return {
            "name": "minigrid",
            "id": self.cfg.id,
            "size": list(self._size),
            "layout_seed": self.cfg.layout_seed,
            "max_steps": self._episode_length,
            "task": self.cfg.task,
            "obs": self.cfg.obs,
            "tile_size": self.cfg.tile_size,
            "actions": self.cfg.actions,
            "interactions": None if self.cfg.interactions is None else list(self.cfg.interactions),
            "random_start": self.cfg.random_start,
            "markov": self.cfg.obs != "egocentric",
            "start": list(self.start_state),
            "goal": [list(g) for g in sorted(self._goals)],
            "mission": str(mg.mission),
            "n_actions": len(self.action_names),
            "action_names": list(self.action_names),
            "state_fields": list(self.state_fields),
            "obs_spec": self.obs_spec.to_dict(),
            "obs_dim": self.obs_dim,
        }
