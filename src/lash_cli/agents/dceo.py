"""Deep Covering Eigenoptions (Klissarov & Machado 2023), the reward-using baseline.

Online, from the agent's own experience: a Laplacian representation ``f`` (the same learner as
discovery), and one option per non-constant eigenvector, trained on ``r_i = f_i(s') − f_i(s)``.
Behaviour: when ε-exploration fires, an option starts with probability ``option_prob``
(uniformly chosen; it then acts greedily and ends with probability ``termination`` after
every step, mean duration 1/termination), else a random primitive. The main critic learns the
extrinsic reward; the options are a second critic of the same off-policy learner, their
batches relabelled by :class:`OptionRewards`. ``batching`` trades gradient steps for batch size
at the same samples per env step: on one CPU core a step on a large batch costs far less than
as many steps on its parts."""

from __future__ import annotations

import numpy as np
import torch

from lash_cli.agents.learner import Critic, Head, LogFn, OffPolicyLearner, make_replay
from lash_cli.agents.task import task_schedule
from lash_cli.buffers import Batch, TrajectoryBuffer
from lash_cli.config.agent import DQNConfig, TrainConfig
from lash_cli.config.baseline import DCEOConfig
from lash_cli.core import device
from lash_cli.core.decisions import Outcome
from lash_cli.core.networks import Encoder
from lash_cli.core.spaces import ObsSpec
from lash_cli.core.state import State, load_module_state, module_state
from lash_cli.laplacian.trainer import LaplacianLearner, build_encoder


class OptionRewards:
    """Every option's eigen-purpose on a replayed batch, from the online representation,
    which takes one gradient step every ``every`` updates of the main critic first. Each
    column is divided by its batch mean |r|: a per-option scale that leaves each option's
    optimal policy unchanged and keeps the Huber loss in its quadratic range."""

    def __init__(
        self,
        encoder: Encoder,
        laplacian: LaplacianLearner,
        trajectories: TrajectoryBuffer,
        main: Critic,
        every: int,
    ) -> None:
        self.encoder, self.laplacian, self.trajectories = encoder, laplacian, trajectories
        self.main, self.every = main, every
        self.stats: dict[str, float] = {}

    def observe(self, next_obs: np.ndarray) -> None:
        pass

    def rewards(self, batch: Batch) -> np.ndarray | None:
        self.stats = {}
        if len(self.trajectories) < 2:
            return None
        if self.main.updates % self.every == 0:
            self.encoder.train()
            self.stats["losses/laplacian"] = float(self.laplacian.step(self.trajectories)[0])
            self.encoder.eval()
        with torch.no_grad():
            f = self.encoder(device.tensor(np.concatenate([batch.obs, batch.next_obs])))
        f_s, f_next = device.numpy(f)[:, 1:].reshape(2, len(batch.obs), -1)
        reward = f_next - f_s
        return (reward / (np.abs(reward).mean(0, keepdims=True) + 1e-8)).astype(np.float32)

    def state_dict(self) -> State:
        return {
            "encoder": module_state(self.encoder),
            "laplacian": self.laplacian.state_dict(),
            "trajectories": self.trajectories.state_dict(),
        }

    def load_state_dict(self, state: State) -> None:
        load_module_state(self.encoder, state["encoder"])
        self.laplacian.load_state_dict(state["laplacian"])
        self.trajectories.load_state_dict(state["trajectories"])


class DCEOAgent:
    def __init__(
        self,
        spec: ObsSpec,
        n_actions: int,
        cfg: DCEOConfig,
        agent: DQNConfig,
        train: TrainConfig,
        budget: int,
        seed: int,
        rng: np.random.Generator,
        log: LogFn | None = None,
        value_range: tuple[float, float] | None = None,
        consistent: bool = False,
    ) -> None:
        self.cfg, self.n_actions, self.rng = cfg, n_actions, rng
        k = cfg.batching  # k× the batch, k× less often: the same samples per env step
        agent = agent.replace(
            train_freq=agent.train_freq * k,
            batch_size=agent.batch_size * k,
            target_update=max(1, agent.target_update // k),  # the same copies per env step
        )
        laplacian = cfg.laplacian.replace(batch_size=cfg.laplacian.batch_size * k)
        main = Critic(
            spec, n_actions, 1, agent, seed, value_range=value_range, consistent=consistent
        )
        replay = make_replay(agent, spec)
        self.n_options = cfg.laplacian.d - 1
        self.options = Critic(
            spec, n_actions, self.n_options, agent.replace(gamma=cfg.option_gamma), seed + 1
        )
        encoder = build_encoder(laplacian, spec, seed + 2, agent.torso)
        self.trajectories = TrajectoryBuffer(cfg.trajectory_capacity, spec)
        relabel = OptionRewards(
            encoder,
            LaplacianLearner(laplacian, encoder, seed + 2),
            self.trajectories,
            main,
            cfg.laplacian_every,
        )
        self.learner = OffPolicyLearner(
            {
                "main": Head(main),
                "options": Head(self.options, relabel, prioritize=False, tag="option_"),
            },
            replay,
            agent,
            task_schedule(train, budget),
            budget,
            rng,
            log,
        )
        self._episode: list[np.ndarray] = []
        self.option: int | None = None
        self.options_started = 0

    @property
    def updates(self) -> int:
        return self.learner.updates

    def _option_action(self, obs: np.ndarray) -> int:
        assert self.option is not None
        if self.rng.random() < self.cfg.option_epsilon:
            return int(self.rng.integers(self.n_actions))
        return int(self.options.q_values(obs)[0, self.option].argmax())

    def act(self, obs: np.ndarray, step: int) -> int:
        if not self._episode:
            self._episode.append(obs)
        if self.option is None and self.rng.random() < self.learner.epsilon(step):
            if len(self.trajectories) >= 2 and self.rng.random() < self.cfg.option_prob:
                self.option = int(self.rng.integers(self.n_options))
                self.options_started += 1
            else:
                return int(self.rng.integers(self.n_actions))
        if self.option is not None:
            return self._option_action(obs)
        return self.learner.greedy(obs, 0.0)

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        return self.learner.greedy(obs, epsilon)

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> None:
        self.learner.store(obs, action, out.reward, out.obs, out.terminated, out.steps)
        self._episode.append(out.obs)
        if out.ended:
            self.trajectories.add_episode(np.stack(self._episode))
            self._episode = []
            self.option = None
        elif self.option is not None and self.rng.random() < self.cfg.termination:
            self.option = None
        if self.learner.due():
            self.learner.learn(step)

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        return self.learner.critic.q_values(obs)[:, 0].max(-1)

    def state_dict(self) -> State:
        return {
            "learner": self.learner.state_dict(),
            "episode": np.stack(self._episode) if self._episode else np.zeros((0, 1), np.float32),
            "option": self.option,
            "options_started": self.options_started,
        }

    def load_state_dict(self, state: State) -> None:
        self.learner.load_state_dict(state["learner"])
        self._episode = list(np.array(state["episode"])) if len(state["episode"]) else []
        self.option = state["option"]
        self.options_started = int(state["options_started"])
