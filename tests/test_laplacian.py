"""Laplacian learner: objective values by hand, exact eigenvectors in closed form, the metrics,
config errors, and the learner recovering a small grid's eigenvectors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import torch

from lash_cli.buffers import TrajectoryBuffer
from lash_cli.config import defaults
from lash_cli.config.laplacian import LaplacianConfig
from lash_cli.core.errors import ConfigError
from lash_cli.core.networks import Encoder
from lash_cli.core.spaces import ObsSpec
from lash_cli.laplacian.exact import (
    eigenvalue_groups,
    exact_eigenvectors,
    per_vector_cosine,
    quality,
    subspace_overlap,
)
from lash_cli.laplacian.objectives import allo_dual_step, allo_loss, ggdo_coefficients, ggdo_loss
from lash_cli.laplacian.trainer import train_laplacian


def t(rows: list[list[float]]) -> torch.Tensor:
    return torch.tensor(rows, dtype=torch.float64)


# d = 2, two samples per batch. By hand:
#   f_u - f_v = [[1, 0], [-1, 0]]
#   M_x = F_x^T F_x / 2 = [[1, 1], [1, 2]]  ->  E_x = M_x - I = [[0, 1], [1, 1]]
#   M_y = F_y^T F_y / 2 = [[1, 1], [1, 1]]  ->  E_y = M_y - I = [[0, 1], [1, 0]]
F_U = [[1.0, 0.0], [0.0, 1.0]]
F_V = [[0.0, 0.0], [1.0, 1.0]]
F_X = [[1.0, 0.0], [1.0, 2.0]]
F_Y = [[1.0, 1.0], [1.0, 1.0]]


def test_ggdo_value_by_hand() -> None:
    # c = (2, 1); positive = mean(2*1 + 1*0, 2*1 + 1*0) = 2
    # weights min(c_j, c_k) = [[2, 1], [1, 1]]; orthogonality = 2*0*0 + 1*1*1 + 1*1*1 + 1*1*0 = 2
    assert ggdo_coefficients(2).tolist() == [2.0, 1.0]
    terms = ggdo_loss(t(F_U), t(F_V), t(F_X), t(F_Y), beta=0.5)
    assert terms.positive.item() == pytest.approx(2.0)
    assert terms.orthogonality.item() == pytest.approx(2.0)
    assert terms.total.item() == pytest.approx(2.0 + 0.5 * 2.0)


def test_allo_value_by_hand() -> None:
    # positive = mean(1 + 0, 1 + 0) = 1 (no coefficients in ALLO)
    # lower triangles: E_x = [[0, 0], [1, 1]], E_y = [[0, 0], [1, 0]]
    # errors = (E_x + E_y) / 2 = [[0, 0], [1, 0.5]]
    # dual term = 0.3*0 + 0.2*1 + (-0.1)*0.5 = 0.15; barrier term = 2 * (1*1 + 1*0) = 2
    duals = t([[0.3, 0.0], [0.2, -0.1]])
    terms = allo_loss(t(F_U), t(F_V), t(F_X), t(F_Y), duals, barrier=2.0)
    assert terms.positive.item() == pytest.approx(1.0)
    assert terms.dual_term.item() == pytest.approx(0.15)
    assert terms.barrier_term.item() == pytest.approx(2.0)
    assert terms.orthogonality.item() == pytest.approx(2.15)
    assert terms.total.item() == pytest.approx(3.15)
    assert terms.errors.tolist() == [[0.0, 0.0], [1.0, 0.5]]
    stepped = allo_dual_step(duals, terms.errors, dual_lr=0.1, clip=100.0)
    np.testing.assert_allclose(stepped.numpy(), [[0.3, 0.0], [0.3, -0.05]])
    assert allo_dual_step(duals, terms.errors, dual_lr=100.0, clip=1.0)[1, 0].item() == 1.0


def test_allo_stop_gradient_keeps_earlier_vectors_blind_to_later_ones() -> None:
    """The gradient on f_1 must not depend on f_2: that is what orders ALLO's eigenvectors."""
    duals = t([[0.3, 0.0], [0.2, -0.1]])

    def grad_first_column(f_x: torch.Tensor, f_y: torch.Tensor) -> torch.Tensor:
        f_x = f_x.clone().requires_grad_(True)
        allo_loss(t(F_U), t(F_V), f_x, f_y, duals, barrier=2.0).total.backward()
        assert f_x.grad is not None
        return f_x.grad[:, 0]

    base = grad_first_column(t(F_X), t(F_Y))
    moved_x, moved_y = t(F_X), t(F_Y)
    moved_x[:, 1] += torch.tensor([3.0, -1.0], dtype=torch.float64)
    moved_y[:, 1] -= 2.0
    assert torch.allclose(base, grad_first_column(moved_x, moved_y))

    f_x = t(F_X).requires_grad_(True)  # GGDO, by contrast, couples them
    ggdo_loss(t(F_U), t(F_V), f_x, t(F_Y)).total.backward()
    f_x2 = moved_x.clone().requires_grad_(True)
    ggdo_loss(t(F_U), t(F_V), f_x2, t(F_Y)).total.backward()
    assert f_x.grad is not None and f_x2.grad is not None
    assert not torch.allclose(f_x.grad[:, 0], f_x2.grad[:, 0])


