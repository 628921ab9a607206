"""Tests for lash_cli.envs: dynamics (checked against MiniGrid's own step), rewards and episode
ends, the enumerated state graph, random starts and config errors."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest
from minigrid.core.grid import Grid
from minigrid.envs import DoorKeyEnv, FourRoomsEnv
from minigrid.minigrid_env import MiniGridEnv

from lash_cli.config import defaults
from lash_cli.config.env import ENV_NAMES, EnvConfig
from lash_cli.core.errors import ConfigError
from lash_cli.envs import LashEnv, make_env
from lash_cli.envs.graph import enumerate_states

RIGHT, DOWN, LEFT, UP, PICKUP, TOGGLE = range(6)
DX = (1, 0, -1, 0)
DY = (0, 1, 0, -1)

FOURROOMS = EnvConfig.of("fourrooms")
DOORKEY = EnvConfig.of("doorkey", size=8)


def facing(env: LashEnv, pos: tuple[int, int], **fixed: int) -> tuple[int, ...]:
    """A reachable state that faces cell `pos`, with the given state fields fixed."""
    graph = enumerate_states(env.cfg)
    for s in graph.states:
        named = dict(zip(graph.fields, s, strict=True))
        ahead = (s[0] + DX[named["dir"]], s[1] + DY[named["dir"]])
        if ahead == pos and all(named[k] == v for k, v in fixed.items()):
            return s
    raise AssertionError(f"no reachable state faces {pos} with {fixed}")


def next_to_goal(env: LashEnv) -> tuple[tuple[int, ...], int]:
    """A reachable state beside the goal (door open on DoorKey) and the action onto the goal."""
    graph = enumerate_states(env.cfg)
    for i, s in enumerate(graph.states):
        if env.cfg.name == "fourrooms" or s[4] == 1:
            for action in range(4):
                if graph.states[graph.next_state[i, action]][:2] == env.goal and s[:2] != env.goal:
                    return s, action
    raise AssertionError("no state beside the goal")


def step_state(env: LashEnv, action: int) -> tuple[int, ...]:
    return env.step(action)[4]["state"]


# -- dynamics --------------------------------------------------------------------------------


def test_walls_block_movement() -> None:
    env = make_env(FOURROOMS, reward_free=True)
    env.reset()
    env.set_state((1, 1))  # top-left corner of the top-left room
    assert step_state(env, LEFT) == (1, 1)
    assert step_state(env, UP) == (1, 1)
    assert step_state(env, RIGHT) == (2, 1)
    walls = env.walls()
    y = next(y for y in range(1, 18) if walls[y, 9] and not walls[y, 8])  # inner vertical wall
    env.set_state((8, y))
    assert step_state(env, RIGHT) == (8, y)


def test_fourrooms_has_260_states_all_free_cells() -> None:
    env = make_env(FOURROOMS, reward_free=True)
    graph = enumerate_states(FOURROOMS)
    assert graph.n_states == 260
    free = {(x, y) for y, x in zip(*np.nonzero(~env.walls()), strict=True)}
    assert set(graph.states) == {(int(x), int(y)) for x, y in free}
    assert graph.states[graph.start] == env.start_state


def test_doorkey_state_counts() -> None:
    # Measured once and pinned: a change here means the dynamics or the state definition changed.
    assert enumerate_states(DOORKEY).n_states == 251
    assert enumerate_states(EnvConfig.of("doorkey", size=16)).n_states == 1856


def minigrid_of(cfg: EnvConfig) -> MiniGridEnv:
    """MiniGrid's own env on cfg's layout, never truncating."""
    ref: MiniGridEnv = FourRoomsEnv() if cfg.name == "fourrooms" else DoorKeyEnv(size=cfg.size)
    ref.max_steps = 10**9
    ref.reset(seed=cfg.layout_seed)
    return ref


def minigrid_act(ref: MiniGridEnv, action: int) -> None:
    """One of our actions spelled in MiniGrid's: turn right until facing, then forward."""
    if action < 4:
        while ref.agent_dir != action:
            ref.step(ref.actions.right)
        ref.step(ref.actions.forward)
    else:
        ref.step(ref.actions.pickup if action == PICKUP else ref.actions.toggle)


