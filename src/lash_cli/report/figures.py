"""Grid heatmaps of per-state quantities (values, visitation, eigenvectors), headless.

A state is drawn at its cell; on DoorKey the panels split by ``has_key`` and the other state
fields (direction, door) are reduced per cell: ``max`` for values, ``sum`` for counts."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # no display on clusters and CI; must precede pyplot

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from lash_cli.envs.graph import StateGraph  # noqa: E402


def _panels(graph: StateGraph) -> list[tuple[str, np.ndarray]]:
    """(title, boolean mask over states) per panel: split by what the agent carries."""
    for field, (empty, full) in (
        ("has_key", ("without key", "with key")),
        ("carrying", ("carrying nothing", "carrying an object")),
    ):
        if field in graph.fields:
            k = graph.table()[:, graph.fields.index(field)]
            if (k > 0).any():
                return [(empty, k == 0), (full, k > 0)]
    return [("", np.ones(graph.n_states, bool))]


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
    walls: np.ndarray,
    *,
    title: str,
    reduce: str = "max",
    log_scale: bool = False,
    label: str = "",
) -> Figure:
    """One heatmap panel per ``has_key`` value; walls in dark grey, unreachable cells blank."""
    panels = _panels(graph)
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 4), squeeze=False)
    grids = [cell_grid(graph, values, m, walls.shape, reduce) for _, m in panels]
    finite = np.concatenate([g[np.isfinite(g)] for g in grids] or [np.zeros(1)])
    lo, hi = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    norm: Any = None
    if log_scale and finite.size and finite.max() > 0:
        norm = matplotlib.colors.LogNorm(vmin=max(finite[finite > 0].min(), 1e-12), vmax=hi)
    cmap = matplotlib.colormaps["viridis"].copy()
    cmap.set_bad((1, 1, 1, 0))  # transparent: the walls drawn below stay visible
    image = None
    for ax, (name, _), grid in zip(axes[0], panels, grids, strict=True):
        ax.imshow(np.where(walls, 1.0, np.nan), cmap="Greys", vmin=0, vmax=1.4)
        kwargs = {"norm": norm} if norm is not None else {"vmin": lo, "vmax": hi}
        image = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, **kwargs)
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
