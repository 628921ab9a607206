"""The run folder and the one loop around every command's work: metrics.json, TensorBoard,
progress bars, checkpoints, resume, interruption and faults.

Every file a run writes goes through :func:`atomic_write_bytes` (write a temporary file, then
``os.replace``), so a crash or kill leaves either the previous version or the new one, never a
truncated file. A checkpoint is one safetensors file: the arrays of a nested state
(:mod:`lash_cli.core.state`) as tensors and the rest as JSON in its header, never a pickle."""

from __future__ import annotations

import json
import os
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from lash_cli.core import device
from lash_cli.core.errors import ConfigError, RunError
from lash_cli.core.state import State, Stateful, flatten, unflatten

METRICS = "metrics.json"
CHECKPOINT = "checkpoint.safetensors"
CHECKPOINT_VERSION = 2
"""2: one nested state per part (``state_dict``); 1 (flat, per-part names) is not resumed."""


def atomic_write_bytes(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, default=_jsonable) + "\n")


def _jsonable(x: Any) -> Any:
    if hasattr(x, "tolist"):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON-serialisable: {type(x).__name__}")


def write_checkpoint(path: Path, state: State) -> None:
    import numpy as np
    from safetensors.numpy import save

    arrays, rest = flatten(state)
    tensors = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
    blob = save(tensors, metadata={"lash": json.dumps(rest, default=_jsonable)})
    atomic_write_bytes(path, blob)


def read_checkpoint(path: Path) -> State:
    from safetensors import safe_open

    with safe_open(str(path), framework="np") as f:
        arrays = {k: f.get_tensor(k) for k in f.keys()}  # noqa: SIM118 (not a dict)
        rest = json.loads((f.metadata() or {})["lash"])
    return unflatten(arrays, rest)


def resumable(config: Mapping[str, Any]) -> dict[str, Any]:
    """The config keys that must match for a resume: not resume itself, not progress bars, not
    the device (a run stopped on one machine may finish on another)."""
    return {k: v for k, v in config.items() if k not in ("resume", "progress", "device")}


def open_checkpoint(root: Path, config: Mapping[str, Any]) -> State | None:
    """The run folder's checkpoint for ``resume=true``, or None when it has none; refuses a
    damaged file or one written under another config, naming the first (dotted) key that
    differs."""
    path = root / CHECKPOINT
    if not path.is_file():
        return None
    try:
        state = read_checkpoint(path)
    except Exception as e:  # safetensors raises its own error types for damaged files
        raise ConfigError(f"resume=true: {path} is unreadable ({type(e).__name__})") from None
    if state.get("version") != CHECKPOINT_VERSION:
        raise ConfigError(
            f"resume=true: {path} was written by another lash (checkpoint version "
            f"{state.get('version')!r}, this one reads {CHECKPOINT_VERSION}); start a new run"
        )
    saved, now = flatten_config(state["config"]), flatten_config(resumable(config))
    for key in sorted(set(saved) | set(now)):
        if key not in saved:
            raise ConfigError(
                f"resume=true: {key} is not in the checkpoint of {root}, written by a lash "
                "from before that key; start a new run"
            )
        if saved[key] != now.get(key):
            raise ConfigError(
                f"resume=true: {key} was {saved[key]!r} in {root}, it is "
                f"{now.get(key)!r} now; resume with the same config"
            )
    return state


