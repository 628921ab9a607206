"""The outcome model and the planned skill learner: value iteration checked against closed
forms, and the network fitted to it."""

import json

import numpy as np
import pytest
import torch

from conftest import TINY
from lash_cli.core.networks import QNetwork
from lash_cli.core.spaces import ObsSpec
from lash_cli.skills.model import OutcomeModel
from lash_cli.skills.planner import fit_network, plan
from lash_cli.skills.storage import DAGError, load_dag


def chain(n: int) -> OutcomeModel:
    """States 0..n-1 on a line; node 0 steps left, node 1 right (walls hold), node 2 is a
    two-step jump right seen only from state 0."""
    model = OutcomeModel(ObsSpec.vector(1))
    obs = [np.array([float(i)], np.float32) for i in range(n)]
    for i in range(n):
        model.add(obs[i], 0, obs[max(0, i - 1)], 1)
        model.add(obs[i], 1, obs[min(n - 1, i + 1)], 1)
    model.add(obs[0], 2, obs[2], 2)
    return model


def test_model_keeps_states_in_order_and_marks_unseen_outcomes():
    model = chain(4)
    nxt, steps = model.tables(n_nodes=3)
    assert model.n_states == 4 and model.observations()[:, 0].tolist() == [0, 1, 2, 3]
    assert nxt[:, 1].tolist() == [1, 2, 3, 3] and nxt[:, 2].tolist() == [2, -1, -1, -1]
    assert steps[0, 2] == 2 and model.pairs == 9
    assert model.visits().tolist() == [2, 2, 3, 2]  # arrivals; s2 also by the jump
    copy = OutcomeModel(ObsSpec.vector(1))
    copy.load_state_dict(model.state_dict())
    assert copy.get(np.array([2.0], np.float32)) == 2 and copy.pairs == 9
    np.testing.assert_array_equal(copy.tables(3)[0], nxt)


def test_tables_grow_by_what_is_added():
    model = chain(3)
    rows = model._next.shape[0]
    for node in range(3, 40):  # a column at a time, as lookups of new nodes do
        model.tables(node + 1)
        model.add(np.array([0.0], np.float32), node, np.array([1.0], np.float32), 1)
    assert model._next.shape == (rows, 40) and model.n_nodes == 40


def test_a_level_view_keeps_only_what_that_level_saw():
    model = chain(3)  # seen at level 0
    model.level = 1
    a, b = np.array([0.0], np.float32), np.array([1.0], np.float32)
    model.add(a, 1, b, 1)  # seen again at level 1
    model.add(a, 3, b, 4)  # a new node of level 1
    nxt, _ = model.tables(n_nodes=4, level=1)
    assert nxt[0].tolist() == [-1, 1, -1, 1] and (nxt[1:] == -1).all()
    assert model.tables(n_nodes=4)[0][0].tolist() == [0, 1, 2, 1]


def test_value_iteration_matches_the_closed_form_on_a_chain():
    n, gamma = 6, 0.9
    model = chain(n)
    obs, (nxt, steps) = model.observations(), model.tables(n_nodes=3)
    f = np.stack([obs[:, 0], -obs[:, 0]], 1)  # skill 0: go right; skill 1: go left
    p = plan(f, nxt, steps, gamma)
    # Going right from i earns 1 per step until the wall: V(i) = Σ_{t < n-1-i} γ^t.
    right = np.array([sum(gamma**t for t in range(n - 1 - i)) for i in range(n)])
    left = np.array([sum(gamma**t for t in range(i)) for i in range(n)])
    np.testing.assert_allclose(p.q[0].max(-1)[1:], right[1:], atol=1e-5)
    np.testing.assert_allclose(p.q[1].max(-1), left, atol=1e-5)
    # The jump from 0 earns 2 in one decision and bootstraps with γ²: better than stepping.
    np.testing.assert_allclose(p.q[0, 0, 2], 2 + gamma**2 * right[2], atol=1e-5)
    np.testing.assert_allclose(p.q[0, 0, 1], 1 + gamma * right[1], atol=1e-5)
    assert p.greedy(0, 0) == 2 and p.greedy(0, 1) == 1 and p.greedy(1, n - 1) == 0
    assert np.isneginf(p.q[0, 1, 2])  # never seen from state 1


def test_a_state_without_outcomes_is_worth_zero():
    model = OutcomeModel(ObsSpec.vector(1))
    a, b = np.zeros(1, np.float32), np.ones(1, np.float32)
    model.add(a, 0, b, 1)  # b was reached but nothing was ever executed from it
    nxt, steps = model.tables(n_nodes=1)
    p = plan(model.observations().copy(), nxt, steps, gamma=0.5)
    assert p.q[0, 0, 0] == pytest.approx(1.0) and p.greedy(0, 1) is None


def test_fitted_network_picks_the_planned_nodes():
    n = 12
    model = chain(n)
    obs, (nxt, steps) = model.observations() / n, model.tables(n_nodes=3)
    f = np.stack([obs[:, 0], -obs[:, 0]], 1) * n
    target = plan(f, nxt, steps, gamma=0.9)
    torch.manual_seed(0)
    net = QNetwork(ObsSpec.vector(1), n_actions=3, n_heads=2, hidden=(64, 64))
    stats = fit_network(net, [0, 1], obs, target, [0, 1], steps=1500, lr=3e-3, seed=0)
    assert stats["skills/fit_agreement"] >= 0.95, stats
    with torch.no_grad():
        q = net(torch.as_tensor(obs)).numpy()
    assert (q[1:, 1].argmax(-1) == 0).all()  # skill "left" steps left wherever it can


def test_planned_discover_keeps_its_plans_in_the_dag_and_acts_by_them(run_lash, tmp_path):
    run = tmp_path / "run"
    out = run_lash(
        "discover", "levels=2", *TINY, "skills.fit_steps=50",
        f"hydra.run.dir={run}",
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    manifest = json.loads((run / "dag" / "manifest.json").read_text())
    assert manifest["schema_version"] == 4
    assert all(len(lv["plans"]) == 1 and lv["plans"][0]["states"] > 0 for lv in manifest["levels"])
    dag = load_dag(run / "dag")
    for level in dag.levels:
        table = level.plans[0]
        for s in dag.skills:
            if s.level == level.level:
                for row in range(0, len(table.obs), 7):
                    assert (
                        dag.greedy_action(s.node, table.obs[row]) == table.q[row, s.head].argmax()
                    )
    # skills.memory=run (the default): level 2 plans on everything level 1 saw, and more.
    seen = [{row.tobytes() for row in level.plans[0].obs} for level in dag.levels]
    assert seen[0] < seen[1]
    # An edited plan file is refused like any weight file.
    plan_file = run / "dag" / manifest["levels"][0]["plans"][0]["file"]
    plan_file.write_bytes(plan_file.read_bytes()[:-8])
    with pytest.raises(DAGError, match="sha256"):
        load_dag(run / "dag")
