"""Observations of a frozen MiniGrid layout, built from what a state changes, not by
MiniGrid's re-render.

A layout's walls, floors, goals and lava never move; only the agent, doors (their state) and
the objects that can be carried do. So each observation is the layout's static background
with a few cells painted over it: the :class:`Scene` of a state. This is what makes the
grid, egocentric and pixel observations cheap (MiniGrid's own `step` re-encodes the agent's
view and `get_frame` re-renders every tile). tests/test_observe.py checks every observer
against MiniGrid's own encodings and frames, step by step.

- ``grid``: MiniGrid's fully observed encoding, (width, height, 4) uint8 indexed [x, y]:
  object / colour / state per cell, the agent's cell as MiniGrid's FullyObsWrapper writes it
  (agent, red, direction), and a 4th channel that shows what the agent carries on its cell
  (1 + type * 6 + colour; 0 elsewhere), so that the grid alone is Markov.
- ``egocentric``: MiniGrid's agent view (its `gen_obs()["image"]`, 7x7 unless the env says
  otherwise) with the direction as a 4th channel, (7, 7, 4) uint8. Not Markov: states that
  look alike from where the agent stands are one observation.
- ``pixels``: MiniGrid's top-down frame (`get_frame(highlight=False)`), (height * tile,
  width * tile, 3) uint8.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from minigrid.core.constants import COLOR_TO_IDX, OBJECT_TO_IDX
from minigrid.core.grid import Grid
from minigrid.core.world_object import WorldObj
from minigrid.minigrid_env import MiniGridEnv

from lash_cli.core.spaces import ObsSpec

Code = tuple[int, int, int]
"""MiniGrid's (object, colour, state) encoding of one cell."""

EMPTY: Code = (OBJECT_TO_IDX["empty"], 0, 0)
WALL: Code = (OBJECT_TO_IDX["wall"], COLOR_TO_IDX["grey"], 0)
AGENT = OBJECT_TO_IDX["agent"]
DOOR = OBJECT_TO_IDX["door"]
N_COLOURS = len(COLOR_TO_IDX)


@dataclass(frozen=True)
class Scene:
    """What one state shows over the static background."""

    x: int
    y: int
    direction: int
    carrying: Code | None
    objects: tuple[tuple[int, int, Code], ...]
    """(x, y, code) of every door and every object on the grid that can change."""


def carried_code(code: Code | None) -> int:
    """The grid observation's 4th channel on the agent's cell: 0, or 1 + type * 6 + colour."""
    return 0 if code is None else 1 + code[0] * N_COLOURS + code[1]


class Layout:
    """The static part of a frozen MiniGrid layout: its size and every cell that never
    changes, encoded as MiniGrid encodes cells. ``dynamic`` are the objects a Scene paints."""

    def __init__(self, mg: MiniGridEnv, dynamic: list[WorldObj]) -> None:
        grid = mg.grid
        self.width, self.height = grid.width, grid.height
        self.view = int(mg.agent_view_size)
        self.see_through_walls = bool(mg.see_through_walls)
        moving = {id(o) for o in dynamic}
        self.static: list[list[WorldObj | None]] = [[None] * self.height for _ in range(self.width)]
        codes = np.zeros((self.width, self.height, 3), np.uint8)
        for x in range(self.width):
            for y in range(self.height):
                cell = grid.get(x, y)
                if cell is None or id(cell) in moving:
                    codes[x, y] = EMPTY
                else:
                    codes[x, y] = cell.encode()
                    self.static[x][y] = cell
        self.codes = codes

    def painted(self, scene: Scene) -> np.ndarray:
        """(width, height, 3) codes of the scene without the agent."""
        codes = self.codes.copy()
        for x, y, code in scene.objects:
            codes[x, y] = code
        return codes


class GridObserver:
    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.spec = ObsSpec((layout.width, layout.height, 4), "uint8", "cells")
        self._blank = np.zeros((layout.width, layout.height, 4), np.uint8)
        self._blank[..., :3] = layout.codes

    def __call__(self, scene: Scene) -> np.ndarray:
        obs = self._blank.copy()
        for x, y, code in scene.objects:
            obs[x, y, :3] = code
        obs[scene.x, scene.y] = (AGENT, COLOR_TO_IDX["red"], scene.direction, 0)
        obs[scene.x, scene.y, 3] = carried_code(scene.carrying)
        return obs


