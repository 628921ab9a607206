"""`lash evaluate`: a sweep's run folders → the success table and the figures."""

from __future__ import annotations

import sys

import hydra
from omegaconf import DictConfig
from rich.console import Console

from lash_cli.commands import CONFIG_DIR, output_dir, to_plain, user_errors


@hydra.main(config_path=CONFIG_DIR, config_name="evaluate", version_base="1.3")
def app(cfg: DictConfig) -> None:
    from lash_cli.config.evaluate import EvaluateConfig
    from lash_cli.report.evaluate import evaluate

    plain = to_plain(cfg)
    with user_errors("evaluate"):
        ecfg = EvaluateConfig.parse(plain)
        console = Console(width=None if sys.stdout.isatty() else 150)  # tables fit in logs
        out = output_dir()
        result = evaluate(ecfg, out, console)
    console.print(
        f"[green]results:[/green] {out}/results.md, results.csv, results.json"
        + (", paired.md" if result["paired"] else "")
        + (", suite.md" if result["suite"] and result["suite"]["rows"] else "")
        + f" and {len(result['figures'])} figures in {out}/figures"
    )
