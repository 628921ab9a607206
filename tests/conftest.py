"""Shared helpers: run the real `lash` executable, and tiny budgets for end-to-end runs."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

LASH = str(Path(sys.executable).with_name("lash"))

# Small enough for seconds per run, large enough to exercise every phase of every level.
TINY = [
    "explore_steps=400",
    "skills.steps=400",
    "skills.fit_steps=200",
    "laplacian.steps=30",
    "laplacian.hidden=[32,32]",
    "laplacian.batch_size=64",
    "agent.hidden=[32]",
    "agent.learning_starts=64",
    "agent.batch_size=32",
    "eval_starts=4",
    "progress=false",
]


# A DoorKey small enough for seconds per task run (solve, baseline).
ENV = ["env=doorkey", "env.size=6", "env.max_steps=60"]
TINY_TASK = [
    *ENV,
    "budget=400",
    "agent.hidden=[32]",
    "agent.learning_starts=50",
    "agent.batch_size=16",
    "train.eval_episodes=2",
    "progress=false",
]


def lash(*args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "HYDRA_FULL_ERROR": "0"}
    return subprocess.run(
        [LASH, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env
    )


@pytest.fixture
def run_lash(tmp_path: Path):
    def run(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
        return lash(*args, cwd=tmp_path, timeout=timeout)

    return run


@pytest.fixture(autouse=True)
def one_torch_thread():  # type: ignore[no-untyped-def]
    """One torch thread per test, as every `lash` run has by default: the suite runs one worker
    per core, and OpenMP's spinning threads slow to a crawl when another process shares them."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
