"""docs/RESULTS.md's tables, rebuilt from committed data.

Each table is a block of docs/RESULTS.md between ``<!-- tables.py: NAME -->`` and
``<!-- end: NAME -->``. A success table is made from the CSV records of
benchmarks/results/records/ (`benchmarks/records.py` writes them from run folders) by `lash
evaluate`'s own table code, so a block is what `lash evaluate` prints for those runs; a speed,
memory, coverage or Laplacian table from its benchmark's JSON (`bench_tables.py`).

    python benchmarks/tables.py            # print every table
    python benchmarks/tables.py --check    # exit 1 if a block of docs/RESULTS.md differs
    python benchmarks/tables.py --write    # rewrite the blocks of docs/RESULTS.md
"""

from __future__ import annotations

import argparse
import ast
import csv
import difflib
import json
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from lash_cli.report import paired, suite
from lash_cli.report import table as tab
from lash_cli.report.collect import RunRecord

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_tables import BENCH_TABLES  # noqa: E402
from records import RESULT_FIELDS, TASK_FIELDS  # noqa: E402  (the writer of the records read here)

ROOT = Path(__file__).resolve().parent.parent
RECORDS = ROOT / "benchmarks" / "results" / "records"
DOC = ROOT / "docs" / "RESULTS.md"
BLOCK = re.compile(
    r"<!-- tables.py: (?P<name>[\w-]+) -->\n(?P<body>.*?)<!-- end: (?P=name) -->", re.S
)


@dataclass(frozen=True)
class Spec:
    """One table: the records it is made of, the rows kept, and evaluate's options.
    ``variant`` names what a record's run varied that its record does not carry (a baseline's
    setting, a discovery budget): a ``variant`` column, grouped by like a ``group_by`` key."""

    records: tuple[str, ...]
    keep: Callable[[dict[str, str]], bool] = lambda row: True
    pooled: bool = False
    group_by: tuple[str, ...] = ()
    variant: Callable[[str, dict[str, str]], str] | None = None  # (records file, row) → name
    paired: str | None = None  # evaluate's paired=: each row against this one, run by run
    suite: str | None = None  # evaluate's suite=: every task of a world, discovery paid once

    @property
    def columns(self) -> tuple[str, ...]:
        return (*self.group_by, "variant") if self.variant else self.group_by


# the discovery budgets of the front: explore_steps and skills.steps per level, and levels
FRONT = {
    "l1_x025": "1 level, 0.25× steps",
    "l3_x025": "3 levels, 0.25× steps",
    "l1_x1": "1 level, 1× steps",
    "l3_x1": "3 levels, 1× steps (default)",
}


# the task critic's target of each doorkey16_grid solve records file (the default's: the rest)
GRID_TARGETS = {
    "doorkey16_grid_gamma095.csv": "agent.gamma=0.95",
    "doorkey16_grid_clip.csv": "agent.clip_targets=true",
    "doorkey16_grid_consistent.csv": "agent.operator=consistent",
    "doorkey16_grid_consistent_clip.csv": "agent.operator=consistent, clip_targets=true",
}

# the deep path's doorkey16_grid LaSH runs of seeds 6-9, made later than seeds 0-5
GRID_DEEP_LATER = ("doorkey16_grid_deep_seeds67.csv", "doorkey16_grid_deep_seeds89.csv")


def _grid_target(name: str, row: dict[str, str]) -> str:
    """A LaSH row's task target, by its records file (later seeds in ``<file>_seeds*.csv``)."""
    if row["method"] != "lash":
        return ""
    return GRID_TARGETS.get(re.sub(r"_seeds\w+\.csv$", ".csv", name), "Bellman target (default)")


