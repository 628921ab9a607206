"""docs/RESULTS.md's speed, memory, coverage and Laplacian tables, from the committed benchmark
JSON of benchmarks/results/ (each written by the benchmark script the doc names beside it).

`benchmarks/tables.py` renders these next to the success tables and checks them the same way;
each function here reads its JSON files and returns the block's markdown."""

from __future__ import annotations

import json
import statistics
from collections.abc import Callable
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent / "results"


def _load(name: str) -> Any:
    path = RESULTS / name
    if not path.is_file():
        raise SystemExit(f"{path} is missing: rerun the benchmark that writes it")
    return json.loads(path.read_text())


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def _int(x: float) -> str:
    return f"{round(x):,}"


def _mib(x: float) -> str:
    return f"{round(x):,} MiB"


def _spread(values: list[float]) -> str:
    """A walk metric over seeds: mean [min, max]."""
    mean = f"{statistics.fmean(values):.1f}".removesuffix(".0")
    return f"{mean} [{min(values)}, {max(values)}]"


def env_speed() -> str:
    """benchmarks/env_speed.py: steps/s per observation and MiniGrid's own step."""
    columns = {
        "lash obs=compact": "compact",
        "lash obs=grid": "grid",
        "lash obs=egocentric": "egocentric",
        "lash obs=pixels": "pixels",
        "MiniGrid step": "MiniGrid's own `step`",
        "MiniGrid step + get_frame": "`step` + `get_frame`",
    }
    worlds: dict[str, dict[str, float]] = {}
    for row in _load("env_speed.json")["rows"]:
        worlds.setdefault(row["id"], {})[columns[row["what"]]] = row["sps"]
    rows = [
        [w if w.startswith("MiniGrid-") else f"`{w}`"]
        + [_int(sps[c]) if c in sps else "" for c in columns.values()]
        for w, sps in worlds.items()
    ]
    return _table(["world", *columns.values()], rows)


def laplacian_obs() -> str:
    """benchmarks/laplacian_quality.py --obs ...: FourRooms' overlaps from each observation."""
    by_obs: dict[str, list[dict[str, Any]]] = {}
    for r in _load("laplacian_quality_obs.json")["results"]:
        by_obs.setdefault(r["obs"], []).append(r)
    rows = []
    for obs, runs in by_obs.items():
        runs = sorted(runs, key=lambda r: r["seed"])
        rows.append(
            [
                f"`{obs}`",
                ", ".join(f"{r['quality']['overlap_4']:.3f}" for r in runs),
                ", ".join(f"{r['quality']['overlap_8']:.3f}" for r in runs),
                _int(1000 * statistics.median(r["stats"]["seconds_per_step"] for r in runs)),
            ]
        )
    seeds = ", ".join(str(r["seed"]) for r in sorted(runs, key=lambda r: r["seed"]))
    header = ["`env.obs`", f"overlap, first 4 (seeds {seeds})", "overlap, first 8"]
    return _table([*header, "ms per step"], rows)


PRESETS = (
    "lavacrossing_s9n1",
    "keycorridor_s3r3",
    "multiroom_n4s5",
    "doorkey16_grid",
    "unlockpickup",
    "obstructedmaze_1dl",
)


def discover_presets() -> str:
    """benchmarks/run_cost.py discover experiment=<preset> levels=3, per preset."""
    rows = []
    for preset in PRESETS:
        d = _load(f"cost_discover_{preset}.json")
        levels = "; ".join(
            " / ".join(_int(lv[k]) for k in ("explore", "laplacian", "skills"))
            for lv in d["levels"]
        )
        rows.append(
            [
                f"`{preset}`",
                f"{d['wall_seconds'] / 60:.1f} min",
                _mib(d["peak_rss_mib"]),
                "yes" if d["ground_truth"] else "no",
                levels,
            ]
        )
    header = ["preset", "wall time", "peak RSS", "ground truth"]
    return _table([*header, "per level: explore / Laplacian / skills (s)"], rows)