def minigrid_state(ref: MiniGridEnv, env: LashEnv) -> tuple[int, ...]:
    x, y = (int(v) for v in ref.agent_pos)
    if env.cfg.name == "fourrooms":
        return (x, y)
    door: Any = ref.grid.get(*env.door_pos)
    return (x, y, int(ref.agent_dir), int(ref.carrying is not None), int(door.is_open))


@pytest.mark.parametrize("cfg", [FOURROOMS, DOORKEY, EnvConfig.of("doorkey", size=5)])
def test_dynamics_match_minigrid_step_along_a_walk(cfg: EnvConfig) -> None:
    ours = make_env(cfg, reward_free=True)
    ours.reset()
    ref = minigrid_of(cfg)
    visited = set()
    for action in np.random.default_rng(0).integers(ours.action_space.n, size=1500):
        minigrid_act(ref, int(action))
        ours.step(int(action))
        assert ours.state == minigrid_state(ref, ours)
        visited.add(ours.state[2:])
    if cfg.name == "doorkey":
        assert {(k, o) for _, k, o in visited} == {(0, 0), (1, 0), (1, 1)}, "walk missed a phase"


@pytest.mark.parametrize("cfg", [FOURROOMS, DOORKEY])
def test_dynamics_match_minigrid_step_on_every_transition(cfg: EnvConfig) -> None:
    """Every (state, action) of the graph against MiniGrid's step from the same state; on DoorKey
    a closed door with the key carried is tried both locked and closed-unlocked, the two MiniGrid
    states our door_open=0 stands for."""
    env = make_env(cfg, reward_free=True)
    graph = enumerate_states(cfg)
    ref: Any = minigrid_of(cfg)  # MiniGrid's annotations don't allow setting its state
    key = ref.grid.get(*env.key_pos) if cfg.name == "doorkey" else None
    door = ref.grid.get(*env.door_pos) if cfg.name == "doorkey" else None
    for i, state in enumerate(graph.states):
        for locked in (True, False) if door is not None and state[3] == 1 else (True,):
            for action in range(graph.next_state.shape[1]):
                ref.agent_pos = state[:2]
                if door is not None:
                    ref.agent_dir = state[2]
                    ref.carrying = key if state[3] else None
                    ref.grid.set(*env.key_pos, None if state[3] else key)
                    door.is_open = bool(state[4])
                    door.is_locked = locked and not state[4]
                minigrid_act(ref, action)
                assert minigrid_state(ref, env) == graph.states[graph.next_state[i, action]]


def test_pickup_only_when_facing_the_key() -> None:
    env = make_env(DOORKEY, reward_free=True)
    env.reset()
    kx, ky = env.key_pos
    start = facing(env, (kx, ky), has_key=0)
    for other in range(4):
        if (start[0] + DX[other], start[1] + DY[other]) != (kx, ky):
            env.set_state(start)
            env.step(other)  # turn away (and maybe move)
            assert step_state(env, PICKUP)[3] == 0
    env.set_state(start)
    assert step_state(env, PICKUP)[3] == 1
    assert env.minigrid.grid.get(kx, ky) is None  # carried, no longer on the grid
    assert step_state(env, start[2])[:2] == (kx, ky)  # its cell is now walkable
    env.set_state(start)
    assert step_state(env, start[2])[:2] == start[:2]  # but the key itself blocks


def test_toggle_opens_locked_door_only_with_key_and_closes_it_again() -> None:
    env = make_env(DOORKEY, reward_free=True)
    env.reset()
    no_key = facing(env, env.door_pos, has_key=0)
    env.set_state(no_key)
    assert step_state(env, TOGGLE)[4] == 0
    with_key = facing(env, env.door_pos, has_key=1, door_open=0)
    env.set_state(with_key)
    assert step_state(env, TOGGLE)[4] == 1
    assert step_state(env, TOGGLE)[4] == 0  # toggling an open door closes it
    assert step_state(env, TOGGLE)[4] == 1  # and the unlocked door reopens