# each discovery-budget front's records file: (LaSH's discovery and what its solve varied, the
# baselines' total budget)
FRONT_FILES = {
    "doorkey16_grid_deep.csv": ("3 levels, 1× steps", "total of 3 levels, 1×"),
    "doorkey16_grid_deep_seeds67.csv": ("3 levels, 1× steps", ""),
    "doorkey16_grid_deep_seeds89.csv": ("3 levels, 1× steps", ""),
    "doorkey16_grid_deep_dqn_total_seeds6to9.csv": ("", "total of 3 levels, 1×"),
    "doorkey16_grid_total.csv": ("3 levels, 1× steps", "total of 3 levels, 1×"),
    "doorkey16_grid_front.csv": ("1 level, 0.25× steps", "total of 1 level, 0.25×"),
    "doorkey16_grid_front_consistent.csv": ("1 level, 0.25× steps, agent.operator=consistent", ""),
    "doorkey16_grid_front01.csv": ("1 level, 0.1× steps", "total of 1 level, 0.1×"),
    "doorkey16_egocentric_front.csv": ("1 level, 0.25× steps", "total of 1 level, 0.25×"),
    "doorkey16_egocentric_front_width.csv": ("1 level, 0.25× steps, solve.latent.cell=0.0625", ""),
    "presets_keycorridor_s3r3_deep.csv": ("3 levels, 1× steps", ""),
    "keycorridor_s3r3_front.csv": ("1 level, 0.25× steps", "total of 1 level, 0.25×"),
    "keycorridor_s3r3_front_rnd_dceo.csv": ("1 level, 0.25× steps", "total of 1 level, 0.25×"),
    "doorkey16_grid_mixed.csv": ("1 level, 0.25× steps", ""),
}


def _lash_variant(name: str, row: dict[str, str], deep: str) -> str:
    """A LaSH row's discovery: the deep path's records files (named ``<deep>*.csv``: later
    seeds may come in their own file), or the defaults' tables."""
    if row["method"] != "lash":
        return ""
    deep_path = "explorer=latent, skills.learner=timed (no table)"
    return deep_path if name.startswith(deep) else "defaults (tables)"


def _front_variant(name: str, row: dict[str, str]) -> str:
    """A front's budget: LaSH's discovery (any ``lash*`` method), or the baselines' total."""
    return FRONT_FILES[name][not row["method"].startswith("lash")]


def _uniform(row: dict[str, str]) -> bool:
    """The task's ε-share uniform (``solve.explore=epsilon``; records from before it had one)."""
    return row.get("explore", "epsilon") == "epsilon"


def _keycorridor_variant(name: str, row: dict[str, str]) -> str:
    """KeyCorridor's DQN rows: the first records (their CPU not recorded), or the rerun with
    the processor it names; LaSH's rows by discovery."""
    if name == "presets_keycorridor_s3r3_dqn_rerun.csv":
        return f"rerun on {row['cpu']}"
    if row["method"] == "dqn":
        return "first records (CPU not recorded)"
    return _lash_variant(name, row, "presets_keycorridor_s3r3_deep")


