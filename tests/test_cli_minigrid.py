"""Any MiniGrid world through the `lash` command: discover -> solve -> baseline -> evaluate
with the grid observation and the cnn torso, discovery without ground truth, and one-line
errors for bad ids and unsupported combinations before any work starts."""

import json
from pathlib import Path

import pytest

from conftest import TINY, lash

WORLD = ["env=minigrid", "env.id=MiniGrid-DoorKey-5x5-v0", "env.max_steps=40"]
GRID = [*WORLD, "env.obs=grid", "agent.torso=cnn"]
TASK = [
    "budget=300",
    "agent.hidden=[32]",
    "agent.learning_starts=50",
    "agent.batch_size=16",
    "train.eval_episodes=2",
    "progress=false",
]


@pytest.fixture(scope="module")
def grid_run(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("minigrid")
    out = lash("discover", *GRID, "levels=2", *TINY, "hydra.run.dir=run", cwd=root)
    assert out.returncode == 0, out.stderr
    return root


def test_discover_solve_baseline_evaluate_on_grid_with_cnn(grid_run: Path) -> None:
    m = json.loads((grid_run / "run" / "metrics.json").read_text())
    assert m["status"] == "complete" and m["ground_truth"] is True
    assert m["env"]["id"] == "MiniGrid-DoorKey-5x5-v0" and m["env"]["markov"] is True
    assert m["env"]["obs_spec"] == {"shape": [5, 5, 4], "dtype": "uint8", "kind": "cells"}
    manifest = json.loads((grid_run / "run" / "dag" / "manifest.json").read_text())
    arch = manifest["levels"][0]["encoder"]["arch"]
    assert arch["torso"] == "cnn" and arch["obs_spec"]["kind"] == "cells"
    assert "overlap_4" in m["levels"][0]["laplacian"]
    dag = grid_run / "run" / "dag"
    out = lash("solve", *GRID, f"dag={dag}", *TASK, "hydra.run.dir=solve", cwd=grid_run)
    assert out.returncode == 0, out.stderr
    out = lash("baseline", *GRID, "baseline=rnd", *TASK, "hydra.run.dir=rnd", cwd=grid_run)
    assert out.returncode == 0, out.stderr
    for folder in ("solve", "rnd"):
        run = json.loads((grid_run / folder / "metrics.json").read_text())
        assert run["status"] == "complete" and run["env"]["obs"] == "grid"
        assert (grid_run / folder / "visitation.png").is_file()
    out = lash(
        "evaluate",
        f"runs=[{grid_run / 'run'},{grid_run / 'solve'},{grid_run / 'rnd'}]",
        "walk_steps=200",
        "hydra.run.dir=eval",
        cwd=grid_run,
    )
    assert out.returncode == 0, out.stderr
    figures = {p.name for p in (grid_run / "eval").rglob("*.png")}
    assert any("eigenvectors_level1" in f for f in figures), figures
    assert any("skills_level2" in f for f in figures), figures


def test_a_dag_from_another_observation_is_refused(grid_run: Path) -> None:
    dag = grid_run / "run" / "dag"
    out = lash("solve", *WORLD, f"dag={dag}", *TASK, "hydra.run.dir=x", cwd=grid_run)
    assert out.returncode != 0
    assert "env obs is 'grid' in the DAG, 'compact' here" in out.stderr


def test_discovery_without_ground_truth(tmp_path: Path) -> None:
    """A world larger than quality.max_states runs on; metrics say ground truth was skipped and
    eigenvectors.csv lists the visited states."""
    args = ["env=minigrid", "env.id=MiniGrid-KeyCorridorS3R1-v0", "quality.max_states=50"]
    out = lash("discover", *args, "levels=1", *TINY, "hydra.run.dir=run", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["ground_truth"] is False and m["n_states"] is None
    assert "overlap_4" not in m["levels"][0]["laplacian"]
    rows = (tmp_path / "run" / "level_1" / "eigenvectors.csv").read_text().splitlines()
    assert rows[0].startswith("x,y,dir,carrying,door0")
    assert len(rows) - 1 > 50  # more states than the graph was allowed: the visited ones
    out = lash(
        "evaluate", f"runs={tmp_path / 'run'}", "walk_steps=300", "hydra.run.dir=eval", cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    figures = {p.name for p in (tmp_path / "eval").rglob("*.png")}
    assert {"eigenvectors_level1", "skills_level1", "random_walks"} <= {
        f.split("seed0_")[-1].removesuffix(".png") for f in figures
    }, figures


def test_deep_path_discovers_with_the_embed_torso(tmp_path: Path) -> None:
    deep = ["agent.torso=embed", "skills.learner=timed", "explorer=latent", "levels=1"]
    out = lash("discover", *WORLD, "env.obs=grid", *deep, *TINY, "hydra.run.dir=run", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    level = json.loads((tmp_path / "run" / "dag" / "manifest.json").read_text())["levels"][0]
    assert level["encoder"]["arch"]["torso"] == "embed"
    assert {n["arch"]["torso"] for n in level["networks"]} == {"embed"}


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["env=minigrid", "env.id=MiniGrid-DorKey-5x5-v0"], "did you mean MiniGrid-DoorKey-5x5"),
        (["env=minigrid"], "env.id is missing"),
        (["env=minigrid", "env.id=MiniGrid-Dynamic-Obstacles-5x5-v0"], "cannot run in lash"),
        ([*WORLD, "agent.torso=cnn"], "agent.torso=cnn needs env.obs=grid"),
        ([*WORLD, "env.obs=pixels", "agent.torso=embed"], "agent.torso=embed needs env.obs=grid"),
        ([*WORLD, "env.task=pickup:ball"], "needs a ball"),
        (["env=fourrooms", "env.obs=egocentric"], "use env=minigrid env.id=MiniGrid-FourRooms"),
        (["env=doorkey", "env.actions=native"], "always has directional moves"),
    ],
)
def test_bad_worlds_are_one_line_errors_before_work(tmp_path: Path, args, message) -> None:
    out = lash("discover", *args, *TINY, "hydra.run.dir=run", cwd=tmp_path, timeout=60)
    assert out.returncode != 0
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0], out.stderr
    assert not (tmp_path / "run" / "metrics.json").exists()


