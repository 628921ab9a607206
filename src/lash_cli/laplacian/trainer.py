"""Train the Laplacian encoder from stored trajectories, one gradient step at a time.

Threads are left as the caller set them (``torch.set_num_threads``): the discovery loop owns the
process and knows what else runs in it."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np
import torch

from lash_cli.buffers import TrajectoryBuffer
from lash_cli.config.laplacian import LaplacianConfig
from lash_cli.core import device
from lash_cli.core.errors import check_finite
from lash_cli.core.networks import Encoder, seeded
from lash_cli.core.spaces import ObsSpec
from lash_cli.core.state import (
    State,
    generator_state,
    load_generator_state,
    load_optimizer_state,
    optimizer_state,
)
from lash_cli.laplacian.objectives import allo_dual_step, allo_loss, ggdo_loss

LogFn = Callable[[str, float, int], None]
ProgressFn = Callable[[int], None]
CheckpointFn = Callable[[int, Encoder], None]


def build_encoder(
    cfg: LaplacianConfig,
    spec: ObsSpec,
    seed: int,
    torso: str,
    keep: Sequence[int] | None = None,
) -> Encoder:
    """A fresh encoder whose initial weights depend on ``seed`` only, without disturbing the
    caller's global torch RNG."""
    with seeded(seed):
        return Encoder(spec, cfg.d, cfg.hidden, torso, keep)


def untrained_encoder(
    cfg: LaplacianConfig, buffer: TrajectoryBuffer, seed: int, torso: str
) -> Encoder:
    """The encoder :func:`train_laplacian` would start from, before any gradient step: its
    columns are random smooth functions of the observation, the control for the eigenvectors.
    Its input centre is fitted on a batch of the size training first sees."""
    encoder = build_encoder(cfg, buffer.spec, seed, torso)
    rng = np.random.default_rng(seed)
    with torch.no_grad():
        encoder.train()
        encoder(device.tensor(buffer.sample_states(4 * cfg.batch_size, rng)))
    return encoder.eval()


class LaplacianLearner:
    """One encoder with its Adam state and (ALLO) duals; :meth:`step` takes one gradient step.

    ``train_laplacian`` drives it for a fixed number of steps; DCEO calls it online."""

    def __init__(self, cfg: LaplacianConfig, encoder: Encoder, seed: int) -> None:
        self.cfg, self.encoder = cfg, encoder
        self.rng = np.random.default_rng(seed)
        self.optimizer = torch.optim.Adam(encoder.parameters(), lr=cfg.lr)
        self.duals = torch.zeros(cfg.d, cfg.d, device=device.current())
        self.allo = cfg.objective == "allo"

    def step(self, buffer: TrajectoryBuffer, lr: float | None = None) -> torch.Tensor:
        """One step on pairs and states from ``buffer``; returns (total, positive,
        orthogonality), detached."""
        cfg, batch = self.cfg, self.cfg.batch_size
        u, v = buffer.sample_pairs(batch, self.rng, cfg.offset_lambda)
        x = buffer.sample_states(batch, self.rng)
        y = buffer.sample_states(batch, self.rng)
        f_u, f_v, f_x, f_y = self.encoder(device.tensor(np.concatenate([u, v, x, y]))).split(batch)
        errors = None
        if self.allo:
            terms = allo_loss(f_u, f_v, f_x, f_y, self.duals, cfg.barrier)
            total, positive, orthogonality = terms.total, terms.positive, terms.orthogonality
            errors = terms.errors
        else:
            total, positive, orthogonality = ggdo_loss(f_u, f_v, f_x, f_y, cfg.beta)
        if lr is not None:
            for group in self.optimizer.param_groups:
                group["lr"] = lr
        check_finite("losses/laplacian", total.item())
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()
        self.optimizer.step()
        if errors is not None:
            self.duals = allo_dual_step(self.duals, errors, cfg.dual_lr, cfg.dual_clip)
        return torch.stack([total.detach(), positive.detach(), orthogonality.detach()])

    def state_dict(self) -> State:
        """Adam's state, the duals and the pair sampler (the encoder is its owner's)."""
        return {
            "optim": optimizer_state(self.optimizer),
            "duals": device.numpy(self.duals).copy(),
            "rng": generator_state(self.rng),
        }

    def load_state_dict(self, state: State) -> None:
        load_optimizer_state(self.optimizer, state["optim"])
        self.duals = device.tensor(np.array(state["duals"]))
        load_generator_state(self.rng, state["rng"])