def test_closed_door_blocks_open_door_passes() -> None:
    env = make_env(DOORKEY, reward_free=True)
    env.reset()
    closed = facing(env, env.door_pos, has_key=1, door_open=0)
    env.set_state(closed)
    assert step_state(env, closed[2])[:2] == closed[:2]
    env.set_state(closed[:4] + (1,))
    assert step_state(env, closed[2])[:2] == env.door_pos


def test_set_state_rejects_impossible_states() -> None:
    env = make_env(DOORKEY, reward_free=True)
    with pytest.raises(ValueError):
        env.set_state((0, 0, 0, 0, 0))  # a wall
    with pytest.raises(ValueError):
        env.set_state((*env.key_pos, 0, 0, 0))  # on the key
    with pytest.raises(ValueError):
        env.set_state((*env.door_pos, 0, 1, 0))  # inside the closed door
    with pytest.raises(ValueError):
        env.set_state((1, 1))  # wrong length


# -- layout ----------------------------------------------------------------------------------


@pytest.mark.parametrize("cfg", [FOURROOMS, DOORKEY])
def test_layout_identical_across_resets(cfg: EnvConfig) -> None:
    env = make_env(cfg, reward_free=True, seed=3)
    fresh: MiniGridEnv = FourRoomsEnv() if cfg.name == "fourrooms" else DoorKeyEnv(size=cfg.size)
    fresh.reset(seed=cfg.layout_seed)
    rng = np.random.default_rng(1)
    for _ in range(5):
        _, info = env.reset()
        assert info["state"] == env.start_state
        assert env.minigrid.grid == fresh.grid
        assert env.minigrid.agent_dir == fresh.agent_dir
        assert env.minigrid.carrying is None
        for action in rng.integers(env.action_space.n, size=700):  # picks up / opens on the way
            env.step(int(action))
    assert make_env(cfg, reward_free=False, seed=9).spec_dict() == env.spec_dict() | {
        "random_start": False
    }


def test_layout_differs_across_layout_seeds() -> None:
    specs = [
        make_env(EnvConfig.of("doorkey", size=8, layout_seed=s), reward_free=True).spec_dict()
        for s in range(4)
    ]
    layouts = {(tuple(s["start"]), tuple(s["key"]), tuple(s["door"])) for s in specs}
    assert len(layouts) == 4


def test_spec_dict_is_json() -> None:
    for cfg in (FOURROOMS, DOORKEY):
        spec = make_env(cfg, reward_free=True).spec_dict()
        assert json.loads(json.dumps(spec)) == spec
        assert spec["max_steps"] == cfg.episode_length
    assert FOURROOMS.episode_length == 100 and DOORKEY.episode_length == 640


def test_observations() -> None:
    env = make_env(DOORKEY, reward_free=True)
    obs, info = env.reset()
    assert obs.dtype == np.float32 and obs.shape == (8,) and env.observation_space.contains(obs)
    x, y, d, _, _ = info["state"]
    np.testing.assert_allclose(obs[:2], [x / 7 - 0.5, y / 7 - 0.5], rtol=1e-6)
    assert obs[2 + d] == 1.0 and obs[2:6].sum() == 1.0 and obs[6] == obs[7] == 0.0
    fr = make_env(FOURROOMS, reward_free=True)
    assert fr.reset()[0].shape == (2,) and fr.action_space.n == 4 and env.action_space.n == 6
    corners = np.stack([fr.obs_of((0, 0)), fr.obs_of((18, 18))])
    np.testing.assert_array_equal(corners, [[-0.5, -0.5], [0.5, 0.5]])


# -- rewards and episode ends ----------------------------------------------------------------


