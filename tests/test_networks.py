"""The network factory's torsos: the embed torso's code table covers MiniGrid's codes, and its
centring leaves a static background at zero so that only the cells a state changes carry
signal."""

import numpy as np
import pytest
import torch
from minigrid.core.constants import COLOR_TO_IDX, DIR_TO_VEC, OBJECT_TO_IDX, STATE_TO_IDX

from lash_cli.config.agent import TORSOS
from lash_cli.core import networks
from lash_cli.core.spaces import ObsSpec
from lash_cli.envs.observe import carried_code

CELLS = ObsSpec((5, 4, 4), "uint8", "cells")


def test_config_offers_every_torso_the_factory_builds() -> None:
    assert ("auto", *networks.TORSOS) == TORSOS


def test_embed_vocabulary_covers_minigrid_codes() -> None:
    objects, colours, states, fourth = networks.CELL_VOCAB
    assert objects == len(OBJECT_TO_IDX) and colours == len(COLOR_TO_IDX)
    assert states == max(len(STATE_TO_IDX), len(DIR_TO_VEC))
    largest = carried_code((max(OBJECT_TO_IDX.values()), max(COLOR_TO_IDX.values()), 0))
    assert fourth == largest + 1 and fourth > len(DIR_TO_VEC)


def grids(n: int, seed: int) -> np.ndarray:
    """Random codes in the background, the same in every grid; cell (1, 2) varies."""
    rng = np.random.default_rng(seed)
    base = np.stack([rng.integers(0, v, size=CELLS.shape[:2]) for v in networks.CELL_VOCAB], -1)
    x = np.repeat(base[None], n, 0).astype(np.uint8)
    x[:, 1, 2, 0] = rng.integers(0, networks.CELL_VOCAB[0], size=n)
    return x


def test_embed_centres_the_static_background_to_zero() -> None:
    embed = networks.Embed(CELLS.shape, 3, centre=True)
    x = torch.as_tensor(grids(64, 0))
    h = embed(x)  # the first training batch sets the code frequencies
    assert h.shape == (64, 3, 5, 4)
    still = torch.ones(5, 4, dtype=torch.bool)
    still[1, 2] = False
    assert h[:, :, still].abs().max() < 1e-5
    assert h[:, :, 1, 2].abs().max() > 1e-2
    assert torch.allclose(embed(x), h)  # set once, kept
    plain = networks.Embed(CELLS.shape, 3, centre=False)
    assert plain(x)[:, :, still].abs().max() > 1e-2


def test_embed_torso_is_a_network_of_cells_only() -> None:
    q = networks.QNetwork(CELLS, 3, 2, [16], "embed")
    assert isinstance(q.net[0], networks.Embed) and q.values(grids(2, 1)).shape == (2, 2, 3)
    assert networks.QNetwork.from_arch(q.arch()).torso == "embed"
    with pytest.raises(ValueError, match="embed torso reads grid or egocentric"):
        networks.Encoder(ObsSpec((8, 8, 3), "uint8", "image"), 2, [8], "embed")
