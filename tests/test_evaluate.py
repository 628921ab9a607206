"""`lash evaluate`: table numbers from hand-made metrics.json, broken runs skipped, figures."""

import json
from pathlib import Path

import numpy as np
import pytest

from lash_cli.report.collect import collect
from lash_cli.report.table import sort_rows, summarize, to_csv, to_markdown

ENV = {"name": "doorkey", "size": 16, "layout_seed": 0, "max_steps": 100, "task": "open_door"}


def write_run(root: Path, name: str, **fields) -> Path:
    m = {
        "schema_version": 1,
        "command": "baseline",
        "method": "dqn",
        "status": "complete",
        "env": ENV,
        "seed": 0,
        "budget": 1000,
        "success": False,
        "first_success_step": None,
        "first_success_step_total": None,
        "pretrain_env_steps": 0,
        "final_success_rate": 0.0,
        "final_mean_return": 0.0,
        "curve": {"step": [100, 200], "return": [0.0, 1.0], "length": [100, 100]},
        **fields,
    }
    folder = root / name
    folder.mkdir(parents=True)
    (folder / "metrics.json").write_text(json.dumps(m))
    return folder


def lash_runs(root: Path, steps: list[int | None]) -> None:
    for i, s in enumerate(steps):
        write_run(
            root,
            f"lash{i}",
            command="solve",
            method="lash",
            levels=3,
            actions="augmented",
            success=s is not None,
            first_success_step=s,
            first_success_step_total=None if s is None else s + 500,
            pretrain_env_steps=500,
            final_success_rate=1.0 if s else 0.0,
            final_mean_return=0.5,
        )


def test_table_numbers_from_hand_made_runs(tmp_path):
    lash_runs(tmp_path, [100, 300, None, 200, 400])
    write_run(tmp_path, "dqn0")
    write_run(tmp_path, "dqn1", success=True, first_success_step=900, first_success_step_total=900)
    runs, skipped = collect([str(tmp_path)])
    assert len(runs) == 7 and skipped == []
    rows = {r["method"]: r for r in sort_rows(summarize(runs, resamples=2000), "env")}
    lash = rows["LaSH 3-level"]
    assert (lash["runs"], lash["successes"], lash["success_rate"]) == (5, 4, 0.8)
    assert lash["steps_mean"] == 250 and lash["steps_std"] == pytest.approx(
        np.std([100, 300, 200, 400])
    )
    assert lash["steps_median"] == 250 and lash["steps_total_mean"] == 750
    assert lash["success_ci_low"] <= 0.8 <= lash["success_ci_high"]
    assert 0.2 <= lash["success_ci_low"] < 0.8 < lash["success_ci_high"] <= 1.0
    assert lash["steps_median_ci_low"] <= 250 <= lash["steps_median_ci_high"]
    assert lash["final_success_rate"] == 0.8
    dqn = rows["DQN"]
    assert (dqn["runs"], dqn["success_rate"], dqn["steps_mean"]) == (2, 0.5, 900)
    assert list(rows) == ["LaSH 3-level", "DQN"]  # LaSH first
    md = to_markdown(list(rows.values()), [])
    assert "| LaSH 3-level | 5 | 80% [" in md and "250 ± 112" in md
    assert to_csv(list(rows.values()), []).splitlines()[0].startswith("env,method,runs")


def test_broken_unfinished_and_old_runs_are_skipped_and_listed(tmp_path):
    lash_runs(tmp_path, [100])
    write_run(tmp_path, "running", status="running")
    write_run(tmp_path, "old", schema_version=0)
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "metrics.json").write_text("{not json")
    runs, skipped = collect([str(tmp_path)])
    assert len(runs) == 1
    reasons = {p.name: why for p, why in skipped}
    assert set(reasons) == {"running", "old", "broken"}
    assert "schema_version 0" in reasons["old"] and "unfinished" in reasons["running"]


