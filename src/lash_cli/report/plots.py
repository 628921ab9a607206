"""The figures of `lash evaluate`: eigenvectors per level (paper Fig. 2 left), random-walk and
policy visitation (Fig. 3 top, Fig. 5), skill policies (Fig. 6), learning curves (Fig. 2 right)
and success steps per method. Each function returns a matplotlib Figure."""

from __future__ import annotations

import csv
import warnings
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from lash_cli.config import defaults
from lash_cli.config.env import EnvConfig
from lash_cli.envs import StateGraph, build_world, enumerate_states, make_env, visited_states
from lash_cli.report.figures import WorldMap, _panels, cell_grid, plt, visits_array
from lash_cli.skills.dag import SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.explore import RandomExplorer, explore

ARROWS = {"right": (1, 0), "down": (0, 1), "left": (-1, 0), "up": (0, -1)}
LETTERS = {"pickup": "P", "drop": "D", "toggle": "U", "done": "X"}


def env_config(spec: Mapping[str, Any]) -> EnvConfig:
    return EnvConfig.from_spec(spec)


def world_map(cfg: EnvConfig) -> WorldMap:
    return WorldMap.of(build_world(cfg.replace(random_start=False), reward_free=True))


def figure_states(
    cfg: EnvConfig,
    csvs: Sequence[Path] = (),
    visits: Mapping[tuple[int, ...], int] | None = None,
) -> StateGraph:
    """The states a per-state figure draws: every reachable one where the world has at most
    quality.max_states, else those the CSVs list or a walk visited."""
    graph = enumerate_states(cfg, int(defaults("quality/default")["max_states"]))
    if graph is not None:
        return graph
    env = build_world(cfg, reward_free=True)
    n = len(env.state_fields)
    seen: dict[tuple[int, ...], int] = dict(visits or {})
    for path in csvs:
        with open(path) as f:
            reader = csv.reader(f)
            next(reader)
            for row in reader:
                seen.setdefault(tuple(int(v) for v in row[:n]), 1)
    return visited_states(env, seen)


def _heat_axes(n_rows: int, n_cols: int, size: float = 2.6) -> tuple[Figure, np.ndarray]:
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(size * n_cols, size * n_rows), squeeze=False)
    for ax in axes.flat:
        ax.set_xticks([])
        ax.set_yticks([])
    return fig, axes


def heat_rows(
    graph: StateGraph,
    world: WorldMap,
    rows: Sequence[tuple[str, np.ndarray]],
    *,
    reduce: str,
    title: str,
    log_scale: bool = False,
    cmap: str = "viridis",
) -> Figure:
    """One row per ``(name, values over states)``, one column per has_key panel; each row has
    its own colour scale."""
    import matplotlib

    panels = _panels(graph)
    fig, axes = _heat_axes(len(rows), len(panels))
    # transparent: the walls drawn below stay visible
    colormap = matplotlib.colormaps[cmap].with_extremes(bad=(1, 1, 1, 0))
    for i, (name, values) in enumerate(rows):
        grids = [cell_grid(graph, values, mask, world.shape, reduce) for _, mask in panels]
        finite = np.concatenate([g[np.isfinite(g)] for g in grids])
        kwargs: dict[str, Any] = {}
        if finite.size:
            if log_scale and finite.max() > 0:
                kwargs["norm"] = matplotlib.colors.LogNorm(
                    vmin=max(finite[finite > 0].min(), 1e-12), vmax=finite.max()
                )
            else:
                kwargs.update(vmin=finite.min(), vmax=finite.max())
        for j, ((panel, _), grid) in enumerate(zip(panels, grids, strict=True)):
            ax = axes[i, j]
            world.draw_under(ax)
            ax.imshow(np.ma.masked_invalid(grid), cmap=colormap, **kwargs)
            world.draw_over(ax)
            ax.set_title(f"{name}\n{panel}".strip(), fontsize=9)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return fig


def read_state_csv(path: Path, graph: StateGraph) -> dict[str, np.ndarray]:
    """Columns of a per-state CSV (eigenvectors.csv, visitation.csv) in graph order."""
    with open(path) as f:
        reader = csv.reader(f)
        header = next(reader)
        n_fields = len(graph.fields)
        columns: dict[str, np.ndarray] = {h: np.zeros(graph.n_states) for h in header[n_fields:]}
        for row in reader:
            i = graph.index.get(tuple(int(v) for v in row[:n_fields]))
            if i is None:
                continue
            for h, v in zip(header[n_fields:], row[n_fields:], strict=True):
                columns[h][i] = float(v)
    return columns


