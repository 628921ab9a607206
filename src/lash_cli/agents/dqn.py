"""The one DQN core: a multi-head Q network, target network, double-DQN SMDP backups.

Skills (one head per skill of a level), `solve` and the baselines all train through
:class:`DQN`. A decision that took ``k`` primitive steps bootstraps with ``gamma**k`` (SMDP)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from torch import nn

from lash_cli.buffers import Batch
from lash_cli.errors import check_finite
from lash_cli.schema import DQNConfig
from lash_cli.state import load_module, load_optimizer, module_arrays, optimizer_state


def mlp(in_dim: int, hidden: Sequence[int], out_dim: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(in_dim, h), nn.ReLU()]
        in_dim = h
    layers.append(nn.Linear(in_dim, out_dim))
    return nn.Sequential(*layers)


class QNetwork(nn.Module):
    """Shared trunk, ``n_heads × n_actions`` outputs: one head per skill of a level."""

    def __init__(self, obs_dim: int, n_actions: int, n_heads: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.obs_dim, self.n_actions, self.n_heads = obs_dim, n_actions, n_heads
        self.hidden = tuple(hidden)
        self.net = mlp(obs_dim, hidden, n_heads * n_actions)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs).view(-1, self.n_heads, self.n_actions)

    def arch(self) -> dict[str, Any]:
        return {
            "obs_dim": self.obs_dim,
            "n_actions": self.n_actions,
            "n_heads": self.n_heads,
            "hidden": list(self.hidden),
        }


class DQN:
    """Online and target Q networks with an Adam optimiser and the double-DQN SMDP update."""

    def __init__(
        self, obs_dim: int, n_actions: int, n_heads: int, cfg: DQNConfig, seed: int
    ) -> None:
        self.cfg = cfg
        torch.manual_seed(seed)
        self.q = QNetwork(obs_dim, n_actions, n_heads, cfg.hidden)
        self.target = QNetwork(obs_dim, n_actions, n_heads, cfg.hidden)
        self.target.load_state_dict(self.q.state_dict())
        self.target.requires_grad_(False)
        # fused Adam: one kernel for all parameters, 25 % faster per CPU step than the default
        self.optim = torch.optim.Adam(self.q.parameters(), lr=cfg.lr, fused=True)
        self.updates = 0
        self.td_errors = np.zeros(0, np.float32)  # |δ| of the last batch (mean over heads)

    @torch.no_grad()
    def q_values(self, obs: np.ndarray) -> np.ndarray:
        """``(B, heads, actions)`` Q values of the online network."""
        return self.q(torch.as_tensor(obs, dtype=torch.float32).reshape(-1, self.q.obs_dim)).numpy()

    def act(self, obs: np.ndarray, head: int, epsilon: float, rng: np.random.Generator) -> int:
        """ε-greedy action of one head."""
        if rng.random() < epsilon:
            return int(rng.integers(self.q.n_actions))
        return int(self.q_values(obs)[0, head].argmax())

    def update(self, batch: Batch) -> dict[str, float]:
        """One gradient step on every head: ``y = r + (1 - done) γ^k Q'(s', a*)``. Leaves the
        batch's ``|δ|`` in :attr:`td_errors` for prioritized replay."""
        obs = torch.as_tensor(batch.obs)
        next_obs = torch.as_tensor(batch.next_obs)
        action = torch.as_tensor(batch.action)
        reward = torch.as_tensor(batch.reward)  # (B, H)
        discount = torch.as_tensor(
            (1.0 - batch.done) * self.cfg.gamma**batch.steps, dtype=torch.float32
        )
        with torch.no_grad():
            next_target = self.target(next_obs)  # (B, H, A)
            if self.cfg.double:
                best = self.q(next_obs).argmax(-1, keepdim=True)
            else:
                best = next_target.argmax(-1, keepdim=True)
            next_value = next_target.gather(-1, best).squeeze(-1)
            y = reward + discount[:, None] * next_value
        q_all = self.q(obs)
        index = action.view(-1, 1, 1).expand(-1, q_all.shape[1], 1)
        q_taken = q_all.gather(-1, index).squeeze(-1)
        per_sample = nn.functional.smooth_l1_loss(q_taken, y, reduction="none").mean(-1)
        if batch.weights is None:
            loss = per_sample.mean()
        else:  # prioritized replay: importance weights undo the sampling bias
            loss = (torch.as_tensor(batch.weights) * per_sample).mean()
        self.td_errors = (y - q_taken).detach().abs().mean(-1).numpy()
        check_finite("losses/td_loss", loss.item())
        self.optim.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(self.q.parameters(), self.cfg.max_grad_norm)
        self.optim.step()
        self.updates += 1
        if self.updates % self.cfg.target_update == 0:
            self.target.load_state_dict(self.q.state_dict())
        return {"losses/td_loss": loss.item(), "losses/q_values": q_taken.mean().item()}

    def state(self, prefix: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Networks, optimizer and update count, for a checkpoint."""
        optim_arrays, optim_meta = optimizer_state(f"{prefix}.optim", self.optim)
        arrays = {
            **module_arrays(f"{prefix}.q", self.q),
            **module_arrays(f"{prefix}.target", self.target),
            **optim_arrays,
        }
        return arrays, {"updates": self.updates, "optim": optim_meta}

    def load_state(self, prefix: str, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        load_module(f"{prefix}.q", self.q, arrays)
        load_module(f"{prefix}.target", self.target, arrays)
        load_optimizer(f"{prefix}.optim", self.optim, arrays, meta["optim"])
        self.updates = int(meta["updates"])