TABLES: dict[str, Spec] = {
    "doorkey16_frontier": Spec(("doorkey16_frontier.csv",)),
    "doorkey16_grid_lash": Spec(("doorkey16_grid_lash.csv",)),
    # the same MDP and observation: the deep path against the defaults, DQN and RND at equal
    # total steps
    "doorkey16_grid_deep": Spec(
        (
            "doorkey16_grid_lash.csv",
            "doorkey16_grid_deep.csv",
            *GRID_DEEP_LATER,
            "doorkey16_grid_deep_dqn_total_seeds6to9.csv",
            "doorkey16_grid_total.csv",
        ),
        variant=lambda name, row: _lash_variant(name, row, "doorkey16_grid_deep"),
    ),
    # the deep path's discovery budget from the grid: 3 levels at 1x against 1 level at 0.25x
    # (and its solve with the consistent operator) and 0.1x, each beside the baselines given
    # its total
    "doorkey16_grid_front": Spec(
        (
            "doorkey16_grid_deep.csv",
            *GRID_DEEP_LATER,
            "doorkey16_grid_deep_dqn_total_seeds6to9.csv",
            "doorkey16_grid_total.csv",
            "doorkey16_grid_front.csv",
            "doorkey16_grid_front_consistent.csv",
            "doorkey16_grid_front01.csv",
        ),
        keep=_uniform,
        variant=_front_variant,
        paired="LaSH 1-level (variant=1 level, 0.25× steps)",
    ),
    # the same DAGs with the task's ε-share directed (solve.explore=latent) and its control
    # without DAG and Laplacian (baseline=latent), every row against the latent ε-share's
    "doorkey16_grid_directed": Spec(
        ("doorkey16_grid_front.csv",),
        variant=_front_variant,
        paired="LaSH 1-level, latent task exploration (variant=1 level, 0.25× steps)",
    ),
    # the same DAGs made afresh (identical to the front's) with half of the task's ε-share
    # uniform (solve.uniform_share=0.5), beside the uniform and directed ε-shares and the
    # control baseline=latent, every row against the mixed one
    "doorkey16_grid_mixed": Spec(
        ("doorkey16_grid_front.csv", "doorkey16_grid_mixed.csv"),
        keep=lambda row: row["method"] in ("lash", "latent"),
        variant=_front_variant,
        paired="LaSH 1-level, latent task exploration (50% uniform) (variant=1 level, 0.25× steps)",
    ),
    # the front's DAGs of seeds 0-4 on every task of their world (key, door, goal), LaSH with
    # the uniform and the half-uniform ε-share against the control baseline=latent at each
    # task's budget: per task, and the tasks together with the DAG's discovery paid once
    "doorkey16_grid_tasks": Spec(
        ("doorkey16_grid_front.csv", "doorkey16_grid_mixed.csv", "doorkey16_grid_tasks.csv"),
        keep=lambda row: (
            row["path"].split("/")[1] in ("lash", "lash_latent_mixed", "latent")
            and int(row["seed"]) < 5
        ),
        paired="first",
        suite="first",
    ),
    # the deep path's 3-level DAGs of seeds 6-9 on every task of their world, against the
    # control baseline=latent at each task's budget, discovery paid once
    "doorkey16_grid_tasks_deep": Spec(
        (*GRID_DEEP_LATER, "doorkey16_grid_tasks_deep.csv"),
        paired="first",
        suite="first",
    ),
    # the task critic's target on the same DAGs: the default Bellman target against the
    # consistent operator, clipped targets and a shorter discount (agent.*), beside DQN
    "doorkey16_grid_task_target": Spec(
        (
            "doorkey16_grid_deep.csv",
            *GRID_DEEP_LATER,
            "doorkey16_grid_deep_dqn_total_seeds6to9.csv",
            "doorkey16_grid_gamma095.csv",
            "doorkey16_grid_clip.csv",
            "doorkey16_grid_consistent.csv",
            "doorkey16_grid_consistent_seeds6to9.csv",
            "doorkey16_grid_consistent_clip.csv",
            "doorkey16_grid_consistent_clip_seeds6to9.csv",
        ),
        variant=_grid_target,
    ),
    # the same on the defaults' DAGs (tables) for doorkey16_goal over layouts, pooled
    "doorkey16_goal_task_target": Spec(
        (
            "doorkey16_goal_task_target_bellman.csv",
            "doorkey16_goal_task_target_consistent.csv",
            "doorkey16_goal_task_target_clip.csv",
        ),
        pooled=True,
        variant=lambda name, row: {
            "doorkey16_goal_task_target_consistent.csv": "agent.operator=consistent",
            "doorkey16_goal_task_target_clip.csv": "agent.clip_targets=true",
        }.get(name, "Bellman target (default)"),
    ),
    # the control: DQN with the consistent operator where DQN finds the reward and loses it
    "keycorridor_dqn_task_target": Spec(
        ("keycorridor_dqn_task_target_bellman.csv", "keycorridor_dqn_task_target_consistent.csv"),
        variant=lambda name, row: (
            "agent.operator=consistent" if "consistent" in name else "Bellman target (default)"
        ),
    ),
    "lavacrossing_s9n1": Spec(
        (
            "presets_lavacrossing_s9n1.csv",
            "presets_lavacrossing_s9n1_dqn_total.csv",
            "presets_lavacrossing_s9n1_total.csv",
        )
    ),
    "keycorridor_s3r3": Spec(
        (
            "presets_keycorridor_s3r3.csv",
            "presets_keycorridor_s3r3_deep.csv",
            "presets_keycorridor_s3r3_rnd_dceo.csv",
            "presets_keycorridor_s3r3_dqn_total.csv",
            "presets_keycorridor_s3r3_total.csv",
            "presets_keycorridor_s3r3_total_seeds34.csv",
            "presets_keycorridor_s3r3_dqn_rerun.csv",
        ),
        variant=_keycorridor_variant,
    ),
    # the grid front's discovery budget on KeyCorridor: one level at 0.25× steps against the
    # deep path's three levels at 1×, beside the baselines given its total
    "keycorridor_s3r3_front": Spec(
        (
            "presets_keycorridor_s3r3_deep.csv",
            "keycorridor_s3r3_front.csv",
            "keycorridor_s3r3_front_rnd_dceo.csv",
        ),
        variant=_front_variant,
        paired="LaSH 1-level (variant=1 level, 0.25× steps)",
    ),
    "unlockpickup": Spec(
        (
            "presets_unlockpickup.csv",
            "presets_unlockpickup_rnd_dceo.csv",
            "presets_unlockpickup_dqn_total.csv",
            "presets_unlockpickup_total.csv",
            "presets_frontier.csv",
        ),
        keep=lambda row: row["id"] == "MiniGrid-UnlockPickup-v0",
    ),
    "obstructedmaze_1dl": Spec(
        (
            "presets_obstructedmaze_1dl.csv",
            "presets_obstructedmaze_1dl_rnd_dceo.csv",
            "presets_obstructedmaze_1dl_dqn_total.csv",
            "presets_obstructedmaze_1dl_total.csv",
            "presets_obstructedmaze_1dl_total_seeds24.csv",
        )
    ),
    "multiroom_n4s5": Spec(
        (
            "presets_multiroom_n4s5.csv",
            "presets_multiroom_n4s5_deep.csv",
            "presets_multiroom_n4s5_deep_seeds34.csv",
            "presets_multiroom_n4s5_rnd_dceo.csv",
            "presets_multiroom_n4s5_dqn_total.csv",
            "presets_multiroom_n4s5_total.csv",
            "presets_multiroom_n4s5_total_seeds12.csv",
            "presets_multiroom_n4s5_total_seeds34.csv",
            "presets_multiroom_n4s5_dceo_total.csv",
            "presets_multiroom_n4s5_dceo_total_seed1.csv",
            "presets_multiroom_n4s5_dceo_total_seeds23.csv",
            "presets_multiroom_n4s5_dceo_total_seed4.csv",
            "presets_frontier.csv",
        ),
        keep=lambda row: row["id"] == "MiniGrid-MultiRoom-N4-S5-v1",
        variant=lambda name, row: _lash_variant(name, row, "presets_multiroom_n4s5_deep"),
    ),
    "doorkey8_layouts": Spec(("doorkey8_layouts.csv",)),
    "doorkey16_lash_defaults": Spec(("doorkey16_lash_defaults.csv",)),
    # DoorKey-16 over layouts 0-4: layout 0's LaSH and frontier rows are the first seeds of
    # their 10-seed records, so every layout has the same seeds
    # the task phase on the defaults' DAGs over layouts 0-4: DQN or a plan on the recorded
    # outcomes, the ε-share uniform or the frontier's, and both without skills (the control)
    "doorkey16_goal_task_policy": Spec(
        ("doorkey16_goal_task_policy.csv",), pooled=True, paired="first"
    ),
    "doorkey16_layouts": Spec(
        (
            "doorkey16_lash_defaults.csv",
            "doorkey16_frontier.csv",
            "doorkey16_layouts.csv",
            "doorkey16_layouts_rnd.csv",
            "doorkey16_layouts_dqn_seeds23.csv",
            "doorkey16_layouts_dceo_seeds23.csv",
            "doorkey16_layouts_rnd_seeds12.csv",
            "doorkey16_layouts_rnd_seeds23.csv",
        ),
        keep=lambda row: int(row["seed"]) < 4 and row["method"] != "lash_random_walk",
        pooled=True,
        paired="first",
    ),
    "doorkey16_layouts_each": Spec(
        ("doorkey16_lash_defaults.csv", "doorkey16_frontier.csv", "doorkey16_layouts.csv"),
        keep=lambda row: (
            int(row["seed"]) < 4
            and row["method"] in ("lash", "frontier", "random")
            and row["levels"] in ("3", "0", "")
        ),
        pooled=True,
        group_by=("env.layout_seed",),
    ),
    "dceo_batching": Spec(
        ("dceo_batching1.csv", "doorkey16_layouts.csv"),
        keep=lambda row: (
            row["method"] == "dceo" and row["layout_seed"] == "0" and row["task"] == "open_door"
        ),
        variant=lambda name, row: (
            "batching=1, 2×256 encoder"
            if name == "dceo_batching1.csv"
            else "batching=4, 2×128 (default)"
        ),
    ),
    "paper_doorkey": Spec(
        ("paper_doorkey.csv", "doorkey16_lash_defaults.csv", "doorkey16_layouts.csv"),
        keep=lambda row: (
            int(row["seed"]) < 2
            and row["layout_seed"] == "0"
            and row["method"] in ("lash", "lash_l1", "dceo", "random", "dqn")
        ),
        variant=lambda name, row: (
            "paper protocol"
            if name == "paper_doorkey.csv"
            else "defaults"
            if row["method"].startswith("lash")
            else ""
        ),
    ),
    "doorkey16_front": Spec(
        ("doorkey16_front.csv", "doorkey16_layouts.csv", "doorkey16_frontier.csv"),
        keep=lambda row: int(row["seed"]) < 2 and row["layout_seed"] == "0",
        variant=lambda name, row: (
            FRONT.get(row["path"].split("/")[0], "") if name == "doorkey16_front.csv" else ""
        ),
    ),
    # discovery's explorer on layout 0, seeds 0-1: the default (frontier) against the uniform
    # walk and explorer=latent (and latent's first version, uniform at level 1; and with the
    # DQN skill learner: discovery with no table keyed by observation)
    "doorkey16_explorers": Spec(
        (
            "doorkey16_explorer_random.csv",
            "doorkey16_explorer_latent.csv",
            "doorkey16_explorer_latent_uniform1.csv",
            "doorkey16_explorer_latent_dqn.csv",
            "doorkey16_lash_defaults.csv",
        ),
        keep=lambda row: int(row["seed"]) < 2 and row["method"] == "lash" and row["levels"] == "3",
        variant=lambda name, row: {
            "doorkey16_explorer_random.csv": "explorer=random",
            "doorkey16_explorer_latent.csv": "explorer=latent",
            "doorkey16_explorer_latent_uniform1.csv": "explorer=latent, uniform at level 1",
            "doorkey16_explorer_latent_dqn.csv": "explorer=latent, DQN skills (no table)",
        }.get(name, "explorer=frontier (default)"),
    ),
    # discovery's explorer over layouts 0-4, seeds 0-1 each: the default (frontier, first, the
    # paired reference) against the uniform walk, Alg. 2's greedy chaining and explorer=latent
    "doorkey16_explorers_layouts": Spec(
        (
            "doorkey16_lash_defaults.csv",
            "doorkey16_layouts.csv",
            "doorkey16_explorer_random.csv",
            "doorkey16_explorer_random_layouts.csv",
            "doorkey16_explorer_greedy_layouts.csv",
            "doorkey16_explorer_latent.csv",
            "doorkey16_explorer_latent_layouts.csv",
            "doorkey16_explorer_latent_layouts_seed1.csv",
        ),
        keep=lambda row: int(row["seed"]) < 2 and row["method"] == "lash" and row["levels"] == "3",
        pooled=True,
        variant=lambda name, row: (
            f"explorer={row['explorer']}" if "explorer" in name else "explorer=frontier (default)"
        ),
        paired="first",
    ),
    # the deep path on layout 0, 10 seeds: nothing keyed by observation in discovery
    # (explorer=latent, skills.learner=timed), beside the defaults and layout 0's baselines
    "doorkey16_deep": Spec(
        (
            "doorkey16_deep.csv",
            "doorkey16_deep_unit.csv",
            "doorkey16_lash_defaults.csv",
            "doorkey16_frontier.csv",
            "doorkey16_layouts.csv",
            "doorkey16_layouts_rnd.csv",
        ),
        keep=lambda row: (
            row["layout_seed"] == "0"
            and row["levels"] in ("3", "0", "")
            and row["method"] != "lash_random_walk"
        ),
        variant=lambda name, row: (
            "explorer=latent, skills.learner=timed, reward per step (no table)"
            if name == "doorkey16_deep.csv"
            else "explorer=latent, skills.learner=timed, reward per decision (no table)"
            if name == "doorkey16_deep_unit.csv"
            else "defaults (tables)"
            if row["method"] == "lash"
            else ""
        ),
    ),
    # doorkey16_grid's MDP through the egocentric view (aliased): the deep path against the
    # defaults (tables keyed by the view) and the baselines on the same view
    "doorkey16_egocentric": Spec(
        (
            "doorkey16_egocentric.csv",
            "doorkey16_egocentric_tables.csv",
            "doorkey16_egocentric_random_explorer.csv",
            "doorkey16_egocentric_unit.csv",
        ),
        variant=lambda name, row: (
            f"explorer={row['explorer']}, skills.learner={row['learner']}"
            + (f", skills.reward_unit={row['reward_unit']}" if row.get("reward_unit") else "")
            if row["method"] == "lash"
            else ""
        ),
    ),
    # the grid front's discovery budget through the egocentric view: one level at 0.25× steps
    # beside the random walk over its DAG and the baselines given its total
    "doorkey16_egocentric_front": Spec(
        ("doorkey16_egocentric_front.csv",),
        keep=_uniform,
        variant=_front_variant,
        paired="LaSH 1-level (variant=1 level, 0.25× steps)",
    ),
    # the same DAGs with the task's ε-share directed (solve.explore=latent, =frontier) and the
    # controls without skills (over the primitives) or without DAG and Laplacian
    # (baseline=latent), every row against the latent ε-share's
    "doorkey16_egocentric_directed": Spec(
        ("doorkey16_egocentric_front.csv", "doorkey16_egocentric_front_width.csv"),
        keep=lambda row: row["method"] != "lash_random_walk",
        variant=_front_variant,
        paired="LaSH 1-level, latent task exploration (variant=1 level, 0.25× steps)",
    ),
    "doorkey16_hierarchy_layouts": Spec(
        ("doorkey16_hierarchy_layouts.csv", "doorkey16_lash_defaults.csv", "doorkey16_layouts.csv"),
        keep=lambda row: int(row["seed"]) < 2 and row["method"] == "lash" and row["levels"] == "3",
        pooled=True,
        paired="first",
    ),
    # the purpose ablation on the deep path (layout 0): the Laplacian, random and
    # position-only purposes, run together here, beside the Laplacian's 10-seed first records
    "doorkey16_deep_purpose": Spec(
        ("doorkey16_deep_purpose.csv", "doorkey16_deep_unit.csv"),
        keep=lambda row: row["layout_seed"] == "0",
        variant=lambda name, row: (
            f"on {row['cpu']}"
            if name == "doorkey16_deep_purpose.csv"
            else "first records (CPU not recorded)"
        ),
    ),
    # the same deep path on layouts 0-4, seeds 0-1 each: the Laplacian against random and
    # position-only purposes
    "doorkey16_deep_purpose_layouts": Spec(
        ("doorkey16_deep_purpose.csv",),
        keep=lambda row: int(row["seed"]) < 2,
        pooled=True,
        paired="first",
    ),
    "doorkey16_purpose_layouts": Spec(
        (
            "doorkey16_purpose_ablation_layouts.csv",
            "doorkey16_purpose_ablation.csv",
            "doorkey16_layouts.csv",
            "doorkey16_lash_defaults.csv",
        ),
        keep=lambda row: int(row["seed"]) < 2 and row["method"] == "lash" and row["levels"] == "3",
        pooled=True,
        paired="first",
    ),
}


