"""The per-run records behind a published table: one CSV row per finished task run.

Reads every metrics.json under the given folders (solve and baseline runs) and writes the fields
a success table is made of, small enough to commit beside the table; `benchmarks/tables.py`
renders docs/RESULTS.md's tables from them, the same tables `lash evaluate` gives on the run
folders.

    python benchmarks/records.py outputs/redesign --out benchmarks/results/redesign_doorkey16.csv
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

ENV_FIELDS = ("id", "obs", "size", "layout_seed", "max_steps", "task", "layout_range")
RUN_FIELDS = ("command", "method", "levels", "actions", "seed", "budget")
DISCOVERY_FIELDS = ("purpose", "hierarchy", "learner", "reward_unit", "explorer")
TASK_FIELDS = ("mode", "explore", "uniform_share")  # solve.* (absent before they existed)
RESULT_FIELDS = (
    "success",
    "first_success_step",
    "pretrain_env_steps",
    "final_success_rate",
    "final_mean_return",
)
FIELDS = (
    "path",
    *RUN_FIELDS[:4],
    "env",
    *ENV_FIELDS,
    *RUN_FIELDS[4:],
    *RESULT_FIELDS,
    "equal_total_steps",  # a baseline at equal total steps: the DAG's discovery steps it got
    *DISCOVERY_FIELDS,  # a solve run: how its DAG was discovered (the ablations' labels)
    *TASK_FIELDS,
    "latent_cells",  # the latent ε-share's cells reached (solve.explore=latent, baseline=latent)
    "wall_seconds",  # what the run cost (docs/cluster.md), on whatever else shared the cores
    "episodes",  # training episodes, and how many of them succeeded
    "successful_episodes",
    "cpu",  # the processor its numbers came from: a rerun repeats them on the same kind only
)


def record(path: Path, root: Path) -> dict | None:
    m = json.loads(path.read_text())
    if m.get("status") != "complete" or m.get("command") not in ("solve", "baseline"):
        return None
    env, total, found = m["env"], m.get("equal_total"), m.get("discovery") or {}
    return {
        "path": str(path.parent.relative_to(root)),
        **{k: m.get(k) for k in RUN_FIELDS},
        "env": env["name"],
        **{k: env.get(k) for k in ENV_FIELDS},
        **{k: m[k] for k in RESULT_FIELDS},
        "equal_total_steps": total["discovery_env_steps"] if total else None,
        **{k: found.get(k) for k in DISCOVERY_FIELDS},
        **{k: m.get(k) for k in TASK_FIELDS},
        "latent_cells": (m.get("latent_cells") or {}).get("cells"),
        "wall_seconds": round(m["wall_seconds"], 1) if "wall_seconds" in m else None,
        "episodes": m.get("episodes"),
        "successful_episodes": m.get("successful_episodes"),
        "cpu": m.get("cpu"),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("roots", nargs="+", type=Path)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    rows = []
    for root in args.roots:
        for path in sorted(root.rglob("metrics.json")):
            row = record(path, root)
            if row is not None:
                rows.append(row)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {len(rows)} runs to {args.out}")


if __name__ == "__main__":
    main()