def test_reward_free_never_terminates_and_truncates_at_episode_length() -> None:
    env = make_env(EnvConfig.of("fourrooms", max_steps=30), reward_free=True)
    for _ in range(3):
        env.reset()
        state, action = next_to_goal(env)
        env.set_state(state)
        back = (action + 2) % 4
        for t in range(1, 31):
            _, reward, terminated, truncated, info = env.step(action if t % 2 else back)
            assert info["success"] == (t % 2 == 1)  # on the goal after every odd step
            assert reward == 0.0 and not terminated
            assert truncated == (t == 30)


@pytest.mark.parametrize(
    "cfg",
    [
        FOURROOMS,
        EnvConfig.of("doorkey", size=8, task="reach_goal"),
        EnvConfig.of("doorkey", size=8, task="open_door"),
    ],
)
def test_task_mode_terminates_with_reward_on_success(cfg: EnvConfig) -> None:
    env = make_env(cfg, reward_free=False)
    env.reset()
    _, reward, terminated, _, info = env.step(0)
    assert reward == 0.0 and not terminated and not info["success"]
    if cfg.task == "open_door":
        env.set_state(facing(env, env.door_pos, has_key=1, door_open=0))
        action = TOGGLE
    else:
        state, action = next_to_goal(env)
        env.set_state(state)
    _, reward, terminated, _, info = env.step(action)
    assert reward == 1.0 and terminated and info["success"]


# -- state graph -----------------------------------------------------------------------------


@pytest.mark.parametrize("cfg", [FOURROOMS, DOORKEY])
def test_next_state_table_agrees_with_stepping(cfg: EnvConfig) -> None:
    graph = enumerate_states(cfg)
    env = make_env(cfg, reward_free=True)
    rng = np.random.default_rng(0)
    for _ in range(4):
        _, info = env.reset()
        i = graph.index[info["state"]]
        for action in rng.integers(env.action_space.n, size=500):
            _, _, _, _, info = env.step(int(action))
            i_next = graph.index[info["state"]]
            assert graph.next_state[i, action] == i_next
            i = i_next
    assert graph.next_state.dtype == np.int64 and graph.next_state.shape == (
        graph.n_states,
        env.action_space.n,
    )
    np.testing.assert_array_equal(graph.obs, np.stack([env.obs_of(s) for s in graph.states]))
    assert graph.table().shape == (graph.n_states, len(graph.fields))
    assert graph.table().dtype == np.int64


@pytest.mark.parametrize("cfg", [FOURROOMS, DOORKEY])
def test_adjacency_and_laplacian(cfg: EnvConfig) -> None:
    graph = enumerate_states(cfg)
    adj = graph.adjacency()
    assert adj.dtype == np.float64
    np.testing.assert_array_equal(adj, adj.T)
    assert np.all(np.diag(adj) == 0) and set(np.unique(adj)) <= {0.0, 1.0}
    lap = graph.laplacian()
    np.testing.assert_allclose(lap.sum(axis=1), 0.0)
    eigenvalues = np.linalg.eigvalsh(lap)
    assert abs(eigenvalues[0]) < 1e-9 and eigenvalues[1] > 1e-6  # one connected component
    if cfg.name == "fourrooms":
        assert adj.sum(axis=1).max() == 4
    np.testing.assert_array_equal(graph.sparse_laplacian().toarray(), lap)


def test_enumerate_states_returns_independent_copies() -> None:
    graph = enumerate_states(EnvConfig.of("fourrooms", random_start=True, max_steps=5))
    graph.next_state[:] = 0
    graph.states.clear()
    again = enumerate_states(FOURROOMS)
    assert again.n_states == 260 and again.next_state.max() > 0


# -- random starts ---------------------------------------------------------------------------