class Run:
    """One run folder with a TensorBoard writer and rich progress bars."""

    def __init__(
        self, root: Path, *, console: Console | None = None, show_progress: bool = True
    ) -> None:
        from torch.utils.tensorboard import SummaryWriter

        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.console = console or Console()
        self.show_progress = show_progress
        self.tb = SummaryWriter(str(self.root / "tensorboard"))
        self.started = time.time()

    def path(self, *parts: str) -> Path:
        p = self.root.joinpath(*parts)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def log(self, tag: str, value: float, step: int) -> None:
        self.tb.add_scalar(tag, value, step)

    def log_hparams(self, flat: Mapping[str, Any]) -> None:
        rows = "\n".join(f"|{k}|{v}|" for k, v in flat.items())
        self.tb.add_text("hyperparameters", f"|param|value|\n|-|-|\n{rows}")

    def write_metrics(self, metrics: Mapping[str, Any]) -> None:
        write_json(self.root / METRICS, dict(metrics))

    @contextmanager
    def phase(self, description: str, total: int) -> Iterator[Callable[[int], None]]:
        """A progress bar for one phase; yields ``advance(n)``."""
        if not self.show_progress:
            yield lambda n: None
            return
        columns = (
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
        )
        with Progress(*columns, console=self.console, transient=False) as bar:
            task = bar.add_task(description, total=total)
            yield lambda n: bar.advance(task, n)
            bar.update(task, completed=total)

    def close(self) -> None:
        self.tb.flush()
        self.tb.close()


class RunLoop:
    """What discover and the task loop share around their work: metrics.json from the start,
    a checkpoint of every stateful part, ``resume=true``, and a run stopped by a fault
    (:class:`RunError`) or a signal (``KeyboardInterrupt``) marked as such in metrics.json,
    with what was written before left valid.

    ``stage`` names what runs now; a fault's message and metrics.json's ``error`` carry it.
    metrics.json's ``device`` says where the networks ran and ``cpu`` on which processor (after
    a resume: where it finished)."""

    def __init__(self, run: Run, config: Mapping[str, Any], metrics: dict[str, Any]) -> None:
        self.run, self.config, self.metrics = run, config, metrics
        metrics.update(device=str(device.current()), cpu=device.cpu())
        self.stage = "start"

    def resume(self, parts: Mapping[str, Stateful]) -> State | None:
        """Load every part from the run folder's checkpoint and take its metrics; returns the
        checkpoint (for what the caller saved beside the parts), or None without one."""
        state = open_checkpoint(self.run.root, self.config)
        if state is None:
            return None
        for name, part in parts.items():
            part.load_state_dict(state[name])
        # the run's clock goes on from the checkpoint: wall_seconds, train_seconds and sps
        # count the work before it too (the work lost after it is counted again, when redone)
        self.run.started -= float(state.get("elapsed", 0.0))
        self.metrics = {**state["metrics"], "status": "running"}
        self.metrics.update(device=str(device.current()), cpu=device.cpu())
        return state

    def checkpoint(self, parts: Mapping[str, Stateful], **extra: Any) -> None:
        """Write every part's state, the metrics so far and ``extra`` (JSON) atomically."""
        state: State = {name: part.state_dict() for name, part in parts.items()}
        state.update(
            version=CHECKPOINT_VERSION,
            config=resumable(self.config),
            metrics=self.metrics,
            elapsed=time.time() - self.run.started,
            **extra,
        )
        write_checkpoint(self.run.root / CHECKPOINT, state)

    def write(self, **fields: Any) -> None:
        self.metrics.update(fields)
        self.run.write_metrics(self.metrics)

    @contextmanager
    def guard(
        self, progress: Callable[[], dict[str, Any]] = dict, label: str = ""
    ) -> Iterator[None]:
        """Mark metrics.json ``failed`` or ``interrupted`` (with ``progress()`` merged in) when
        the body stops early, and re-raise with the stage named."""
        try:
            yield
        except RunError as e:
            self.write(**progress(), status="failed", error=f"{self.stage}: {e}")
            raise type(e)(f"{label}{self.stage}: {e}") from None
        except KeyboardInterrupt:
            self.write(**progress(), status="interrupted", error=f"interrupted in {self.stage}")
            raise


def flatten_config(cfg: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested config keys joined by dots (for the hyperparameter table)."""
    out: dict[str, Any] = {}
    for k, v in cfg.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten_config(v, key + "."))
        else:
            out[key] = v
    return out
