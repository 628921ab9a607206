"""`device=`: where networks and updates run. The CPU tests run everywhere; the CUDA tests run
where torch sees a GPU and are skipped elsewhere."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from conftest import ENV, TINY, TINY_TASK
from lash_cli.agents.learner import Critic
from lash_cli.buffers import Batch
from lash_cli.config.agent import DQNConfig
from lash_cli.core import device
from lash_cli.core.errors import ConfigError
from lash_cli.core.networks import Encoder
from lash_cli.core.spaces import ObsSpec
from lash_cli.skills.storage import load_dag

CUDA = torch.cuda.is_available()
needs_cuda = pytest.mark.skipif(not CUDA, reason="torch sees no CUDA device here")
TIMES = {"wall_seconds", "train_seconds", "sps"}


@pytest.fixture
def placed():
    """Restores the process's device after a test that moves it."""
    yield device.use
    device.use("cpu")


@pytest.mark.skipif(CUDA, reason="auto is the CPU only where torch sees no CUDA device")
def test_auto_is_the_cpu_without_cuda_and_a_missing_gpu_is_a_config_error():
    assert device.resolve("auto") == torch.device("cpu")
    with pytest.raises(ConfigError, match=r"device=cuda:0: torch sees 0 CUDA device"):
        device.resolve("cuda:0")


def test_an_unknown_device_name_is_a_config_error():
    with pytest.raises(ConfigError, match="must be cpu, auto, cuda or cuda:N"):
        device.resolve("tpu")


@pytest.mark.parametrize("command", ["discover", "solve", "baseline"])
def test_a_bad_or_missing_device_is_one_line_before_any_work(run_lash, tmp_path, command):
    extra = TINY if command == "discover" else TINY_TASK
    for value, says in [("gpu", "device='gpu' is invalid"), ("cuda:9", "CUDA device")]:
        out = run_lash(command, *extra, f"device={value}", f"hydra.run.dir={tmp_path / value}")
        lines = [line for line in out.stderr.splitlines() if line.strip()]
        if value == "cuda:9" and CUDA and torch.cuda.device_count() > 9:
            continue
        assert out.returncode == 2 and len(lines) == 1 and says in lines[0], out.stderr
        assert not (tmp_path / value / "metrics.json").exists()


def test_metrics_say_where_the_networks_ran_and_auto_changes_nothing_on_the_cpu(run_lash, tmp_path):
    """``device=auto`` is the CPU here (or the GPU where there is one); on the CPU the run
    equals ``device=cpu``'s in every metric but wall-clock time."""
    runs = {}
    for name in ("cpu", "auto"):
        args = ("baseline", "baseline=dqn", *TINY_TASK, f"device={name}")
        out = run_lash(*args, f"hydra.run.dir={tmp_path / name}")
        assert out.returncode == 0, out.stderr[-2000:]
        runs[name] = json.loads((tmp_path / name / "metrics.json").read_text())
    assert runs["cpu"]["device"] == "cpu"
    assert runs["auto"]["device"] == ("cuda" if CUDA else "cpu")
    assert runs["cpu"]["cpu"].endswith(torch.backends.cpu.get_cpu_capability())
    if not CUDA:
        same = {k: v for k, v in runs["cpu"].items() if k not in TIMES}
        assert same == {k: v for k, v in runs["auto"].items() if k not in TIMES}


def _batch(spec: ObsSpec, n: int, rng: np.random.Generator) -> Batch:
    obs = rng.integers(0, 3, (n, *spec.shape)).astype(spec.dtype)
    return Batch(
        obs=obs,
        action=rng.integers(0, 3, n),
        reward=rng.normal(size=(n, 1)).astype(np.float32),
        next_obs=np.roll(obs, 1, axis=0),
        done=np.zeros(n, np.float32),
        steps=np.ones(n),
        weights=None,
        indices=None,
    )