def discover_cost() -> str:
    """benchmarks/run_cost.py discover ... on the idle machine, FourRooms and DoorKey-16."""
    rows = []
    for name in ("cost_discover_fourrooms19.json", "cost_discover_doorkey16.json"):
        d = _load(name)
        per = "; ".join(
            " / ".join(f"{lv[k]:.1f}" for k in ("explore", "laplacian", "skills"))
            for lv in d["levels"]
        )
        run = "`discover " + " ".join(d["overrides"]) + "`"
        rows.append([run, f"{d['wall_seconds']:.1f} s", _mib(d["peak_rss_mib"]), per])
    return _table(["run", "wall", "peak RSS", "per level: explore / Laplacian / skills (s)"], rows)


SHARES = ("env", "learning", "acting", "report", "replay", "rest")


def _run_name(args: list[str], preset: list[str]) -> str:
    """A throughput run by the arguments it had beyond its preset and budget."""
    kept = [a for a in args if a not in preset and not a.startswith(("budget=", "dag="))]
    return " ".join(a for a in kept if a != "baseline")


def throughput() -> str:
    """benchmarks/throughput.py: env steps/s, wall, memory and the profile's shares."""
    d = _load("throughput.json")
    rows = []
    for r in d["runs"]:
        shares = [f"{round(100 * r['shares'][k])} %" for k in SHARES]
        rows.append(
            [
                _run_name(r["args"], d["preset"]),
                _int(r["sps"]),
                f"{r['wall_seconds']:.1f} s",
                _mib(r["peak_rss_mib"]),
                *shares,
            ]
        )
    header = [
        f"command ({d['budget'] // 1000}k-step task budget)",
        "env steps/s (discover: of its explore and skill phases)",
        "wall",
        "peak RSS",
        *SHARES,
    ]
    phases = next(r["phase_seconds"] for r in d["runs"] if r["command"] == "discover")
    line = ", ".join(f"{k} {v:.1f} s" for k, v in phases.items())
    return _table(header, rows) + f"\nDiscover's phases, all 3 levels: {line}.\n"


def dceo_speed() -> str:
    """benchmarks/throughput.py --commands dqn dceo --budget 100000: DCEO now and before."""
    rows = []
    for name in ("throughput_dceo.json", "throughput_dceo_batching1.json"):
        d = _load(name)
        for r in d["runs"]:
            rows.append(
                [
                    "`" + _run_name(r["args"], d["preset"][:1]) + "`",
                    _int(r["sps"]),
                    f"{r['wall_seconds']:.1f} s",
                    _mib(r["peak_rss_mib"]),
                ]
            )
    return _table(["run", "env steps/s", "wall", "peak RSS"], rows)


def sb3_dqn() -> str:
    """benchmarks/sb3_dqn.py: lash's DQN against SB3's at identical settings."""

    def first(x: int | None) -> str:
        return "–" if x is None else _int(x)

    rows = [
        [
            str(r["seed"]),
            _int(r["lash"]["sps"]),
            _int(r["sb3"]["sps"]),
            f"{r['lash']['sps'] / r['sb3']['sps']:.2f}×",
            first(r["lash"]["first_success_step"]),
            first(r["sb3"]["first_success_step"]),
        ]
        for r in _load("sb3_dqn.json")["runs"]
    ]
    header = ["seed", "lash env steps/s", "SB3 env steps/s", "ratio"]
    return _table([*header, "lash first success", "SB3 first success"], rows)


def visitation(name: str) -> str:
    """benchmarks/visitation.py on DoorKey-16: coverage of every walker, mean [min, max]."""
    results = _load(name)["results"]
    rows = [
        [
            walker,
            _spread([r["states_covered"] for r in runs]),
            _spread([r["episodes_has_key"] for r in runs]),
            _spread([r["episodes_door_open"] for r in runs]),
        ]
        for walker, runs in results.items()
    ]
    header = ["walker", "states covered", "episodes with key", "episodes with door open"]
    return _table(header, rows)


