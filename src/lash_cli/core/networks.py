"""Every network lash builds comes from :func:`build`, keyed by the observation spec: the
Laplacian encoder, the Q networks of skills, tasks and DCEO's options, RND's target and
predictor, DCEO's representation. A new observation type adds its torso here, in one place.

A network is one ``nn.Sequential``: the torso's layers, then a linear layer to the outputs. Its
parameter names (``net.0.weight``, ...) are what DAG weight files store."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np
import torch
from torch import nn

from lash_cli.core.spaces import ObsSpec

TORSOS = ("mlp",)


def torso_for(spec: ObsSpec, torso: str = "auto") -> str:
    """The torso a spec gets: an MLP for flat vectors."""
    if torso == "auto":
        return "mlp"
    if torso not in TORSOS:
        raise ValueError(f"torso {torso!r} is unknown: allowed auto, {', '.join(TORSOS)}")
    return torso


def build(spec: ObsSpec, hidden: Sequence[int], out_dim: int, torso: str = "auto") -> nn.Sequential:
    """Torso layers for ``spec`` followed by a linear layer to ``out_dim`` outputs."""
    torso_for(spec, torso)
    layers: list[nn.Module] = []
    width = spec.dim
    for h in hidden:
        layers += [nn.Linear(width, int(h)), nn.ReLU()]
        width = int(h)
    layers.append(nn.Linear(width, out_dim))
    return nn.Sequential(*layers)


class QNetwork(nn.Module):
    """A shared torso with ``n_heads × n_actions`` outputs: one head per skill of a level (one
    head for a task)."""

    def __init__(self, spec: ObsSpec, n_actions: int, n_heads: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.spec, self.n_actions, self.n_heads = spec, n_actions, n_heads
        self.hidden = tuple(int(h) for h in hidden)
        self.net = build(spec, self.hidden, n_heads * n_actions)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs).view(-1, self.n_heads, self.n_actions)

    @torch.no_grad()
    def values(self, obs: np.ndarray) -> np.ndarray:
        """``(B, heads, actions)`` Q values of numpy observations."""
        x = torch.as_tensor(obs, dtype=torch.float32).reshape(-1, *self.spec.shape)
        return self(x).numpy()

    def arch(self) -> dict[str, Any]:
        return {
            "obs_dim": self.spec.dim,
            "n_actions": self.n_actions,
            "n_heads": self.n_heads,
            "hidden": list(self.hidden),
            "torso": "mlp",
        }

    @classmethod
    def from_arch(cls, arch: Mapping[str, Any]) -> QNetwork:
        torso_for(ObsSpec.vector(int(arch["obs_dim"])), str(arch.get("torso", "mlp")))
        return cls(
            ObsSpec.vector(int(arch["obs_dim"])),
            int(arch["n_actions"]),
            int(arch["n_heads"]),
            [int(h) for h in arch["hidden"]],
        )


class Encoder(nn.Module):
    """The Laplacian representation f: S → R^d. Column i approximates the eigenvector with the
    i-th smallest eigenvalue, so column 0 is close to constant and carries no skill."""

    def __init__(self, spec: ObsSpec, d: int, hidden: Sequence[int]) -> None:
        super().__init__()
        if spec.dim < 1 or d < 1:
            raise ValueError(f"encoder needs obs_dim >= 1 and d >= 1, got {spec.dim}, {d}")
        self.spec, self.d = spec, int(d)
        self.hidden = tuple(int(h) for h in hidden)
        self.net = build(spec, self.hidden, self.d)

    @property
    def obs_dim(self) -> int:
        return self.spec.dim

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """(B, *shape) -> (B, d)."""
        return self.net(obs)

    @torch.no_grad()
    def embed(self, obs: np.ndarray, batch_size: int = 65536) -> np.ndarray:
        """Embed numpy observations without gradients, for metrics, purposes and figures."""
        x = np.asarray(obs, np.float32)
        outs = [
            self(torch.from_numpy(x[i : i + batch_size])).numpy()
            for i in range(0, len(x), batch_size)
        ]
        return np.concatenate(outs, axis=0) if outs else np.zeros((0, self.d), np.float32)

    def arch(self) -> dict[str, Any]:
        return {"obs_dim": self.spec.dim, "d": self.d, "hidden": list(self.hidden), "torso": "mlp"}

    @classmethod
    def from_arch(cls, arch: Mapping[str, Any]) -> Encoder:
        torso_for(ObsSpec.vector(int(arch["obs_dim"])), str(arch.get("torso", "mlp")))
        return cls(
            ObsSpec.vector(int(arch["obs_dim"])), int(arch["d"]), [int(h) for h in arch["hidden"]]
        )


@contextmanager
def seeded(seed: int) -> Iterator[None]:
    """New networks built inside draw their initial weights from ``seed`` alone; the caller's
    global torch RNG is left as it was."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        yield