def test_group_by_splits_rows(tmp_path):
    lash_runs(tmp_path / "a", [100, 200])
    for i in range(2):
        write_run(
            tmp_path / "b", f"l1_{i}", command="solve", method="lash", levels=1, actions="augmented"
        )
    runs, _ = collect([str(tmp_path)])
    rows = summarize(runs, group_by=["levels"], resamples=100)
    assert sorted((r["method"], r["levels"]) for r in rows) == [
        ("LaSH 1-level", 1),
        ("LaSH 3-level", 3),
    ]


def test_evaluate_cli_bad_input_is_one_line(run_lash, tmp_path):
    (tmp_path / "empty").mkdir()
    out = run_lash("evaluate", f"runs={tmp_path / 'empty'}")
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "no run folder" in out.stderr
    write_run(tmp_path, "old/x", schema_version=0)
    out = run_lash("evaluate", f"runs={tmp_path / 'old'}")
    assert out.returncode == 2 and "no complete run" in out.stderr
    assert "schema_version 0" in out.stdout  # listed as skipped
    out = run_lash("evaluate", f"runs={tmp_path}", "sort=colour")
    assert out.returncode == 2 and "sort='colour' is unknown" in out.stderr


def test_evaluate_cli_mixed_envs_get_one_table_each(run_lash, tmp_path):
    lash_runs(tmp_path / "runs", [100, None])
    write_run(tmp_path / "runs", "fr", env={**ENV, "name": "fourrooms", "size": 19})
    out = run_lash("evaluate", f"runs={tmp_path / 'runs'}", "figures=false", "hydra.run.dir=ev")
    assert out.returncode == 0, out.stderr
    assert "runs of 2 envs: one table per env" in out.stdout
    md = (tmp_path / "ev" / "results.md").read_text()
    assert md.count("### ") == 2
    result = json.loads((tmp_path / "ev" / "results.json").read_text())
    assert len(result["rows"]) == 2 and result["n_runs"] == 3


def test_layouts_are_separate_tables_or_one_pooled_row(tmp_path):
    for layout, steps in ((0, [100, 300]), (3, [None, 500])):
        for i, s in enumerate(steps):
            write_run(
                tmp_path,
                f"dqn_l{layout}_{i}",
                env={**ENV, "layout_seed": layout},
                success=s is not None,
                first_success_step=s,
                first_success_step_total=s,
            )
    runs, _ = collect([str(tmp_path)])
    separate = summarize(runs, resamples=100)
    assert sorted((r["env"], r["runs"], r["success_rate"]) for r in separate) == [
        ("doorkey-16 layout 3 open_door T=100", 2, 0.5),
        ("doorkey-16 open_door T=100", 2, 1.0),
    ]
    (pooled,) = summarize(runs, resamples=100, pooled=True)
    assert pooled["env"] == "doorkey-16 (pooled layouts) open_door T=100"
    assert (pooled["runs"], pooled["layouts"], pooled["success_rate"]) == (4, 2, 0.75)
    assert pooled["steps_median"] == 300
    assert "| DQN | 4 (2 layouts) | 75% [" in to_markdown([pooled], [])


def test_equal_total_runs_share_a_row_whatever_their_dags_discovery_steps(tmp_path):
    for i, extra in enumerate((165_010, 165_031)):
        total = {"dag": f"d{i}", "discovery_env_steps": extra}
        write_run(tmp_path, f"t{i}", budget=1000 + extra, equal_total=total)
    write_run(tmp_path, "plain")
    runs, _ = collect([str(tmp_path)])
    rows = {r["method"]: r for r in summarize(runs, resamples=100)}
    total = rows["DQN at equal total steps"]
    assert (total["runs"], total["budget"], total["budget_max"]) == (2, 166_010, 166_031)
    assert rows["DQN"]["runs"] == 1 and rows["DQN"]["budget"] == 1000
    assert "| 166,010–166,031 |" in to_markdown(list(rows.values()), [])


