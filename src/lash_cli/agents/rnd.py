"""Random Network Distillation (Burda et al. 2019): a novelty bonus relabelled onto replayed
batches of the off-policy learner.

A frozen random ``target`` net and a trained ``predictor`` net read normalised observations
(running mean/std, clipped); the bonus is the predictor's squared error on ``s'``, divided by
a running std of the discounted intrinsic return (as CleanRL's ``ppo_rnd`` and the paper do).
It is recomputed whenever a batch is replayed, so stale novelty is never stored."""

from __future__ import annotations

import numpy as np
import torch

from lash_cli.buffers import Batch
from lash_cli.config.baseline import RNDConfig
from lash_cli.core import device
from lash_cli.core.networks import build, seeded
from lash_cli.core.spaces import ObsSpec
from lash_cli.core.state import (
    State,
    load_module_state,
    load_optimizer_state,
    module_state,
    optimizer_state,
)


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

    def state_dict(self) -> State:
        return {"mean": np.asarray(self.mean), "var": np.asarray(self.var), "count": self.count}

    def load_state_dict(self, state: State) -> None:
        self.mean, self.var = np.array(state["mean"]), np.array(state["var"])
        self.count = float(state["count"])


class RND:
    """The task reward plus the RND bonus: a :class:`~lash_cli.agents.learner.Relabel`."""

    def __init__(self, spec: ObsSpec, cfg: RNDConfig, seed: int, torso: str) -> None:
        self.cfg = cfg
        # a vector is standardised and clipped (Burda et al.); cells and pixels go to the
        # networks as they are, whose torso embeds or scales them
        self.standardise = spec.kind == "vector"
        with seeded(seed):
            self.target = build(spec, cfg.hidden, cfg.out_dim, torso)
            self.predictor = build(spec, cfg.hidden, cfg.out_dim, torso)
        self.target.requires_grad_(False)
        self.optim = torch.optim.Adam(self.predictor.parameters(), lr=cfg.lr, fused=True)
        self.obs_stats = RunningMeanStd(spec.shape)
        self.return_stats = RunningMeanStd()
        self._return = 0.0
        self.stats: dict[str, float] = {}

    def _normalise(self, obs: np.ndarray) -> torch.Tensor:
        if not self.standardise:
            return device.tensor(obs)
        x = (obs - self.obs_stats.mean) / np.sqrt(self.obs_stats.var + 1e-8)
        return device.tensor(np.clip(x, -self.cfg.obs_clip, self.cfg.obs_clip), dtype=torch.float32)

    def _error(self, x: torch.Tensor) -> torch.Tensor:
        return (self.predictor(x) - self.target(x)).pow(2).mean(-1)

    def observe(self, next_obs: np.ndarray) -> None:
        """Update the observation and intrinsic-return statistics with one new state."""
        self.obs_stats.update(next_obs[None])
        with torch.no_grad():
            r = float(self._error(self._normalise(next_obs[None]))[0])
        self._return = self._return * self.cfg.int_gamma + r
        self.return_stats.update(np.array([self._return]))

    def rewards(self, batch: Batch) -> np.ndarray:
        """Stored reward plus the normalised bonus of each ``s'``; trains the predictor."""
        error = self._error(self._normalise(batch.next_obs))
        loss = error.mean()
        self.optim.zero_grad(set_to_none=True)
        loss.backward()
        self.optim.step()
        self.stats = {"losses/rnd_predictor": loss.item()}
        scale = np.sqrt(self.return_stats.var + 1e-8)
        bonus = (self.cfg.int_coef * device.numpy(error) / scale).astype(np.float32)
        return batch.reward + bonus[:, None]

    def state_dict(self) -> State:
        return {
            "target": module_state(self.target),
            "predictor": module_state(self.predictor),
            "optim": optimizer_state(self.optim),
            "obs_stats": self.obs_stats.state_dict(),
            "return_stats": self.return_stats.state_dict(),
            "return": self._return,
        }

    def load_state_dict(self, state: State) -> None:
        load_module_state(self.target, state["target"])
        load_module_state(self.predictor, state["predictor"])
        load_optimizer_state(self.optim, state["optim"])
        self.obs_stats.load_state_dict(state["obs_stats"])
        self.return_stats.load_state_dict(state["return_stats"])
        self._return = float(state["return"])