def _see_behind(code: np.ndarray) -> bool:
    """MiniGrid's `see_behind`: walls and closed doors block the view."""
    if code[0] == WALL[0]:
        return False
    return not (code[0] == DOOR and code[2] != 0)


def visible(view: np.ndarray) -> np.ndarray:
    """MiniGrid's `Grid.process_vis` on a (v, v, 3) view with the agent at (v // 2, v - 1)."""
    w, h = view.shape[:2]
    mask = np.zeros((w, h), bool)
    mask[w // 2, h - 1] = True
    for j in reversed(range(h)):
        for i in range(w - 1):
            if mask[i, j] and _see_behind(view[i, j]):
                mask[i + 1, j] = True
                if j > 0:
                    mask[i + 1, j - 1] = mask[i, j - 1] = True
        for i in reversed(range(1, w)):
            if mask[i, j] and _see_behind(view[i, j]):
                mask[i - 1, j] = True
                if j > 0:
                    mask[i - 1, j - 1] = mask[i, j - 1] = True
    return mask


class EgocentricObserver:
    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.view = v = layout.view
        self.spec = ObsSpec((v, v, 4), "uint8", "cells")
        self._padded = np.empty((layout.width + 2 * v, layout.height + 2 * v, 3), np.uint8)
        self._padded[:] = WALL  # MiniGrid's slice sees walls outside the grid
        self._padded[v:-v, v:-v] = layout.codes

    def __call__(self, scene: Scene) -> np.ndarray:
        grid = self._padded.copy()
        v = self.view
        for x, y, code in scene.objects:
            grid[x + v, y + v] = code
        x, y, d = scene.x + v, scene.y + v, scene.direction
        half = v // 2
        top = {0: (x, y - half), 1: (x - half, y), 2: (x - v + 1, y - half)}
        tx, ty = top.get(d, (x - half, y - v + 1))
        view = grid[tx : tx + v, ty : ty + v]
        # MiniGrid turns the slice left d + 1 times so that the agent looks up the view
        view = np.rot90(view, k=-(d + 1), axes=(0, 1))
        obs = np.zeros((v, v, 4), np.uint8)
        if self.layout.see_through_walls:
            obs[..., :3] = view
        else:
            obs[..., :3] = np.where(visible(view)[..., None], view, 0)
        obs[half, v - 1, :3] = scene.carrying if scene.carrying is not None else EMPTY
        obs[..., 3] = d
        return obs


class PixelObserver:
    def __init__(self, layout: Layout, tile: int) -> None:
        self.layout, self.tile = layout, tile
        self.spec = ObsSpec((layout.height * tile, layout.width * tile, 3), "uint8", "image")
        self._tiles: dict[tuple[Code | None, int | None], np.ndarray] = {}
        frame = np.zeros(self.spec.shape, np.uint8)
        for x in range(layout.width):
            for y in range(layout.height):
                frame[y * tile : (y + 1) * tile, x * tile : (x + 1) * tile] = self._tile(
                    self._static_code(x, y), None
                )
        self._frame = frame

    def _static_code(self, x: int, y: int) -> Code | None:
        cell = self.layout.static[x][y]
        return None if cell is None else cell.encode()

    def _tile(self, code: Code | None, direction: int | None) -> np.ndarray:
        key = (code, direction)
        if key not in self._tiles:
            obj = None if code is None else WorldObj.decode(*code)
            self._tiles[key] = Grid.render_tile(obj, agent_dir=direction, tile_size=self.tile)
        return self._tiles[key]

    def __call__(self, scene: Scene) -> np.ndarray:
        frame = self._frame.copy()
        t = self.tile
        under: Code | None = self._static_code(scene.x, scene.y)
        for x, y, code in scene.objects:
            if (x, y) == (scene.x, scene.y):
                under = code
            else:
                frame[y * t : (y + 1) * t, x * t : (x + 1) * t] = self._tile(code, None)
        frame[scene.y * t : (scene.y + 1) * t, scene.x * t : (scene.x + 1) * t] = self._tile(
            under, scene.direction
        )
        return frame


Observer = GridObserver | EgocentricObserver | PixelObserver


def make_observer(kind: str, layout: Layout, tile: int) -> Observer:
    if kind == "grid":
        return GridObserver(layout)
    if kind == "egocentric":
        return EgocentricObserver(layout)
    if kind == "pixels":
        return PixelObserver(layout, tile)
    raise ValueError(f"observation {kind!r} is built by the env itself")