def eigenvector_figure(run: Path, spec: Mapping[str, Any], level: int) -> Figure | None:
    path = run / f"level_{level}" / "eigenvectors.csv"
    if not path.is_file():
        return None
    cfg = env_config(spec)
    graph = figure_states(cfg, [path])
    columns = read_state_csv(path, graph)
    rows = [(name, v) for name, v in columns.items() if name != "f1"]
    return heat_rows(
        graph,
        world_map(cfg),
        rows,
        reduce="max",
        title=f"level {level}: learned eigenvectors f2..fd",
        cmap="RdBu_r",
    )


def random_walk_visits(
    dag: SkillDAG, spec: Mapping[str, Any], levels: int, steps: int, seed: int
) -> Counter[tuple[int, ...]]:
    """Visits of a uniform random walk over primitives ∪ skills of levels 1..levels."""
    env = make_env(env_config(spec), reward_free=True, seed=seed)
    walker = Walker(env, dag.up_to(levels), max_node_steps=1000)
    explore(walker, RandomExplorer(), steps, np.random.default_rng(seed))
    return walker.visits


def walk_figure(dag: SkillDAG, spec: Mapping[str, Any], steps: int, seed: int) -> Figure:
    """Random walks with primitives only, after level 1 and after the last level, drawn over
    one set of states (all of them, or every state some walk visited)."""
    cfg = env_config(spec)
    levels = sorted({0, 1, dag.n_levels})
    walks = [random_walk_visits(dag, spec, lv, steps, seed) for lv in levels]
    graph = figure_states(cfg, visits=sum(walks, Counter()))
    rows = []
    for lv, visits in zip(levels, walks, strict=True):
        name = "primitives" if lv == 0 else f"after level {lv}"
        rows.append((f"{name}: {len(visits)} states", visits_array(graph, visits)))
    return heat_rows(
        graph,
        world_map(cfg),
        rows,
        reduce="sum",
        log_scale=True,
        title=f"random walks over the skill-augmented action space, {steps:,} steps",
    )


def skill_policy_figure(
    dag: SkillDAG, spec: Mapping[str, Any], level: int, csvs: Sequence[Path] = ()
) -> Figure:
    """Each skill of ``level`` as its greedy choice per cell (the most frequent over the states
    at the cell): arrows for directional moves, letters for interactions (P pickup, D drop,
    U toggle, X done; l, r, f: native turns and forward), a coloured dot per lower-level skill
    named in the legend. DoorKey panels split by has_key and show the door closed; other
    worlds split by what the agent carries."""
    cfg = env_config(spec)
    graph = figure_states(cfg, csvs)
    world = world_map(cfg)
    table = graph.table()
    skills = [s for s in dag.skills if s.level == level]
    panels = _panels(graph)
    door = graph.fields.index("door_open") if "door_open" in graph.fields else None
    arrows = ARROWS if cfg.actions == "directional" else {}
    lower = [s.node for s in dag.skills if s.level < level]
    palette = plt.get_cmap("tab10")
    colour = {node: palette(i % 10) for i, node in enumerate(lower)}
    used: set[int] = set()
    fig, axes = _heat_axes(len(skills), len(panels), size=3.0)
    for i, s in enumerate(skills):
        q = np.stack([dag.skill_q(s.node, o) for o in graph.obs])
        choice = q.argmax(1)
        for j, (panel, mask) in enumerate(panels):
            ax = axes[i, j]
            world.draw_under(ax)
            sel = mask & (table[:, door] == 0) if door is not None else mask
            cells: dict[tuple[int, int], list[int]] = {}
            for k in np.flatnonzero(sel):
                cells.setdefault((int(table[k, 0]), int(table[k, 1])), []).append(int(choice[k]))
            for (x, y), picks in cells.items():
                node = max(set(picks), key=picks.count)
                name = dag.node_name(node)
                if name in arrows:
                    dx, dy = arrows[name]
                    ax.arrow(
                        x - 0.3 * dx,
                        y - 0.3 * dy,
                        0.45 * dx,
                        0.45 * dy,
                        head_width=0.3,
                        head_length=0.2,
                        color="tab:blue",
                        lw=0.8,
                    )
                elif dag.is_primitive(node):
                    letter = LETTERS.get(name, name[:1])
                    ax.text(x, y, letter, ha="center", va="center", fontsize=7, color="black")
                else:
                    used.add(node)
                    ax.plot(x, y, marker="o", ms=5, color=colour[node], mec="white", mew=0.4)
            world.draw_over(ax)
            ax.set_title(f"{dag.node_name(s.node)}\n{panel}".strip(), fontsize=9)
    if used:
        handles = [
            Line2D([], [], ls="", marker="o", color=colour[n], label=dag.node_name(n))
            for n in sorted(used)
        ]
        fig.legend(handles=handles, loc="lower center", ncol=min(6, len(handles)), fontsize=8)
    fig.suptitle(f"level {level} skills: greedy choice per cell")
    fig.tight_layout(rect=(0, 0.04 if used else 0, 1, 1))
    return fig


