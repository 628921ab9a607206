"""Skill execution, the eigen-purpose reward, eigenvector choice, explorers, DAG save/load."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from lash_cli.agents.learner import LinearSchedule
from lash_cli.agents.task import DQNAgent, task_schedule
from lash_cli.config.agent import DQNConfig, TrainConfig
from lash_cli.config.discover import ExplorerConfig
from lash_cli.config.env import EnvConfig
from lash_cli.core.decisions import Outcome, chain
from lash_cli.core.errors import ConfigError
from lash_cli.core.networks import Encoder, QNetwork
from lash_cli.core.spaces import ObsSpec
from lash_cli.envs import enumerate_states, make_env
from lash_cli.skills.cells import LatentCells, dag_cells, untrained_encoder
from lash_cli.skills.dag import Level, Skill, SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.explore import (
    DirectedAgent,
    FrontierExplorer,
    GreedyExplorer,
    LatentExplorer,
    NoveltyExplorer,
    RandomExplorer,
    coverage,
    explore,
)
from lash_cli.skills.model import OutcomeModel
from lash_cli.skills.planned_task import PlannedAgent
from lash_cli.skills.purpose import EigenPurpose, choose_eigenvectors
from lash_cli.skills.storage import DAGError, load_dag, save_dag

V2 = ObsSpec.vector(2)

CFG = EnvConfig.of("fourrooms", max_steps=100)


def small_dag(levels: int = 2, option_length: int = 3, seed: int = 0) -> SkillDAG:
    """A DAG with random (untrained) networks: enough to test mechanics exactly."""
    torch.manual_seed(seed)
    env = make_env(CFG, reward_free=True)
    dag = SkillDAG(env.spec_dict(), env.action_names, env.state_fields, V2)
    for level in range(1, levels + 1):
        n = dag.n_nodes
        net = QNetwork(V2, n, 2, [16])
        enc = Encoder(V2, 4, [16])
        skills = [Skill(n + h, level, 2, 1 - 2 * h, n, option_length, 0, h, 0.1) for h in range(2)]
        dag.add_level(Level(level, enc, [net], [s.node for s in skills]), skills)
    return dag


def test_level1_skill_runs_option_length_primitive_steps_and_reports_each_decision():
    dag = small_dag(levels=1, option_length=3)
    decisions = []
    walker = Walker(
        make_env(CFG, reward_free=True),
        dag,
        max_node_steps=100,
        on_decision=lambda o, n, o2, k, r, t: decisions.append((n, k)),
    )
    out = walker.run(4)
    assert out.steps == 3 and walker.env_steps == 3
    assert [k for _, k in decisions] == [1, 1, 1, 3]
    assert all(n < 4 for n, _ in decisions[:3]) and decisions[-1][0] == 4


def test_level2_skill_nests_and_respects_the_step_cap():
    dag = small_dag(levels=2, option_length=3)
    walker = Walker(make_env(CFG, reward_free=True), dag, max_node_steps=100)
    assert walker.run(6).steps <= 9
    capped = Walker(make_env(CFG, reward_free=True), dag, max_node_steps=4)
    assert capped.run(6).steps <= 4


def test_a_timed_skill_chooses_with_the_head_of_its_decisions_left(tmp_path):
    """Head t of a time-aware skill prefers primitive t: running it with 3 decisions (4 heads
    from head 1 on) must take 3, 2, 1, before and after a save and load."""
    env = make_env(CFG, reward_free=True)
    dag = SkillDAG(env.spec_dict(), env.action_names, env.state_fields, V2)
    net = QNetwork(V2, 4, 4, [8])
    with torch.no_grad():
        last = net.net[-1]
        last.weight.zero_()
        last.bias.copy_(torch.eye(4).flatten())  # head h: action h is worth 1, the others 0
    skill = Skill(4, 1, 2, 1, 4, 3, 0, 1, 1.0, timed=True)
    dag.add_level(Level(1, Encoder(V2, 4, [8]), [net], [4]), [skill])
    save_dag(dag, tmp_path / "dag")
    for d in (dag, load_dag(tmp_path / "dag")):
        decisions: list[int] = []
        hook = lambda o, n, o2, k, r, t, seen=decisions: seen.append(n)  # noqa: E731
        Walker(make_env(CFG, reward_free=True), d, max_node_steps=100, on_decision=hook).run(4)
        assert decisions == [3, 2, 1, 4] and d.skills[0].timed
    _edit(tmp_path / "dag", lambda m: m["nodes"][4].update(head=2))
    with pytest.raises(DAGError, match="does not fit network 0"):
        load_dag(tmp_path / "dag")


def test_option_return_is_discounted_per_primitive_step_and_stops_at_the_goal():
    """An option that always steps right, started two cells left of the goal (13, 12): it gets
    r=0 then r=1 on its second step, so its return is 0 + γ·1 and it ends the episode."""
    env = make_env(CFG, reward_free=False)
    assert tuple(env.spec_dict()["goal"]) == (13, 12)
    dag = small_dag(levels=1, option_length=5)
    net = dag.levels[0].networks[0]
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.net[-1].bias[0] = 1.0  # head 0, action 0 (right) has the highest Q everywhere
    walker = Walker(env, dag, max_node_steps=100, gamma=0.5)
    walker.teleport((11, 12))
    out = walker.run(dag.skills[0].node)
    assert (out.steps, out.reward, out.terminated, out.ended) == (2, 0.5, True, True)


def test_eigen_purpose_telescopes():
    enc = Encoder(V2, 4, [8])
    purpose = EigenPurpose(enc, [2, 3], [1, -1], [0.5, 2.0])
    a, b, c = (np.random.default_rng(i).uniform(-0.5, 0.5, 2).astype(np.float32) for i in range(3))
    np.testing.assert_allclose(purpose(a, b) + purpose(b, c), purpose(a, c), atol=1e-6)
    with torch.no_grad():
        f = enc(torch.as_tensor(np.stack([a, c]))).numpy()
    np.testing.assert_allclose(
        purpose(a, c), [(f[1, 1] - f[0, 1]) / 0.5, -(f[1, 2] - f[0, 2]) / 2.0], rtol=1e-5
    )


def test_choose_eigenvectors_skips_correlated_and_takes_both_signs():
    rng = np.random.default_rng(0)
    f = rng.normal(size=(500, 5))
    eigs, signs, skipped = choose_eigenvectors(
        4, f, [f[:, 1] * 3 + 0.01 * rng.normal(size=500)], 0.9
    )
    assert skipped == [2] and eigs == [3, 3, 4, 4] and signs == [1, -1, 1, -1]
    eigs, _, _ = choose_eigenvectors(4, f, [], 0.9)
    assert eigs == [2, 2, 3, 3]


def test_greedy_explorer_takes_the_highest_valued_skill():
    dag = small_dag(levels=1)
    obs = np.zeros(2, np.float32)
    values = dag.skill_values(obs)
    pick = GreedyExplorer(epsilon=0.0).select(obs, dag, np.random.default_rng(0))
    assert pick == dag.skills[int(values.argmax())].node
    picks = {RandomExplorer().select(obs, dag, np.random.default_rng(i)) for i in range(200)}
    assert picks == set(range(dag.n_nodes))
    with pytest.raises(ConfigError, match="explorer.name='nope' is unknown"):
        ExplorerConfig.parse({"name": "nope"})
    with pytest.raises(ConfigError, match="explorer.epsilon is missing"):
        ExplorerConfig.parse({"name": "greedy"})


def test_novelty_explorer_tries_new_nodes_then_heads_for_the_least_visited_outcome():
    dag = small_dag(levels=1)
    last = dag.n_nodes - 1
    model = OutcomeModel(V2)
    nov = NoveltyExplorer(model)
    s, a, b = (np.array(v, np.float32) for v in ([0, 0], [1, 0], [2, 0]))
    assert nov.select(s, dag, np.random.default_rng(0)) in range(dag.n_nodes)  # unseen state
    for node in range(last):
        model.add(s, node, b if node == 1 else a, 1)
    assert {nov.select(s, dag, np.random.default_rng(i)) for i in range(50)} == {last}
    model.add(s, last, a, 1)
    # every node was run from s; b was reached once, a more often: go to b
    assert {nov.select(s, dag, np.random.default_rng(i)) for i in range(50)} == {1}
    copy = OutcomeModel(V2)
    copy.load_state_dict(model.state_dict())
    for x, y in zip(copy.tables(dag.n_nodes), model.tables(dag.n_nodes), strict=True):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(copy.visits(), model.visits())
    assert {NoveltyExplorer(copy).select(s, dag, np.random.default_rng(i)) for i in range(9)} == {1}


def test_frontier_explorer_plans_its_way_to_the_nearest_untried_node():
    dag = small_dag(levels=1)
    n = dag.n_nodes
    a, b, c = (np.array(v, np.float32) for v in ([0, 0], [1, 0], [2, 0]))
    model = OutcomeModel(V2)
    fr = FrontierExplorer(model)
    for node in range(n):  # from a only node 0 leads on (to b); from b only node 1 (to c)
        model.add(a, node, b if node == 0 else a, 1)
        model.add(b, node, c if node == 1 else b, 1)
    model.add(c, 0, c, 1)  # c still has untried nodes 1..n-1
    picks = {
        (fr.select(a, dag, np.random.default_rng(i)), fr.select(b, dag, np.random.default_rng(i)))
        for i in range(20)
    }
    assert picks == {(0, 1)}
    assert {fr.select(c, dag, np.random.default_rng(i)) for i in range(50)} == set(range(1, n))
    copy = OutcomeModel(V2)
    copy.load_state_dict(model.state_dict())
    assert FrontierExplorer(copy).select(a, dag, np.random.default_rng(0)) == 0
    assert FrontierExplorer(copy).select(b, dag, np.random.default_rng(0)) == 1
    model.add(c, 1, a, 1)  # what the model learns, the explorer knows: node 1 is tried now
    assert {fr.select(c, dag, np.random.default_rng(i)) for i in range(50)} == set(range(2, n))


def test_the_directed_agent_explores_by_the_frontier_over_primitives_else_acts_greedily():
    """solve.explore=frontier: the ε-share of decisions is the frontier explorer's, among the
    primitives (the first ``n_primitives`` actions); the rest are the learner's greedy ones.
    With ``uniform_share`` that share of the ε-decisions is uniform over the whole action set."""
    agent_cfg = DQNConfig.of("dqn", hidden=[8])
    a, b = (np.array(v, np.float32) for v in ([0, 0], [1, 0]))

    def directed(epsilon: float, seed: int, uniform_share: float = 0.0) -> DirectedAgent:
        train = TrainConfig.of("default", epsilon_start=epsilon, epsilon_end=epsilon)
        rng = np.random.default_rng(seed)
        torch.manual_seed(0)
        dqn = DQNAgent(V2, 10, agent_cfg, train, 100, 0, rng)
        return DirectedAgent(dqn, V2, 3, task_schedule(train, 100), rng, None, None, uniform_share)

    explorers = [directed(1.0, i) for i in range(30)]
    assert {d.act(a, 0) for d in explorers} == {0, 1, 2}
    for d in explorers:  # nodes 0 and 1 tried from a: the frontier takes the untried one
        for node in (0, 1):
            d.model.add(a, node, b, 1)
    assert {d.act(a, 0) for d in explorers} == {2}
    # solve.uniform_share: that share of the ε-decisions is uniform over all 10 actions
    mixed = directed(1.0, 0, uniform_share=0.5)
    for node in (0, 1):
        mixed.model.add(a, node, b, 1)
    picks = [mixed.act(a, 0) for _ in range(2000)]
    assert set(picks) == set(range(10)) and 0.5 < np.mean([p == 2 for p in picks]) < 0.6
    greedy = directed(0.0, 0)
    best = int(greedy.agent.learner.critic.q_values(b[None])[0, 0].argmax())
    assert {greedy.act(b, 0) for _ in range(10)} == {best}


def test_the_planned_task_agent_walks_uniformly_until_a_reward_then_follows_its_plan():
    """solve.mode=planned: value iteration on the recorded outcomes and rewards."""
    a, b, goal = (np.array(v, np.float32) for v in ([0, 0], [1, 0], [2, 0]))
    agent = PlannedAgent(V2, 4, 0.99, LinearSchedule(0.0, 0.0, 1), np.random.default_rng(0))

    def outcome(obs: np.ndarray, reward: float = 0.0) -> Outcome:
        done = reward > 0
        return Outcome(obs=obs, state=(), steps=1, reward=reward, terminated=done, ended=done)

    for node in range(4):  # from a only node 2 leads on (to b)
        agent.observe(a, node, outcome(b if node == 2 else a), 0)
    assert {agent.greedy(a, 0.0) for _ in range(40)} == {0, 1, 2, 3}  # no reward seen yet
    for node in range(4):  # from b node 3 reaches the goal
        agent.observe(b, node, outcome(goal, 1.0) if node == 3 else outcome(b), 0)
    assert {agent.greedy(a, 0.0) for _ in range(20)} == {2}
    assert {agent.greedy(b, 0.0) for _ in range(20)} == {3}
    np.testing.assert_allclose(agent.values(np.stack([a, b])), [0.99, 1.0])
    copy = PlannedAgent(V2, 4, 0.99, LinearSchedule(0.0, 0.0, 1), np.random.default_rng(1))
    copy.load_state_dict(agent.state_dict())
    assert copy.greedy(a, 0.0) == 2 and copy.greedy(b, 0.0) == 3


def test_the_planned_task_agent_resumes_on_the_plan_it_was_acting_on():
    """A plan is kept until the model grows by REPLAN_GROWTH: a checkpoint carries it (and the
    model's count of changed outcomes, part of the plan's key), so a resumed run acts as the
    uninterrupted one would, not on a fresh plan."""
    chain = [np.array([i, 0], np.float32) for i in range(61)]

    def outcome(obs: np.ndarray, reward: float = 0.0) -> Outcome:
        done = reward > 0
        return Outcome(obs=obs, state=(), steps=1, reward=reward, terminated=done, ended=done)

    agent = PlannedAgent(V2, 2, 0.9, LinearSchedule(0.0, 0.0, 1), np.random.default_rng(0))
    for i in range(59):  # action 0 walks the chain; its last step is rewarded
        agent.observe(chain[i], 0, outcome(chain[i + 1]), 0)
    agent.observe(chain[59], 0, outcome(chain[60], 1.0), 0)
    assert agent.greedy(chain[0], 0.0) == 0
    agent.observe(chain[30], 1, outcome(chain[31]), 0)
    agent.observe(chain[30], 1, outcome(chain[32]), 0)  # a changed outcome (an aliased view)
    assert agent.greedy(chain[0], 0.0) == 0 and agent.model.changes == 1  # planned again
    agent.observe(chain[0], 1, outcome(chain[58]), 0)  # a shortcut, one pair more: no replan
    assert agent.greedy(chain[0], 0.0) == 0
    fresh = PlannedAgent(V2, 2, 0.9, LinearSchedule(0.0, 0.0, 1), np.random.default_rng(0))
    fresh.load_state_dict({k: v for k, v in agent.state_dict().items() if k != "plan"})
    assert fresh.greedy(chain[0], 0.0) == 1  # planned now, the shortcut wins
    resumed = PlannedAgent(V2, 2, 0.9, LinearSchedule(0.0, 0.0, 1), np.random.default_rng(0))
    resumed.load_state_dict(agent.state_dict())
    assert resumed.greedy(chain[0], 0.0) == 0


def test_a_terminal_state_is_absorbing_so_the_frontier_does_not_head_back_to_it():
    dag = small_dag(levels=1)
    n = dag.n_nodes
    a, b, lava = (np.array(v, np.float32) for v in ([0, 0], [1, 0], [5, 5]))
    for terminal in (False, True):
        model = OutcomeModel(V2)
        for node in range(n):  # from a: node 0 into lava, every other node to b
            model.record(a, node, lava if node == 0 else b, 1, 0.0, terminal and node == 0)
        model.record(b, 0, a, 1, 0.0, False)  # b still has untried nodes 1..n-1
        nxt, _ = model.tables(n, explored=True)
        picks = {
            FrontierExplorer(model).select(a, dag, np.random.default_rng(i)) for i in range(40)
        }
        if terminal:  # lava leads nowhere: head for b's untried nodes
            assert list(nxt[model.get(lava)]) == [model.get(lava)] * n
            assert picks == set(range(1, n))
        else:  # lava's nodes look untried and are as near as b's
            assert (nxt[model.get(lava)] < 0).all() and 0 in picks
        copy = OutcomeModel(V2)
        copy.load_state_dict(model.state_dict())
        assert copy.terminals == int(terminal)


def test_explorers_aim_at_what_exploration_has_not_run_the_planner_sees_everything():
    dag = small_dag(levels=1)
    n = dag.n_nodes
    a, b = (np.array(v, np.float32) for v in ([0, 0], [1, 0]))
    model = OutcomeModel(V2)
    for node in range(n - 1):
        model.add(a, node, b, 1)
    model.exploring = False  # skill learning runs the last node from a, and everything from b
    model.add(a, n - 1, b, 1)
    for node in range(n):
        model.add(b, node, a, 1)
    assert model.get(b, explored=True) is not None  # b was reached while exploring
    assert (model.tables(n)[0] >= 0).all() and model.pairs == 2 * n
    explored, _ = model.tables(n, explored=True)
    assert explored[0].tolist() == [1] * (n - 1) + [-1] and (explored[1] == -1).all()
    for explorer in (FrontierExplorer(model), NoveltyExplorer(model)):
        assert {explorer.select(a, dag, np.random.default_rng(i)) for i in range(20)} == {n - 1}
    assert model.visits().tolist() == [0, n - 1]  # arrivals while exploring only


def positions_dag() -> SkillDAG:
    """One level whose encoder is f(x, y) = (0, x, y, 0): the cells of (x, y), exactly."""
    dag = small_dag(levels=1)
    encoder = Encoder(V2, 4, [])
    with torch.no_grad():
        encoder.net[-1].weight.copy_(torch.tensor([[0.0, 0], [1, 0], [0, 1], [0, 0]]))
        encoder.net[-1].bias.zero_()
    dag.levels[0].encoder = encoder
    return dag


def test_latent_explorer_calibrates_each_embedding_then_plans_over_its_cells():
    run_model = OutcomeModel(V2)
    latent = LatentExplorer(run_model, dims=2, cell=0.5, first_cell=0.5, calibrate=4)
    primitives = small_dag(levels=0)
    n0 = primitives.n_nodes
    first = [np.array(v, np.float32) for v in ([0, 0], [3, 1], [1, 4], [5, 5])]
    picks = {latent.select(o, primitives, np.random.default_rng(i)) for i, o in enumerate(first)}
    assert len(picks) > 1 and latent.cells.width is not None  # uniform while calibrating
    assert latent.levels == 0 and latent.cells.encoder is not None  # level 1: an untrained encoder
    cells = {tuple(latent.cells.of(o)) for o in first}
    assert len(cells) > 1  # random smooth features tell these observations apart
    assert {
        latent.select(first[0], primitives, np.random.default_rng(i)) for i in range(60)
    } == set(range(n0))  # nothing run from its cell yet: every node is untried
    dag = positions_dag()
    n = dag.n_nodes
    for i, xy in enumerate(([0, 0], [2, 2], [0, 2], [2, 0])):  # calibration: std 1 each way
        latent.select(np.array(xy, np.float32), dag, np.random.default_rng(i))
    assert latent.cells.encoder is dag.levels[-1].encoder and latent.cells.width.tolist() == [
        0.5,
        0.5,
    ]
    a1, a2, b = (np.array(v, np.float32) for v in ([0.1, 0.0], [0.4, 0.2], [3.0, 0.0]))
    assert latent.cells.of(a1).tolist() == latent.cells.of(a2).tolist() == [0, 0]
    latent.record(a1, 0, b, 1, 0.0, False)  # a1 and a2 share a cell, so they share outcomes
    assert {latent.select(a2, dag, np.random.default_rng(i)) for i in range(60)} == set(range(1, n))
    for node in range(1, n):
        latent.record(a2, node, a1, 1, 0.0, False)
    assert {latent.select(a1, dag, np.random.default_rng(i)) for i in range(20)} == {0}  # to b
    run_model.exploring = False  # skill learning: not heard
    latent.record(b, 0, a1, 1, 0.0, False)
    assert latent.model.get(latent.cells.of(b), explored=True) is not None  # reached, ...
    assert latent.model.tables(n, explored=True)[0][latent.model.get(latent.cells.of(b))][0] < 0
    two = small_dag(levels=2)  # a new level: a new embedding, calibrated afresh
    latent.select(a1, two, np.random.default_rng(0))
    assert latent.levels == 2 and latent.cells.width is None and latent.model.pairs == 0


@pytest.mark.parametrize("obs", ["grid", "egocentric", "pixels"])
def test_latent_explorer_runs_unchanged_from_every_observation(obs):
    cfg = EnvConfig.of("minigrid", id="MiniGrid-DoorKey-5x5-v0", obs=obs, max_steps=50)
    env = make_env(cfg, reward_free=True, seed=0)
    dag = SkillDAG(env.spec_dict(), env.action_names, env.state_fields, env.obs_spec)
    torch.manual_seed(0)
    n = dag.n_nodes
    skills = [Skill(n + h, 1, 2, 1 - 2 * h, n, 3, 0, h, 0.1) for h in range(2)]
    net = QNetwork(env.obs_spec, n, 2, [16])
    level = Level(1, Encoder(env.obs_spec, 4, [16]), [net], [s.node for s in skills])
    dag.add_level(level, skills)
    model = OutcomeModel(env.obs_spec)
    latent = LatentExplorer(model, dims=2, cell=0.25, first_cell=0.0625, calibrate=20)
    walker = Walker(env, dag, max_node_steps=50, on_decision=chain(model.record, latent.record))
    explore(walker, latent, 600, np.random.default_rng(0))
    assert latent.cells.width is not None and (latent.cells.width > 0).all()
    assert latent.model.explored_pairs > 10 and latent.model.spec.shape == (2,)


def test_the_directed_agent_over_latent_cells_calibrates_explores_by_cell_and_resumes():
    """solve.explore=latent: the ε-share is uniform over the primitives while the cells
    calibrate (nothing recorded), then the frontier over (cell, primitive) pairs, so that
    observations in one cell share what was tried. A restored agent acts as the saved one."""
    dag = positions_dag()
    train = TrainConfig.of("default", epsilon_start=1.0, epsilon_end=1.0)

    def agent(seed: int) -> DirectedAgent:
        rng = np.random.default_rng(seed)
        torch.manual_seed(0)
        dqn = DQNAgent(V2, dag.n_nodes, DQNConfig.of("dqn", hidden=[8]), train, 100, 0, rng)
        cells = dag_cells(dag, dims=2, cell=0.5, first_cell=0.5, calibrate=4, seed=0)
        return DirectedAgent(dqn, V2, 3, task_schedule(train, 100), rng, cells=cells)

    a1, a2, b = (np.array(v, np.float32) for v in ([0.1, 0.0], [0.4, 0.2], [3.0, 0.0]))

    def to(obs: np.ndarray) -> Outcome:
        return Outcome(obs=obs, state=(), steps=1, reward=0.0, terminated=False, ended=False)

    d = agent(0)
    assert d.cells is not None
    for i, xy in enumerate(([0, 0], [2, 2], [0, 2], [2, 0])):  # calibration: std 1 each way
        obs = np.array(xy, np.float32)
        assert d.act(obs, 0) in (0, 1, 2)
        if i < 3:
            d.observe(obs, 0, to(b), 0)
    assert d.model.pairs == 0 and d.cells.width is not None
    assert d.cells.width.tolist() == [0.5, 0.5] and d.model.spec.shape == (2,)
    d.observe(a1, 0, to(b), 0)
    d.observe(a1, 1, to(b), 0)
    assert {d.act(a2, 0) for _ in range(30)} == {2}  # a2 is in a1's cell: 2 is untried there
    resumed = agent(1)
    resumed.load_state_dict(d.state_dict())
    assert resumed.cells is not None and resumed.cells.width is not None
    assert resumed.cells.width.tolist() == [0.5, 0.5]
    assert {resumed.act(a2, 0) for _ in range(30)} == {2}
    fresh = agent(1)  # without the model of cells, every primitive is untried
    assert len({fresh.act(a2, 0) for _ in range(60)}) > 1


def test_untrained_latent_cells_are_restored_to_the_same_centre_and_widths():
    """Before a DAG level, cells are an untrained encoder's, its input centred on the
    calibration sample: a checkpoint's sample gives a fresh encoder the same cells."""
    cfg = EnvConfig.of("minigrid", id="MiniGrid-DoorKey-5x5-v0", obs="grid", max_steps=50)
    env = make_env(cfg, reward_free=True, seed=0)
    obs, rng = [env.reset(seed=0)[0]], np.random.default_rng(0)
    for _ in range(40):
        obs.append(env.step(int(rng.integers(3)))[0])
    cells = LatentCells(untrained_encoder(env.obs_spec, 2, 0), 2, 0.0625, 20, trained=False)
    assert [cells.calibrating(o) for o in obs[:20]] == [True] * 20
    assert not cells.calibrating(obs[20])
    copy = LatentCells(untrained_encoder(env.obs_spec, 2, 0), 2, 0.0625, 20, trained=False)
    copy.load_state_dict(cells.state_dict())
    assert copy.width is not None and cells.width is not None
    np.testing.assert_array_equal(copy.width, cells.width)
    assert [copy.of(o).tolist() for o in obs] == [cells.of(o).tolist() for o in obs]
    assert len({tuple(cells.of(o)) for o in obs}) > 1


