"""What an observation looks like, and what identifies a state: torch-free, for every layer.

:func:`state_key` is the one place that says which observations count as the same state, for
every table keyed by state (the outcome model, plan tables, memos of frozen skills and
purposes). Today the observation is exact and Markov, so its bytes are the key; an observation
type that is not (an aliased view, pixels) supplies another key here."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ObsSpec:
    """The shape of one observation; a flat float vector today."""

    shape: tuple[int, ...]

    @property
    def dim(self) -> int:
        return math.prod(self.shape)

    @classmethod
    def vector(cls, dim: int) -> ObsSpec:
        return cls((int(dim),))


def state_key(obs: np.ndarray) -> bytes:
    """The key of the state an observation shows."""
    return obs.tobytes()
