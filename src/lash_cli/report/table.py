"""The success-rate table (paper Fig. 4): one row per (env, method, group_by values).

Success rate with a 95 % percentile-bootstrap interval; success steps (task env steps to the
first success) as mean ± std over the successful runs, with the median and its bootstrap
interval; the final policy's success rate and return; all from metrics.json, never typed."""

from __future__ import annotations

import csv
import io
import zlib
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy import stats

from lash_cli.report.collect import RunRecord

METHOD_ORDER = (
    "lash",
    "lash_random_walk",
    "frontier",
    "frontier_planned",
    "latent",
    "dceo",
    "rnd",
    "dqn",
    "random",
)
BASELINE_NAMES = {
    "dqn": "DQN",
    "rnd": "RND",
    "dceo": "DCEO",
    "random": "Primitives (random walk)",
    "frontier": "Frontier explorer (primitives)",
    "frontier_planned": "Frontier explorer + planned policy (primitives)",
    "latent": "DQN, latent task exploration (untrained cells)",
}
COLUMNS = (
    "env",
    "method",
    "runs",
    "layouts",
    "successes",
    "success_rate",
    "success_ci_low",
    "success_ci_high",
    "steps_mean",
    "steps_std",
    "steps_median",
    "steps_median_ci_low",
    "steps_median_ci_high",
    "steps_total_mean",
    "final_success_rate",
    "final_mean_return",
    "budget",
    "budget_max",
)


def method_label(m: dict[str, Any]) -> str:
    method = m.get("method", "?")
    if method in ("lash", "lash_random_walk"):
        label = f"LaSH {m.get('levels', '?')}-level"
        found = m.get("discovery") or {}
        if found.get("purpose", "laplacian") != "laplacian":
            label += f", {found['purpose']} purposes"
        if found.get("hierarchy", "dag") != "dag":
            label += f", {found['hierarchy']}"
        if m.get("actions", "augmented") != "augmented":
            label += f" ({m['actions']})"
        if m.get("mode", "dqn") == "planned":
            label += ", planned task policy"
        if m.get("explore", "epsilon") != "epsilon":
            label += f", {m['explore']} task exploration"
            if m.get("uniform_share"):
                label += f" ({m['uniform_share']:.0%} uniform)"
        return label + (" random walk" if method == "lash_random_walk" else "")
    label = BASELINE_NAMES.get(method, str(method))
    return label + (" at equal total steps" if m.get("equal_total") else "")


def method_rank(m: dict[str, Any]) -> int:
    """Where a run's method comes in a table: LaSH first, then the baselines, others last."""
    method = m.get("method")
    return METHOD_ORDER.index(method) if method in METHOD_ORDER else len(METHOD_ORDER)


def env_label(m: dict[str, Any], pooled: bool = False, task: bool = True) -> str:
    """The task a run was on; ``pooled``: any layout of it; ``task=False``: its world, for
    every task of it."""
    e = m.get("env", {})
    size = f"-{e.get('size')}" if e.get("name") == "doorkey" else ""
    layout = f" layout {e.get('layout_seed')}" if e.get("layout_seed") else ""
    if e.get("layout_seed") == "episode":
        first, end = e["layout_range"]
        layout = f" layouts {first}–{end - 1} per episode"
    layout = " (pooled layouts)" if pooled else layout
    seen = f" ({e['obs']})" if e.get("obs", "compact") != "compact" else ""
    name = e.get("id") or e.get("name")
    what = f" {e.get('task')}" if task else ""
    return f"{name}{size}{layout}{seen}{what} T={e.get('max_steps')}"


def lookup(record: RunRecord, key: str) -> Any:
    """A group_by value: metrics, then the run's config, then its DAG's discover config."""
    sources = [record.metrics, record.config, record.dag_config]
    for source in sources:
        node: Any = source
        for part in key.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        if node is not None:
            return node
    return None