def visitation_lavacrossing() -> str:
    """benchmarks/visitation.py on LavaCrossing, before and after terminal states absorb."""
    before = _load("visitation_lavacrossing_before_terminal_fix.json")["results"]
    after = _load("visitation_lavacrossing.json")["results"]
    rows = []
    for walker, runs in after.items():
        cells = [walker]
        for part in (before[walker], runs):
            cells.append(_spread([r["states_covered"] for r in part]))
            cells.append(_int(statistics.fmean(r["episodes"] for r in part)))
        rows.append(cells)
    header = ["walker", "states covered, before", "episodes, before", "states covered"]
    return _table([*header, "episodes"], rows)


SKILL_LEARNERS = {
    "planned (the default)": "doorkey16_latent",
    "dqn, skill phase alone, 1 update per 4 decisions": "doorkey16_latent_dqn",
    "timed, skill phase alone, 1 per 4": "doorkey16_latent_timed_phase",
    "timed, skill phase alone, 1 per decision (2 levels)": "doorkey16_latent_timed_phase_tf1",
    "timed, the run's experience, 1 per 4": "doorkey16_latent_timed_tf4",
    "dqn, the run's experience, 1 per decision": "doorkey16_latent_dqnx",
    "timed, the run's experience, 1 per decision": "doorkey16_latent_timed",
    "timed, the run's experience, 1 per decision, reward per decision": (
        "doorkey16_latent_timed_unit"
    ),
}
"""Discover runs with explorer=latent on doorkey16_short (metrics in results/discover/); the
last with skills.reward_unit=decision (the default since), the others with step."""


LAYOUT_LEARNERS = {
    "timed, the run's experience, 1 per decision": "doorkey8_layouts_timed",
}
"""Discover runs with explorer=latent on doorkey8_layouts' training layouts 0-999."""


EGOCENTRIC_LEARNERS = {
    "timed, the run's experience, 1 per decision": "doorkey16_egocentric_timed",
    "timed, as above, reward per decision (skills.reward_unit=decision)": (
        "doorkey16_egocentric_timed_unit"
    ),
    "timed, explorer=random (the uniform walk over the DAG)": "doorkey16_egocentric_random",
    "planned (the default), tables keyed by the view": "doorkey16_egocentric_planned",
    "timed, reward per decision, one level at 0.25× steps": "doorkey16_egocentric_front",
}
"""Discover runs on doorkey16_egocentric: the deep path (explorer=latent unless named), and the
defaults, whose tables are keyed by the view."""


GRID_LEARNERS = {
    "doorkey16_grid: timed, the run's experience, 1 per decision": "doorkey16_grid_timed",
    "doorkey16_grid: as above, one level at 0.25× steps": "doorkey16_grid_front",
    "keycorridor_s3r3: timed, the run's experience, 1 per decision": "keycorridor_s3r3_timed",
    "keycorridor_s3r3: as above, one level at 0.25× steps": "keycorridor_s3r3_front",
    "multiroom_n4s5: timed, the run's experience, 1 per decision": "multiroom_n4s5_timed",
}
"""Discover runs by the deep path (explorer=latent, skills.learner=timed) from the grid."""


def _discover_runs(prefix: str) -> list[tuple[Path, list[dict]]]:
    """Each discover run in results/discover/<prefix>_seed*.json with its per-level metrics (the
    prefix may hold a glob, as a layout's ``layout*``)."""
    runs = sorted((RESULTS / "discover").glob(f"{prefix}_seed*.json"))
    return [(r, json.loads(r.read_text())["levels"]) for r in runs]


def _discover_levels(prefix: str) -> list[list[dict]]:
    return [levels for _, levels in _discover_runs(prefix)]


PURPOSES = {
    "laplacian (default)": "doorkey16_latent_timed_unit",
    "random (untrained encoder)": "doorkey16_deep_purpose_random",
    "position (x, y only)": "doorkey16_deep_purpose_position",
}
"""Discover runs by the deep path (explorer=latent, skills.learner=timed) on doorkey16_short
with each ``skills.purpose``: the purposes set both the skills' rewards and the latent
explorer's cells."""

PURPOSES_LAYOUTS = {
    "laplacian (default)": "doorkey16_deep_laplacian_layout*",
    "random (untrained encoder)": "doorkey16_deep_random_layout*",
    "position (x, y only)": "doorkey16_deep_position_layout*",
}
"""The same deep path on doorkey16_short's layouts 1-4, seeds 0-1 each."""