def test_random_start_covers_many_states() -> None:
    cfg = EnvConfig.of("fourrooms", random_start=True)
    env = make_env(cfg, reward_free=True, seed=0)
    starts = [env.reset()[1]["state"] for _ in range(2000)]
    assert len(set(starts)) > 250
    again = make_env(cfg, reward_free=True, seed=0)
    assert [again.reset()[1]["state"] for _ in range(50)] == starts[:50]
    dk = make_env(EnvConfig.of("doorkey", size=8, random_start=True), reward_free=True, seed=1)
    dk_starts = {dk.reset()[1]["state"] for _ in range(2000)}
    assert len(dk_starts) > 200 and {s[3] for s in dk_starts} == {0, 1}


def test_random_start_in_task_mode_never_starts_solved() -> None:
    env = make_env(EnvConfig.of("fourrooms", random_start=True), reward_free=False, seed=0)
    assert all(env.reset()[1]["state"] != env.goal for _ in range(1000))


# -- config errors ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("mapping", "named"),
    [
        ({"name": "maze"}, "env.name"),
        ({"name": "doorkey", "size": 4}, "env.size"),
        ({"name": "doorkey", "size": 8.0}, "env.size"),
        ({"name": "fourrooms", "size": 13}, "env.size"),
        ({"name": "fourrooms", "task": "open_door"}, "env.task"),
        ({"name": "doorkey", "task": "fetch"}, "env.task"),
        ({"max_steps": 0}, "env.max_steps"),
        ({"layout_seed": -1}, "env.layout_seed"),
        ({"random_start": "yes"}, "env.random_start"),
        ({"nmae": "doorkey"}, "env.nmae"),
    ],
)
def test_bad_input_gives_one_line_config_error(mapping: dict[str, object], named: str) -> None:
    with pytest.raises(ConfigError) as excinfo:
        EnvConfig.parse({**defaults("env/fourrooms"), **mapping})
    message = str(excinfo.value)
    assert "\n" not in message and named in message


def test_config_error_messages_list_allowed_values() -> None:
    with pytest.raises(ConfigError, match="allowed fourrooms, doorkey, minigrid"):
        EnvConfig.parse({**defaults("env/fourrooms"), "name": "maze"})
    with pytest.raises(ConfigError, match="allowed keys are name, id, size"):
        EnvConfig.of("doorkey", sise=8)
    with pytest.raises(ConfigError, match="env.size is missing"):
        EnvConfig.parse({k: v for k, v in defaults("env/doorkey").items() if k != "size"})
    with pytest.raises(ConfigError, match="open_door"):
        EnvConfig.of("doorkey", task="reach")
    assert ENV_NAMES == ("fourrooms", "doorkey", "minigrid")


def test_doorkey_minimum_size_is_minigrids() -> None:
    make_env(EnvConfig.of("doorkey", size=5), reward_free=True).reset()
    with pytest.raises(ValueError):
        DoorKeyEnv(size=4).reset(seed=0)


def test_from_mapping_accepts_omegaconf() -> None:
    omegaconf = pytest.importorskip("omegaconf")
    node = omegaconf.OmegaConf.create({"name": "doorkey", "size": 16, "max_steps": 100})
    cfg = EnvConfig.parse({**defaults("env/doorkey"), **node})
    assert cfg == EnvConfig.of("doorkey", size=16, max_steps=100)
    assert cfg.episode_length == 100


def test_grid_equality_helper_is_meaningful() -> None:
    # Guards test_layout_identical_across_resets: MiniGrid's Grid.__eq__ compares encodings.
    a, b = DoorKeyEnv(size=8), DoorKeyEnv(size=8)
    a.reset(seed=0)
    b.reset(seed=1)
    assert isinstance(a.grid, Grid) and a.grid != b.grid


def test_reset_to_a_given_state_and_step_before_reset() -> None:
    env = make_env(DOORKEY, reward_free=True)
    with pytest.raises(RuntimeError):
        env.step(0)
    state = facing(env, env.door_pos, has_key=1, door_open=1)
    obs, info = env.reset(options={"state": state})
    assert info["state"] == state and env.state == state
    np.testing.assert_array_equal(obs, env.obs_of(state))
    with pytest.raises(ValueError):
        env.step(6)