def test_an_outcome_that_changes_under_aliasing_makes_the_frontier_replan():
    dag = small_dag(levels=1)
    n = dag.n_nodes
    a, b, c = (np.array(v, np.float32) for v in ([0, 0], [1, 0], [2, 0]))
    model = OutcomeModel(V2)
    for node in range(n):  # a and b are done, neither leads to c, which has untried nodes
        model.add(a, node, b if node == 0 else a, 1)
        model.add(b, node, b, 1)
    model.add(c, 0, c, 1)
    fr = FrontierExplorer(model)
    assert {fr.select(a, dag, np.random.default_rng(i)) for i in range(40)} == set(range(n))
    model.add(a, 1, c, 1)  # an aliased a: node 1 leads to c now (no new pair)
    assert model.changes == 1 and model.pairs == 2 * n + 1
    assert {fr.select(a, dag, np.random.default_rng(i)) for i in range(20)} == {1}


def test_novelty_and_frontier_explorers_cover_more_of_doorkey_than_the_random_walk():
    cfg = EnvConfig.of("doorkey", size=16, max_steps=100, task="open_door")
    for seed in (0, 1):
        covered = {}
        for kind in (RandomExplorer, NoveltyExplorer, FrontierExplorer):
            model = OutcomeModel(ObsSpec.vector(8))
            explorer = RandomExplorer() if kind is RandomExplorer else kind(model)
            env = make_env(cfg, reward_free=True, seed=seed)
            dag = SkillDAG(env.spec_dict(), env.action_names, env.state_fields, ObsSpec.vector(8))
            walker = Walker(env, dag, max_node_steps=50, on_decision=model.record)
            explore(walker, explorer, 10_000, np.random.default_rng(seed))
            c = coverage(walker)
            covered[kind.__name__] = (c["states_covered"], c["episodes_has_key"])
        # measured (states, key episodes), seed 0: random 838, 18; novelty 1033, 29; frontier
        # 1488, 61. Seed 1: 843, 21; 996, 30; 1488, 62.
        rand, nov, front = covered.values()
        assert nov[0] > 1.1 * rand[0] and nov[1] > rand[1], covered
        assert front[0] > 1.3 * nov[0] and front[1] > 1.5 * nov[1], covered


