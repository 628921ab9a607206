"""The one off-policy learner: every Q function lash trains learns here.

:class:`OffPolicyLearner` owns the replay, the update schedule (learning starts, train
frequency), the ε and β schedules, the priorities, the log cadence and its own checkpoint. It
trains one or more :class:`Critic`\\ s (online and target Q networks with the double-DQN SMDP
update) from the same sampled batches. What tells the learners apart is only how a sampled batch
gets its rewards, a :class:`Relabel` per critic:

- the task reward as stored (``lash solve``, the dqn baseline): :class:`TaskReward`;
- the task reward plus a novelty bonus recomputed at replay time (the rnd baseline);
- the eigen-purpose of every head of a level (the DQN skill learner);
- DCEO's option rewards from its online representation (the dceo baseline).

A decision that took ``k`` primitive steps stores its discounted reward and bootstraps with
``γ^k`` (SMDP); a time limit is not a terminal."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import torch
from torch import nn

from lash_cli.buffers import Batch, PrioritizedReplayBuffer, ReplayBuffer
from lash_cli.config.agent import DQNConfig
from lash_cli.core import device
from lash_cli.core.errors import check_finite
from lash_cli.core.networks import QNetwork
from lash_cli.core.spaces import ObsSpec
from lash_cli.core.state import (
    State,
    load_module_state,
    load_optimizer_state,
    module_state,
    optimizer_state,
)

LogFn = Callable[[str, float, int], None]


@dataclass(frozen=True)
class LinearSchedule:
    """``start`` → ``end`` linearly over ``duration`` steps, then ``end``."""

    start: float
    end: float
    duration: float

    def __call__(self, step: float) -> float:
        frac = min(1.0, step / max(1.0, self.duration))
        return self.start + frac * (self.end - self.start)


def make_replay(cfg: DQNConfig, spec: ObsSpec) -> ReplayBuffer:
    """The replay buffer ``agent.replay`` names, with one stored reward per decision."""
    if cfg.replay == "uniform":
        return ReplayBuffer(cfg.buffer_size, spec)
    return PrioritizedReplayBuffer(cfg.buffer_size, spec, alpha=cfg.per_alpha, beta=cfg.per_beta)


class Relabel(Protocol):
    """How a sampled batch gets one critic's rewards."""

    stats: dict[str, float]  # what it measured in its last call, for the log

    def observe(self, next_obs: np.ndarray) -> None:
        """A decision ending in ``next_obs`` was stored."""
        ...

    def rewards(self, batch: Batch) -> np.ndarray | None:
        """``(B, heads)`` rewards for the critic, or None to skip its update this time."""
        ...

    def state_dict(self) -> State: ...

    def load_state_dict(self, state: State) -> None: ...


class TaskReward:
    """The reward the task gave, as stored."""

    def __init__(self) -> None:
        self.stats: dict[str, float] = {}

    def observe(self, next_obs: np.ndarray) -> None:
        pass

    def rewards(self, batch: Batch) -> np.ndarray | None:
        return batch.reward

    def state_dict(self) -> State:
        return {}

    def load_state_dict(self, state: State) -> None:
        pass


