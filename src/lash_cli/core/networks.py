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

from lash_cli.core import device
from lash_cli.core.spaces import ObsSpec

TORSOS = ("mlp", "cnn", "embed")

CENTRE = True
"""Whether cells and pixels are centred (:class:`Centre`); benchmarks switch it off to
measure what it does."""
CELL_SCALE = 1.0
"""Cells codes enter the cnn torso divided by this."""
PIXEL_SCALE = 1.0
"""Pixels enter the cnn torso divided by this: as they are, since after centring only the
agent's tile and the objects it moved differ, and a smaller signal left the encoder's output
constant (docs/observations.md)."""
PIXEL_STEM = (16, 4)
"""(channels, kernel and stride) of the pixel torso's first convolution: one output per 4x4
patch, a MiniGrid cell at the default tile size, so pixels then go through the cells stack."""
CELL_VOCAB = (11, 6, 4, 67)
"""How many codes each channel of a cell observation takes, for the embed torso: MiniGrid's
object and colour indices, the state (a door's, or the agent's direction), and the 4th channel
(what the agent carries on the grid, its direction in the agent's view)."""
EMBED = 8
"""Width of the embed torso's learned vector per cell code."""
CONV = ((16, 2),)
"""(channels, stride) of the cnn torso's 3x3 convolutions, then the MLP widths. Small on
purpose: what a step costs on the CPU per design is in docs/observations.md."""


def torso_for(spec: ObsSpec, torso: str = "auto") -> str:
    """The torso a spec gets: an MLP for flat vectors, the cnn torso for cells and pixels
    (``embed``, asked for, reads cells only)."""
    if torso == "auto":
        return "mlp" if spec.kind == "vector" else "cnn"
    if torso not in TORSOS:
        raise ValueError(f"torso {torso!r} is unknown: allowed auto, {', '.join(TORSOS)}")
    if torso == "embed" and spec.kind != "cells":
        raise ValueError(f"the embed torso reads grid or egocentric cells, not {spec.kind}")
    return torso


class Centre(nn.Module):
    """Subtracts the mean of the first batch (of two or more) the network sees in training
    mode: a data-dependent initialisation, kept in the weights file with the rest. A grid or a
    frame is almost the same static background in every state; the few cells where states
    differ carry the signal, and the networks learn from them only once the background is taken
    away (docs/observations.md measures it)."""

    def __init__(self, shape: Sequence[int]) -> None:
        super().__init__()
        self.mean: torch.Tensor
        self.ready: torch.Tensor
        self.register_buffer("mean", torch.zeros(tuple(shape)))
        self.register_buffer("ready", torch.zeros((), dtype=torch.bool))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x.float()
        if self.training and x.shape[0] > 1 and not bool(self.ready):
            self.mean.copy_(x.detach().mean(0))
            self.ready.fill_(True)
        return x - self.mean


class Cells(nn.Module):
    """(B, W, H, C) centred MiniGrid codes -> (B, C, W, H), the codes as numbers (as MiniGrid's
    reference agents feed them, not as per-code embeddings, which cost several times as much
    per step on the CPU) and not scaled down: after centring, the one cell where the agent
    stands is all that differs, and a smaller signal left the encoder's output constant."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x.float().div(CELL_SCALE).permute(0, 3, 1, 2)


class Embed(nn.Module):
    """(B, W, H, C) MiniGrid codes -> (B, EMBED, W, H): each channel's code looks up a learned
    vector and a cell is the sum of its channels' vectors, so a door that opens or a key that is
    carried moves its cell as far as any other change does, where :class:`Cells` moves it by a
    difference of code numbers. Centred as :class:`Centre` centres: minus the cell's mean
    vector under the code frequencies of the first batch it trains on, so a static background
    is zero."""

    def __init__(self, shape: Sequence[int], dim: int, centre: bool) -> None:
        super().__init__()
        width, height, channels = (int(n) for n in shape)
        if channels != len(CELL_VOCAB):
            raise ValueError(f"the embed torso reads {len(CELL_VOCAB)} channels, not {channels}")
        self.vocab, self.centre = sum(CELL_VOCAB), centre
        self.table = nn.Embedding(self.vocab, dim)
        self.offsets: torch.Tensor
        self.frequency: torch.Tensor
        self.ready: torch.Tensor
        offsets = torch.tensor((0, *CELL_VOCAB[:-1])).cumsum(0)
        self.register_buffer("offsets", offsets)
        self.register_buffer("frequency", torch.zeros(width, height, self.vocab))
        self.register_buffer("ready", torch.zeros((), dtype=torch.bool))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        idx = x.long() + self.offsets
        if self.centre and self.training and x.shape[0] > 1 and not bool(self.ready):
            cells = torch.arange(idx.shape[1] * idx.shape[2], device=idx.device)
            flat = (cells.view(1, -1, 1) * self.vocab + idx.flatten(1, 2)).flatten()
            counts = torch.zeros(self.frequency.numel(), device=idx.device)
            counts.index_add_(0, flat, torch.ones(flat.shape, device=idx.device))
            self.frequency.copy_(counts.view_as(self.frequency) / x.shape[0])
            self.ready.fill_(True)
        table = self.table.weight
        h = table[idx].sum(-2)  # indexing: faster per CPU step than nn.Embedding's own call
        if self.centre:
            h = h - self.frequency @ table
        return h.permute(0, 3, 1, 2)


class Pixels(nn.Module):
    """(B, H, W, 3) centred pixels -> (B, 3, H, W)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x.float().div(PIXEL_SCALE).permute(0, 3, 1, 2)