def path_laplacian(n: int) -> np.ndarray:
    adj = np.zeros((n, n))
    idx = np.arange(n - 1)
    adj[idx, idx + 1] = adj[idx + 1, idx] = 1.0
    return np.diag(adj.sum(1)) - adj


def test_exact_eigenvectors_of_a_path_match_the_closed_form() -> None:
    n, k = 12, 6
    vals, vecs = exact_eigenvectors(path_laplacian(n), k)
    ks = np.arange(k)
    np.testing.assert_allclose(vals, 2 - 2 * np.cos(np.pi * ks / n), atol=1e-10)
    np.testing.assert_allclose(np.linalg.norm(vecs, axis=0), 1.0, atol=1e-12)
    closed = np.cos(np.pi * np.outer(np.arange(n) + 0.5, ks) / n)
    np.testing.assert_allclose(per_vector_cosine(vecs, closed), 1.0, atol=1e-10)
    assert np.all(vecs[:, 0] > 0)  # constant eigenvector, sign fixed positive


def test_subspace_overlap() -> None:
    rng = np.random.default_rng(0)
    q, _ = np.linalg.qr(rng.normal(size=(30, 4)))
    rotation, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    assert subspace_overlap(q @ rotation * 3.0, q) == pytest.approx(1.0)
    eye = np.eye(5)
    assert subspace_overlap(eye[:, [0, 1]], eye[:, [0, 2]]) == pytest.approx(0.5)
    other = rng.normal(size=(30, 4))
    assert subspace_overlap(other, q) < 0.9
    collapsed = np.repeat(q[:, :1], 4, axis=1)  # rank 1: at most one direction of credit
    assert subspace_overlap(collapsed, q) == pytest.approx(0.25)


def test_per_vector_cosine_is_sign_and_scale_invariant() -> None:
    rng = np.random.default_rng(1)
    a = rng.normal(size=(20, 3))
    np.testing.assert_allclose(per_vector_cosine(-2.0 * a, a), 1.0)
    flipped = a * np.array([1.0, -1.0, 5.0])
    np.testing.assert_allclose(per_vector_cosine(flipped, a), 1.0)
    b = np.stack([a[:, 0], a[:, 2], a[:, 1]], axis=1)
    assert per_vector_cosine(b, a)[1] < 0.99


def test_eigenvalue_groups() -> None:
    vals = np.array([0.0, 1.0, 1.05, 2.0, 3.0, 3.01, 3.02])
    assert eigenvalue_groups(vals) == [[0], [1, 2], [3], [4, 5, 6]]
    assert eigenvalue_groups(vals, rel_tol=0.001) == [[0], [1], [2], [3], [4], [5], [6]]


def test_config_from_mapping_and_errors() -> None:
    from omegaconf import OmegaConf

    node = OmegaConf.create({**defaults("laplacian/ggdo"), "objective": "allo", "hidden": [64, 32]})
    cfg = LaplacianConfig.parse(node)
    assert cfg.objective == "allo" and cfg.hidden == (64, 32)
    assert LaplacianConfig.of("allo", lr=1).lr == 1.0
    bad = [
        ({"objective": "gdo"}, "laplacian.objective", "ggdo"),
        ({"d": 1}, "laplacian.d", ">= 2"),
        ({"steps": -1}, "laplacian.steps", ">= 0"),
        ({"batch_size": 0}, "laplacian.batch_size", ">= 1"),
        ({"offset_lambda": 1.0}, "laplacian.offset_lambda", "[0, 1)"),
        ({"hidden": "256"}, "laplacian.hidden", "list"),
        ({"lr_final": 2.0}, "laplacian.lr_final", "[0, 1]"),
        ({"betta": 1.0}, "laplacian.betta", "allowed keys"),
    ]
    for mapping, key, allowed in bad:
        with pytest.raises(ConfigError) as err:
            LaplacianConfig.of("allo", **mapping)
        message = str(err.value)
        assert key in message and allowed in message and "\n" not in message, message


