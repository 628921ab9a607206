"""One thin Hydra app per subcommand, and the pieces they share: locating conf/, turning a
DictConfig into plain data, printing the config, and reporting bad input as one line."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from lash_cli.config import config_dir

# name -> (module holding `app`, one-line summary); later commands plug in here.
COMMANDS: dict[str, tuple[str, str]] = {
    "discover": (
        "lash_cli.commands.discover",
        "discover a skill hierarchy without reward (Alg. 3)",
    ),
    "solve": (
        "lash_cli.commands.solve",
        "learn a task over primitives and a frozen skill DAG (SMDP DQN)",
    ),
    "baseline": (
        "lash_cli.commands.baseline",
        "run a baseline on a task: dqn, rnd, dceo or random",
    ),
    "evaluate": (
        "lash_cli.commands.evaluate",
        "success-rate table and figures from a sweep of runs",
    ),
}


CONFIG_DIR = str(config_dir())


def to_plain(cfg: Any) -> dict[str, Any]:
    """The job config as plain Python containers, interpolations resolved, Hydra's node dropped."""
    from omegaconf import OmegaConf

    data = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(data, dict)
    data.pop("hydra", None)
    return {str(k): v for k, v in data.items()}


def output_dir() -> Path:
    from hydra.core.hydra_config import HydraConfig

    return Path(HydraConfig.get().runtime.output_dir)


@contextmanager
def user_errors(command: str) -> Iterator[None]:
    """Report bad input (:class:`ConfigError`, exit status 2) or a fault that stopped the run
    (:class:`RunError`, a disk error; exit status 3) as one line on stderr."""
    from lash_cli.core.errors import ConfigError, RunError

    try:
        yield
    except ConfigError as e:
        print(f"lash {command}: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    except KeyboardInterrupt as e:
        why = str(e) or "SIGINT"
        print(
            f"lash {command}: interrupted ({why}); metrics.json says what completed",
            file=sys.stderr,
        )
        raise SystemExit(130) from None
    except RunError as e:
        print(f"lash {command}: stopped: {e}", file=sys.stderr)
        raise SystemExit(3) from None
    except OSError as e:  # full disk, read-only folder, permissions
        target = f" ({e.filename})" if e.filename else ""
        print(f"lash {command}: stopped: cannot write{target}: {e.strerror or e}", file=sys.stderr)
        raise SystemExit(3) from None


def print_config(console: Any, cfg: dict[str, Any], path: Path) -> None:
    """Print the composed config (YAML, highlighted) and save it beside the run."""
    import yaml
    from rich.panel import Panel
    from rich.syntax import Syntax

    from lash_cli.runs import atomic_write_text

    text = yaml.safe_dump(cfg, sort_keys=False)
    console.print(Panel(Syntax(text, "yaml"), title="config", expand=False))
    atomic_write_text(path, text)


def set_torch(threads: int, device: str) -> None:
    """Apply ``torch_threads`` (one by default: on a shared 2-core machine more threads slow
    training whenever another process shares a core, docs/RESULTS.md), flush denormal floats
    (Adam's moments drift into them, and the CPU handles them far slower), refuse
    nondeterministic kernels (same seed and config, same numbers) and place the networks on
    ``device`` (a CUDA device that is not there is a one-line error)."""
    import torch

    from lash_cli.core import device as placement

    torch.set_num_threads(threads)
    torch.set_flush_denormal(True)
    torch.use_deterministic_algorithms(True)
    placement.use(device)


def stop_on_signals() -> None:
    """Turn SIGTERM (cluster preemption, ``kill``) into the same stop as Ctrl-C."""
    import signal

    def stop(signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt(signal.Signals(signum).name)

    signal.signal(signal.SIGTERM, stop)
