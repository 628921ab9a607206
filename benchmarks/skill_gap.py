"""Where a skill falls short of its exact optimum, decision by decision.

Each skill of a level runs from start states drawn, as discover's own stats draw them, from the
states its run visited (``--starts visits``: the last level's exploration and skill phase, kept
in the run's checkpoint with their visit counts), or from a uniform walk over the nodes below
the level from the reset (``--starts walk``). At each of its decisions (``t`` decisions left,
at state ``s``) the exact ``Q_t(s, n) = V(next(s, n), t − 1) − value(s)`` of every node ``n`` of
the action set is computed on the deterministic world's ground truth, a DP over node outcomes
from the start that needs no enumeration of the world. The skill's shortfall
``V(s_0, L) − value(s_L)`` is exactly the sum of its decisions' regrets
``max_n Q_t(s, n) − Q_t(s, chosen)``, so the report splits it by decisions left, by how often
the start was visited, and says how often the optimal plan and the skill pick a primitive or
move an object (what is carried, a door, an object's place): what limits a level's skills.

    python benchmarks/skill_gap.py --run <discover run> [--run ...] --out results/x.json
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import OmegaConf

from lash_cli.config.env import EnvConfig
from lash_cli.envs import make_env
from lash_cli.envs.build import World
from lash_cli.runs import CHECKPOINT, read_checkpoint
from lash_cli.skills.dag import Skill, SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.stats import GroundTruth, optimal_value, purpose
from lash_cli.skills.storage import load_dag

POSITION = ("x", "y", "dir")


def walk_visits(env: World, dag: SkillDAG, level: int, n: int, rng: np.random.Generator) -> Counter:
    """The visits of a uniform walk of ``20 n`` nodes below ``level`` from the reset."""
    nodes = dag.n_primitives + sum(1 for s in dag.skills if s.level < level)
    walker = Walker(env, dag, max_node_steps=1000)
    for _ in range(20 * n):
        walker.run(int(rng.integers(nodes)))
    return walker.visits


def run_visits(run: Path) -> Counter:
    """The states the run's walker visited in its last level, with their counts."""
    snap = read_checkpoint(run / CHECKPOINT)["walker"]["visits"]
    return Counter({tuple(int(x) for x in s): int(c) for s, c in snap})


def draw_starts(visits: Counter, n: int, rng: np.random.Generator) -> list:
    """``n`` distinct visited states (all of them if fewer), as discover's own stats draw them."""
    seen = sorted(visits)
    return [seen[i] for i in rng.choice(len(seen), min(n, len(seen)), replace=False)]