def _as_learners(purposes: dict[str, str]) -> dict[str, str]:
    """A purposes table's runs as rows of skill_optimality (all by the time-aware learner)."""
    return {f"timed, {k} purposes": v for k, v in purposes.items()}


def purpose_discovery(purposes: dict[str, str] = PURPOSES) -> str:
    """What each purpose's discovery did, per level: the states and the exploration episodes
    with the key / the door open of the level's explore phase, and the share of starts its best
    skill picks up the key from / opens the door from (mean over runs)."""
    rows = []
    for label, prefix in purposes.items():
        levels = _discover_levels(prefix)
        for lv in range(len(levels[0]) if levels else 0):
            seen = [run[lv]["exploration"] for run in levels]
            best = [
                statistics.fmean(max(s[k] for s in run[lv]["skills"]) for run in levels)
                for k in ("picks_up_key", "opens_door")
            ]
            rows.append(
                [
                    label,
                    str(lv + 1),
                    str(len(levels)),
                    _spread([e["states_covered"] for e in seen]),
                    _spread([e["episodes_has_key"] for e in seen]),
                    _spread([e["episodes_door_open"] for e in seen]),
                    " / ".join(f"{b:.2f}" for b in best),
                ]
            )
    header = ["skills.purpose", "level", "runs", "states explored", "episodes with key"]
    return _table([*header, "episodes door open", "best skill: picks up key / opens door"], rows)


def skill_optimality(learners: dict[str, str] = SKILL_LEARNERS) -> str:
    """Discover's own skill stats (metrics.json), per learner and level: optimality over the
    level's 4 skills and the seeds, and the share of starts its best skill picks up the key
    from / opens the door from (among starts without)."""
    rows = []
    for label, prefix in learners.items():
        levels = _discover_levels(prefix)
        for lv in range(len(levels[0]) if levels else 0):
            skills = [s for run in levels for s in run[lv]["skills"]]
            opt = [s["optimality"] for s in skills]
            best = [
                [max(s.get(k, s.get("picks_up")) for s in run[lv]["skills"]) for run in levels]
                for k in ("picks_up_key", "opens_door")
            ]
            rows.append(
                [
                    label,
                    str(lv + 1),
                    str(len(levels)),
                    f"{statistics.fmean(opt):.2f} [{min(opt):.2f}, {max(opt):.2f}]",
                    f"{sum(o >= 0.8 for o in opt)}/{len(opt)}",
                    " / ".join(f"{statistics.fmean(b):.2f}" for b in best),
                ]
            )
    header = ["skills.learner, replay", "level", "runs", "optimality mean [min, max]"]
    return _table([*header, "skills ≥ 0.8", "best skill: picks up key / opens door"], rows)


SKILL_PHASE_SETTINGS = {
    "keycorridor_s3r3: skills.epsilon_end=0.3 against the default 0.05": (
        "keycorridor_s3r3_timed",
        "keycorridor_s3r3_eps03",
    ),
    "keycorridor_s3r3: skills.explore_mix=0.3 against the default 0.1": (
        "keycorridor_s3r3_timed",
        "keycorridor_s3r3_mix03",
    ),
}
"""Deep-path discover runs (explorer=latent, skills.learner=timed) whose skill phase tries more
of the nodes a state offers (its skill followed less greedily, or more of its decisions left to
the explorer), against the same seeds' defaults."""


def _levels_by_seed(prefix: str) -> dict[int, list[dict]]:
    return {int(r.stem.rsplit("_seed", 1)[1]): levels for r, levels in _discover_runs(prefix)}


def _mean_optimality(level: dict) -> float:
    return statistics.fmean(s["optimality"] for s in level["skills"])