def binned_returns(runs: Sequence[Mapping[str, Any]], budget: int, bins: int) -> np.ndarray:
    """Mean episodic return of each run in each of ``bins`` equal step bins: (runs, bins)."""
    edges = np.linspace(0, budget, bins + 1)
    out = np.full((len(runs), bins), np.nan)
    for i, m in enumerate(runs):
        step = np.asarray(m["curve"]["step"], np.float64)
        ret = np.asarray(m["curve"]["return"], np.float64)
        which = np.clip(np.searchsorted(edges, step, side="left") - 1, 0, bins - 1)
        for b in range(bins):
            sel = which == b
            if sel.any():
                out[i, b] = ret[sel].mean()
    return out


def curves_figure(
    groups: Mapping[str, Sequence[Mapping[str, Any]]], env: str, bins: int = 25
) -> Figure:
    """Mean episodic return over seeds per method, with a 95 % normal-approximation band."""
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for method, runs in groups.items():
        budget = int(max(m["budget"] for m in runs))
        y = binned_returns(runs, budget, bins)
        x = np.linspace(0, budget, bins + 1)[1:]
        n = np.sum(np.isfinite(y), 0)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # bins no run reached are NaN
            mean, std = np.nanmean(y, 0), np.nanstd(y, 0)
        half = 1.96 * std / np.sqrt(np.maximum(n, 1))
        ax.plot(x, mean, label=f"{method} ({len(runs)})")
        ax.fill_between(x, mean - half, mean + half, alpha=0.2)
    ax.set_xlabel("task env steps")
    ax.set_ylabel("episodic return")
    ax.set_title(env, fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def success_steps_figure(groups: Mapping[str, Sequence[Mapping[str, Any]]], env: str) -> Figure:
    """First-success steps per method: a box over the successful runs and every run as a dot
    (failed runs drawn at the budget, hollow)."""
    fig, ax = plt.subplots(figsize=(6, 0.6 + 0.5 * len(groups)))
    rng = np.random.default_rng(0)
    names = list(groups)
    for i, method in enumerate(names):
        runs = groups[method]
        ok = [m["first_success_step"] for m in runs if m["success"]]
        failed = [m["budget"] for m in runs if not m["success"]]
        if ok:
            ax.boxplot([ok], positions=[i], orientation="horizontal", widths=0.5, showfliers=False)
        ax.scatter(ok, i + rng.uniform(-0.15, 0.15, len(ok)), s=14, color="tab:blue", zorder=3)
        ax.scatter(
            failed,
            i + rng.uniform(-0.15, 0.15, len(failed)),
            s=14,
            facecolors="none",
            edgecolors="tab:red",
            zorder=3,
        )
    ax.set_yticks(range(len(names)), names, fontsize=8)
    ax.set_xlabel("task env steps to first success (hollow: no success within the budget)")
    ax.set_title(env, fontsize=10)
    fig.tight_layout()
    return fig


def success_by_total_figure(groups: Mapping[str, Sequence[Mapping[str, Any]]], env: str) -> Figure:
    """The equal-total-budget comparison at every budget: the share of a group's runs whose first
    success came within T env steps, discovery included, against T. Each curve stops where its
    shortest run's steps (discovery + task budget) end: beyond, success is not known."""
    fig, ax = plt.subplots(figsize=(6.4, 4))
    for label, runs in groups.items():
        end = min(m["budget"] + m["pretrain_env_steps"] for m in runs)
        start = min(m["pretrain_env_steps"] for m in runs)
        totals = np.sort([m["first_success_step_total"] for m in runs if m["success"]])
        reached = totals[totals <= end]
        xs = np.concatenate([[max(start, 1)], reached, [end]])
        ys = np.concatenate([[0], np.arange(1, len(reached) + 1), [len(reached)]])
        ax.step(xs, ys / len(runs), where="post", label=f"{label} ({len(runs)})")
    ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("total env steps T (discovery + task)")
    ax.set_ylabel("share of runs with a success within T")
    ax.set_title(env, fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def policy_visitation_figure(runs: Sequence[Any], env: str, method: str) -> Figure | None:
    """Visits of the final task policy (eval episodes), summed over the runs of one group."""
    paths = [r.path / "visitation.csv" for r in runs if (r.path / "visitation.csv").is_file()]
    if not paths:
        return None
    cfg = env_config(runs[0].metrics["env"])
    graph = figure_states(cfg, paths)
    total = np.zeros(graph.n_states)
    learning = np.zeros(graph.n_states)
    for p in paths:
        cols = read_state_csv(p, graph)
        total += cols["eval_visits"]
        learning += cols["train_visits"]
    return heat_rows(
        graph,
        world_map(cfg),
        [("while learning", learning), ("final policy", total)],
        reduce="sum",
        log_scale=True,
        title=f"{method}, {env}: visits over {len(paths)} run(s)",
    )