def test_the_front_splits_a_method_by_its_dags_discovery_steps():
    from lash_cli.report.evaluate import by_discovery
    from lash_cli.report.plots import success_by_total_figure

    def run(pretrain, total):
        return {
            "success": total is not None,
            "first_success_step_total": total,
            "pretrain_env_steps": pretrain,
            "budget": 1000,
        }

    groups = {
        "LaSH 3-level": [run(41_000, 41_100), run(41_000, None), run(165_000, 165_050)],
        "DQN": [run(0, 900), run(0, None)],
    }
    split = by_discovery(groups)
    assert sorted(split) == ["DQN", "LaSH 3-level, 165k discovery", "LaSH 3-level, 41k discovery"]
    assert len(split["LaSH 3-level, 41k discovery"]) == 2
    fig = success_by_total_figure(split, "doorkey-16")
    curves = {line.get_label(): line for line in fig.axes[0].get_lines()}
    dqn = curves["DQN (2)"]
    # half of DQN's runs succeed at 900 steps, and the curve stops at its budget
    assert list(dqn.get_xdata()) == [1, 900, 1000] and list(dqn.get_ydata()) == [0, 0.5, 0.5]


def paired_runs(root: Path) -> None:
    """LaSH with the Laplacian's and with random purposes on layouts 0-1 x seeds 0-1, and DQN
    on layout 1 only."""
    laplacian = {(0, 0): (10, 1.0), (0, 1): (20, 1.0), (1, 0): (None, 0.0), (1, 1): (40, 0.5)}
    random = {(0, 0): (30, 0.5), (0, 1): (20, 1.0), (1, 0): (50, 1.0), (1, 1): (90, 0.0)}
    for purpose, runs in (("laplacian", laplacian), ("random", random)):
        for (layout, seed), (step, final) in runs.items():
            write_run(
                root,
                f"{purpose}_l{layout}_s{seed}",
                command="solve",
                method="lash",
                levels=3,
                env={**ENV, "layout_seed": layout},
                seed=seed,
                discovery={"purpose": purpose},
                success=step is not None,
                first_success_step=step,
                # the Laplacian's DAG cost 100 discovery steps, the random purposes' none
                first_success_step_total=None
                if step is None
                else step + 100 * (purpose == "laplacian"),
                final_success_rate=final,
            )
    write_run(root, "dqn", env={**ENV, "layout_seed": 1}, seed=1)
    write_run(root, "dqn_s0", env={**ENV, "layout_seed": 1}, seed=0)


def test_paired_rows_compare_run_by_run_over_shared_layouts_and_seeds(tmp_path):
    from scipy import stats

    from lash_cli.report.paired import compare, to_markdown

    paired_runs(tmp_path)
    runs, _ = collect([str(tmp_path)])
    rows = {r["row"]: r for r in compare(runs, "first", pooled=True)}
    assert set(rows) == {"LaSH 3-level, random purposes", "DQN"}
    rand = rows["LaSH 3-level, random purposes"]
    assert rand["against"] == "LaSH 3-level" and rand["pairs"] == 4
    # random is sooner where the Laplacian never succeeded, later in two pairs, tied in one
    assert (rand["sooner"], rand["later"], rand["tied"]) == (1, 2, 1)
    assert rand["sign_p"] == pytest.approx(stats.binomtest(1, 3, 0.5).pvalue)
    # with the discovery steps counted, random's runs are sooner in every pair
    assert (rand["total_sooner"], rand["total_later"], rand["total_tied"]) == (4, 0, 0)
    assert rand["total_sign_p"] == pytest.approx(stats.binomtest(4, 4, 0.5).pvalue)
    assert (rand["final_higher"], rand["final_lower"], rand["final_tied"]) == (1, 2, 1)
    assert rand["final_difference"] == pytest.approx((-0.5 + 0 + 1.0 - 0.5) / 4)
    dqn = rows["DQN"]  # DQN never succeeds: later where LaSH does, tied where it does not
    assert (dqn["pairs"], dqn["sooner"], dqn["later"], dqn["tied"]) == (2, 0, 1, 1)
    assert (dqn["total_sooner"], dqn["total_later"], dqn["total_tied"]) == (0, 1, 1)
    md = to_markdown(list(rows.values()))
    assert (
        "| LaSH 3-level, random purposes | LaSH 3-level | 4 | 1 / 2 / 1 | 1.000 "
        "| 4 / 0 / 0, 0.125 |" in md
    )
    # per layout: each layout's table pairs by seed only
    separate = compare(runs, "LaSH 3-level")
    assert sorted((r["env"], r["row"], r["pairs"]) for r in separate) == [
        ("doorkey-16 layout 1 open_door T=100", "DQN", 2),
        ("doorkey-16 layout 1 open_door T=100", "LaSH 3-level, random purposes", 2),
        ("doorkey-16 open_door T=100", "LaSH 3-level, random purposes", 2),
    ]


