"""Layouts that change every episode (``env.layout_seed=episode``): the pool draws layouts from
its range, steps each exactly as that layout's fixed MDP, and a state names its layout."""

from pathlib import Path

import numpy as np
import pytest

from lash_cli.config import defaults
from lash_cli.config.env import EnvConfig
from lash_cli.core.errors import ConfigError
from lash_cli.envs import LayoutPool, MiniGridWorld, build_world, enumerate_states, make_env
from lash_cli.skills.locate import check_dag_fits
from lash_cli.skills.storage import DAGError

DOORKEY = "MiniGrid-DoorKey-8x8-v0"


def pool_config(**overrides) -> EnvConfig:
    base = {**defaults("env/minigrid"), "id": DOORKEY, "obs": "grid", "layout_seed": "episode"}
    return EnvConfig.parse({**base, "layout_range": [0, 20], **overrides})


def test_resets_draw_layouts_from_the_range_reproducibly() -> None:
    def layouts(seed: int) -> list[int]:
        env = make_env(pool_config(), reward_free=True, seed=seed)
        return [env.reset()[1]["state"][-1] for _ in range(30)]

    drawn = layouts(0)
    assert set(drawn) <= set(range(20)) and len(set(drawn)) > 10
    assert drawn == layouts(0) and drawn != layouts(1)


@pytest.mark.parametrize("env_id", [DOORKEY, "MiniGrid-KeyCorridorS3R3-v0"])
def test_each_layout_steps_as_its_own_fixed_mdp(env_id: str) -> None:
    """Every step of the pool equals the same step of MiniGridWorld on the drawn layout: the
    observation, reward and ends; the pool's state shows that observation."""
    cfg = pool_config(id=env_id)
    pool = build_world(cfg, reward_free=False, seed=3)
    assert isinstance(pool, LayoutPool)
    rng = np.random.default_rng(0)
    starts = set()
    for _ in range(6):
        obs, info = pool.reset()
        layout = info["state"][-1]
        fixed = MiniGridWorld(cfg.replace(layout_seed=layout, layout_range=None), reward_free=False)
        want, _ = fixed.reset()
        assert np.array_equal(obs, want)
        starts.add(fixed.start_state)
        for _ in range(60):
            a = int(rng.integers(len(pool.action_names)))
            got, want_step = pool.step(a), fixed.step(a)
            assert np.array_equal(got[0], want_step[0])
            assert got[1:4] == want_step[1:4]
            state = got[4]["state"]
            assert state[-1] == layout and state[:4] == want_step[4]["state"][:4]
            assert np.array_equal(pool.obs_of(state), got[0])
            if got[2] or got[3]:
                break
    assert len(starts) > 1  # the layouts differ


def test_layouts_with_fewer_doors_fill_the_state() -> None:
    """KeyCorridorS3R3's layouts 0-19 have 6 to 8 doors: the state holds 8, a missing one -1."""
    pool = build_world(pool_config(id="MiniGrid-KeyCorridorS3R3-v0"), reward_free=True, seed=0)
    doors = [f for f in pool.state_fields if f.startswith("door")]
    assert len(doors) == 8 and pool.state_fields[-5:] == (
        "object0_x",
        "object0_y",
        "object1_x",
        "object1_y",
        "layout",
    )
    six = pool.world(2)  # a layout with 6 doors
    assert len(six.door_cells) == 6
    pool.reset()
    pool.set_state((*six.start_state[:10], -1, -1, *six.start_state[10:], 2))
    assert pool.state[10:12] == (-1, -1) and pool.state[-1] == 2
    assert np.array_equal(pool.obs_of(pool.state), six.obs_of(six.start_state))


def test_a_state_names_its_layout() -> None:
    pool = build_world(pool_config(), reward_free=True, seed=0)
    a = pool.world(4).start_state + (4,)
    b = pool.world(7).start_state + (7,)
    pool.reset()
    pool.set_state(b)
    assert pool.state == b and np.array_equal(pool.obs_of(b), pool.world(7).obs_of(b[:-1]))
    assert not np.array_equal(pool.obs_of(a), pool.obs_of(b))
    assert pool.successor(a, 0)[-1] == 4
    assert pool.state_fields[-1] == "layout"


def test_no_ground_truth_and_dags_fit_across_ranges() -> None:
    train, held_out = pool_config(), pool_config(layout_range=[1000, 1010])
    assert enumerate_states(train, 10**6) is None
    env = build_world(train, reward_free=True)
    manifest = {
        "env": env.spec_dict(),
        "state_spec": {"fields": list(env.state_fields), "obs_dim": env.obs_spec.dim},
        "action_spec": {"primitives": list(env.action_names)},
    }
    check_dag_fits(manifest, build_world(held_out, reward_free=False), Path("dag"))
    fixed = pool_config(layout_seed=0)
    with pytest.raises(DAGError, match="env layout_seed is 'episode' in the DAG, 0 here"):
        check_dag_fits(manifest, build_world(fixed, reward_free=False), Path("dag"))


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"obs": "compact"}, "env.obs=compact does not"),
        ({"random_start": True}, "every episode starts at its layout's start"),
        ({"layout_range": [5, 5]}, "two seeds with 0 <= first < end"),
        ({"layout_range": None}, "needs env.layout_range=\\[first,end\\]"),
        ({"layout_seed": "each"}, "must be an integer >= 0 or episode"),
        ({"layout_range": [0, 20_000]}, "holds 20,000 layouts: at most 10,000"),
    ],
)
def test_bad_pools_are_one_line_errors(overrides: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as err:
        pool_config(**overrides)
    assert "\n" not in str(err.value)


def test_only_minigrid_ids_draw_layouts() -> None:
    doorkey = {**defaults("env/doorkey"), "size": 8, "obs": "grid", "layout_seed": "episode"}
    with pytest.raises(ConfigError, match="needs env=minigrid"):
        EnvConfig.parse({**doorkey, "layout_range": [0, 10]})