def test_layouts_per_episode_discover_then_solve_on_held_out_layouts(tmp_path: Path) -> None:
    """Discover on layouts 0-9, solve on 100-109 with that DAG; the runs record the pool and
    evaluate labels it; a DAG of one fixed layout is refused on a pool."""
    pool = [*GRID, "env.layout_seed=episode"]
    out = lash(
        "discover",
        *pool,
        "env.layout_range=[0,10]",
        "levels=1",
        *TINY,
        "hydra.run.dir=run",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["ground_truth"] is False and m["env"]["layout_range"] == [0, 10]
    visited = (tmp_path / "run" / "level_1" / "eigenvectors.csv").read_text().splitlines()
    assert visited[0].split(",")[7] == "layout"
    assert len({row.split(",")[7] for row in visited[1:]}) > 1  # states of several layouts
    held_out = [*pool, "env.layout_range=[100,110]", f"dag={tmp_path / 'run' / 'dag'}"]
    out = lash("solve", *held_out, *TASK, "hydra.run.dir=solve", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    s = json.loads((tmp_path / "solve" / "metrics.json").read_text())
    assert s["status"] == "complete" and s["env"]["layout_range"] == [100, 110]
    rows = (tmp_path / "solve" / "visitation.csv").read_text().splitlines()[1:]
    assert {int(r.split(",")[7]) for r in rows} <= set(range(100, 110))
    out = lash(
        "evaluate",
        f"runs=[{tmp_path / 'solve'}]",
        "figures=false",
        "hydra.run.dir=eval",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert "layouts 100–109 per episode" in (tmp_path / "eval" / "results.md").read_text()
    fixed = lash("discover", *GRID, "levels=1", *TINY, "hydra.run.dir=fixed", cwd=tmp_path)
    assert fixed.returncode == 0, fixed.stderr
    out = lash(
        "solve",
        *pool,
        f"dag={tmp_path / 'fixed' / 'dag'}",
        *TASK,
        "hydra.run.dir=x",
        cwd=tmp_path,
    )
    assert out.returncode != 0
    assert "env layout_seed is 0 in the DAG, 'episode' here" in out.stderr