class Flat(nn.Module):
    """Any observation -> (B, dim) floats, for the MLP torso."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x.float().flatten(1)


def _conv_out(size: int, stride: int) -> int:
    return (size - 1) // stride + 1  # 3x3, padding 1


def build(spec: ObsSpec, hidden: Sequence[int], out_dim: int, torso: str = "auto") -> nn.Sequential:
    """Torso layers for ``spec`` followed by a linear layer to ``out_dim`` outputs. Cells and
    pixels are first centred (:class:`Centre`); the cnn torso then scales them (pixels through
    ``PIXEL_STEM``), ``CONV``, then the MLP widths. The embed torso looks cells up
    (:class:`Embed`, centred itself) into the same ``CONV`` stack. Weights are drawn on the CPU,
    then the network moves to the run's device (:mod:`lash_cli.core.device`)."""
    kind = torso_for(spec, torso)
    centred = spec.kind != "vector" and CENTRE and kind != "embed"
    layers: list[nn.Module] = [Centre(spec.shape)] if centred else []
    if kind == "mlp":
        if spec.kind != "vector":
            layers.append(Flat())
        width = spec.dim
    else:
        if spec.kind == "vector":
            raise ValueError("the cnn torso needs a grid, egocentric or pixel observation")
        if kind == "embed":
            layers.append(Embed(spec.shape, EMBED, CENTRE))
            channels, size = EMBED, list(spec.shape[:2])
        elif spec.kind == "cells":
            layers.append(Cells())
            channels, size = spec.shape[-1], list(spec.shape[:2])
        else:
            out, k = PIXEL_STEM
            layers += [Pixels(), nn.Conv2d(3, out, k, stride=k), nn.ReLU()]
            channels, size = out, [(n - k) // k + 1 for n in spec.shape[:2]]
        for out, stride in CONV:
            layers += [nn.Conv2d(channels, out, 3, stride=stride, padding=1), nn.ReLU()]
            channels, size = out, [_conv_out(n, stride) for n in size]
        layers.append(nn.Flatten())
        width = channels * size[0] * size[1]
    for h in hidden:
        layers += [nn.Linear(width, int(h)), nn.ReLU()]
        width = int(h)
    layers.append(nn.Linear(width, out_dim))
    return nn.Sequential(*layers).to(device.current())


def spec_of(arch: Mapping[str, Any]) -> ObsSpec:
    """The observation spec a saved architecture was built for."""
    if "obs_spec" in arch:
        return ObsSpec.from_dict(dict(arch["obs_spec"]))
    return ObsSpec.vector(int(arch["obs_dim"]))


class QNetwork(nn.Module):
    """A shared torso with ``n_heads × n_actions`` outputs: one head per skill of a level (one
    head for a task)."""

    def __init__(
        self,
        spec: ObsSpec,
        n_actions: int,
        n_heads: int,
        hidden: Sequence[int],
        torso: str = "auto",
    ) -> None:
        super().__init__()
        self.spec, self.n_actions, self.n_heads = spec, n_actions, n_heads
        self.hidden = tuple(int(h) for h in hidden)
        self.torso = torso_for(spec, torso)
        self.net = build(spec, self.hidden, n_heads * n_actions, self.torso)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs).view(-1, self.n_heads, self.n_actions)

    @torch.no_grad()
    def values(self, obs: np.ndarray) -> np.ndarray:
        """``(B, heads, actions)`` Q values of numpy observations."""
        x = device.tensor(np.asarray(obs, self.spec.dtype)).reshape(-1, *self.spec.shape)
        return device.numpy(self(x))

    def arch(self) -> dict[str, Any]:
        return {
            "obs_dim": self.spec.dim,
            "obs_spec": self.spec.to_dict(),
            "n_actions": self.n_actions,
            "n_heads": self.n_heads,
            "hidden": list(self.hidden),
            "torso": self.torso,
        }

    @classmethod
    def from_arch(cls, arch: Mapping[str, Any]) -> QNetwork:
        return cls(
            spec_of(arch),
            int(arch["n_actions"]),
            int(arch["n_heads"]),
            [int(h) for h in arch["hidden"]],
            str(arch.get("torso", "mlp")),
        )


