"""Paired comparisons: two rows' runs on the same layout and seed share the layout's
difficulty (and, for two discovery variants, the level-1 walk and the task seed), so they are
compared run by run with a sign test, which can separate rows whose unpaired intervals
overlap."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from scipy import stats

from lash_cli.core.errors import ConfigError
from lash_cli.report import table as tab
from lash_cli.report.collect import RunRecord

HEADERS = (
    "against",
    "pairs",
    "first success sooner / later / tied",
    "sign test p",
    "with discovery: sooner / later / tied, p",
    "final success higher / lower / tied",
    "final success difference",
)


def row_label(method: str, values: Sequence[Any], group_by: Sequence[str]) -> str:
    """A success-table row's name: its method, then its group_by values."""
    extra = ", ".join(f"{k}={v}" for k, v in zip(group_by, values, strict=True))
    return f"{method} ({extra})" if extra else method


def first_step(m: dict[str, Any]) -> float:
    """A run's first success step; a run that never succeeded comes after every one that did."""
    return float(m["first_success_step"]) if m["success"] else math.inf


def _first_total(m: dict[str, Any]) -> float:
    """The same with the run's discovery steps counted (a DAG's, for LaSH): the comparison at
    equal total steps, where a baseline was given those steps too."""
    return float(m["first_success_step_total"]) if m["success"] else math.inf


def count(pairs: list[tuple[float, float]]) -> tuple[int, int, int]:
    """How many pairs (a, b) have a < b, a > b and a == b (two runs that never succeeded tie)."""
    return (
        sum(a < b for a, b in pairs),
        sum(a > b for a, b in pairs),
        sum(a == b for a, b in pairs),
    )


def sign_test(wins: int, losses: int) -> float | None:
    """Two-sided exact sign test over the pairs that are not tied."""
    n = wins + losses
    return float(stats.binomtest(wins, n, 0.5).pvalue) if n else None


def compare(
    records: Sequence[RunRecord],
    reference: str,
    group_by: Sequence[str] = (),
    pooled: bool = False,
) -> list[dict[str, Any]]:
    """Every row of each env's table against its ``reference`` row (``first``: the table's
    first row in evaluate's default order), over the (layout, seed) pairs both rows ran."""
    tables: dict[str, dict[str, dict[tuple[Any, Any], dict[str, Any]]]] = {}
    order: dict[str, dict[str, tuple[int, int, str]]] = {}
    for r in records:
        if r.command not in ("solve", "baseline"):
            continue
        m = r.metrics
        env = tab.env_label(m, pooled)
        label = row_label(tab.method_label(m), [tab.lookup(r, k) for k in group_by], group_by)
        runs = tables.setdefault(env, {}).setdefault(label, {})
        key = (m.get("env", {}).get("layout_seed"), m.get("seed"))
        if key in runs:
            raise ConfigError(
                f"paired: row {label!r} has two runs of layout {key[0]} seed {key[1]} "
                f"({r.path}); add group_by keys that tell them apart"
            )
        runs[key] = m
        order.setdefault(env, {})[label] = (tab.method_rank(m), -(m.get("levels") or 0), label)
    labels = {label for rows in tables.values() for label in rows}
    if reference != "first" and reference not in labels:
        raise ConfigError(
            f"paired={reference!r} is not a row of these runs: use first or one of "
            + ", ".join(repr(x) for x in sorted(labels))
        )
    out = []
    for env in sorted(tables):
        rows = tables[env]
        ref = min(rows, key=lambda x: order[env][x]) if reference == "first" else reference
        if ref not in rows:
            continue
        base = rows[ref]
        for label in sorted(rows, key=lambda x: order[env][x]):
            if label == ref:
                continue
            shared = sorted(set(rows[label]) & set(base), key=repr)
            pairs = [(rows[label][k], base[k]) for k in shared]
            sooner, later, tied = count([(first_step(a), first_step(b)) for a, b in pairs])
            total = count([(_first_total(a), _first_total(b)) for a, b in pairs])
            finals = [(a["final_success_rate"], b["final_success_rate"]) for a, b in pairs]
            lower, higher, even = count(finals)
            final = [a - b for a, b in finals]
            out.append(
                {
                    "env": env,
                    "row": label,
                    "against": ref,
                    "pairs": len(pairs),
                    "sooner": sooner,
                    "later": later,
                    "tied": tied,
                    "sign_p": sign_test(sooner, later),
                    "total_sooner": total[0],
                    "total_later": total[1],
                    "total_tied": total[2],
                    "total_sign_p": sign_test(total[0], total[1]),
                    "final_higher": higher,
                    "final_lower": lower,
                    "final_tied": even,
                    "final_difference": sum(final) / len(final) if final else None,
                }
            )
    return out


def display_rows(rows: Sequence[dict[str, Any]]) -> list[list[str]]:
    def p(v: float | None) -> str:
        return "–" if v is None else f"{v:.3f}"

    def pp(v: float | None) -> str:
        return "–" if v is None else f"{v * 100:+.0f} points"

    return [
        [
            r["row"],
            r["against"],
            str(r["pairs"]),
            f"{r['sooner']} / {r['later']} / {r['tied']}",
            p(r["sign_p"]),
            f"{r['total_sooner']} / {r['total_later']} / {r['total_tied']}, {p(r['total_sign_p'])}",
            f"{r['final_higher']} / {r['final_lower']} / {r['final_tied']}",
            pp(r["final_difference"]),
        ]
        for r in rows
    ]


def to_markdown(rows: Sequence[dict[str, Any]], level: str = "###") -> str:
    lines = []
    for env in dict.fromkeys(r["env"] for r in rows):
        h = ["method", *HEADERS]
        lines += [f"{level} {env}, paired by layout and seed", ""]
        lines += ["| " + " | ".join(h) + " |", "|" + "---|" * len(h)]
        part = [r for r in rows if r["env"] == env]
        lines += ["| " + " | ".join(c) + " |" for c in display_rows(part)]
        lines.append("")
    return "\n".join(lines)
