"""Grid heatmaps of per-state quantities (values, visitation, eigenvectors), headless.

A state is drawn at its cell; on DoorKey the panels split by ``has_key`` and the other state
fields (direction, door) are reduced per cell: ``max`` for values, ``sum`` for counts."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # no display on clusters and CI; must precede pyplot

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from lash_cli.envs.build import World  # noqa: E402
from lash_cli.envs.graph import StateGraph  # noqa: E402

OBJECTS = {2: "wall", 4: "door", 5: "key", 6: "ball", 7: "box", 8: "goal", 9: "lava"}
"""MiniGrid's object codes that a figure draws."""
COLOURS = {
    0: "#e0252b",  # MiniGrid's red, green, blue, purple, yellow, grey
    1: "#2ca02c",
    2: "#1f5fd6",
    3: "#7030a0",
    4: "#e8c400",
    5: "#646464",
}
START = {0: ">", 1: "v", 2: "<", 3: "^"}


@dataclass(frozen=True)
class WorldMap:
    """What a per-cell figure draws of the world at its start: walls and lava under the
    values; the goal, doors (open: outline, closed: filled, locked: filled and crossed), keys,
    balls, boxes and the agent's start cell and direction over them."""

    walls: np.ndarray
    """(height, width) bool, indexed [y, x]."""
    marks: tuple[tuple[int, int, str, int, int], ...]
    """(x, y, object, colour, state) of every drawn cell but walls."""
    start: tuple[int, int, int]

    @property
    def shape(self) -> tuple[int, int]:
        return self.walls.shape[0], self.walls.shape[1]

    @classmethod
    def of(cls, env: World) -> WorldMap:
        codes = env.layout.codes.copy()
        scene = env.scene(env.start_state)
        for x, y, code in scene.objects:
            codes[x, y] = code
        marks = tuple(
            (x, y, OBJECTS[int(c[0])], int(c[1]), int(c[2]))
            for x in range(codes.shape[0])
            for y in range(codes.shape[1])
            if (c := codes[x, y])[0] in OBJECTS and c[0] != 2
        )
        return cls(codes[..., 0].T == 2, marks, (scene.x, scene.y, scene.direction))

    def draw_under(self, ax: Any) -> None:
        ax.imshow(np.where(self.walls, 1.0, np.nan), cmap="Greys", vmin=0, vmax=1.4)
        for x, y, kind, _, _ in self.marks:
            if kind == "lava":
                ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, color="#ff8c00", alpha=0.6))

    def draw_over(self, ax: Any) -> None:
        for x, y, kind, colour, state in self.marks:
            c = COLOURS[colour]
            if kind == "goal":
                ax.add_patch(
                    Rectangle((x - 0.45, y - 0.45), 0.9, 0.9, fill=False, ec="#2ca02c", lw=2)
                )
            elif kind == "door" and state == 0:  # open: an outline in its colour
                ax.add_patch(Rectangle((x - 0.42, y - 0.42), 0.84, 0.84, fill=False, ec=c, lw=2.2))
            elif kind == "door":  # closed: filled, black edge; locked: crossed too
                hatch = "xx" if state == 2 else None
                ax.add_patch(
                    Rectangle((x - 0.45, y - 0.45), 0.9, 0.9, fc=c, ec="black", lw=1, hatch=hatch)
                )
            elif kind == "key":
                ax.plot(x, y, marker="$k$", color=c, ms=9, mec="white", mew=0.4)
            elif kind == "ball":
                ax.plot(x, y, marker="o", color=c, ms=7, mec="white", mew=0.6)
            elif kind == "box":
                ax.plot(x, y, marker="s", mfc="none", mec=c, ms=8, mew=1.8)
        x, y, d = self.start
        ax.plot(x, y, marker=START[d], color="#e0252b", ms=7, mec="white", mew=0.6)


