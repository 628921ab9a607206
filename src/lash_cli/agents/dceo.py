"""Deep Covering Eigenoptions (Klissarov & Machado 2023), the reward-using baseline.

Online, from the agent's own experience: a Laplacian representation ``f`` (the same learner as
discovery), and one option per non-constant eigenvector, trained by DQN on
``r_i = f_i(s') − f_i(s)``. Behaviour: when ε-exploration fires, an option starts with
probability ``option_prob`` (uniformly chosen; it then acts greedily and ends with probability
``termination`` after every step, mean duration 1/termination), else a random primitive. The main
agent is primitive DQN on the extrinsic reward; all networks learn from one replay."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from lash_cli.agents.dqn import DQN
from lash_cli.agents.task import DQNAgent
from lash_cli.buffers import Batch, TrajectoryBuffer
from lash_cli.laplacian.trainer import LaplacianLearner, build_encoder
from lash_cli.schema import DCEOConfig, DQNConfig, TrainConfig
from lash_cli.skills.execute import Outcome
from lash_cli.state import (
    load_module,
    load_optimizer,
    module_arrays,
    optimizer_state,
    rng_state,
    set_rng_state,
)


class DCEOAgent:
    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        cfg: DCEOConfig,
        agent: DQNConfig,
        train: TrainConfig,
        budget: int,
        seed: int,
        rng: np.random.Generator,
    ) -> None:
        assert cfg.laplacian is not None
        self.cfg, self.n_actions, self.rng, self.train, self.budget = (
            cfg,
            n_actions,
            rng,
            train,
            budget,
        )
        self.main = DQNAgent(obs_dim, n_actions, agent, train, budget, seed, rng)
        self.n_options = cfg.laplacian.d - 1
        option_cfg = DQNConfig(**{**agent.__dict__, "gamma": cfg.option_gamma})
        self.options = DQN(obs_dim, n_actions, self.n_options, option_cfg, seed + 1)
        self.encoder = build_encoder(cfg.laplacian, obs_dim, seed + 2)
        self.laplacian = LaplacianLearner(cfg.laplacian, self.encoder, seed + 2)
        self.trajectories = TrajectoryBuffer(cfg.trajectory_capacity, obs_dim)
        self._episode: list[np.ndarray] = []
        self.option: int | None = None
        self.options_started = 0

    def _option_action(self, obs: np.ndarray) -> int:
        assert self.option is not None
        if self.rng.random() < self.cfg.option_epsilon:
            return int(self.rng.integers(self.n_actions))
        return int(self.options.q_values(obs)[0, self.option].argmax())

    def act(self, obs: np.ndarray, step: int) -> int:
        if not self._episode:
            self._episode.append(obs)
        if self.option is None and self.rng.random() < self.train.epsilon(step, self.budget):
            if len(self.trajectories) >= 2 and self.rng.random() < self.cfg.option_prob:
                self.option = int(self.rng.integers(self.n_options))
                self.options_started += 1
            else:
                return int(self.rng.integers(self.n_actions))
        if self.option is not None:
            return self._option_action(obs)
        return self.main.greedy(obs, 0.0)

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        return self.main.greedy(obs, epsilon)

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> dict[str, float]:
        self.main.store(obs, action, out)
        self._episode.append(out.obs)
        if out.ended:
            self.trajectories.add_episode(np.stack(self._episode))
            self._episode = []
            self.option = None
        elif self.option is not None and self.rng.random() < self.cfg.termination:
            self.option = None
        if not self.main.due():
            return {}
        batch = self.main.sample(step)
        stats = self.main.learn(batch)
        if len(self.trajectories) >= 2:
            if self.main.dqn.updates % self.cfg.laplacian_every == 0:
                self.encoder.train()
                stats["losses/laplacian"] = float(self.laplacian.step(self.trajectories)[0])
                self.encoder.eval()
            option_stats = self.options.update(self._option_batch(batch))
            stats["losses/option_td_loss"] = option_stats["losses/td_loss"]
        return stats

    def _option_batch(self, batch: Batch) -> Batch:
        """The replayed decisions relabelled with every option's eigen-purpose reward, each
        column divided by its batch mean |r| (a per-option scale: it leaves each option's optimal
        policy unchanged and keeps the Huber loss in its quadratic range)."""
        with torch.no_grad():
            f = self.encoder(torch.as_tensor(np.concatenate([batch.obs, batch.next_obs])))
        f_s, f_next = f.numpy()[:, 1:].reshape(2, len(batch.obs), -1)
        reward = f_next - f_s
        reward = reward / (np.abs(reward).mean(0, keepdims=True) + 1e-8)
        return Batch(
            obs=batch.obs,
            action=batch.action,
            reward=reward.astype(np.float32),
            next_obs=batch.next_obs,
            done=batch.done,
            steps=batch.steps,
        )

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        return self.main.values(obs)

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        arrays, main_meta = self.main.state()
        option_arrays, option_meta = self.options.state("options")
        lap_arrays, lap_meta = optimizer_state("laplacian.optim", self.laplacian.optimizer)
        arrays.update(option_arrays)
        arrays.update(lap_arrays)
        arrays.update(module_arrays("encoder", self.encoder))
        arrays.update({f"trajectories.{k}": v for k, v in self.trajectories.arrays().items()})
        arrays["laplacian.duals"] = self.laplacian.duals.numpy()
        arrays["episode"] = np.stack(self._episode) if self._episode else np.zeros((0, 1))
        meta = {
            "main": main_meta,
            "options": option_meta,
            "laplacian_optim": lap_meta,
            "laplacian_rng": rng_state(self.laplacian.rng),
            "option": self.option,
            "options_started": self.options_started,
        }
        return arrays, meta

    def load_state(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        self.main.load_state(arrays, meta["main"])
        self.options.load_state("options", arrays, meta["options"])
        load_module("encoder", self.encoder, arrays)
        load_optimizer("laplacian.optim", self.laplacian.optimizer, arrays, meta["laplacian_optim"])
        self.laplacian.duals = torch.from_numpy(np.array(arrays["laplacian.duals"]))
        set_rng_state(self.laplacian.rng, meta["laplacian_rng"])
        prefix = "trajectories."
        self.trajectories.load_arrays(
            {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
        )
        self._episode = list(np.array(arrays["episode"])) if len(arrays["episode"]) else []
        self.option = meta["option"]
        self.options_started = int(meta["options_started"])
