"""Shared helpers: run the `lash` command (in this process, or the installed executable), and
tiny budgets for end-to-end runs."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

LASH = str(Path(sys.executable).with_name("lash"))
os.environ["HYDRA_FULL_ERROR"] = "0"  # a failed run is one line, in this process as in a shell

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


def lash(
    *args: str, cwd: Path, timeout: float = 300, process: bool = False
) -> subprocess.CompletedProcess[str]:
    """Run `lash` with these arguments in ``cwd``: the return code, stdout and stderr.

    By default in this process, through the console script's own ``main``: a run of the
    executable spends most of a tiny run's time importing torch and its compiler (which every
    torch optimizer loads), and a Hydra multirun runs its jobs in one process like this too.
    ``process=True`` runs the installed executable itself."""
    if process:
        env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "HYDRA_FULL_ERROR": "0"}
        return subprocess.run(
            [LASH, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env
        )
    return _in_process(list(args), cwd, timeout)


def _in_process(args: list[str], cwd: Path, timeout: float) -> subprocess.CompletedProcess[str]:
    import contextlib
    import io
    import signal

    import torch

    from lash_cli.cli import main

    def too_long(signum: int, frame: object) -> None:
        raise subprocess.TimeoutExpired([LASH, *args], timeout)

    out, err = io.StringIO(), io.StringIO()
    before = (os.getcwd(), list(sys.argv), signal.getsignal(signal.SIGTERM))
    deterministic = torch.are_deterministic_algorithms_enabled()
    alarm = signal.signal(signal.SIGALRM, too_long)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(args)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, alarm)
        os.chdir(before[0])
        sys.argv = before[1]
        signal.signal(signal.SIGTERM, before[2])
        torch.use_deterministic_algorithms(deterministic)
        torch.set_flush_denormal(False)
    return subprocess.CompletedProcess([LASH, *args], code, out.getvalue(), err.getvalue())


@pytest.fixture
def run_lash(tmp_path: Path):
    def run(
        *args: str, timeout: float = 300, process: bool = False
    ) -> subprocess.CompletedProcess[str]:
        return lash(*args, cwd=tmp_path, timeout=timeout, process=process)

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