def test_paired_refuses_an_unknown_row_and_runs_it_cannot_pair(tmp_path):
    from lash_cli.core.errors import ConfigError
    from lash_cli.report.paired import compare

    paired_runs(tmp_path)
    runs, _ = collect([str(tmp_path)])
    with pytest.raises(ConfigError, match="'LaSH 2-level' is not a row of these runs"):
        compare(runs, "LaSH 2-level")
    write_run(tmp_path, "dqn_again", env={**ENV, "layout_seed": 1}, seed=1, budget=2000)
    runs, _ = collect([str(tmp_path)])
    with pytest.raises(ConfigError, match="two runs of layout 1 seed 1"):
        compare(runs, "first")
    rows = compare(runs, "first", group_by=["budget"], pooled=True)
    assert [r["row"] for r in rows] == [  # DQN's two budgets: two rows
        "LaSH 3-level, random purposes (budget=1000)",
        "DQN (budget=1000)",
        "DQN (budget=2000)",
    ]


def test_evaluate_cli_writes_the_paired_table(run_lash, tmp_path):
    paired_runs(tmp_path / "runs")
    args = ("evaluate", f"runs={tmp_path / 'runs'}", "figures=false", "layouts=pooled")
    out = run_lash(*args, "paired=first", "hydra.run.dir=ev")
    assert out.returncode == 0, out.stderr
    assert "paired by layout and seed" in out.stdout and "results.json, paired.md" in out.stdout
    md = (tmp_path / "ev" / "paired.md").read_text()
    assert "| LaSH 3-level, random purposes | LaSH 3-level | 4 |" in md
    result = json.loads((tmp_path / "ev" / "results.json").read_text())
    assert [r["row"] for r in result["paired"]] == ["LaSH 3-level, random purposes", "DQN"]
    out = run_lash(*args, "paired=nobody", "hydra.run.dir=ev2")
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "paired='nobody' is not a row" in out.stderr
    assert not (tmp_path / "ev2" / "results.md").exists()  # refused before any table is written


def suite_runs(root: Path) -> None:
    """LaSH on one DAG per seed (500 discovery steps) and DQN, on two tasks of one world; LaSH's
    seed 3 ran one task only."""
    goal = {**ENV, "task": "reach_goal"}
    lash = {"command": "solve", "method": "lash", "levels": 1, "pretrain_env_steps": 500}
    steps = {  # seed: (LaSH door, LaSH goal, DQN door, DQN goal); None: never
        0: (10, 100, 300, 400),
        1: (20, None, 200, 900),
        2: (30, 200, 150, 150),
    }
    for seed, (ld, lg, dd, dg) in steps.items():
        for name, env, first, extra in (
            ("lash_door", ENV, ld, lash),
            ("lash_goal", goal, lg, lash),
            ("dqn_door", ENV, dd, {}),
            ("dqn_goal", goal, dg, {}),
        ):
            write_run(
                root,
                f"{name}{seed}",
                env=env,
                seed=seed,
                success=first is not None,
                first_success_step=first,
                first_success_step_total=first and first + extra.get("pretrain_env_steps", 0),
                final_success_rate=1.0 if first else 0.0,
                **extra,
                dag=f"dags/seed{seed}" if extra else None,
            )
    write_run(root, "lash_door3", env=ENV, seed=3, success=True, first_success_step=5,
              first_success_step_total=505, **lash)  # fmt: skip