def _value(text: str) -> Any:
    """A CSV cell back to the metrics.json value it was written from."""
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def metrics(row: dict[str, str]) -> dict[str, Any]:
    """The part of a run's metrics.json that `lash evaluate`'s table reads."""
    v = {k: _value(x) for k, x in row.items()}
    env = {k: v.get(k) for k in ("id", "size", "layout_seed", "max_steps", "task", "layout_range")}
    env.update(name=v["env"], obs=v.get("obs") or "compact")
    first = v["first_success_step"]
    discovery = {k: v[k] for k in ("purpose", "hierarchy") if v.get(k) is not None}
    return {
        **{k: v[k] for k in ("command", "method", "levels", "actions", "seed", "budget")},
        **{k: v[k] for k in RESULT_FIELDS},
        **{k: v[k] for k in TASK_FIELDS if v.get(k) is not None},
        "env": env,
        "first_success_step_total": None if first is None else first + v["pretrain_env_steps"],
        "equal_total": {"discovery_env_steps": v["equal_total_steps"]}
        if v.get("equal_total_steps") is not None
        else None,
        "discovery": discovery or None,
    }


def read(spec: Spec) -> list[RunRecord]:
    records = []
    for name in spec.records:
        if not (RECORDS / name).is_file():
            sys.exit(f"{RECORDS / name} is missing: write it with benchmarks/records.py <runs>")
        with (RECORDS / name).open() as f:
            for row in csv.DictReader(f):
                if spec.keep(row):
                    m = metrics(row)
                    if spec.variant:
                        m["variant"] = spec.variant(name, row)
                    records.append(RunRecord(Path(name) / row["path"], m))
    return records