def skill_optimality_paired(pairs: dict[str, tuple[str, str]] = SKILL_PHASE_SETTINGS) -> str:
    """Two discover settings on the same seeds, per level: the mean optimality of a run's 4
    skills under each, the difference seed by seed (to the two decimals shown, so a tie is a
    tie), and the states the level's exploration covered (they differ from level 2 on, as the
    earlier skills do)."""
    rows = []
    for label, (base, variant) in pairs.items():
        a, b = _levels_by_seed(base), _levels_by_seed(variant)
        seeds = sorted(set(a) & set(b))
        for lv in range(len(a[seeds[0]]) if seeds else 0):
            opt_a = [_mean_optimality(a[s][lv]) for s in seeds]
            opt_b = [_mean_optimality(b[s][lv]) for s in seeds]
            diff = [round(y - x, 2) + 0.0 for x, y in zip(opt_a, opt_b, strict=True)]  # no -0.00
            covered = [
                _int(statistics.fmean(runs[s][lv]["exploration"]["states_covered"] for s in seeds))
                for runs in (a, b)
            ]
            rows.append(
                [
                    label,
                    str(lv + 1),
                    ", ".join(map(str, seeds)),
                    f"{statistics.fmean(opt_a):.2f}",
                    f"{statistics.fmean(opt_b):.2f}",
                    ", ".join(f"{d:+.2f}" for d in diff),
                    f"{sum(d > 0 for d in diff)} / {sum(d < 0 for d in diff)}",
                    " / ".join(covered),
                ]
            )
    header = ["setting", "level", "seeds", "optimality: default", "setting's"]
    header += [
        "difference per seed",
        "higher / lower",
        "states covered (mean): default / setting's",
    ]
    return _table(header, rows)


def skill_heads() -> str:
    """benchmarks/skill_heads.py: each time-aware head against the exact Q_t, per replay."""
    rows = []
    for label, name in (
        ("the skill phase alone, 1 update per 4 decisions", "skill_heads_phase.json"),
        ("the run's experience, 1 per 4", "skill_heads_experience.json"),
        ("the run's experience, 1 per decision", "skill_heads_experience_tf1.json"),
    ):
        if not (RESULTS / name).is_file():
            continue
        result = _load(name)
        for skill, r in result["skills"].items():
            cells = [f"{h['agree']:.2f} ({h['err']:.1f})" for h in r["heads"].values()]
            rows.append([label, f"L{result['level']}", skill, f"{r['optimality']:.2f}", *cells])
    header = ["replay", "level", "skill", "optimality"]
    return _table([*header, *(f"t={t}: agree (err)" for t in range(1, 6))], rows)


def skill_heads_offline() -> str:
    """benchmarks/skill_heads.py --offline: the same critic on exact, full-coverage data."""
    result = _load("skill_heads_offline.json")["offline"]
    rows = [
        [_int(int(updates)), *(f"{h['agree']:.2f} ({h['err']:.2f})" for h in per_t.values())]
        for updates, per_t in result.items()
    ]
    return _table(["updates", *(f"t={t}: agree (err)" for t in range(1, 6))], rows)


def _mean(values: list[Any]) -> str:
    """The mean of the values that exist, to 2 places."""
    present = [v for v in values if v is not None]
    return f"{statistics.fmean(present):.2f}" if present else "–"


def skill_gap() -> str:
    """benchmarks/skill_gap.py on the deep path's grid runs: per world and level, pooled over
    the level's skills and the seeds, where the skills fall short of their exact optimum."""
    rows = []
    for world in ("doorkey16_grid", "keycorridor_s3r3"):
        runs = list(_load(f"skill_gap_{world}.json")["runs"].values())
        for level in runs[0]:
            skills = [s for run in runs for s in run[level]]
            left = list(skills[0]["shortfall_by_left"])
            by_left = [
                ", ".join(_mean([s[key][t] for s in skills]) for t in left)
                for key in ("optimal_decisions_by_left", "shortfall_by_left")
            ]
            moves = [
                _mean([s[f"{who}_moves_object"] for s in skills]) for who in ("optimum", "skill")
            ]
            changes = [
                " / ".join(
                    _mean([s["changes"][who][k] for s in skills]) for who in ("optimum", "skill")
                )
                for k in ("carrying", "door", "place")
            ]
            visited = [
                _mean([s[f"optimality_visited_{n}"] for s in skills]) for n in ("once", "more")
            ]
            rows.append(
                [
                    f"{world} L{level}",
                    str(len(runs)),
                    f"{_mean([s['optimality'] for s in skills])}"
                    f" ({_mean([s['manifest_optimality'] for s in skills])})",
                    *by_left,
                    " / ".join(moves),
                    *changes,
                    _mean([s["starts_visited_once"] for s in skills]),
                    " / ".join(visited),
                ]
            )
    header = ["world, level", "seeds", "optimality (discover's)", "decisions optimal, t = L…1"]
    header += ["share of the shortfall, t = L…1", "moves an object: optimum / skill"]
    header += ["changes carrying", "a door", "an object's place", "starts visited once"]
    return _table([*header, "optimality from those / the others"], rows)