def test_suite_sums_every_task_of_a_world_and_pays_a_dags_discovery_once(tmp_path):
    from lash_cli.report.suite import summarize, to_markdown

    suite_runs(tmp_path)
    runs, _ = collect([str(tmp_path)])
    rows, compared = summarize(runs, "first")
    by = {r["method"]: r for r in rows}
    assert list(by) == ["LaSH 1-level", "DQN"]  # LaSH first
    lash, dqn = by["LaSH 1-level"], by["DQN"]
    assert lash["env"] == "doorkey-16 T=100" and lash["tasks"] == ["open_door", "reach_goal"]
    # seed 3 has no goal run: left out; seed 1 never reached the goal
    assert (lash["seeds"], lash["solved"]) == (3, 2)
    assert lash["steps_median"] == 230  # sums 110, inf, 230
    assert lash["total_median"] == 730  # 500 discovery steps once per seed, not per task
    assert (dqn["seeds"], dqn["solved"], dqn["steps_median"], dqn["total_median"]) == (
        3, 3, 700, 700,
    )  # fmt: skip
    assert lash["final_success_rate"] == pytest.approx(5 / 6)
    (row,) = compared
    assert (row["row"], row["against"], row["seeds"]) == ("DQN", "LaSH 1-level", 3)
    # DQN's sums 700, 1,100, 300 against LaSH's 110, never, 230; with discovery 610, never, 730
    assert row["total"] == (2, 1, 0) and row["alone"] == (1, 2, 0)
    md = to_markdown(rows, compared)
    assert "### doorkey-16 T=100: every task of the world" in md
    assert "| LaSH 1-level | 3 | open_door, reach_goal | 2/3 | 230 | 730 | 83% |" in md
    assert "| DQN | LaSH 1-level | 3 | 2 / 1 / 0, 1.000 | 1 / 2 / 0, 1.000 |" in md


def test_suite_refuses_two_dags_in_one_seed_and_an_unknown_row(tmp_path):
    from lash_cli.core.errors import ConfigError
    from lash_cli.report.suite import summarize

    suite_runs(tmp_path)
    other = {**ENV, "task": "reach_goal"}
    write_run(tmp_path, "lash_goal3", env=other, seed=3, command="solve", method="lash",
              levels=1, pretrain_env_steps=900, dag="dags/another")  # fmt: skip
    runs, _ = collect([str(tmp_path)])
    with pytest.raises(ConfigError, match="'LaSH 1-level' used 2 DAGs at layout 0 seed 3"):
        summarize(runs)
    with pytest.raises(ConfigError, match="suite='LaSH 2-level' is not a row"):
        summarize(runs, "LaSH 2-level")


def test_evaluate_cli_writes_the_suite_table(run_lash, tmp_path):
    suite_runs(tmp_path / "runs")
    for task in ("open_door", "reach_goal"):  # a row that never succeeds: its medians are null
        write_run(tmp_path / "runs", f"random_{task}", method="random", env={**ENV, "task": task})
    args = ("evaluate", f"runs={tmp_path / 'runs'}", "figures=false")
    out = run_lash(*args, "suite=first", "hydra.run.dir=ev")
    assert out.returncode == 0, out.stderr
    assert "suite.md" in out.stdout and "a DAG's discovery counted once" in out.stdout
    md = (tmp_path / "ev" / "suite.md").read_text()
    assert "| LaSH 1-level | 3 | open_door, reach_goal | 2/3 | 230 | 730 |" in md
    text = (tmp_path / "ev" / "results.json").read_text()
    assert "Infinity" not in text  # a median over unsolved seeds is null: valid JSON
    result = json.loads(text)
    assert [r["row"] for r in result["suite"]["paired"]] == ["DQN", "Primitives (random walk)"]
    walk = result["suite"]["rows"][-1]
    assert walk["method"] == "Primitives (random walk)" and walk["total_median"] is None
    assert "| Primitives (random walk) | 1 | open_door, reach_goal | 0/1 | not every task |" in md
    out = run_lash(*args, "suite=nobody", "hydra.run.dir=ev2")
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "suite='nobody' is not a row" in out.stderr
    assert not (tmp_path / "ev2" / "results.md").exists()
