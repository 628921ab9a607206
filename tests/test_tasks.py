"""The task phase: SMDP decisions over skills, prioritized replay, action sets, DAG checks."""

import numpy as np
import pytest
import torch

from lash_cli.agents.task import DQNAgent
from lash_cli.buffers import PrioritizedReplayBuffer, SumTree
from lash_cli.config.agent import DQNConfig, TrainConfig
from lash_cli.config.env import EnvConfig
from lash_cli.core.errors import ConfigError
from lash_cli.core.spaces import ObsSpec
from lash_cli.envs import make_env
from lash_cli.skills.execute import Walker
from lash_cli.skills.locate import check_dag_fits, resolve_dag
from lash_cli.skills.storage import DAGError, read_manifest, save_dag
from lash_cli.tasks import action_set
from test_skills import CFG, V2, small_dag


def always_right(dag):
    """Make every skill of every level pick action 0: right for level 1, the first level-1
    skill for level 2 (its action 0 is a primitive too, so force node 4 via the bias)."""
    for level in dag.levels:
        net = level.networks[0]
        with torch.no_grad():
            for p in net.parameters():
                p.zero_()
            bias = net.net[-1].bias.view(net.n_heads, net.n_actions)
            bias[:, 0 if level.level == 1 else 4] = 1.0


def test_nested_option_is_one_smdp_decision_with_per_step_discount():
    """Level-2 skill (L=2) runs the level-1 skill (L=3, always right) twice from 5 cells left
    of the goal: 5 steps, reward 1 on the 5th, so Σγ^t r_t = γ^4, terminal, stored as k=5."""
    env = make_env(CFG, reward_free=False)
    dag = small_dag(levels=2, option_length=3)
    for s in dag.skills:
        if s.level == 2:
            s.option_length = 2
    always_right(dag)
    gamma = 0.5
    walker = Walker(env, dag, max_node_steps=100, gamma=gamma)
    walker.teleport((8, 12))
    agent_cfg = DQNConfig.of(
        "dqn", hidden=[8], gamma=gamma, learning_starts=10**6, replay="uniform"
    )
    actions = action_set(dag, "augmented", None)
    train = TrainConfig.of("default")
    agent = DQNAgent(V2, len(actions), agent_cfg, train, 100, 0, np.random.default_rng(0))
    node = dag.skills[2].node  # first level-2 skill
    obs = walker.obs
    out = walker.run(node)
    assert (out.steps, out.terminated) == (5, True)
    assert out.reward == pytest.approx(gamma**4)
    agent.observe(obs, actions.index(node), out, walker.env_steps)
    r = agent.learner.replay
    assert (r.steps[0], r.done[0], r.action[0]) == (5, 1.0, actions.index(node))
    assert r.reward[0, 0] == pytest.approx(gamma**4)


def test_time_limit_is_not_a_terminal():
    env = make_env(EnvConfig.of("fourrooms", max_steps=2), reward_free=False)
    dag = small_dag(levels=1, option_length=5)
    always_right(dag)
    walker = Walker(env, dag, max_node_steps=100, gamma=0.9)
    out = walker.run(dag.skills[0].node)
    assert (out.steps, out.ended, out.terminated) == (2, True, False)


def test_action_sets():
    dag = small_dag(levels=2)
    assert action_set(dag, "primitives", None) == [0, 1, 2, 3]
    assert action_set(dag, "options", None) == [4, 5, 6, 7]
    assert action_set(dag, "augmented", 1) == [0, 1, 2, 3, 4, 5]


def test_sum_tree_finds_the_prefix_sum_interval():
    rng = np.random.default_rng(0)
    tree = SumTree(37)
    p = rng.uniform(0, 2, 37)
    tree.set(np.arange(37), p)
    tree.set(np.array([5]), np.array([3.0]))  # the single-slot path
    p[5] = 3.0
    assert tree.total == pytest.approx(p.sum())
    mass = rng.uniform(0, p.sum(), 1000)
    expected = np.searchsorted(np.cumsum(p), mass, side="right")
    assert np.array_equal(tree.find(mass), expected)