def train_laplacian(
    cfg: LaplacianConfig,
    buffer: TrajectoryBuffer,
    *,
    seed: int,
    torso: str,
    encoder: Encoder | None = None,
    log: LogFn | None = None,
    progress: ProgressFn | None = None,
    step_offset: int = 0,
    checkpoint: CheckpointFn | None = None,
) -> tuple[Encoder, dict[str, float]]:
    """Run ``cfg.steps`` gradient steps of ``cfg.objective`` on pairs and states from ``buffer``.

    Warm-starts ``encoder`` in place when given (a fresh Adam state and, for ALLO, fresh duals
    each call). ``log(tag, value, step)`` gets window means every ``cfg.log_every`` steps, with
    ``step`` counted from ``step_offset`` so successive calls can share one TensorBoard axis;
    ``progress(n)`` gets the number of steps just done. ``checkpoint(step, encoder)`` runs at the
    same points as ``log`` (e.g. a quality curve); its time is excluded from ``train_seconds``.
    Returns the encoder in eval mode and final stats (plain floats)."""
    if len(buffer) < 2:
        raise ValueError(f"the trajectory buffer holds {len(buffer)} states; need at least 2")
    if encoder is None:
        encoder = build_encoder(cfg, buffer.spec, seed, torso)
    elif encoder.spec != buffer.spec or encoder.d != cfg.d:
        raise ValueError(
            f"warm-start encoder maps {encoder.spec.shape} -> {encoder.d}, "
            f"but the buffer holds {buffer.spec.shape} and laplacian.d is {cfg.d}"
        )
    learner = LaplacianLearner(cfg, encoder, seed)
    d = cfg.d
    allo = learner.allo

    window = torch.zeros(
        3, device=device.current()
    )  # running sums of total, positive, orthogonality over the log window
    window_steps = 0
    last: dict[str, float] = {}
    since_progress = 0
    paused = 0.0  # seconds spent in checkpoint callbacks
    encoder.train()
    start = time.perf_counter()
    for step in range(1, cfg.steps + 1):
        lr = None
        if cfg.lr_final != 1.0:
            fraction = (step - 1) / max(cfg.steps - 1, 1)
            lr = cfg.lr * (1.0 - fraction * (1.0 - cfg.lr_final))
        window += learner.step(buffer, lr)
        window_steps += 1

        if step % cfg.log_every == 0 or step == cfg.steps:
            means = (window / window_steps).tolist()
            last = {"loss": means[0], "loss_positive": means[1], "loss_orthogonality": means[2]}
            if log is not None:
                at = step_offset + step
                log("losses/laplacian", means[0], at)
                log("losses/laplacian_positive", means[1], at)
                log("losses/laplacian_orthogonality", means[2], at)
                if allo:
                    log("laplacian/barrier", float(cfg.barrier), at)
                    for i, value in enumerate(torch.diagonal(learner.duals).tolist()):
                        log(f"laplacian/dual_{i + 1}", value, at)
                    offdiag = torch.tril(learner.duals, diagonal=-1).abs().sum() / max(
                        d * (d - 1) / 2, 1
                    )
                    log("laplacian/dual_offdiag_abs_mean", float(offdiag), at)
            window.zero_()
            window_steps = 0
            if checkpoint is not None:
                paused_at = time.perf_counter()
                checkpoint(step_offset + step, encoder)
                paused += time.perf_counter() - paused_at
        since_progress += 1
        if progress is not None and (step % cfg.progress_every == 0 or step == cfg.steps):
            progress(since_progress)
            since_progress = 0
    seconds = time.perf_counter() - start - paused

    encoder.eval()
    stats: dict[str, float] = {
        "train_seconds": seconds,
        "steps": float(cfg.steps),
        "seconds_per_step": seconds / cfg.steps if cfg.steps else 0.0,
        **last,
    }
    if allo:
        stats["barrier"] = float(cfg.barrier)
        for i, value in enumerate(torch.diagonal(learner.duals).tolist()):
            stats[f"dual_{i + 1}"] = value
    return encoder, stats
