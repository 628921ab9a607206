"""The one off-policy learner: exact SMDP values, its schedule, relabel hooks, priorities,
logging and checkpoint."""

import numpy as np
import pytest
import torch

from lash_cli.agents.learner import Critic, Head, LinearSchedule, OffPolicyLearner, make_replay
from lash_cli.buffers import PrioritizedReplayBuffer, ReplayBuffer
from lash_cli.config.agent import DQNConfig
from lash_cli.core.errors import ConfigError
from lash_cli.core.spaces import ObsSpec

GAMMA = 0.9
S3 = ObsSpec.vector(3)


def chain_buffer() -> ReplayBuffer:
    """s0 --a0 (1 step, r=1)--> s1;  s0 --a1 (3 steps, r=.5)--> s2;  s1 ends (r=0);
    s2 --a0--> end with r=2, --a1--> end with r=0. Head 1 has every reward negated."""
    eye = np.eye(3, dtype=np.float32)
    buf = ReplayBuffer(64, spec=ObsSpec.vector(3), n_heads=2)
    rows = [
        (0, 0, 1.0, 1, False, 1),
        (0, 1, 0.5, 2, False, 3),
        (1, 0, 0.0, 1, True, 1),
        (1, 1, 0.0, 1, True, 1),
        (2, 0, 2.0, 2, True, 1),
        (2, 1, 0.0, 2, True, 1),
    ]
    for s, a, r, s2, done, k in rows:
        buf.add(eye[s], a, np.array([r, -r]), eye[s2], done, k)
    return buf


def test_double_dqn_learns_exact_smdp_values_for_every_head():
    cfg = DQNConfig.of("dqn", hidden=[32], lr=3e-3, gamma=GAMMA, batch_size=32, target_update=50)
    critic = Critic(S3, 2, 2, cfg, seed=0)
    buf = chain_buffer()
    rng = np.random.default_rng(0)
    for _ in range(3000):
        batch = buf.sample(32, rng)
        critic.update(batch, batch.reward)
    q = critic.q_values(np.eye(3, dtype=np.float32))
    expected_head0 = np.array([[1.0, 0.5 + GAMMA**3 * 2.0], [0.0, 0.0], [2.0, 0.0]])
    expected_head1 = np.array([[-1.0, -0.5 + GAMMA**3 * 0.0], [0.0, 0.0], [-2.0, 0.0]])
    np.testing.assert_allclose(q[:, 0], expected_head0, atol=0.05)
    np.testing.assert_allclose(q[:, 1], expected_head1, atol=0.05)


def test_a_time_aware_critic_learns_the_exact_finite_horizon_values():
    """s0 --a0 (r=1)--> sink;  s0 --a1 (r=0)--> s1 --any (r=2)--> sink2 (10 steps each: no γ
    applies). With 1 decision left a0 is best, with 2 a1: a discounted critic cannot see that."""
    cfg = DQNConfig.of("dqn", hidden=[32], lr=3e-3, gamma=GAMMA, batch_size=32, target_update=50)
    eye = np.eye(4, dtype=np.float32)
    buf = ReplayBuffer(64, spec=ObsSpec.vector(4), n_heads=2)
    rows = [(0, 0, 1.0, 2), (0, 1, 0.0, 1), (1, 0, 2.0, 3), (1, 1, 2.0, 3)]
    rows += [(s, a, 0.0, s) for s in (2, 3) for a in (0, 1)]
    for s, a, r, s2 in rows:
        buf.add(eye[s], a, np.array([r, -r]), eye[s2], False, 10)
    critic = Critic(ObsSpec.vector(4), 2, 2 * 3, cfg, seed=0, horizon=3)
    rng = np.random.default_rng(0)
    for _ in range(3000):
        batch = buf.sample(32, rng)
        critic.update(batch, batch.reward)
    q = critic.q_values(eye[:1])[0]  # (2 skills x 3 decisions left, actions) at s0
    expected = np.array([[1.0, 0.0], [1.0, 2.0], [1.0, 2.0]])
    np.testing.assert_allclose(q[:3], expected, atol=0.05)
    np.testing.assert_allclose(q[3:], -expected, atol=0.05)
    assert q[0].argmax() == 0 and q[1].argmax() == 1
    with pytest.raises(ValueError, match="groups of horizon=3"):
        Critic(ObsSpec.vector(4), 2, 4, cfg, seed=0, horizon=3)


EYE3 = np.eye(3, dtype=np.float32)


def loop_mdp() -> tuple[DQNConfig, ReplayBuffer]:
    """s0 --a0 (r=0)--> s0 loops, s0 --a1 (r=1)--> end: Q(s0) = (γ, 1)."""
    cfg = DQNConfig.of("dqn", hidden=[32], lr=3e-3, gamma=GAMMA, batch_size=32, target_update=50)
    buf = ReplayBuffer(64, spec=S3)
    buf.add(EYE3[0], 0, np.array([0.0]), EYE3[0], False, 1)
    buf.add(EYE3[0], 1, np.array([1.0]), EYE3[1], True, 1)
    return cfg, buf