def bootstrap_ci(
    data: Sequence[float], statistic: Any, rng: np.random.Generator, resamples: int = 10_000
) -> tuple[float, float]:
    """95 % percentile-bootstrap interval; a constant sample gives its value twice."""
    x = np.asarray(data, np.float64)
    if len(x) == 0:
        return (float("nan"), float("nan"))
    if np.all(x == x[0]):
        return (float(x[0]), float(x[0]))
    res = stats.bootstrap(
        (x,), statistic, n_resamples=resamples, method="percentile", random_state=rng
    )
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def summarize(
    records: Sequence[RunRecord],
    group_by: Sequence[str] = (),
    seed: int = 0,
    resamples: int = 10_000,
    pooled: bool = False,
) -> list[dict[str, Any]]:
    """One row per group of task runs (discover runs have no task and are left out);
    ``pooled``: the runs of every layout together, with the layouts counted."""
    groups: dict[tuple[Any, ...], list[RunRecord]] = {}
    for r in records:
        if r.command not in ("solve", "baseline"):
            continue
        # a budget of discovery + task steps varies by the seed's DAG: one row for all of them
        budget = "equal total" if r.metrics.get("equal_total") else r.metrics.get("budget")
        key = (
            env_label(r.metrics, pooled),
            method_label(r.metrics),
            budget,
            *(lookup(r, k) for k in group_by),
        )
        groups.setdefault(key, []).append(r)
    rows = []
    for key, runs in groups.items():
        # a row's intervals depend on its runs only: not on the other rows or the runs' order
        rng = np.random.default_rng([seed, zlib.crc32(repr(key).encode())])
        m = [r.metrics for r in runs]
        success = sorted(float(bool(x["success"])) for x in m)
        steps = sorted(float(x["first_success_step"]) for x in m if x["success"])
        totals = [float(x["first_success_step_total"]) for x in m if x["success"]]
        lo, hi = bootstrap_ci(success, np.mean, rng, resamples)
        med_lo, med_hi = bootstrap_ci(steps, np.median, rng, resamples)
        row: dict[str, Any] = {
            "env": key[0],
            "method": key[1],
            **{k: v for k, v in zip(group_by, key[3:], strict=True)},
            "runs": len(runs),
            "layouts": len({x.get("env", {}).get("layout_seed") for x in m}),
            "successes": int(sum(success)),
            "success_rate": float(np.mean(success)),
            "success_ci_low": lo,
            "success_ci_high": hi,
            "steps_mean": float(np.mean(steps)) if steps else None,
            "steps_std": float(np.std(steps)) if steps else None,
            "steps_median": float(np.median(steps)) if steps else None,
            "steps_median_ci_low": med_lo if steps else None,
            "steps_median_ci_high": med_hi if steps else None,
            "steps_total_mean": float(np.mean(totals)) if totals else None,
            "final_success_rate": float(np.mean([x["final_success_rate"] for x in m])),
            "final_mean_return": float(np.mean([x["final_mean_return"] for x in m])),
            "budget": min(x["budget"] for x in m),
            "budget_max": max(x["budget"] for x in m),
            "_method_key": method_rank(m[0]),
            "_levels": m[0].get("levels") or 0,
        }
        rows.append(row)
    return rows


def sort_rows(rows: list[dict[str, Any]], by: str) -> list[dict[str, Any]]:
    """``env`` (default: env, then LaSH by levels, then the baselines) or any column name
    (descending for rates, ascending otherwise); ties keep the default order."""
    rows = sorted(rows, key=lambda r: (r["env"], r["_method_key"], -r["_levels"], r["method"]))
    if by in ("env", "method"):
        return rows
    if rows and by not in rows[0]:
        raise KeyError(by)
    descending = by.endswith("rate") or by.endswith("return") or by == "successes"

    def key(r: dict[str, Any]) -> tuple[str, float]:
        v = r[by]
        x = float("inf") if v is None else float(v)
        return (r["env"], -x if descending else x)

    return sorted(rows, key=key)


def public(row: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in row.items() if not k.startswith("_")}


def _fmt(v: Any, kind: str = "") -> str:
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return "–"
    if kind == "pct":
        return f"{v:.0%}"
    if kind == "int":
        return f"{v:,.0f}"
    return f"{v:.3f}" if isinstance(v, float) else str(v)


def display_rows(rows: list[dict[str, Any]], group_by: Sequence[str]) -> list[list[str]]:
    out = []
    for r in rows:
        steps = (
            "–" if r["steps_mean"] is None else f"{r['steps_mean']:,.0f} ± {r['steps_std']:,.0f}"
        )
        median = (
            "–"
            if r["steps_median"] is None
            else f"{r['steps_median']:,.0f} [{r['steps_median_ci_low']:,.0f}, "
            f"{r['steps_median_ci_high']:,.0f}]"
        )
        out.append(
            [
                r["method"],
                *(str(r[k]) for k in group_by),
                str(r["runs"]) + (f" ({r['layouts']} layouts)" if r["layouts"] > 1 else ""),
                f"{r['success_rate']:.0%} [{r['success_ci_low']:.0%}, {r['success_ci_high']:.0%}]",
                steps,
                median,
                _fmt(r["steps_total_mean"], "int"),
                _fmt(r["final_success_rate"], "pct"),
                _fmt(r["final_mean_return"]),
                _fmt(r["budget"], "int")
                + ("" if r["budget_max"] == r["budget"] else f"–{r['budget_max']:,}"),
            ]
        )
    return out


HEADERS = (
    "method",
    "runs",
    "success [95% CI]",
    "steps mean ± std",
    "median steps [95% CI]",
    "steps incl. discovery",
    "final success",
    "final return",
    "budget",
)


def headers(group_by: Sequence[str]) -> list[str]:
    return [HEADERS[0], *group_by, *HEADERS[1:]]


def to_markdown(rows: list[dict[str, Any]], group_by: Sequence[str]) -> str:
    lines = []
    for env in dict.fromkeys(r["env"] for r in rows):
        part = [r for r in rows if r["env"] == env]
        budget = part[0]["budget"]
        lines += [f"### {env} (task budget {budget:,} env steps)", ""]
        h = headers(group_by)
        lines += ["| " + " | ".join(h) + " |", "|" + "---|" * len(h)]
        lines += ["| " + " | ".join(cells) + " |" for cells in display_rows(part, group_by)]
        lines.append("")
    lines.append(
        "Steps are task env steps to the first success, over the successful runs; "
        "'incl. discovery' adds the DAG's reward-free steps; a baseline 'at equal total steps' "
        "had a budget of the DAG's discovery steps plus the task budget. Budget: env steps the "
        "run could spend on the task. Intervals: 95 % percentile bootstrap over runs."
    )
    return "\n".join(lines) + "\n"


def to_csv(rows: list[dict[str, Any]], group_by: Sequence[str]) -> str:
    buf = io.StringIO()
    cols = [COLUMNS[0], COLUMNS[1], *group_by, *COLUMNS[2:]]
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols})
    return buf.getvalue()