class Critic:
    """Online and target Q networks (``heads × actions`` outputs) with Adam and the double-DQN
    SMDP update: ``y = r + (1 - done) γ^k Q'(s', argmax_a Q(s', a))``, Huber loss, gradient
    clipping, a hard target copy every ``target_update`` updates.

    A decision that leaves the observation as it was (toggle or pickup where nothing is) is
    worth only ``1 - γ^k`` less than the best one under this target, a gap that approximation
    error fills: the greedy policy can then repeat it forever. ``consistent=True`` bootstraps
    such a decision on itself, ``Q'(s, a)`` (Bellemare et al. 2016's consistent Bellman
    operator: the optimal policy is unchanged and a decision that stays put is worth what
    repeating it forever pays). ``value_range=(lo, hi)`` clips ``y`` to the values the return
    can take, so an overestimate cannot feed on itself through such a loop.

    ``horizon=L > 0`` makes it a finite-horizon, undiscounted critic, the exact target of a skill
    that makes ``L`` decisions: heads come in groups of ``L``, head ``g·L + t − 1`` is
    ``Q_t(s, a)`` with ``t`` decisions left, and ``y = r_g + (1 - done) Q'_{t-1}(s', ·)`` with
    ``Q_0 = 0``. Group ``g`` takes reward column ``g``, so one batch trains every skill at every
    number of decisions left."""

    def __init__(
        self,
        spec: ObsSpec,
        n_actions: int,
        n_heads: int,
        cfg: DQNConfig,
        seed: int,
        horizon: int = 0,
        value_range: tuple[float, float] | None = None,
        consistent: bool = False,
    ) -> None:
        if horizon and n_heads % horizon:
            raise ValueError(f"{n_heads} heads are not groups of horizon={horizon}")
        self.cfg, self.horizon, self.value_range = cfg, horizon, value_range
        self.consistent = consistent
        torch.manual_seed(seed)
        self.q = QNetwork(spec, n_actions, n_heads, cfg.hidden, cfg.torso)
        self.target = QNetwork(spec, n_actions, n_heads, cfg.hidden, cfg.torso)
        self.target.load_state_dict(self.q.state_dict())
        self.target.requires_grad_(False)
        # fused Adam: one kernel for all parameters, faster per CPU step than the default
        self.optim = torch.optim.Adam(self.q.parameters(), lr=cfg.lr, fused=True)
        self.updates = 0
        self.td_errors = np.zeros(0, np.float32)  # |δ| of the last batch (mean over heads)

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        """``(B, heads, actions)`` Q values of the online network."""
        return self.q.values(obs)

    def act(self, obs: np.ndarray, head: int, epsilon: float, rng: np.random.Generator) -> int:
        """ε-greedy action of one head."""
        if rng.random() < epsilon:
            return int(rng.integers(self.q.n_actions))
        return int(self.q_values(obs)[0, head].argmax())

    def update(self, batch: Batch, reward: np.ndarray) -> dict[str, float]:
        """One gradient step on every head; leaves the batch's ``|δ|`` in :attr:`td_errors`."""
        obs = device.tensor(batch.obs)
        next_obs = device.tensor(batch.next_obs)
        action = device.tensor(batch.action)
        r = device.tensor(reward)  # (B, H), or (B, H / horizon)
        gamma = 1.0 if self.horizon else self.cfg.gamma
        discount = device.tensor((1.0 - batch.done) * gamma**batch.steps, dtype=torch.float32)
        with torch.no_grad():
            next_target = self.target(next_obs)  # (B, H, A)
            if self.cfg.double:
                best = self.q(next_obs).argmax(-1, keepdim=True)
            else:
                best = next_target.argmax(-1, keepdim=True)
            if self.consistent:  # a decision that stayed put bootstraps on itself
                stayed = (batch.obs == batch.next_obs).reshape(len(batch.obs), -1).all(-1)
                taken = action.view(-1, 1, 1).expand_as(best)
                best = torch.where(device.tensor(stayed).view(-1, 1, 1), taken, best)
            next_value = next_target.gather(-1, best).squeeze(-1)
            if self.horizon:
                r = r.repeat_interleave(self.horizon, dim=1)
                next_value = self._one_decision_fewer(next_value)
            y = r + discount[:, None] * next_value
            if self.value_range is not None:
                y = y.clamp(*self.value_range)
        q_all = self.q(obs)
        index = action.view(-1, 1, 1).expand(-1, q_all.shape[1], 1)
        q_taken = q_all.gather(-1, index).squeeze(-1)
        per_sample = nn.functional.smooth_l1_loss(q_taken, y, reduction="none").mean(-1)
        if batch.weights is None:
            loss = per_sample.mean()
        else:  # prioritized replay: importance weights undo the sampling bias
            loss = (device.tensor(batch.weights) * per_sample).mean()
        self.td_errors = device.numpy((y - q_taken).abs().mean(-1))
        check_finite("losses/td_loss", loss.item())
        self.optim.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(self.q.parameters(), self.cfg.max_grad_norm)
        self.optim.step()
        self.updates += 1
        if self.updates % self.cfg.target_update == 0:
            self.target.load_state_dict(self.q.state_dict())
        return {"losses/td_loss": loss.item(), "losses/q_values": q_taken.mean().item()}

    def _one_decision_fewer(self, value: torch.Tensor) -> torch.Tensor:
        """``(B, H)`` values with ``t`` decisions left moved to the heads with ``t + 1``;
        the heads with one decision left get 0 (the skill ends after it)."""
        grouped = value.view(len(value), -1, self.horizon)
        shifted = torch.cat([torch.zeros_like(grouped[..., :1]), grouped[..., :-1]], -1)
        return shifted.reshape(value.shape)

    def state_dict(self) -> State:
        return {
            "q": module_state(self.q),
            "target": module_state(self.target),
            "optim": optimizer_state(self.optim),
            "updates": self.updates,
        }

    def load_state_dict(self, state: State) -> None:
        load_module_state(self.q, state["q"])
        load_module_state(self.target, state["target"])
        load_optimizer_state(self.optim, state["optim"])
        self.updates = int(state["updates"])