class Encoder(nn.Module):
    """The Laplacian representation f: S → R^d. Column i approximates the eigenvector with the
    i-th smallest eigenvalue, so column 0 is close to constant and carries no skill."""

    def __init__(
        self,
        spec: ObsSpec,
        d: int,
        hidden: Sequence[int],
        torso: str = "auto",
        keep: Sequence[int] | None = None,
    ) -> None:
        super().__init__()
        if spec.dim < 1 or d < 1:
            raise ValueError(f"encoder needs obs_dim >= 1 and d >= 1, got {spec.dim}, {d}")
        self.spec, self.d = spec, int(d)
        self.hidden = tuple(int(h) for h in hidden)
        self.torso = torso_for(spec, torso)
        self.net = build(spec, self.hidden, self.d, self.torso)
        # ``keep``: the only vector entries f may read (the others are zeroed), so that the
        # same architecture can be restricted to, e.g., the agent's position.
        self.keep = None if keep is None else tuple(int(i) for i in keep)
        mask = None
        if self.keep is not None:
            if len(spec.shape) != 1 or not all(0 <= i < spec.dim for i in self.keep):
                raise ValueError(f"keep={self.keep} does not index a vector of shape {spec.shape}")
            mask = torch.zeros(spec.dim)
            mask[list(self.keep)] = 1.0
        self.mask: torch.Tensor | None
        self.register_buffer("mask", None if mask is None else mask.to(device.current()))

    @property
    def obs_dim(self) -> int:
        return self.spec.dim

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """(B, *shape) -> (B, d)."""
        return self.net(obs if self.mask is None else obs * self.mask)

    @torch.no_grad()
    def embed(self, obs: np.ndarray, batch_size: int = 65536) -> np.ndarray:
        """Embed numpy observations without gradients, for metrics, purposes and figures."""
        x = np.asarray(obs, self.spec.dtype)
        outs = [
            device.numpy(self(device.tensor(x[i : i + batch_size])))
            for i in range(0, len(x), batch_size)
        ]
        return np.concatenate(outs, axis=0) if outs else np.zeros((0, self.d), np.float32)

    def arch(self) -> dict[str, Any]:
        return {
            "obs_dim": self.spec.dim,
            "obs_spec": self.spec.to_dict(),
            "d": self.d,
            "hidden": list(self.hidden),
            "torso": self.torso,
            **({} if self.keep is None else {"keep": list(self.keep)}),
        }

    @classmethod
    def from_arch(cls, arch: Mapping[str, Any]) -> Encoder:
        return cls(
            spec_of(arch),
            int(arch["d"]),
            [int(h) for h in arch["hidden"]],
            str(arch.get("torso", "mlp")),
            arch.get("keep"),
        )


@contextmanager
def seeded(seed: int) -> Iterator[None]:
    """New networks built inside draw their initial weights from ``seed`` alone; the caller's
    global torch RNG is left as it was."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        yield