def _panels(graph: StateGraph) -> list[tuple[str, np.ndarray]]:
    """(title, boolean mask over states) per panel: split by what the agent carries. Of a pool
    of layouts only the start state's layout is drawn (the one :class:`WorldMap` shows)."""
    shown, layout = np.ones(graph.n_states, bool), ""
    if "layout" in graph.fields:
        column = graph.table()[:, graph.fields.index("layout")]
        shown, layout = column == column[graph.start], f"layout {column[graph.start]}"
    for field, (empty, full) in (
        ("has_key", ("without key", "with key")),
        ("carrying", ("carrying nothing", "carrying an object")),
    ):
        if field in graph.fields:
            k = graph.table()[:, graph.fields.index(field)]
            if (k[shown] > 0).any():
                named = [f"{layout}, {n}" if layout else n for n in (empty, full)]
                return [(named[0], shown & (k == 0)), (named[1], shown & (k > 0))]
    return [(layout, shown)]


def cell_grid(
    graph: StateGraph,
    values: np.ndarray,
    mask: np.ndarray,
    shape: tuple[int, ...],
    reduce: str,
) -> np.ndarray:
    """``(height, width)`` array of ``values`` reduced per cell over the states in ``mask``;
    cells with no such state are NaN."""
    table = graph.table()
    xs, ys = table[mask, 0], table[mask, 1]
    v = np.asarray(values, np.float64)[mask]
    h, w = shape[0], shape[1]
    grid = np.full((h, w), np.nan)
    if reduce == "sum":
        grid[:] = 0.0
        np.add.at(grid, (ys, xs), v)
        grid[grid == 0] = np.nan
    elif reduce == "max":
        flat = np.full(h * w, -np.inf)
        np.maximum.at(flat, ys * w + xs, v)
        grid = np.where(np.isfinite(flat), flat, np.nan).reshape(h, w)
    else:
        raise ValueError(f"reduce={reduce!r}: allowed max, sum")
    return grid


def grid_figure(
    graph: StateGraph,
    values: np.ndarray,
    world: WorldMap,
    *,
    title: str,
    reduce: str = "max",
    log_scale: bool = False,
    label: str = "",
) -> Figure:
    """One heatmap panel per ``has_key`` value; the world drawn as :class:`WorldMap` says,
    unreachable cells blank."""
    panels = _panels(graph)
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 4), squeeze=False)
    grids = [cell_grid(graph, values, m, world.shape, reduce) for _, m in panels]
    finite = np.concatenate([g[np.isfinite(g)] for g in grids] or [np.zeros(1)])
    lo, hi = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    norm: Any = None
    if log_scale and finite.size and finite.max() > 0:
        norm = matplotlib.colors.LogNorm(vmin=max(finite[finite > 0].min(), 1e-12), vmax=hi)
    # transparent: the walls drawn below stay visible
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad=(1, 1, 1, 0))
    image = None
    for ax, (name, _), grid in zip(axes[0], panels, grids, strict=True):
        world.draw_under(ax)
        kwargs = {"norm": norm} if norm is not None else {"vmin": lo, "vmax": hi}
        image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, **kwargs)
        world.draw_over(ax)
        ax.set_title(name)
        ax.set_xticks([])
        ax.set_yticks([])
    if image is not None:
        fig.colorbar(image, ax=list(axes[0]), shrink=0.8, label=label)
    fig.suptitle(title)
    return fig


def visits_array(graph: StateGraph, visits: Mapping[tuple[int, ...], int]) -> np.ndarray:
    """Visit counts in the graph's state order (states outside the graph are dropped)."""
    counts = np.zeros(graph.n_states)
    for state, n in visits.items():
        i = graph.index.get(tuple(state))
        if i is not None:
            counts[i] = n
    return counts


def save_figure(fig: Figure, path: Path) -> None:
    """Write a PNG (to a temporary name first, so a kill never leaves half an image)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    tmp.replace(path)