@needs_cuda
def test_on_cuda_networks_updates_and_checkpoints_stay_on_the_gpu(placed):
    """Weights drawn on the CPU (same seed, same start on every device), then updated on the
    GPU; what leaves a network is numpy, and a checkpoint loads back onto the CPU."""
    spec = ObsSpec((6, 6, 3), "uint8", "cells")
    cfg = DQNConfig.of("dqn", hidden=[16], torso="cnn", learning_starts=1)
    cpu = Critic(spec, 3, 2, cfg, seed=0)
    placed("cuda")
    gpu = Critic(spec, 3, 2, cfg, seed=0)
    assert all(p.is_cuda for p in gpu.q.parameters())
    for a, b in zip(cpu.q.parameters(), gpu.q.parameters(), strict=True):
        assert torch.equal(a, b.cpu())
    rng = np.random.default_rng(0)
    batch = _batch(spec, 8, rng)
    gpu.update(batch, batch.reward.repeat(2, 1))
    assert isinstance(gpu.td_errors, np.ndarray) and gpu.q_values(batch.obs).shape == (8, 2, 3)
    encoder = Encoder(spec, 4, [16])
    assert encoder.embed(batch.obs).shape == (8, 4)
    state = gpu.state_dict()
    placed("cpu")
    cpu.load_state_dict(state)
    for a, b in zip(cpu.q.parameters(), gpu.q.parameters(), strict=True):
        assert torch.equal(a, b.cpu())


@needs_cuda
def test_a_deep_grid_discover_on_cuda_is_solved_on_the_cpu(run_lash, tmp_path):
    """The deep path (cnn torso, time-aware skills, latent explorer) on the GPU writes a DAG
    that a CPU solve loads and uses."""
    world = ["env=minigrid", "env.id=MiniGrid-DoorKey-5x5-v0", "env.max_steps=40", "env.obs=grid"]
    grid = [*world, "explorer=latent", "skills.learner=timed"]
    out = run_lash("discover", *grid, "levels=2", *TINY, "device=cuda", "hydra.run.dir=gpu")
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads((tmp_path / "gpu" / "metrics.json").read_text())["device"] == "cuda"
    assert load_dag(tmp_path / "gpu" / "dag").n_levels == 2
    task = [*world, *TINY_TASK[len(ENV) :]]
    out = run_lash("solve", *task, "dag=gpu/dag", "hydra.run.dir=solve")
    assert out.returncode == 0, out.stderr[-3000:]
    metrics = json.loads((tmp_path / "solve" / "metrics.json").read_text())
    assert metrics["status"] == "complete" and metrics["device"] == "cpu"


def test_a_run_may_resume_on_another_device_but_not_under_another_config():
    from lash_cli.runs import resumable

    config = {"seed": 0, "device": "cpu", "resume": False}
    assert resumable(config) == resumable({**config, "device": "cuda:1", "resume": True})
    assert resumable(config) != resumable({**config, "seed": 1})


def test_cpu_kernels_finds_the_ops_that_round_differently_under_other_kernels(tmp_path):
    """benchmarks/cpu_kernels.py: every op and a run equal themselves under this CPU's own
    kernels; torch's generic kernels, forced where vector ones exist, change some op's bits."""
    import re
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "cpu_kernels.py"
    run = " ".join(["baseline", "baseline=dqn", *TINY_TASK])
    args = [sys.executable, str(script), "--run", run, "--only", "ATEN_CPU_CAPABILITY=default"]
    done = subprocess.run(args, capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    cells = [re.split(r"\s{2,}", line.strip()) for line in done.stdout.splitlines()]
    rows = {row[0]: row[1:] for row in cells if len(row) == 3}  # a name and two settings
    ops = ["linear (matmul)", "conv2d", "sum", "softmax", "exp, log", "20 Adam steps of an MLP"]
    assert all(rows[op][0] == "same" for op in ops)
    assert rows["metrics.json"][0] == "same" and rows["final_success_rate"][0] != "None"
    if torch.backends.cpu.get_cpu_capability() != "DEFAULT":
        assert any(rows[op][1] == "DIFFERS" for op in ops)