def grid_walks(
    size: int, transitions: int, episode: int, seed: int
) -> tuple[TrajectoryBuffer, np.ndarray, np.ndarray]:
    """Random walks with random starts on an open size x size grid (blocked moves stay put)."""
    xs, ys = np.meshgrid(np.arange(size), np.arange(size), indexing="xy")
    cells = np.stack([xs.ravel(), ys.ravel()], axis=1)
    n = len(cells)
    moves = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]])
    target = cells[:, None, :] + moves[None]
    inside = np.all((target >= 0) & (target < size), axis=2)
    nxt = np.where(inside, target[..., 1] * size + target[..., 0], np.arange(n)[:, None])
    adj = np.zeros((n, n))
    adj[np.repeat(np.arange(n), 4), nxt.ravel()] = 1.0
    np.fill_diagonal(adj, 0.0)
    laplacian = np.diag(adj.sum(1)) - adj
    obs = (cells / (size - 1) - 0.5).astype(np.float32)

    rng = np.random.default_rng(seed)
    n_episodes = transitions // episode
    walk = np.empty((n_episodes, episode + 1), np.int64)
    walk[:, 0] = rng.integers(n, size=n_episodes)
    actions = rng.integers(4, size=(n_episodes, episode))
    for step in range(episode):
        walk[:, step + 1] = nxt[walk[:, step], actions[:, step]]
    buffer = TrajectoryBuffer(n_episodes * (episode + 1), ObsSpec.vector(2))
    for states in walk:
        buffer.add_episode(obs[states])
    return buffer, obs, laplacian


@pytest.fixture(scope="module")
def grid() -> tuple[TrajectoryBuffer, np.ndarray, np.ndarray]:
    return grid_walks(size=7, transitions=20_000, episode=50, seed=0)


@pytest.mark.parametrize("objective", ["ggdo", "allo"])
def test_learner_recovers_a_grid_laplacian(grid, objective) -> None:  # type: ignore[no-untyped-def]
    """Each shipped objective, its shipped batch, rates and offsets, on a 7x7 grid."""
    buffer, obs, laplacian = grid
    cfg = LaplacianConfig.of(objective, d=4, hidden=[128, 128], steps=800)
    logged: dict[str, list[float]] = {}
    done: list[int] = []
    encoder, stats = train_laplacian(
        cfg,
        buffer,
        seed=0,
        torso="mlp",
        log=lambda tag, value, step: logged.setdefault(tag, []).append(value),
        progress=done.append,
    )
    q = quality(encoder, obs, laplacian, ks=(3, 4, 8))
    # First 3 of the 7x7 grid: the constant and the degenerate x/y half-waves (λ = 0, .198, .198;
    # λ4 = .396). Both objectives recover them for every seed tried (ov3 >= .994); the 4th (the
    # x*y product wave) is often left in a slot held by a λ = .753 wave at this budget (ov4 .75-.99
    # over seeds, for both), the slow escape docs/laplacian.md describes, so it is not asserted.
    assert q["overlap_3"] >= 0.95, q
    assert "overlap_8" not in q and {"overlap_4", "group_overlap_2-3", "cosine_4"} <= set(q)
    assert json.loads(json.dumps(q)) == q
    assert sum(done) == cfg.steps
    for tag in ("losses/laplacian", "losses/laplacian_positive", "losses/laplacian_orthogonality"):
        assert len(logged[tag]) == cfg.steps // cfg.log_every
        assert all(map(math.isfinite, logged[tag]))
    assert stats["train_seconds"] > 0 and not encoder.training


def test_allo_trains_and_logs_duals(grid) -> None:  # type: ignore[no-untyped-def]
    """A smoke run (ALLO's quality is measured by benchmarks/laplacian_quality.py)."""
    buffer, _, _ = grid
    cfg = LaplacianConfig.of("allo", d=4, hidden=[64], steps=100, dual_lr=1e-2)
    logged: dict[str, tuple[float, int]] = {}
    _, stats = train_laplacian(
        cfg,
        buffer,
        seed=0,
        torso="mlp",
        log=lambda tag, v, s: logged.__setitem__(tag, (v, s)),
        step_offset=1000,
    )
    assert {"laplacian/barrier", "laplacian/dual_1", "losses/laplacian"} <= set(logged)
    assert all(math.isfinite(v) and s == 1100 for v, s in logged.values())
    assert stats["dual_4"] != 0.0 and stats["barrier"] == cfg.barrier


def test_training_is_seeded_and_leaves_global_rng_alone(grid) -> None:  # type: ignore[no-untyped-def]
    buffer, obs, _ = grid
    cfg = LaplacianConfig.of("ggdo", d=3, hidden=[32], steps=20)
    state = torch.get_rng_state()
    a, _ = train_laplacian(cfg, buffer, seed=3, torso="mlp")
    b, _ = train_laplacian(cfg, buffer, seed=3, torso="mlp")
    c, _ = train_laplacian(cfg, buffer, seed=4, torso="mlp")
    assert torch.equal(state, torch.get_rng_state())
    np.testing.assert_array_equal(a.embed(obs), b.embed(obs))
    assert not np.array_equal(a.embed(obs), c.embed(obs))
    warm, _ = train_laplacian(cfg, buffer, seed=5, torso="mlp", encoder=a)
    assert warm is a
    with pytest.raises(ValueError, match="laplacian.d"):
        wrong = Encoder(ObsSpec.vector(2), 3, (8,))
        train_laplacian(cfg.replace(d=5, steps=1), buffer, seed=0, torso="mlp", encoder=wrong)
