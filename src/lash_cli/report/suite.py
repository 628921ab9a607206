"""Tasks of one world together. A reward-free DAG is discovered once and serves every task of its
world, where a baseline learns each task from nothing, so over a suite of tasks LaSH's cost
counts the DAG's discovery steps once. Per row and (layout, seed): the task steps to the first
success of every task of the world, summed, and that sum with the discovery steps added once;
each row against a reference row seed by seed, with a sign test as in the paired table."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from lash_cli.core.errors import ConfigError
from lash_cli.report import paired as pair
from lash_cli.report import table as tab
from lash_cli.report.collect import RunRecord

HEADERS = (
    "method",
    "seeds",
    "tasks",
    "every task solved",
    "task steps summed: median",
    "with discovery once: median",
    "final success, mean of tasks",
)
PAIRED_HEADERS = (
    "method",
    "against",
    "seeds",
    "with discovery once: sooner / later / tied, p",
    "task steps alone: sooner / later / tied, p",
)

Runs = dict[tuple[Any, Any], dict[str, dict[str, Any]]]  # (layout, seed) → task → metrics


def _discovery(label: str, key: tuple[Any, Any], runs: dict[str, dict[str, Any]]) -> float:
    """The discovery steps of the one DAG a seed's tasks used (none for a baseline); a seed whose
    tasks used two DAGs is refused, since each would have to be paid for."""
    dags = {
        m.get("dag") or m["pretrain_env_steps"]: float(m["pretrain_env_steps"])
        for m in runs.values()
        if m.get("pretrain_env_steps")
    }
    if len(dags) > 1:
        raise ConfigError(
            f"suite: row {label!r} used {len(dags)} DAGs at layout {key[0]} seed {key[1]} "
            f"({', '.join(map(str, dags))}); a suite counts one DAG's discovery once: solve "
            "every task of a seed on the same DAG"
        )
    return next(iter(dags.values()), 0.0)


def _gather(
    records: Sequence[RunRecord], group_by: Sequence[str], pooled: bool
) -> tuple[dict[str, dict[str, Runs]], dict[str, set[str]], dict[str, tuple[int, int, str]]]:
    worlds: dict[str, dict[str, Runs]] = {}
    tasks: dict[str, set[str]] = {}
    order: dict[str, tuple[int, int, str]] = {}
    for r in records:
        if r.command not in ("solve", "baseline"):
            continue
        m = r.metrics
        world = tab.env_label(m, pooled, task=False)
        label = pair.row_label(tab.method_label(m), [tab.lookup(r, k) for k in group_by], group_by)
        task = str(m.get("env", {}).get("task"))
        key = (m.get("env", {}).get("layout_seed"), m.get("seed"))
        runs = worlds.setdefault(world, {}).setdefault(label, {}).setdefault(key, {})
        if task in runs:
            raise ConfigError(
                f"suite: row {label!r} has two runs of task {task} at layout {key[0]} seed "
                f"{key[1]} ({r.path}); add group_by keys that tell them apart"
            )
        runs[task] = m
        tasks.setdefault(world, set()).add(task)
        order[label] = (tab.method_rank(m), -(m.get("levels") or 0), label)
    return worlds, tasks, order


def summarize(
    records: Sequence[RunRecord],
    reference: str = "first",
    group_by: Sequence[str] = (),
    pooled: bool = False,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The suite's rows per world (seeds with a run of every task of the world only), and each
    row against ``reference`` (``first``: the world's first row in evaluate's order)."""
    worlds, tasks, order = _gather(records, group_by, pooled)
    labels = {label for rows in worlds.values() for label in rows}
    if reference != "first" and reference not in labels:
        raise ConfigError(
            f"suite={reference!r} is not a row of these runs: use first or one of "
            + ", ".join(repr(x) for x in sorted(labels))
        )
    rows, compared = [], []
    for world in sorted(worlds):
        costs: dict[str, dict[tuple[Any, Any], tuple[float, float]]] = {}
        for label in sorted(worlds[world], key=order.__getitem__):
            whole = {k: v for k, v in worlds[world][label].items() if set(v) == tasks[world]}
            if not whole:
                continue
            steps = {k: sum(pair.first_step(m) for m in v.values()) for k, v in whole.items()}
            costs[label] = {
                k: (steps[k], steps[k] + _discovery(label, k, v)) for k, v in whole.items()
            }
            finals = [m["final_success_rate"] for v in whole.values() for m in v.values()]
            rows.append(
                {
                    "env": world,
                    "method": label,
                    "tasks": sorted(tasks[world]),
                    "seeds": len(whole),
                    "solved": sum(math.isfinite(s) for s in steps.values()),
                    "steps_median": _median(list(steps.values())),
                    "total_median": _median([t for _, t in costs[label].values()]),
                    "final_success_rate": float(np.mean(finals)),
                }
            )
        if not costs:
            continue
        ref = min(costs, key=order.__getitem__) if reference == "first" else reference
        for label in costs:
            if label == ref or ref not in costs:
                continue
            shared = sorted(set(costs[label]) & set(costs[ref]), key=repr)
            total = pair.count([(costs[label][k][1], costs[ref][k][1]) for k in shared])
            alone = pair.count([(costs[label][k][0], costs[ref][k][0]) for k in shared])
            compared.append(
                {
                    "env": world,
                    "row": label,
                    "against": ref,
                    "seeds": len(shared),
                    "total": total,
                    "total_sign_p": pair.sign_test(total[0], total[1]),
                    "alone": alone,
                    "alone_sign_p": pair.sign_test(alone[0], alone[1]),
                }
            )
    return rows, compared


def _median(sums: list[float]) -> float | None:
    """A median over seeds; None (valid JSON, unlike infinity) when it falls on a seed that did
    not solve every task."""
    m = float(np.median(sums))
    return m if math.isfinite(m) else None


def _steps(v: float | None) -> str:
    return "not every task" if v is None else f"{v:,.0f}"


def _counts(c: Sequence[int], p: float | None) -> str:
    return f"{c[0]} / {c[1]} / {c[2]}, " + ("–" if p is None else f"{p:.3f}")


def display_rows(rows: Sequence[dict[str, Any]]) -> list[list[str]]:
    return [
        [
            r["method"],
            str(r["seeds"]),
            ", ".join(r["tasks"]),
            f"{r['solved']}/{r['seeds']}",
            _steps(r["steps_median"]),
            _steps(r["total_median"]),
            f"{r['final_success_rate']:.0%}",
        ]
        for r in rows
    ]


def display_paired(rows: Sequence[dict[str, Any]]) -> list[list[str]]:
    return [
        [
            r["row"],
            r["against"],
            str(r["seeds"]),
            _counts(r["total"], r["total_sign_p"]),
            _counts(r["alone"], r["alone_sign_p"]),
        ]
        for r in rows
    ]


def to_markdown(
    rows: Sequence[dict[str, Any]], compared: Sequence[dict[str, Any]], level: str = "###"
) -> str:
    lines = []
    for world in dict.fromkeys(r["env"] for r in rows):
        for title, headers, cells in (
            (
                "every task of the world",
                HEADERS,
                display_rows([r for r in rows if r["env"] == world]),
            ),
            (
                "every task of the world, paired by layout and seed",
                PAIRED_HEADERS,
                display_paired([r for r in compared if r["env"] == world]),
            ),
        ):
            if not cells:
                continue
            lines += [f"{level} {world}: {title}", ""]
            lines += ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
            lines += ["| " + " | ".join(c) + " |" for c in cells]
            lines.append("")
    return "\n".join(lines)
