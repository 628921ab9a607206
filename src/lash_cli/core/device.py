"""Where every network and update runs: the run's ``device`` (``cpu``, ``auto``, ``cuda`` or
``cuda:N``), chosen once per process by the command, like torch's thread count.

Networks are built on the CPU, so the same seed gives the same initial weights on every
device, and then moved to :func:`current`; numpy data enters through :func:`tensor` and leaves
through :func:`numpy`. Everything else (env, replay, outcome model, checkpoints) stays numpy on
the CPU. The CPU is the default and deterministic; CUDA runs are fast for the cnn torso's
batches but not promised bit-identical from run to run (docs/observations.md)."""

from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import Any

import numpy as np
import torch

from lash_cli.core.errors import ConfigError

_current = torch.device("cpu")


def resolve(name: str) -> torch.device:
    """``auto``: the first CUDA device when torch sees one, else the CPU. A CUDA device that is
    not there is a one-line :class:`ConfigError`."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except RuntimeError:
        raise ConfigError(
            f"device={name!r} is invalid: must be cpu, auto, cuda or cuda:N"
        ) from None
    if device.type == "cuda":
        count = torch.cuda.device_count() if torch.cuda.is_available() else 0
        index = device.index or 0
        if index >= count:
            raise ConfigError(
                f"device={name}: torch sees {count} CUDA device(s) on this machine "
                f"(torch {torch.__version__}, CUDA build {torch.version.cuda or 'none'}); "
                "use device=cpu or device=auto"
            )
    return device


def use(name: str) -> torch.device:
    """Make ``name`` the device of every network built from now on in this process. On CUDA,
    cuBLAS gets the workspace setting that its deterministic kernels need, and an op without a
    deterministic kernel warns instead of failing."""
    global _current
    device = resolve(name)
    if device.type == "cuda":
        os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")
        torch.use_deterministic_algorithms(True, warn_only=True)
    _current = device
    return device


def current() -> torch.device:
    return _current


def cpu() -> str:
    """The processor and the vector instructions torch's CPU kernels chose on it. A seed's
    numbers repeat on the same kind of CPU; on another the kernels may round differently and the
    runs drift apart (docs/observations.md, "Devices"), so metrics.json names the CPU."""
    model = platform.processor() or platform.machine()
    info = Path("/proc/cpuinfo")
    if info.exists():
        for line in info.read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return f"{model}, {torch.backends.cpu.get_cpu_capability()}"


def tensor(data: Any, dtype: torch.dtype | None = None) -> torch.Tensor:
    """Numpy (or a number) as a tensor on the current device; on the CPU it shares memory."""
    return torch.as_tensor(data, dtype=dtype, device=_current)


def numpy(t: torch.Tensor) -> np.ndarray:
    """A tensor's values as numpy, from any device."""
    return t.detach().cpu().numpy()
