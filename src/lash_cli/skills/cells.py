"""Decision points without an exact state key: cells of a learned (or untrained) Laplacian
embedding, which discovery's latent explorer and the task's latent ε-share plan over."""

from __future__ import annotations

import numpy as np
import torch

from lash_cli.core import device
from lash_cli.core.networks import Encoder
from lash_cli.core.spaces import ObsSpec
from lash_cli.core.state import State
from lash_cli.skills.dag import SkillDAG


class LatentCells:
    """Decision points without an exact state key: the cell ``floor(f(s) / width)`` of
    eigenvectors 2..``dims``+1 of a Laplacian ``encoder``, ``width`` being ``cell`` standard
    deviations of each over the first ``calibrate`` observations shown to :meth:`calibrating`.
    ``trained=False``: an untrained encoder (random smooth features of the observation), whose
    input is first centred on those observations. The calibration observations are the whole
    state: a checkpoint carries them and a restore calibrates again, to the same widths."""

    MEMO = 100_000  # cells remembered per observation hash before the memo is cleared

    def __init__(
        self, encoder: Encoder, dims: int, cell: float, calibrate: int, trained: bool = True
    ) -> None:
        self.encoder, self.dims, self.cell, self.calibrate = encoder, dims, cell, calibrate
        self.trained = trained
        self.spec = ObsSpec((dims,), "int64")  # what a cell is, for an outcome model of cells
        self.sample: list[np.ndarray] = []
        self.width: np.ndarray | None = None
        self._memo: dict[int, np.ndarray] = {}  # a function of the observation: only a cache

    def _embed(self, obs: np.ndarray) -> np.ndarray:
        return self.encoder.embed(obs)[:, 1 : 1 + self.dims].astype(np.float64)

    def calibrating(self, obs: np.ndarray) -> bool:
        """True while the widths are unset, taking ``obs`` into the calibration sample."""
        if self.width is not None:
            return False
        self.sample.append(np.array(obs))
        if len(self.sample) >= self.calibrate:
            self._calibrate()
        return True

    def _calibrate(self) -> None:
        obs = np.stack(self.sample)
        if not self.trained:  # the untrained encoder's input centre (grids, frames)
            with torch.no_grad():
                self.encoder.train()
                self.encoder(device.tensor(obs))
                self.encoder.eval()
        std = np.std(self._embed(obs), axis=0)
        self.width = self.cell * np.maximum(std, 1e-6)

    def of(self, obs: np.ndarray) -> np.ndarray:
        """The cell of ``obs`` (once calibrated)."""
        assert self.width is not None
        h = hash(obs.tobytes())
        c = self._memo.get(h)
        if c is None:
            if len(self._memo) >= self.MEMO:
                self._memo.clear()
            c = self._memo[h] = np.floor(self._embed(obs[None])[0] / self.width).astype(np.int64)
        return c

    def state_dict(self) -> State:
        return {"sample": np.stack(self.sample) if self.sample else self.encoder.spec.zeros(0)}

    def load_state_dict(self, state: State) -> None:
        self.sample, self.width, self._memo = list(state["sample"]), None, {}
        if len(self.sample) >= self.calibrate:
            self._calibrate()


LATENT_HIDDEN = (64, 64)  # the untrained encoder's layers


def untrained_encoder(spec: ObsSpec, dims: int, seed: int) -> Encoder:
    """Random smooth features of the observation, for cells before the DAG has a level: an
    encoder of ``LATENT_HIDDEN`` at its initialisation under ``seed``."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return Encoder(spec, dims + 1, LATENT_HIDDEN).eval()


def dag_cells(
    dag: SkillDAG, dims: int, cell: float, first_cell: float, calibrate: int, seed: int
) -> LatentCells:
    """Cells of the newest DAG level's encoder, ``cell`` wide; with no level yet, of an
    untrained encoder, ``first_cell`` wide."""
    if dag.n_levels:
        return LatentCells(dag.levels[-1].encoder, dims, cell, calibrate)
    encoder = untrained_encoder(dag.spec, dims, seed)
    return LatentCells(encoder, dims, first_cell, calibrate, trained=False)
