"""The eigen-purpose: the reward of a level's skills, ``sign · (f_e(s') − f_e(s)) / scale``
(Alg. 3), and how the level picks its eigenvectors and scales.

The reward telescopes, so any observed decision trains every skill of the level off-policy,
whatever the behaviour that made it."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from lash_cli.buffers import Batch, TrajectoryBuffer
from lash_cli.config.discover import SkillsConfig
from lash_cli.core import device
from lash_cli.core.networks import Encoder
from lash_cli.core.spaces import state_key
from lash_cli.core.state import State


class EigenPurpose:
    """Reward vector of a level's skills; ``f`` is memoised per state (the encoder is frozen)."""

    def __init__(
        self,
        encoder: Encoder,
        eigenvectors: Sequence[int],
        signs: Sequence[int],
        scales: Sequence[float],
    ) -> None:
        self.encoder = encoder
        self.columns = np.asarray(eigenvectors) - 1  # 1-based eigenvector index -> column
        self.weights = np.asarray(signs, np.float32) / np.asarray(scales, np.float32)
        self._memo: dict[bytes, np.ndarray] = {}

    def f(self, obs: np.ndarray) -> np.ndarray:
        key = state_key(obs)
        v = self._memo.get(key)
        if v is None:
            with torch.no_grad():
                x = device.tensor(np.asarray(obs, self.encoder.spec.dtype))[None]
                full = device.numpy(self.encoder(x)[0])
            v = full[self.columns] * self.weights
            self._memo[key] = v
        return v

    def batch(self, obs: np.ndarray) -> np.ndarray:
        """``f`` of many observations at once, shape ``(n, skills)``."""
        return self.encoder.embed(obs)[:, self.columns] * self.weights

    def __call__(self, obs: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
        return self.f(next_obs) - self.f(obs)


class PurposeReward:
    """The eigen-purpose of heads ``columns`` on a replayed batch: a
    :class:`~lash_cli.agents.learner.Relabel` for the DQN skill learner."""

    def __init__(self, purpose: EigenPurpose, columns: slice) -> None:
        self.purpose, self.columns = purpose, columns
        self.stats: dict[str, float] = {}

    def observe(self, next_obs: np.ndarray) -> None:
        pass

    def rewards(self, batch: Batch) -> np.ndarray:
        rows = [self.purpose(o, n) for o, n in zip(batch.obs, batch.next_obs, strict=True)]
        return np.stack(rows)[:, self.columns]

    def state_dict(self) -> State:
        return {}

    def load_state_dict(self, state: State) -> None:
        pass


def one_step_scales(
    encoder: Encoder, buffer: TrajectoryBuffer, rng: np.random.Generator, n: int = 4096
) -> np.ndarray:
    """Mean ``|f_i(s_{t+1}) − f_i(s_t)|`` per column: makes one good primitive step worth ~1."""
    u, v = buffer.sample_pairs(n, rng, offset_lambda=0.0)
    with torch.no_grad():
        diff = (encoder(device.tensor(v)) - encoder(device.tensor(u))).abs()
    moved = diff.sum(1) > 0
    scale = device.numpy(diff[moved].mean(0)) if bool(moved.any()) else np.ones(diff.shape[1])
    return np.maximum(scale, 1e-6)


def reward_unit(skills: SkillsConfig, option_length: int, level: int) -> float:
    """One-step units per unit of a level's skill reward. A decision at level ``l`` of the DAG
    runs up to ``L^(l-1)`` primitive steps, so its rewards and TD errors are up to that many
    one-step units; the DQN critics' Huber loss is linear beyond 1 and fits such errors by their
    sign alone. ``skills.reward_unit=decision`` divides them by ``L^(l-1)`` for the dqn and
    timed learners; the planned learner's value iteration needs no unit."""
    if skills.reward_unit == "step" or skills.learner == "planned" or skills.hierarchy == "flat":
        return 1.0
    return float(option_length ** (level - 1))


def choose_eigenvectors(
    n_skills: int, f_new: np.ndarray, f_old: list[np.ndarray], max_corr: float
) -> tuple[list[int], list[int], list[int]]:
    """Pick ``(eigenvectors, signs, skipped)``: eigenvectors 2, 3, ... (1-based) each with both
    signs, skipping any whose |correlation| with an eigenvector already used by a DAG skill
    exceeds ``max_corr`` (levels would otherwise relearn the same skill)."""
    d = f_new.shape[1]
    candidates, skipped = [], []
    for e in range(2, d + 1):
        col = f_new[:, e - 1]
        corr = [abs(np.corrcoef(col, old)[0, 1]) for old in f_old if np.std(old) > 0]
        if np.std(col) > 0 and corr and max(corr) > max_corr:
            skipped.append(e)
        else:
            candidates.append(e)
    candidates += skipped  # fall back on correlated ones rather than learn too few skills
    eigs: list[int] = []
    signs: list[int] = []
    for e in candidates:
        for sign in (1, -1):
            if len(eigs) < n_skills:
                eigs.append(e)
                signs.append(sign)
    return eigs, signs, [e for e in skipped if e not in eigs]
