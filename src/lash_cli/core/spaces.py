"""What an observation looks like, and what identifies a state: torch-free, for every layer.

:func:`state_key` is the one place that says which observations count as the same state, for
every table keyed by state (the outcome model, plan tables, memos of frozen skills and
purposes). Every observation lash builds is a deterministic function of the state, so equal
bytes are at least the same view; where the observation is Markov (compact, grid, pixels)
they are the same state. An egocentric view is not: two states that look alike from where the
agent stands share a key, which is the aliasing docs/observations.md measures."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

KINDS = ("vector", "cells", "image")
"""vector: floats for an MLP; cells: MiniGrid codes per cell (uint8, last axis the channels);
image: RGB pixels (uint8)."""


@dataclass(frozen=True)
class ObsSpec:
    """The shape, dtype and kind of one observation."""

    shape: tuple[int, ...]
    dtype: str = "float32"
    kind: str = "vector"

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"observation kind {self.kind!r} is unknown: allowed {KINDS}")

    @property
    def dim(self) -> int:
        return math.prod(self.shape)

    @classmethod
    def vector(cls, dim: int) -> ObsSpec:
        return cls((int(dim),))

    def to_dict(self) -> dict[str, object]:
        return {"shape": list(self.shape), "dtype": self.dtype, "kind": self.kind}

    @classmethod
    def from_dict(cls, d: dict[str, object]) -> ObsSpec:
        shape = d["shape"]
        assert isinstance(shape, list)
        return cls(tuple(int(s) for s in shape), str(d["dtype"]), str(d["kind"]))

    def zeros(self, n: int) -> np.ndarray:
        """An (n, *shape) array of this spec's dtype, for buffers and tables."""
        return np.zeros((n, *self.shape), self.dtype)


def state_key(obs: np.ndarray) -> bytes:
    """The key of the state an observation shows."""
    return obs.tobytes()
