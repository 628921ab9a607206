"""Random Network Distillation (Burda et al. 2019) as a bonus on the DQN core.

A frozen random ``target`` net and a trained ``predictor`` net read normalised observations
(running mean/std, clipped to ±5); the bonus is the predictor's squared error on ``s'``, divided
by a running std of the discounted intrinsic return (as CleanRL's ``ppo_rnd`` and the paper do).
With DQN the bonus is recomputed when a batch is replayed, so stale novelty is not stored."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from lash_cli.agents.dqn import mlp
from lash_cli.buffers import Batch
from lash_cli.schema import RNDConfig
from lash_cli.state import load_module, load_optimizer, module_arrays, optimizer_state


class RunningMeanStd:
    """Mean and variance of a stream, merged batch by batch (Chan et al.)."""

    def __init__(self, shape: tuple[int, ...] = ()) -> None:
        self.mean = np.zeros(shape, np.float64)
        self.var = np.ones(shape, np.float64)
        self.count = 1e-4

    def update(self, x: np.ndarray) -> None:
        x = np.asarray(x, np.float64)
        n = x.shape[0]
        delta = x.mean(0) - self.mean
        total = self.count + n
        self.mean = self.mean + delta * n / total
        m2 = self.var * self.count + x.var(0) * n + delta**2 * self.count * n / total
        self.var = m2 / total
        self.count = total


class RND:
    def __init__(self, obs_dim: int, cfg: RNDConfig, seed: int) -> None:
        self.cfg = cfg
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            self.target = mlp(obs_dim, cfg.hidden, cfg.out_dim)
            self.predictor = mlp(obs_dim, cfg.hidden, cfg.out_dim)
        self.target.requires_grad_(False)
        self.optim = torch.optim.Adam(self.predictor.parameters(), lr=cfg.lr, fused=True)
        self.obs_stats = RunningMeanStd((obs_dim,))
        self.return_stats = RunningMeanStd()
        self._return = 0.0
        self.last_loss = 0.0

    def _normalise(self, obs: np.ndarray) -> torch.Tensor:
        x = (obs - self.obs_stats.mean) / np.sqrt(self.obs_stats.var + 1e-8)
        return torch.as_tensor(
            np.clip(x, -self.cfg.obs_clip, self.cfg.obs_clip), dtype=torch.float32
        )

    def _error(self, x: torch.Tensor) -> torch.Tensor:
        return (self.predictor(x) - self.target(x)).pow(2).mean(-1)

    def observe(self, next_obs: np.ndarray) -> None:
        """Update the observation and intrinsic-return statistics with one new state."""
        self.obs_stats.update(next_obs[None])
        with torch.no_grad():
            r = float(self._error(self._normalise(next_obs[None]))[0])
        self._return = self._return * self.cfg.int_gamma + r
        self.return_stats.update(np.array([self._return]))

    def reward(self, batch: Batch) -> np.ndarray:
        """The normalised bonus of each ``s'`` in the batch; trains the predictor on them."""
        error = self._error(self._normalise(batch.next_obs))
        loss = error.mean()
        self.optim.zero_grad(set_to_none=True)
        loss.backward()
        self.optim.step()
        self.last_loss = loss.item()
        scale = np.sqrt(self.return_stats.var + 1e-8)
        return (self.cfg.int_coef * error.detach().numpy() / scale).astype(np.float32)

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        optim_arrays, optim_meta = optimizer_state("rnd.optim", self.optim)
        arrays = {
            **module_arrays("rnd.target", self.target),
            **module_arrays("rnd.predictor", self.predictor),
            **optim_arrays,
            "rnd.obs_mean": self.obs_stats.mean,
            "rnd.obs_var": self.obs_stats.var,
        }
        meta = {
            "optim": optim_meta,
            "obs_count": self.obs_stats.count,
            "return_stats": [
                self.return_stats.mean.item(),
                self.return_stats.var.item(),
                self.return_stats.count,
            ],
            "return": self._return,
        }
        return arrays, meta

    def load_state(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        load_module("rnd.target", self.target, arrays)
        load_module("rnd.predictor", self.predictor, arrays)
        load_optimizer("rnd.optim", self.optim, arrays, meta["optim"])
        self.obs_stats.mean = np.array(arrays["rnd.obs_mean"])
        self.obs_stats.var = np.array(arrays["rnd.obs_var"])
        self.obs_stats.count = float(meta["obs_count"])
        mean, var, count = meta["return_stats"]
        self.return_stats.mean = np.array(mean)
        self.return_stats.var = np.array(var)
        self.return_stats.count = float(count)
        self._return = float(meta["return"])
