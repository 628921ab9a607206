"""`lash evaluate`: runs → success table (results.md/.csv/.json) and figures.

Reads only run folders (metrics.json, config, DAGs, per-state CSVs); never trains. Unfinished or
broken runs are listed and skipped."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from lash_cli.config.evaluate import EvaluateConfig
from lash_cli.core.errors import ConfigError
from lash_cli.report import paired as pair
from lash_cli.report import suite as tasks_together
from lash_cli.report import table as tab
from lash_cli.report.collect import RunRecord, collect
from lash_cli.runs import atomic_write_text, write_json


def slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").lower()


def rich_tables(rows: list[dict[str, Any]], group_by: list[str]) -> list[Table]:
    tables = []
    for env in dict.fromkeys(r["env"] for r in rows):
        part = [r for r in rows if r["env"] == env]
        t = Table(title=f"{env} (task budget {part[0]['budget']:,} env steps)")
        for i, h in enumerate(tab.headers(group_by)):
            t.add_column(h, justify="left" if i == 0 else "right")
        for cells in tab.display_rows(part, group_by):
            t.add_row(*cells)
        tables.append(t)
    return tables


def rich_paired(rows: list[dict[str, Any]]) -> list[Table]:
    tables = []
    for env in dict.fromkeys(r["env"] for r in rows):
        t = Table(title=f"{env}, paired by layout and seed")
        for i, h in enumerate(["method", *pair.HEADERS]):
            t.add_column(h, justify="left" if i < 2 else "right")
        for cells in pair.display_rows([r for r in rows if r["env"] == env]):
            t.add_row(*cells)
        tables.append(t)
    return tables


def rich_suite(rows: list[dict[str, Any]], compared: list[dict[str, Any]]) -> list[Table]:
    tables = []
    for world in dict.fromkeys(r["env"] for r in rows):
        mine = [r for r in rows if r["env"] == world]
        theirs = [r for r in compared if r["env"] == world]
        for title, headers, cells in (
            ("every task", tasks_together.HEADERS, tasks_together.display_rows(mine)),
            ("paired", tasks_together.PAIRED_HEADERS, tasks_together.display_paired(theirs)),
        ):
            if not cells:
                continue
            t = Table(title=f"{world}: {title}, a DAG's discovery counted once per seed")
            for i, h in enumerate(headers):
                t.add_column(h, justify="left" if i < 2 else "right")
            for c in cells:
                t.add_row(*c)
            tables.append(t)
    return tables


def evaluate(cfg: EvaluateConfig, out: Path, console: Console) -> dict[str, Any]:
    allowed_sort = {"env", "method", *tab.COLUMNS, *cfg.group_by}
    if cfg.sort not in allowed_sort:
        raise ConfigError(
            f"sort={cfg.sort!r} is unknown: allowed {', '.join(sorted(allowed_sort))}"
        )
    records, skipped = collect(cfg.runs)
    if not records and not skipped:
        raise ConfigError(f"runs={cfg.runs}: no run folder (no metrics.json) under these paths")
    if cfg.only_env:
        records = [
            r
            for r in records
            if cfg.only_env in (r.metrics.get("env", {}).get("name"), tab.env_label(r.metrics))
        ]
    for path, reason in skipped:
        console.print(f"[yellow]skipped[/yellow] {path}: {reason}")
    if not records:
        raise ConfigError(f"runs={cfg.runs}: no complete run to evaluate ({len(skipped)} skipped)")
    pooled = cfg.layouts == "pooled"
    rows = tab.summarize(records, cfg.group_by, cfg.seed, cfg.resamples, pooled)
    rows = tab.sort_rows(rows, cfg.sort)
    compared = pair.compare(records, cfg.paired, cfg.group_by, pooled) if cfg.paired else []
    suite = (
        tasks_together.summarize(records, cfg.suite, cfg.group_by, pooled) if cfg.suite else None
    )
    envs = list(dict.fromkeys(r["env"] for r in rows))
    if len(envs) > 1:
        console.print(f"runs of {len(envs)} envs: one table per env")
    for t in rich_tables(rows, cfg.group_by):
        console.print(t)
    public = [tab.public(r) for r in rows]
    if rows:
        atomic_write_text(out / "results.md", tab.to_markdown(rows, cfg.group_by))
        atomic_write_text(out / "results.csv", tab.to_csv(rows, cfg.group_by))
    for t in rich_paired(compared):
        console.print(t)
    if compared:
        atomic_write_text(out / "paired.md", pair.to_markdown(compared))
    if suite and suite[0]:
        for t in rich_suite(*suite):
            console.print(t)
        atomic_write_text(out / "suite.md", tasks_together.to_markdown(*suite))
    figures = draw_figures(cfg, records, out, console) if cfg.figures else []
    result = {
        "schema_version": 1,
        "command": "evaluate",
        "runs": cfg.runs,
        "group_by": cfg.group_by,
        "rows": public,
        "paired": compared,
        "suite": {"rows": suite[0], "paired": suite[1]} if suite else None,
        "n_runs": len(records),
        "skipped": [{"path": str(p), "reason": why} for p, why in skipped],
        "figures": [str(f) for f in figures],
    }
    write_json(out / "results.json", result)
    return result


def by_discovery(groups: dict[str, list[dict[str, Any]]]) -> dict[str, list[dict[str, Any]]]:
    """Each method's runs split by how many discovery steps their DAG took (the discovery-budget
    front: DAGs of one method label but other explore_steps, skills.steps or levels)."""
    out: dict[str, list[dict[str, Any]]] = {}
    for label, runs in groups.items():
        keys = [round(m.get("pretrain_env_steps") or 0, -3) for m in runs]
        for m, key in zip(runs, keys, strict=True):
            name = f"{label}, {key / 1000:,.0f}k discovery" if len(set(keys)) > 1 else label
            out.setdefault(name, []).append(m)
    return out


def draw_figures(
    cfg: EvaluateConfig, records: list[RunRecord], out: Path, console: Console
) -> list[Path]:
    import matplotlib.pyplot as plt

    from lash_cli.report import plots
    from lash_cli.report.figures import save_figure
    from lash_cli.skills.storage import DAGError, load_dag

    written: list[Path] = []

    def save(fig: Any, name: str) -> None:
        if fig is None:
            return
        path = out / "figures" / f"{name}.png"
        save_figure(fig, path)
        plt.close(fig)
        written.append(path)

    tasks: dict[str, dict[str, list[RunRecord]]] = {}
    for r in records:
        if r.command in ("solve", "baseline"):
            env = tab.env_label(r.metrics)
            tasks.setdefault(env, {}).setdefault(tab.method_label(r.metrics), []).append(r)
    for env, groups in tasks.items():
        metrics = {m: [r.metrics for r in runs] for m, runs in groups.items()}
        save(plots.curves_figure(metrics, env), f"{slug(env)}_curves")
        save(plots.success_steps_figure(metrics, env), f"{slug(env)}_success_steps")
        save(plots.success_by_total_figure(by_discovery(metrics), env), f"{slug(env)}_front")
        for method, runs in groups.items():
            save(
                plots.policy_visitation_figure(runs, env, method),
                f"{slug(env)}_{slug(method)}_visitation",
            )
    per_env: dict[str, int] = {}
    for r in records:
        if r.command != "discover":
            continue
        spec = r.metrics["env"]
        key = f"{spec.get('id') or spec['name'] + str(spec['size'])}_{spec['layout_seed']}"
        if per_env.get(key, 0) >= cfg.discover_figures:
            continue
        per_env[key] = per_env.get(key, 0) + 1
        try:
            dag = load_dag(r.path / "dag")
        except DAGError as e:
            console.print(f"[yellow]no DAG figures[/yellow] for {r.path}: {e}")
            continue
        name = slug(f"{key}_seed{r.metrics.get('seed', 0)}")
        console.print(f"drawing eigenvectors, skills and random walks of {r.path}")
        for level in range(1, dag.n_levels + 1):
            save(plots.eigenvector_figure(r.path, spec, level), f"{name}_eigenvectors_level{level}")
            csv = r.path / f"level_{level}" / "eigenvectors.csv"
            save(
                plots.skill_policy_figure(dag, spec, level, [csv] if csv.is_file() else []),
                f"{name}_skills_level{level}",
            )
        if cfg.walk_steps:
            save(plots.walk_figure(dag, spec, cfg.walk_steps, cfg.seed), f"{name}_random_walks")
    return written