def skill_gap(
    dag: SkillDAG, env: World, truth: GroundTruth, skill: Skill, starts: list, counts: list[int]
) -> dict[str, Any]:
    value = purpose(dag, env, skill)
    best = optimal_value(truth, value, skill)
    fields = list(dag.state_fields)
    objects = [i for i, f in enumerate(fields) if f not in POSITION]
    length, nodes = skill.option_length, range(skill.n_actions)

    kinds = {
        "carrying": [i for i in objects if fields[i] == "carrying"],
        "door": [i for i in objects if fields[i].startswith("door")],
        "place": [
            i for i in objects if fields[i] != "carrying" and not fields[i].startswith("door")
        ],
    }

    def changes(a: tuple, b: tuple) -> dict[str, bool]:
        return {k: any(a[i] != b[i] for i in idx) for k, idx in kinds.items()}

    regret = np.zeros(length)  # by decisions left - 1
    optimal_pick = np.zeros(length)
    picks_primitive = {"skill": 0, "optimum": 0}
    gains, optima = [], []
    changed: dict[str, list[dict[str, bool]]] = {"optimum": [], "skill": []}
    for start in starts:
        s = s_opt = truth.id(start)
        for made in range(length):
            left = length - made
            state = truth.states[s]
            q = np.array([best(truth.next(s, n), left - 1) for n in nodes])
            chosen = dag.greedy_action(skill.node, env.obs_of(state), left)
            regret[left - 1] += q.max() - q[chosen]
            optimal_pick[left - 1] += q[chosen] >= q.max() - 1e-9
            picks_primitive["skill"] += dag.is_primitive(chosen)
            s = truth.next(s, chosen)
            q_opt = [best(truth.next(s_opt, n), left - 1) for n in nodes]
            n_opt = int(np.argmax(q_opt))
            picks_primitive["optimum"] += dag.is_primitive(n_opt)
            s_opt = truth.next(s_opt, n_opt)
        gains.append(value(truth.states[s]) - value(start))
        optima.append(best(truth.id(start), length) - value(start))
        changed["optimum"].append(changes(start, truth.states[s_opt]))
        changed["skill"].append(changes(start, truth.states[s]))
    g, b = np.array(gains), np.array(optima)
    moves = {who: np.array([any(c.values()) for c in cs]) for who, cs in changed.items()}
    mo = moves["optimum"]
    once = np.array(counts) == 1

    def ratio(mask: np.ndarray) -> float | None:
        return float(g[mask].sum() / b[mask].sum()) if mask.any() and b[mask].sum() > 0 else None

    gap = float(b.sum() - g.sum())
    decisions = len(starts)
    return {
        "skill": dag.node_name(skill.node),
        "starts": len(starts),
        "optimality": ratio(np.ones_like(mo)),
        "manifest_optimality": skill.stats.get("optimality"),
        "shortfall_by_left": {
            str(t): float(regret[t - 1] / gap) if gap > 0 else 0.0 for t in range(length, 0, -1)
        },
        "optimal_decisions_by_left": {
            str(t): float(optimal_pick[t - 1] / decisions) for t in range(length, 0, -1)
        },
        "primitive_decisions": {k: v / (decisions * length) for k, v in picks_primitive.items()},
        "optimum_moves_object": float(mo.mean()),
        "skill_moves_object": float(moves["skill"].mean()),
        "changes": {
            who: {k: float(np.mean([c[k] for c in cs])) for k in kinds}
            for who, cs in changed.items()
        },
        "optimality_where_optimum_moves_object": ratio(mo),
        "optimality_elsewhere": ratio(~mo),
        "starts_visited_once": float(once.mean()),
        "optimality_visited_once": ratio(once),
        "optimality_visited_more": ratio(~once),
    }


def run_gaps(run: Path, levels: list[int] | None, n: int, source: str, seed: int) -> dict:
    cfg = OmegaConf.to_container(OmegaConf.load(run / "config.yaml"), resolve=True)
    assert isinstance(cfg, dict)
    env_cfg = EnvConfig.parse(cfg["env"], "env")
    dag = load_dag(run / "dag")
    env = make_env(env_cfg, reward_free=True, seed=seed)
    truth = GroundTruth(Walker(env, dag, max_node_steps=1000))
    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {}
    for level in levels or range(1, dag.n_levels + 1):
        if source == "visits":
            visits = run_visits(run)
        else:
            visits = walk_visits(make_env(env_cfg, reward_free=True, seed=seed), dag, level, n, rng)
        starts = draw_starts(visits, n, rng)
        counts = [visits[s] for s in starts]
        skills = [s for s in dag.skills if s.level == level]
        out[str(level)] = [skill_gap(dag, env, truth, s, starts, counts) for s in skills]
        print(f"{run} level {level}: optimality", [r["optimality"] for r in out[str(level)]])
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", type=Path, action="append", required=True, help="a discover run")
    p.add_argument("--level", type=int, action="append", help="levels (default: all)")
    p.add_argument("--starts", choices=["visits", "walk"], default="visits")
    p.add_argument("--n", type=int, default=32, help="start states per level")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    torch.set_num_threads(1)
    runs = {str(r): run_gaps(r, args.level, args.n, args.starts, args.seed) for r in args.run}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    result = {"starts": args.starts, "n": args.n, "seed": args.seed, "runs": runs}
    args.out.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
