"""env=minigrid: every MiniGrid id lash accepts builds, keeps its layout and steps exactly like
MiniGrid's own `step`; its observations equal MiniGrid's encodings and frames step by step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from minigrid.core.constants import COLOR_TO_IDX, OBJECT_TO_IDX
from minigrid.minigrid_env import MiniGridEnv

from lash_cli.config import defaults
from lash_cli.config.env import REFUSED, EnvConfig, minigrid_ids, wfc_available
from lash_cli.core.errors import ConfigError
from lash_cli.envs import build_world, enumerate_states, make_env
from lash_cli.envs.observe import carried_code
from lash_cli.envs.world import MiniGridWorld


def config(env_id: str, **overrides: object) -> EnvConfig:
    return EnvConfig.parse({**defaults("env/minigrid"), "id": env_id, **overrides})


def accepted() -> list[str]:
    out = []
    for env_id in minigrid_ids():
        cls = str(gym.registry[env_id].entry_point).rsplit(":", 1)[-1]
        wfc = "wfc" in str(gym.registry[env_id].entry_point)
        if cls not in REFUSED and (wfc_available() or not wfc):
            out.append(env_id)
    return out


def reference(cfg: EnvConfig, max_steps: int) -> MiniGridEnv:
    mg = gym.make(cfg.id, disable_env_checker=True).unwrapped
    assert isinstance(mg, MiniGridEnv)
    mg.reset(seed=cfg.layout_seed)
    mg.max_steps = max_steps
    return mg


def native_action(env: MiniGridWorld, mg: MiniGridEnv, action: int) -> int:
    """Apply a lash action's facing to the reference and return its MiniGrid action."""
    name, native, direction = env._actions[action]
    if direction is not None:
        mg.agent_dir = direction
    return native


def full_encoding(mg: MiniGridEnv) -> np.ndarray:
    """MiniGrid's FullyObsWrapper image, with lash's carried-object channel."""
    image = mg.grid.encode()
    x, y = mg.agent_pos
    image[x, y] = (OBJECT_TO_IDX["agent"], COLOR_TO_IDX["red"], mg.agent_dir)
    out = np.zeros((*image.shape[:2], 4), np.uint8)
    out[..., :3] = image
    out[x, y, 3] = carried_code(None if mg.carrying is None else mg.carrying.encode())
    return out


def run_against_minigrid(cfg: EnvConfig, steps: int, seed: int, obs_check: str | None) -> int:
    """Random actions through lash and through MiniGrid side by side; returns episodes."""
    env = build_world(cfg, reward_free=False, seed=seed)
    assert isinstance(env, MiniGridWorld)
    mg = reference(cfg, env._episode_length)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset()
    episodes = 0
    for _ in range(steps):
        a = int(rng.integers(len(env.action_names)))
        ours = env.step(a)
        ref = mg.step(native_action(env, mg, a))
        assert ours[1] == pytest.approx(float(ref[1])), (cfg.id, "reward")
        assert ours[2:4] == (ref[2], ref[3]), (cfg.id, "terminated, truncated")
        assert tuple(env.minigrid.agent_pos) == tuple(int(v) for v in mg.agent_pos)
        assert np.array_equal(env.minigrid.grid.encode(), mg.grid.encode()), cfg.id
        # the state alone rebuilds the same observation
        assert np.array_equal(env.obs_of(ours[4]["state"]), ours[0])
        if obs_check == "grid":
            assert np.array_equal(ours[0], full_encoding(mg))
        elif obs_check == "egocentric":
            image = mg.gen_obs()["image"]
            assert np.array_equal(ours[0][..., :3], image), cfg.id
            assert (ours[0][..., 3] == mg.agent_dir).all()
        elif obs_check == "pixels":
            assert np.array_equal(ours[0], mg.get_frame(highlight=False, tile_size=cfg.tile_size))
        if ours[2] or ours[3]:
            env.reset()
            mg.reset(seed=cfg.layout_seed)
            episodes += 1
    return episodes


@pytest.mark.parametrize("env_id", accepted())
def test_every_accepted_id_steps_like_minigrid(env_id: str) -> None:
    cfg = config(env_id, actions="native", obs="compact")
    run_against_minigrid(cfg, 150, seed=1, obs_check=None)
    env = build_world(cfg, reward_free=False)
    again = build_world(cfg, reward_free=False)
    assert env.start_state == again.start_state  # the layout seed fixes the layout
    assert np.array_equal(env.minigrid.grid.encode(), again.minigrid.grid.encode())


@pytest.mark.parametrize(
    "env_id",
    [
        "MiniGrid-KeyCorridorS3R3-v0",
        "MiniGrid-ObstructedMaze-1Dlhb-v0",
        "MiniGrid-UnlockPickup-v0",
        "MiniGrid-LavaCrossingS9N1-v0",
        "MiniGrid-Fetch-5x5-N2-v0",
        "MiniGrid-PutNear-6x6-N2-v0",
    ],
)
@pytest.mark.parametrize("obs", ["grid", "egocentric", "pixels"])
def test_observations_equal_minigrid_step_by_step(env_id: str, obs: str) -> None:
    for actions in ("native", "directional"):
        cfg = config(env_id, obs=obs, actions=actions, tile_size=3)
        run_against_minigrid(cfg, 300, seed=2, obs_check=obs)