def summarize_spec(spec: Spec) -> list[dict[str, Any]]:
    """The table's rows, as `lash evaluate` makes them (defaults: bootstrap seed 0)."""
    rows = tab.summarize(read(spec), spec.columns, pooled=spec.pooled)
    return tab.sort_rows(rows, "env")


def render(spec: Spec) -> str:
    rows = summarize_spec(spec)
    lines: list[str] = []
    for env in dict.fromkeys(r["env"] for r in rows):
        part = [r for r in rows if r["env"] == env]
        h = tab.headers(spec.columns)
        lines += [f"#### {env} (task budget {part[0]['budget']:,} env steps)", ""]
        lines += ["| " + " | ".join(h) + " |", "|" + "---|" * len(h)]
        lines += ["| " + " | ".join(c) + " |" for c in tab.display_rows(part, spec.columns)]
        lines.append("")
    if spec.paired:
        compared = paired.compare(read(spec), spec.paired, spec.columns, spec.pooled)
        lines.append(paired.to_markdown(compared, level="####"))
    if spec.suite:
        together = suite.summarize(read(spec), spec.suite, spec.columns, spec.pooled)
        lines.append(suite.to_markdown(*together, level="####"))
    return "\n".join(lines)


def random_walk_presets() -> str:
    """Per preset: the random walk's seeds and median (benchmarks/random_walk.py's JSON) beside
    the frontier explorer's, from its records through `lash evaluate`'s table."""
    frontier = {r["env"].split(" ")[0]: r for r in summarize_spec(Spec(("presets_frontier.csv",)))}
    lines = [
        "| preset | random walk: seeds that succeed | median first success (task steps) "
        "| frontier explorer: seeds | median first success [95% CI] |",
        "|---|---|---|---|---|",
    ]
    for r in json.loads((ROOT / "benchmarks" / "results" / "random_walk.json").read_text())["rows"]:
        env_id = OmegaConf.load(ROOT / "conf" / "experiment" / f"{r['preset']}.yaml").env.get("id")
        walk = f"{round(r['success_share'] * r['seeds'])}/{r['seeds']}"
        cells = [f"`{r['preset']}`", walk, f"{r['median_first_success']:,.0f}"]
        f = frontier.get(env_id)
        if f is None:
            cells += ["not run", ""]
        else:
            median = tab.display_rows([f], ())[0][tab.headers(()).index("median steps [95% CI]")]
            cells += [f"{f['successes']}/{f['runs']}", median]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def blocks(doc: str) -> dict[str, str]:
    return {m["name"]: m["body"] for m in BLOCK.finditer(doc)}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="compare with the doc's blocks")
    mode.add_argument("--write", action="store_true", help="rewrite the doc's blocks")
    p.add_argument("--doc", type=Path, default=DOC)
    args = p.parse_args()
    tables = {name: render(spec) for name, spec in TABLES.items()}
    tables.update({name: make() for name, make in BENCH_TABLES.items()})
    tables["random_walk_presets"] = random_walk_presets()
    if not (args.check or args.write):
        for name, text in tables.items():
            print(f"<!-- tables.py: {name} -->\n{text}<!-- end: {name} -->\n")
        return 0
    doc = args.doc.read_text()
    found = blocks(doc)
    unknown = sorted(set(found) - set(tables))
    if unknown:
        print(f"{args.doc}: blocks with no table in tables.py: {', '.join(unknown)}")
        return 1
    if args.write:
        new = BLOCK.sub(
            lambda m: (
                f"<!-- tables.py: {m['name']} -->\n{tables[m['name']]}<!-- end: {m['name']} -->"
            ),
            doc,
        )
        args.doc.write_text(new)
        missing = sorted(set(tables) - set(found))
        print(f"rewrote {len(found)} blocks" + (f"; not in the doc: {missing}" if missing else ""))
        return 0
    bad = 0
    for name, text in tables.items():
        if name not in found:
            print(f"{args.doc}: no block for table {name!r}")
            bad += 1
        elif found[name] != text:
            bad += 1
            print(f"{args.doc}: table {name!r} differs from its records:")
            sys.stdout.writelines(
                difflib.unified_diff(
                    found[name].splitlines(True), text.splitlines(True), "doc", "records"
                )
            )
    print(f"{len(tables) - bad} of {len(tables)} tables equal their records")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