def test_clipped_targets_stop_a_self_loop_from_holding_an_overestimate():
    """s0 --a0 (r=0)--> s0 loops, s0 --a1 (r=1)--> end: Q(s0) <= 1. From an overestimate of
    +3 everywhere, the loop's target is γ times its own value, so without the clip it decays
    only by γ per target copy; clipped to the return's range it is within it after one."""
    cfg, buf = loop_mdp()
    q0 = {}
    for value_range in (None, (0.0, 1.0)):
        critic = Critic(S3, 2, 1, cfg, seed=0, value_range=value_range)
        last = [m for m in critic.q.modules() if isinstance(m, torch.nn.Linear)][-1]
        with torch.no_grad():
            last.bias += 3.0
        critic.target.load_state_dict(critic.q.state_dict())
        rng = np.random.default_rng(0)
        for _ in range(200):
            batch = buf.sample(32, rng)
            critic.update(batch, batch.reward)
        q0[value_range] = critic.q_values(EYE3[:1])[0, 0]
    assert q0[None][0] > 1.5 and q0[None].argmax() == 0  # the greedy policy loops
    assert q0[(0.0, 1.0)][0] < 1.05 and abs(q0[(0.0, 1.0)][1] - 1.0) < 0.05
    assert q0[(0.0, 1.0)].argmax() == 1


def test_the_consistent_operator_values_staying_put_as_repeating_it_forever():
    """s0 --a0 (r=0)--> s0 loops, s0 --a1 (r=1)--> end. The Bellman target leaves the loop
    only 1 - γ below the exit; the consistent one bootstraps it on itself: worth 0."""
    cfg, buf = loop_mdp()
    q0 = {}
    for consistent in (False, True):
        critic = Critic(S3, 2, 1, cfg, seed=0, consistent=consistent)
        rng = np.random.default_rng(0)
        for _ in range(2000):
            batch = buf.sample(32, rng)
            critic.update(batch, batch.reward)
        q0[consistent] = critic.q_values(EYE3[:1])[0, 0]
    np.testing.assert_allclose(q0[False], [GAMMA, 1.0], atol=0.05)
    np.testing.assert_allclose(q0[True], [0.0, 1.0], atol=0.05)


class Constant:
    """A relabel hook that pays every decision ``value`` and counts what it saw."""

    def __init__(self, value: float) -> None:
        self.value, self.seen, self.stats = value, 0, {"losses/constant": value}

    def observe(self, next_obs):
        self.seen += 1

    def rewards(self, batch):
        return np.full((len(batch.obs), 1), self.value, np.float32)

    def state_dict(self):
        return {"seen": self.seen}

    def load_state_dict(self, state):
        self.seen = state["seen"]


def learner(cfg, relabel, horizon=100, log=None, seed=0):
    critic = Critic(S3, 2, 1, cfg, seed)
    return OffPolicyLearner(
        {"main": Head(critic, relabel)},
        make_replay(cfg, S3),
        cfg,
        LinearSchedule(1.0, 0.0, 50),
        horizon,
        np.random.default_rng(seed),
        log,
    )


def feed(agent, n, start=0):
    eye = np.eye(3, dtype=np.float32)
    for i in range(start, start + n):
        agent.observe(eye[i % 3], i % 2, 0.0, eye[(i + 1) % 3], i % 3 == 2, 1, i)


def test_schedule_relabel_priorities_and_log_cadence():
    cfg = DQNConfig.of("dqn", hidden=[16], batch_size=8, learning_starts=20, train_freq=4)
    cfg = cfg.replace(log_every=3, lr=3e-3)
    logged = []
    hook = Constant(5.0)
    agent = learner(cfg, hook, horizon=100, log=lambda t, v, s: logged.append((t, s)))
    feed(agent, 19)
    assert agent.updates == 0 and hook.seen == 19  # nothing before learning_starts
    feed(agent, 21, start=19)  # decisions 20..40: an update at 20, 24, ..., 40
    assert agent.updates == 6 and agent.critic.updates == 6
    assert isinstance(agent.replay, PrioritizedReplayBuffer)
    assert agent.replay.beta == pytest.approx(cfg.per_beta + 39 / 100 * (1 - cfg.per_beta))
    assert agent.replay.max_priority > 1.0  # TD errors of reward 5 set the priorities
    # every 3rd update is logged (the 1st, 4th), with the hook's own stats and ε
    steps = sorted({s for _, s in logged})
    assert steps == [19, 31] and ("losses/constant", 19) in logged
    assert ("charts/epsilon", 31) in logged and ("losses/td_loss", 31) in logged
    # the Q values follow the relabelled reward (5 a decision), not the stored 0
    for _ in range(500):
        agent.learn(99)
    assert agent.critic.q_values(np.eye(3, dtype=np.float32)).min() > 4.5


def test_a_restored_learner_continues_exactly():
    cfg = DQNConfig.of("dqn", hidden=[16], batch_size=8, learning_starts=8, train_freq=2)
    a, b = learner(cfg, Constant(1.0)), learner(cfg, Constant(1.0), seed=1)
    feed(a, 30)
    b.load_state_dict(a.state_dict())
    b.rng.bit_generator.state = a.rng.bit_generator.state
    feed(a, 20, start=30)
    feed(b, 20, start=30)
    eye = np.eye(3, dtype=np.float32)
    np.testing.assert_array_equal(a.critic.q_values(eye), b.critic.q_values(eye))
    assert a.heads["main"].relabel.seen == b.heads["main"].relabel.seen == 50


def test_schedules():
    eps = LinearSchedule(1.0, 0.05, 0.5 * 1000)
    assert eps(0) == 1.0 and eps(250) == pytest.approx(0.525) and eps(10**6) == pytest.approx(0.05)


def test_config_errors_are_one_line_and_name_the_key():
    with pytest.raises(ConfigError, match=r"agent\.gamma=1\.5") as e:
        DQNConfig.of("dqn", gamma=1.5)
    assert "\n" not in str(e.value)
    with pytest.raises(ConfigError, match=r"agent\.bogus"):
        DQNConfig.of("dqn", bogus=1)
    with pytest.raises(ConfigError, match=r"agent\.buffer_size=8 is invalid: must be >= batch"):
        DQNConfig.of("dqn", buffer_size=8)
