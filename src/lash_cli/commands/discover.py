"""`lash discover`: config → validated DiscoverConfig → discovery → run folder and summary."""

from __future__ import annotations

from typing import TYPE_CHECKING

import hydra
from omegaconf import DictConfig
from rich.console import Console
from rich.table import Table

from lash_cli.commands import (
    CONFIG_DIR,
    output_dir,
    print_config,
    set_torch,
    stop_on_signals,
    to_plain,
    user_errors,
)

if TYPE_CHECKING:
    from lash_cli.skills.dag import SkillDAG


def summary_table(dag: SkillDAG) -> Table:
    """One row per skill: what it optimises and how well (gains vs random walk and optimum)."""
    table = Table(title=f"skill DAG: {dag.n_nodes} nodes, {dag.n_levels} levels")
    events = ("changes_room", "picks_up_key", "opens_door")
    extra = [k for k in events if dag.skills and k in dag.skills[0].stats]
    columns = ["node", "name", "actions", "gain", "random", "optimal", "steps", *extra]
    for col in columns:
        table.add_column(col.replace("_", " "), justify="left" if col == "name" else "right")
    gains = ("mean_gain", "random_gain", "optimal_gain")
    for s in dag.skills:
        st = s.stats
        table.add_row(
            str(s.node),
            dag.node_name(s.node),
            str(s.n_actions),
            *(f"{st.get(k, float('nan')):.2f}" for k in gains),
            f"{st.get('mean_steps', float('nan')):.1f}",
            *(f"{st.get(k, float('nan')):.0%}" for k in extra),
        )
    return table


@hydra.main(config_path=CONFIG_DIR, config_name="discover", version_base="1.3")
def app(cfg: DictConfig) -> None:
    from lash_cli.config.discover import DiscoverConfig

    stop_on_signals()
    plain = to_plain(cfg)
    with user_errors("discover"):
        dcfg = DiscoverConfig.parse(plain)  # before torch is imported: under a second
        set_torch(dcfg.torch_threads, dcfg.device)
    from lash_cli.discovery import discover
    from lash_cli.runs import Run

    console = Console(stderr=False)
    run_dir = output_dir()
    print_config(console, plain, run_dir / "config.yaml")
    run = Run(run_dir, console=console, show_progress=dcfg.progress)
    try:
        with user_errors("discover"):
            dag = discover(dcfg, run, plain)
    finally:
        run.close()
    console.print(summary_table(dag))
    console.print(f"[green]run folder:[/green] {run_dir}  (DAG in {run_dir / 'dag'})")