def _mean_at(runs: list[dict], *path: str) -> str:
    """The mean over runs of the value at ``path`` in each."""
    values = []
    for value in runs:
        for key in path:
            value = value[key]
        values.append(value)
    return _mean(values)


def _means(runs: list[dict], at: tuple[str, ...], *keys: str, sep: str = " / ") -> str:
    """The means over runs of several keys at ``at``, joined by ``sep``."""
    return sep.join(_mean_at(runs, *at, k) for k in keys)


def _held(runs: list[dict], *at: str) -> str:
    """``held share: optimal if held / not`` of a replay_coverage.py split."""
    held = _mean_at(runs, *at, "held_share")
    return f"{held}: {_means(runs, at, 'optimal_if_held', 'optimal_if_not_held')}"


def replay_coverage() -> str:
    """benchmarks/replay_coverage.py on the deep path's grid runs: per world, the last level's
    replay and whether its skills' wrong decisions are ones the replay never held (means over
    the seeds)."""
    rows = []
    for world in ("doorkey16_grid", "keycorridor_s3r3"):
        runs = list(_load(f"replay_coverage_{world}.json")["runs"].values())
        cells = [f"{world} L{runs[0]['level']}", str(len(runs))]
        cells.append(
            f"{_mean_at(runs, 'replay_interaction')} / {_mean_at(runs, 'replay_changes_object')}"
        )
        for group in ("every_decision", "one_decision_left"):
            for where in ("all", "optimum_changes_object"):
                cells.append(_held(runs, group, where))
        regret = [
            _mean_at(runs, "every_decision", "all", f"regret_if_{h}") for h in ("held", "not_held")
        ]
        rows.append([*cells, " / ".join(regret)])
    header = ["world, level", "seeds", "replay: interaction primitives / changes an object"]
    header += ["every decision: held; optimal if held / not"]
    header += ["where the optimum changes an object"]
    header += ["one decision left: held; optimal if held / not"]
    header += ["one decision left, the optimum changes an object"]
    return _table([*header, "regret if held / not (share of the spread)"], rows)


def replay_refit() -> str:
    """benchmarks/replay_coverage.py --refit: the last level's critic trained further on the
    same replay, measured again (means over the seeds)."""
    rows = []
    for world in ("doorkey16_grid", "keycorridor_s3r3"):
        result = _load(f"replay_coverage_refit_{world}.json")
        runs = list(result["runs"].values())
        for more in [0, *result["refit"]]:
            at = [r if more == 0 else r["refit"][str(more)] for r in runs]
            cells = [f"{world} L{runs[0]['level']}", str(len(runs)), _int(more)]
            for group in ("every_decision", "one_decision_left"):
                cells += [_mean_at(at, group, "all", "optimal"), _held(at, group, "all")]
            rows.append(cells)
    header = ["world, level", "seeds", "further updates", "decisions optimal"]
    header += ["held; optimal if held / not", "last decision: optimal"]
    return _table([*header, "last decision: held; optimal if held / not"], rows)


ONE_STEP_VARIANTS = {
    "doorkey16_grid": (),
    "keycorridor_s3r3": (
        "embed",
        "every_node",
        "every_node_6k",
        "every_node_wide",
        "every_node_conv",
    ),
}
"""The variants of the one-step fit measured per world (``--critic``, ``--conv``,
``--every-node``; file name suffixes)."""


