import numpy as np
import pytest

from lash_cli.buffers import ReplayBuffer, TrajectoryBuffer
from lash_cli.core.spaces import ObsSpec


def test_replay_ring_keeps_the_newest_transitions():
    buf = ReplayBuffer(capacity=3, spec=ObsSpec.vector(1), n_heads=2)
    for i in range(5):
        buf.add(np.array([i]), i, np.array([i, -i]), np.array([i + 1]), done=i == 4, steps=i + 1)
    assert len(buf) == 3
    batch = buf.sample(64, np.random.default_rng(0))
    assert set(batch.action.tolist()) == {2, 3, 4}
    for a, o, r, n, d, k in zip(
        batch.action, batch.obs, batch.reward, batch.next_obs, batch.done, batch.steps, strict=True
    ):
        assert o[0] == a and n[0] == a + 1 and k == a + 1
        assert r.tolist() == [a, -a] and d == float(a == 4)


def test_replay_refuses_empty_sample():
    with pytest.raises(ValueError):
        ReplayBuffer(4, ObsSpec.vector(1)).sample(1, np.random.default_rng(0))


def test_pairs_stay_inside_their_episode_and_follow_geometric_offsets():
    buf = TrajectoryBuffer(capacity=1000, spec=ObsSpec.vector(1))
    buf.add_episode(np.arange(300, dtype=np.float32)[:, None])
    buf.add_episode(1000 + np.arange(300, dtype=np.float32)[:, None])
    u, v = buf.sample_pairs(20000, np.random.default_rng(0), offset_lambda=0.9)
    same = (u >= 1000) == (v >= 1000)
    assert same.all()
    k = (v - u)[:, 0]
    assert (k >= 0).all()
    # Away from episode ends the offset is 1 + Geometric: mean 1 / (1 - λ) = 10.
    interior = (u[:, 0] % 1000) < 200
    assert k[interior].min() == 1
    assert abs(k[interior].mean() - 10) < 0.5


def test_one_step_pairs_and_wraparound():
    buf = TrajectoryBuffer(capacity=10, spec=ObsSpec.vector(1))
    buf.add_episode(np.arange(6, dtype=np.float32)[:, None])
    buf.add_episode(100 + np.arange(8, dtype=np.float32)[:, None])  # overwrites the oldest
    assert len(buf) == 10
    u, v = buf.sample_pairs(5000, np.random.default_rng(1), offset_lambda=0.0)
    pairs = set(zip(u[:, 0].tolist(), v[:, 0].tolist(), strict=True))
    # Only states 4, 5 of the first episode survive; 5 is its end, so (5, 5) is the pair.
    assert pairs <= {(4.0, 5.0), (5.0, 5.0)} | {(100.0 + i, 101.0 + i) for i in range(7)} | {
        (107.0, 107.0)
    }
    assert (4.0, 5.0) in pairs and (100.0, 101.0) in pairs