def test_explore_fills_the_trajectory_buffer():
    from lash_cli.buffers import TrajectoryBuffer

    dag = small_dag(levels=1)
    buf = TrajectoryBuffer(10_000, V2)
    walker = Walker(make_env(CFG, reward_free=True), dag, max_node_steps=50, trajectories=buf)
    steps = explore(walker, RandomExplorer(), 1000, np.random.default_rng(0))
    assert steps >= 1000 and len(buf) >= steps


def test_save_load_gives_identical_actions_on_every_state(tmp_path):
    dag = small_dag(levels=2)
    save_dag(dag, tmp_path / "dag", {"seed": 0})
    loaded = load_dag(tmp_path / "dag")
    assert loaded.n_nodes == dag.n_nodes and loaded.env_spec == dag.env_spec
    obs = enumerate_states(CFG).obs
    for s in dag.skills:
        for o in obs:
            assert loaded.greedy_action(s.node, o) == dag.greedy_action(s.node, o)
    for lv in (1, 2):
        np.testing.assert_array_equal(loaded.eigenvectors(lv, obs), dag.eigenvectors(lv, obs))


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda d: (d / "manifest.json").unlink(), "has no manifest.json"),
        (lambda d: (d / "level_1_q0.safetensors").unlink(), "missing weight file"),
        (lambda d: (d / "level_2_encoder.safetensors").write_bytes(b"junk"), "sha256"),
        (lambda d: _truncate(d / "level_1_q0.safetensors"), "truncated, corrupted or was edited"),
        (lambda d: _flip_byte(d / "level_2_q0.safetensors"), "does not match its sha256"),
        (
            lambda d: _edit(d, lambda m: m["levels"][0]["encoder"].pop("sha256")),
            "has no sha256 checksum",
        ),
        (lambda d: _edit(d, lambda m: m.update(schema_version=99)), "schema_version=99"),
        (
            lambda d: _edit(d, lambda m: m["levels"][0]["networks"][0]["arch"].update(n_heads=3)),
            "shape",
        ),
        (lambda d: _edit(d, lambda m: m.pop("env")), "lacks the field 'env'"),
    ],
)
def test_load_refuses_damaged_dags_with_one_line(tmp_path, damage, message):
    folder = save_dag(small_dag(levels=2), tmp_path / "dag")
    damage(folder)
    with pytest.raises(DAGError, match=message) as e:
        load_dag(folder)
    assert "\n" not in str(e.value)