def _one_step_settings(result: dict) -> str:
    """What a replay_coverage.py --one-step file changed in the fresh critic or its data."""
    parts = [f"{k}={v}" for k, v in result.get("critic", {}).items()]
    if result.get("conv"):
        stack = ", ".join(f"{c}:{st}" for c, st in result["conv"])
        parts.append(f"convolutions (channels:stride) {stack}")
    if result.get("every_node"):
        parts.append(f"every node from {_int(result['every_node'])} other visited states")
    return "".join(f", {p}" for p in parts)


def replay_one_step() -> str:
    """benchmarks/replay_coverage.py --one-step: the level's one-step choice at the starts by
    its own trained head and by fresh one-step critics on the same replay (the default
    network, then each ``--critic`` variant's file), and each fit's error at the starts and on
    the replay (means over the seeds)."""
    rows = []
    for world in ("doorkey16_grid", "keycorridor_s3r3"):
        files = [f"replay_coverage_one_step_{world}.json"]
        files += [f"replay_coverage_one_step_{world}_{v}.json" for v in ONE_STEP_VARIANTS[world]]
        for i, name in enumerate(files):
            result = _load(name)
            runs = list(result["runs"].values())
            settings = _one_step_settings(result)
            for fit in (["own"] if i == 0 else []) + list(map(str, result["one_step"])):
                label = (
                    "the level's own critic"
                    if fit == "own"
                    else f"one-step only, {_int(int(fit))} updates{settings}"
                )
                at = ("one_step", fit)
                cells = [f"{world} L{runs[0]['level']}", str(len(runs)), label]
                cells += [_mean_at(runs, *at, "optimal"), _held(runs, *at)]
                cells += [
                    _means(runs, at, "best_is_skill", "optimal_if_best_is_skill", sep="; "),
                    _means(runs, at, "rms_error", "median_margin", "mean_spread"),
                    _means(runs, at, "replay_primitive_rms_error", "replay_primitive_target_std"),
                    _means(runs, at, "replay_skill_rms_error", "replay_skill_target_std"),
                ]
                rows.append(cells)
    header = ["world, level", "seeds", "critic", "optimal", "held; optimal if held / not"]
    header += ["best node a skill: share; optimal", "starts: error / margin / spread"]
    header += ["replay, primitives: error / std", "replay, skill nodes: error / std"]
    return _table(header, rows)


BENCH_TABLES: dict[str, Callable[[], str]] = {
    "skill_heads": skill_heads,
    "skill_heads_offline": skill_heads_offline,
    "skill_optimality": skill_optimality,
    "skill_optimality_layouts": lambda: skill_optimality(LAYOUT_LEARNERS),
    "skill_optimality_egocentric": lambda: skill_optimality(EGOCENTRIC_LEARNERS),
    "skill_optimality_grid": lambda: skill_optimality(GRID_LEARNERS),
    "skill_optimality_skill_phase": skill_optimality_paired,
    "skill_optimality_purposes": lambda: skill_optimality(_as_learners(PURPOSES)),
    "purpose_discovery": purpose_discovery,
    "purpose_discovery_layouts": lambda: purpose_discovery(PURPOSES_LAYOUTS),
    "skill_optimality_purposes_layouts": lambda: skill_optimality(_as_learners(PURPOSES_LAYOUTS)),
    "skill_gap": skill_gap,
    "replay_coverage": replay_coverage,
    "replay_refit": replay_refit,
    "replay_one_step": replay_one_step,
    "env_speed": env_speed,
    "laplacian_obs": laplacian_obs,
    "discover_presets": discover_presets,
    "discover_cost": discover_cost,
    "throughput": throughput,
    "dceo_speed": dceo_speed,
    "sb3_dqn": sb3_dqn,
    "visitation_doorkey16": lambda: visitation("visitation.json"),
    "visitation_latent_30k": lambda: visitation("visitation_latent_30k.json"),
    "visitation_latent_100k": lambda: visitation("visitation_latent_100k.json"),
    "visitation_latent_settings": lambda: visitation("visitation_latent_settings.json"),
    "visitation_lavacrossing": visitation_lavacrossing,
}