def test_prioritized_sampling_is_proportional_and_weights_follow_schaul():
    buf = PrioritizedReplayBuffer(16, ObsSpec.vector(2), alpha=0.5, beta=0.7, eps=0.0)
    for i in range(10):
        buf.add(np.zeros(2), i, 0.0, np.zeros(2), False)
    td = np.arange(1, 11, dtype=float)
    buf.update_priorities(np.arange(10), td)
    probs = td**0.5 / (td**0.5).sum()
    rng = np.random.default_rng(1)
    counts = np.zeros(10)
    for _ in range(3000):
        batch = buf.sample(20, rng)
        np.add.at(counts, batch.action, 1)
        w = (10 * probs[batch.action]) ** -0.7
        np.testing.assert_allclose(batch.weights, w / w.max(), rtol=1e-5)
    freq = counts / counts.sum()
    np.testing.assert_allclose(freq, probs, atol=0.005)
    buf.add(np.zeros(2), 10, 0.0, np.zeros(2), False)  # new decisions get the largest priority
    assert buf.tree.get(np.array([10]))[0] == pytest.approx(10**0.5)


def test_prioritized_replay_changes_what_is_learned_from():
    buf = PrioritizedReplayBuffer(8, ObsSpec.vector(1), alpha=1.0, beta=1.0)
    for i in range(8):
        buf.add(np.zeros(1), i, 0.0, np.zeros(1), False)
    buf.update_priorities(np.arange(8), np.r_[np.zeros(7), 1.0])
    batch = buf.sample(64, np.random.default_rng(0))
    assert (batch.action == 7).mean() > 0.99


def test_train_config_rejects_bad_values():
    with pytest.raises(ConfigError, match="train.eval_epsilon"):
        TrainConfig.of("default", eval_epsilon=1.5)
    with pytest.raises(ConfigError, match="agent.replay"):
        DQNConfig.of("dqn", replay="sorted")


def test_dag_fit_names_the_differing_field(tmp_path):
    dag = small_dag(levels=1)
    folder = save_dag(dag, tmp_path / "dag")
    manifest = read_manifest(folder)
    check_dag_fits(manifest, make_env(CFG, reward_free=False), folder)  # same env: fine
    other = make_env(EnvConfig.of("doorkey", size=6), reward_free=False)
    with pytest.raises(DAGError, match="env name is 'fourrooms' in the DAG, 'doorkey' here"):
        check_dag_fits(manifest, other, folder)


def test_dag_latest_picks_the_newest_matching_run(tmp_path):
    import os

    root = tmp_path / "outputs"
    old = save_dag(small_dag(levels=1), root / "discover/fourrooms/a/dag")
    new = save_dag(small_dag(levels=1), root / "multirun/discover/fourrooms/b/0_seed0/dag")
    os.utime(old / "manifest.json", (1, 1))
    assert resolve_dag("latest", CFG, root) == new
    with pytest.raises(ConfigError, match="no discover run for env doorkey"):
        resolve_dag("latest", EnvConfig.of("doorkey", size=8), root)
    assert resolve_dag(str(new.parent), CFG, root) == new  # a run folder holding dag/
    with pytest.raises(DAGError, match="does not exist"):
        resolve_dag(str(tmp_path / "nowhere"), CFG, root)


def test_dceo_batching_takes_k_times_the_batch_k_times_less_often():
    """The same samples per env step as DQN's schedule in 1/k of the gradient steps."""
    from lash_cli.agents.dceo import DCEOAgent
    from lash_cli.config.baseline import DCEOConfig
    from lash_cli.config.laplacian import LaplacianConfig

    lap = LaplacianConfig.of("allo", d=3, hidden=[16], batch_size=8)
    agent_cfg = DQNConfig.of("dqn", hidden=[8], batch_size=8, train_freq=4, target_update=100)
    for k in (1, 3):
        cfg = DCEOConfig(0.9, 0.1, 0.99, 0.01, 2, k, 1000, lap)
        agent = DCEOAgent(
            V2, 3, cfg, agent_cfg, TrainConfig.of("default"), 100, 0, np.random.default_rng(0)
        )
        learner = agent.learner
        assert (learner.cfg.train_freq, learner.cfg.batch_size) == (4 * k, 8 * k)
        assert learner.heads["main"].critic.cfg.target_update == 100 // k
        assert learner.heads["options"].relabel.laplacian.cfg.batch_size == 8 * k