def _truncate(path):
    path.write_bytes(path.read_bytes()[:-100])


def _flip_byte(path):
    data = bytearray(path.read_bytes())
    data[-1] ^= 0xFF
    path.write_bytes(bytes(data))


class _Exploit:
    """Unpickling this would create the marker file."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def test_a_planted_pickle_is_never_executed(tmp_path):
    import pickle

    folder = save_dag(small_dag(levels=1), tmp_path / "dag")
    marker = tmp_path / "exploited"
    payload = pickle.dumps(_Exploit(marker))
    (folder / "level_1_q0.pt").write_bytes(payload)  # beside the weights: never read
    load_dag(folder)
    (folder / "level_1_q0.safetensors").write_bytes(payload)  # in place of the weights
    with pytest.raises(DAGError, match="sha256"):
        load_dag(folder)
    _edit(
        folder, lambda m: m["levels"][0]["networks"][0].pop("sha256") and m.update(schema_version=1)
    )
    with pytest.raises(
        DAGError, match="unreadable weight file"
    ):  # v1: no checksum, still no pickle
        load_dag(folder)
    assert not marker.exists()


def test_legacy_schema_1_dags_without_checksums_still_load(tmp_path):
    folder = save_dag(small_dag(levels=1), tmp_path / "dag")

    def legacy(m):
        m["schema_version"] = 1
        for lv in m["levels"]:
            lv["encoder"].pop("sha256")
            for net in lv["networks"]:
                net.pop("sha256")

    _edit(folder, legacy)
    assert load_dag(folder).n_levels == 1


def _edit(folder, change):
    m = json.loads((folder / "manifest.json").read_text())
    change(m)
    (folder / "manifest.json").write_text(json.dumps(m))


def test_optimal_value_matches_brute_force_over_primitive_sequences():
    import itertools

    from lash_cli.skills.execute import Walker as W
    from lash_cli.skills.stats import GroundTruth, optimal_value, purpose, skill_stats

    dag = small_dag(levels=1, option_length=3)
    env = make_env(CFG, reward_free=True)
    graph = enumerate_states(CFG)
    skill = dag.skills[0]
    f = dag.eigenvectors(1, graph.obs)[:, skill.eigenvector - 1] * skill.sign / skill.reward_scale
    outcomes = GroundTruth(W(env, dag, max_node_steps=50))
    value = purpose(dag, env, skill)
    optimum = optimal_value(outcomes, value, skill)
    for start in graph.states[::37]:
        i0 = graph.index[start]
        brute = -np.inf
        for seq in itertools.product(range(4), repeat=3):
            i = i0
            for a in seq:
                i = graph.next_state[i, a]
            brute = max(brute, f[i] - f[i0])
        assert value(start) == pytest.approx(f[i0], abs=1e-5)
        gain = optimum(outcomes.id(start), 3) - value(start)
        assert gain == pytest.approx(brute, abs=1e-5)
    stats = skill_stats(env, dag, graph.states[::20], 50, np.random.default_rng(0))
    for st in stats.values():
        assert st["mean_gain"] <= st["optimal_gain"] + 1e-6
        assert st["random_gain"] <= st["optimal_gain"] + 1e-6


def test_saving_over_an_old_dag_replaces_its_weights(tmp_path):
    save_dag(small_dag(levels=1, seed=0), tmp_path / "dag")
    fresh = small_dag(levels=1, seed=1)
    save_dag(fresh, tmp_path / "dag")
    loaded = load_dag(tmp_path / "dag")
    obs = enumerate_states(CFG).obs
    np.testing.assert_array_equal(loaded.eigenvectors(1, obs), fresh.eigenvectors(1, obs))
    assert not list((tmp_path / "dag").glob(".*.tmp"))


def test_no_pickle_loading_anywhere_in_the_package():
    import lash_cli

    root = Path(lash_cli.__file__).parent
    banned = ("torch.load(", "pickle.load", "pickle.loads", "np.load(", "allow_pickle=True")
    hits = [
        f"{p.relative_to(root)}: {b}"
        for p in root.rglob("*.py")
        for b in banned
        if b in p.read_text()
    ]
    assert hits == []


def test_skill_gap_adds_the_decisions_regrets_up_to_the_shortfall():
    """benchmarks/skill_gap.py: per skill, the regrets of its decisions add up to its gap from
    the exact optimum, and its optimality is the one discover's own stats give."""
    from lash_cli.skills.stats import GroundTruth, skill_stats
    from test_tables import load

    gap = load("skill_gap")
    dag = small_dag(levels=2, option_length=3)
    env = make_env(CFG, reward_free=True)
    starts = enumerate_states(CFG).states[::50]
    truth = GroundTruth(Walker(make_env(CFG, reward_free=True), dag, max_node_steps=100))
    stats = skill_stats(env, dag, starts, 100, np.random.default_rng(0))
    for skill in dag.skills:
        r = gap.skill_gap(dag, env, truth, skill, starts, [1] * len(starts))
        assert r["optimality"] == pytest.approx(stats[skill.node]["optimality"], abs=1e-6)
        assert r["optimality"] < 1
        assert sum(r["shortfall_by_left"].values()) == pytest.approx(1.0)
        assert 0 <= r["optimal_decisions_by_left"]["3"] < 1