def test_reset_restores_the_layout_after_objects_moved() -> None:
    cfg = config("MiniGrid-ObstructedMaze-1Dlhb-v0", actions="native")
    env = build_world(cfg, reward_free=False, seed=0)
    first, _ = env.reset()
    rng = np.random.default_rng(0)
    for _ in range(2000):
        *_, info = env.step(int(rng.integers(len(env.action_names))))
    moved = info["state"] != env.start_state
    again, info = env.reset()
    assert moved and info["state"] == env.start_state
    assert np.array_equal(first, again)
    assert np.array_equal(env.minigrid.grid.encode(), reference(cfg, 10).grid.encode())


def test_directional_actions_face_then_move() -> None:
    env = build_world(config("MiniGrid-Empty-8x8-v0"), reward_free=False, seed=0)
    _, info = env.reset()
    x, y = info["state"][:2]
    *_, info = env.step(env.action_names.index("down"))
    assert info["state"][:3] == (x, y + 1, 1)
    assert env.action_names == ("right", "down", "left", "up")  # Empty has nothing to touch


def test_reward_free_keeps_going_after_the_goal_but_not_after_lava() -> None:
    cfg = config("MiniGrid-LavaGapS5-v0")
    env = build_world(cfg, reward_free=True, seed=0)
    graph = enumerate_states(cfg, 10_000)
    assert graph is not None
    lava = [s for s in graph.states if env.layout.codes[s[0], s[1], 0] == OBJECT_TO_IDX["lava"]]
    goal = [s for s in graph.states if env.layout.codes[s[0], s[1], 0] == OBJECT_TO_IDX["goal"]]
    assert lava and goal
    for s in lava:  # absorbing in the graph
        assert (graph.next_state[graph.index[s]] == graph.index[s]).all()
    for s in goal:  # discovery walks on from the goal
        assert (graph.next_state[graph.index[s]] != graph.index[s]).any()
    task = build_world(cfg, reward_free=False, seed=0)
    task.reset(options={"state": goal[0]})
    task.set_state(goal[0])
    # stepping onto the goal again in task mode ends the episode with MiniGrid's reward
    gx, gy = goal[0][:2]
    for a, (dx, dy) in enumerate(((1, 0), (0, 1), (-1, 0), (0, -1))):
        start = (gx - dx, gy - dy, a)
        if start[:2] in {s[:2] for s in graph.states} and start[:2] not in {s[:2] for s in lava}:
            task.reset(options={"state": (*start, *goal[0][3:])})
            _, r, terminated, _, info = task.step(a)
            assert terminated and r > 0 and info["success"]
            break
    else:
        pytest.fail("no cell next to the goal")


def test_predicate_tasks() -> None:
    cfg = config("MiniGrid-DoorKey-5x5-v0", task="pickup:key", interactions=["pickup", "toggle"])
    env = build_world(cfg, reward_free=False, seed=0)
    assert env.action_names == ("right", "down", "left", "up", "pickup", "toggle")
    graph = enumerate_states(cfg)
    assert graph is not None
    carried = [s for s in graph.states if s[3] > 0]
    assert carried
    with pytest.raises(ConfigError, match="needs a ball"):
        build_world(config("MiniGrid-DoorKey-5x5-v0", task="pickup:ball"), reward_free=False)
    with pytest.raises(ConfigError, match="needs a door"):
        build_world(config("MiniGrid-Empty-5x5-v0", task="open_door"), reward_free=False)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"id": "MiniGrid-KeyCoridorS3R3-v0"}, "did you mean MiniGrid-KeyCorridorS3R3-v0"),
        ({"id": "MiniGrid-Dynamic-Obstacles-8x8-v0"}, "obstacles move on every step"),
        ({"id": "BabyAI-GoToLocal-v0"}, "BabyAI levels keep mission progress"),
        pytest.param(
            {"id": "MiniGrid-WFC-MazeSimple-v0"},
            "WFC worlds need imageio",
            marks=pytest.mark.skipif(wfc_available(), reason="this install can build WFC"),
        ),
        ({"id": None}, "env.id is missing"),
        ({"task": "pickup:dragon"}, "names no object"),
        ({"task": "fly"}, "unknown for env=minigrid"),
        ({"obs": "rgb"}, "env.obs='rgb' is unknown"),
        ({"interactions": ["jump"]}, "interactions contains 'jump'"),
        ({"size": 8}, "the id fixes the size"),
    ],
)
def test_bad_minigrid_configs_are_one_line_errors(overrides: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as err:
        config("MiniGrid-KeyCorridorS3R3-v0", **overrides)
    assert "\n" not in str(err.value)


def test_random_start_needs_an_enumerable_graph() -> None:
    cfg = config("MiniGrid-KeyCorridorS3R3-v0", random_start=True)
    with pytest.raises(ConfigError, match="quality.max_states=500"):
        make_env(cfg, reward_free=True, max_states=500)
    small = config("MiniGrid-Empty-5x5-v0", random_start=True)
    env = make_env(small, reward_free=True, seed=0, max_states=500)
    starts = {env.reset()[1]["state"] for _ in range(50)}
    assert len(starts) > 5


def test_legacy_worlds_draw_the_same_scenes() -> None:
    """DoorKey's own wrapper and the generic path through MiniGrid-DoorKey show one state the
    same way in every observation."""
    legacy_cfg = EnvConfig.parse({**defaults("env/doorkey"), "size": 8, "obs": "grid"})
    generic = build_world(
        config("MiniGrid-DoorKey-8x8-v0", obs="grid", interactions=["pickup", "toggle"]),
        reward_free=True,
    )
    legacy = build_world(legacy_cfg, reward_free=True)
    assert np.array_equal(legacy.obs_of(legacy.start_state), generic.obs_of(generic.start_state))