@dataclass
class Head:
    """A critic, how its batches are relabelled, and whether its TD errors set the priorities.
    ``tag`` is inserted in its loss names (``losses/<tag>td_loss``)."""

    critic: Critic
    relabel: Relabel = field(default_factory=TaskReward)
    prioritize: bool = True
    tag: str = ""


class OffPolicyLearner:
    """Replay, schedules, priorities and log cadence around one or more critics.

    ``horizon`` is the length of the learner's run in the steps its callers pass (a task's
    budget, a level's ``skills.steps``): ε follows ``epsilon`` over it and prioritized
    replay's β anneals to 1 over it."""

    def __init__(
        self,
        heads: Mapping[str, Head],
        replay: ReplayBuffer,
        cfg: DQNConfig,
        epsilon: LinearSchedule,
        horizon: int,
        rng: np.random.Generator,
        log: LogFn | None = None,
    ) -> None:
        self.heads, self.replay, self.cfg = dict(heads), replay, cfg
        self.epsilon, self.rng, self.log = epsilon, rng, log
        self.beta = LinearSchedule(cfg.per_beta, 1.0, horizon)
        self.critic = next(iter(self.heads.values())).critic  # the one that acts
        self.stored = 0
        self.updates = 0
        self.log_offset = 0  # added to ``step`` on the log's axis (discover: earlier levels)

    def act(self, obs: np.ndarray, step: int, head: int = 0) -> int:
        """ε-greedy behaviour at ``step`` of the schedule."""
        return self.critic.act(obs, head, self.epsilon(step), self.rng)

    def greedy(self, obs: np.ndarray, epsilon: float, head: int = 0) -> int:
        return self.critic.act(obs, head, epsilon, self.rng)

    def store(
        self,
        obs: np.ndarray,
        action: int,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
        steps: int,
    ) -> None:
        self.replay.add(obs, action, reward, next_obs, terminated, steps)
        self.heard(next_obs)

    def heard(self, next_obs: np.ndarray) -> None:
        """A decision ending in ``next_obs`` was stored in the replay (here, or by whoever owns
        a replay shared with this learner): it counts towards the update schedule."""
        for h in self.heads.values():
            h.relabel.observe(next_obs)
        self.stored += 1

    def due(self) -> bool:
        """Whether the decision just stored triggers a gradient step."""
        filled = len(self.replay) >= self.cfg.learning_starts
        return filled and self.stored % self.cfg.train_freq == 0

    def learn(self, step: int) -> dict[str, float]:
        """Sample one batch, relabel it for every critic, update them, reprioritize."""
        if isinstance(self.replay, PrioritizedReplayBuffer):
            self.replay.beta = self.beta(step)
        batch = self.replay.sample(self.cfg.batch_size, self.rng)
        stats: dict[str, float] = {}
        td: list[np.ndarray] = []
        for h in self.heads.values():
            reward = h.relabel.rewards(batch)
            stats.update(h.relabel.stats)
            if reward is None:
                continue
            for tag, value in h.critic.update(batch, reward).items():
                stats[tag.replace("losses/", f"losses/{h.tag}")] = value
            if h.prioritize:
                td.append(h.critic.td_errors)
        if td:
            self.replay.update_priorities(batch.indices, td[0] if len(td) == 1 else np.mean(td, 0))
        self.updates += 1
        if self.log is not None and self.updates % self.cfg.log_every == 1:
            at = self.log_offset + step
            for tag, value in stats.items():
                self.log(tag, value, at)
            self.log("charts/epsilon", self.epsilon(step), at)
        return stats

    def observe(
        self,
        obs: np.ndarray,
        action: int,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
        steps: int,
        step: int,
    ) -> dict[str, float]:
        """Store one decision and learn when due; returns the losses of an update."""
        self.store(obs, action, reward, next_obs, terminated, steps)
        return self.learn(step) if self.due() else {}

    def state_dict(self) -> State:
        return {
            "heads": {
                name: {"critic": h.critic.state_dict(), "relabel": h.relabel.state_dict()}
                for name, h in self.heads.items()
            },
            "replay": self.replay.state_dict(),
            "stored": self.stored,
            "updates": self.updates,
        }

    def load_state_dict(self, state: State) -> None:
        for name, h in self.heads.items():
            h.critic.load_state_dict(state["heads"][name]["critic"])
            h.relabel.load_state_dict(state["heads"][name]["relabel"])
        self.replay.load_state_dict(state["replay"])
        self.stored, self.updates = int(state["stored"]), int(state["updates"])
