"""What `lash solve` and `lash baseline` share: config → TaskRunConfig → task loop → summary."""

from __future__ import annotations

from typing import Any

from omegaconf import DictConfig
from rich.console import Console
from rich.table import Table

from lash_cli.commands import (
    output_dir,
    print_config,
    set_torch,
    stop_on_signals,
    to_plain,
    user_errors,
)


def summary_table(metrics: dict[str, Any]) -> Table:
    table = Table(
        title=f"{metrics['method']} on {metrics['env']['name']} ({metrics['env']['task']})"
    )
    table.add_column("metric")
    table.add_column("value", justify="right")
    first = metrics["first_success_step"]
    rows = {
        "success within budget": "yes" if metrics["success"] else "no",
        "first success (task env steps)": "-" if first is None else f"{first:,}",
        "budget (env steps)": f"{metrics['budget']:,}",
        "pretrain env steps": f"{metrics['pretrain_env_steps']:,}",
        "successful training episodes": f"{metrics['successful_episodes']} / {metrics['episodes']}",
        "final success rate": f"{metrics['final_success_rate']:.0%}",
        "final mean return": f"{metrics['final_mean_return']:.3f}",
        "env steps / s": f"{metrics['sps']:,.0f}",
    }
    for k, v in rows.items():
        table.add_row(k, v)
    return table


def task_app(command: str, cfg: DictConfig) -> None:
    from lash_cli.config.task import TaskRunConfig

    stop_on_signals()
    plain = to_plain(cfg)
    with user_errors(command):
        tcfg = TaskRunConfig.from_mapping(plain)  # before torch is imported: under a second
        set_torch(int(plain["torch_threads"]), str(plain["device"]))
        from lash_cli.skills.locate import locate_dag
        from lash_cli.tasks import run_task

        tcfg = locate_dag(tcfg)
    from lash_cli.runs import Run

    console = Console()
    run_dir = output_dir()
    print_config(console, plain, run_dir / "config.yaml")
    run = Run(run_dir, console=console, show_progress=bool(plain["progress"]))
    try:
        with user_errors(command):
            metrics = run_task(tcfg, run, plain)
    finally:
        run.close()
    console.print(summary_table(metrics))
    console.print(f"[green]run folder:[/green] {run_dir}")
