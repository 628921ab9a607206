"""Learning one level's skills (Alg. 3, inner loop).

Each skill maximises the eigen-purpose ``sign · (f_e(s') − f_e(s)) / scale`` with DQN over the
current DAG as its action set. The reward telescopes, so every observed decision — those of the
behaviour policy and those made inside executed sub-skills — trains every skill of the level
off-policy. Behaviour: with probability ε run a node picked by the explorer, otherwise follow a
uniformly chosen new skill ε-greedily for ``option_length`` decisions."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch

from lash_cli.agents.dqn import DQN
from lash_cli.buffers import TrajectoryBuffer
from lash_cli.explore import Explorer
from lash_cli.laplacian.encoder import Encoder
from lash_cli.schema import DQNConfig, SkillLearningConfig
from lash_cli.skills.dag import PlanTable
from lash_cli.skills.execute import Walker
from lash_cli.skills.planner import EmpiricalModel, Plan, fit_network, plan, plan_table

Log = Callable[[str, float, int], None]


class EigenPurpose:
    """Reward vector of a level's skills; ``f`` is memoised per observation (it is frozen)."""

    def __init__(
        self,
        encoder: Encoder,
        eigenvectors: Sequence[int],
        signs: Sequence[int],
        scales: Sequence[float],
    ) -> None:
        self.encoder = encoder
        self.columns = np.asarray(eigenvectors) - 1  # 1-based eigenvector index -> column
        self.weights = np.asarray(signs, np.float32) / np.asarray(scales, np.float32)
        self._memo: dict[bytes, np.ndarray] = {}

    def f(self, obs: np.ndarray) -> np.ndarray:
        key = obs.tobytes()
        v = self._memo.get(key)
        if v is None:
            with torch.no_grad():
                full = self.encoder(torch.as_tensor(obs, dtype=torch.float32)[None])[0]
            v = full.numpy()[self.columns] * self.weights
            self._memo[key] = v
        return v

    def batch(self, obs: np.ndarray) -> np.ndarray:
        """``f`` of many observations at once, shape ``(n, skills)``."""
        with torch.no_grad():
            full = self.encoder(torch.as_tensor(obs, dtype=torch.float32)).numpy()
        return full[:, self.columns] * self.weights

    def __call__(self, obs: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
        return self.f(next_obs) - self.f(obs)


def one_step_scales(
    encoder: Encoder, buffer: TrajectoryBuffer, rng: np.random.Generator, n: int = 4096
) -> np.ndarray:
    """Mean ``|f_i(s_{t+1}) − f_i(s_t)|`` per column: makes one good primitive step worth ~1."""
    u, v = buffer.sample_pairs(n, rng, offset_lambda=0.0)
    with torch.no_grad():
        diff = (encoder(torch.as_tensor(v)) - encoder(torch.as_tensor(u))).abs()
    moved = diff.sum(1) > 0
    scale = diff[moved].mean(0).numpy() if bool(moved.any()) else np.ones(diff.shape[1])
    return np.maximum(scale, 1e-6)


def choose_eigenvectors(
    n_skills: int, f_new: np.ndarray, f_old: list[np.ndarray], max_corr: float
) -> tuple[list[int], list[int], list[int]]:
    """Pick ``(eigenvectors, signs, skipped)``: eigenvectors 2, 3, ... (1-based) each with both
    signs, skipping any whose |correlation| with an eigenvector already used by a DAG skill
    exceeds ``max_corr`` (levels would otherwise relearn the same skill)."""
    d = f_new.shape[1]
    candidates, skipped = [], []
    for e in range(2, d + 1):
        col = f_new[:, e - 1]
        corr = [abs(np.corrcoef(col, old)[0, 1]) for old in f_old if np.std(old) > 0]
        if np.std(col) > 0 and corr and max(corr) > max_corr:
            skipped.append(e)
        else:
            candidates.append(e)
    candidates += skipped  # fall back on correlated ones rather than learn too few skills
    eigs: list[int] = []
    signs: list[int] = []
    for e in candidates:
        for sign in (1, -1):
            if len(eigs) < n_skills:
                eigs.append(e)
                signs.append(sign)
    return eigs, signs, [e for e in skipped if e not in eigs]


def learn_skills(
    walker: Walker,
    purpose: EigenPurpose,
    n_skills: int,
    explorer: Explorer,
    cfg: SkillLearningConfig,
    agent_cfg: DQNConfig,
    rng: np.random.Generator,
    seed: int,
    log: Log | None = None,
    progress: Callable[[int], None] | None = None,
    model: EmpiricalModel | None = None,
) -> tuple[list[DQN], list[PlanTable]]:
    """Train the level's skills; returns the DQN(s), one with ``n_skills`` heads or one each,
    and with ``skills.learner=planned`` one plan table per network. A planned learner adds the
    phase's decisions to ``model`` (say, the level's exploration) or to a new one."""
    dag = walker.dag
    obs_dim, n_actions = dag.obs_dim, dag.n_nodes
    if cfg.network == "multihead":
        agents = [DQN(obs_dim, n_actions, n_skills, agent_cfg, seed)]
    else:
        agents = [DQN(obs_dim, n_actions, 1, agent_cfg, seed + i) for i in range(n_skills)]
    if cfg.learner != "planned":
        model = None
    elif model is None:
        model = EmpiricalModel(obs_dim)
    replay = agent_cfg.make_replay(obs_dim, n_skills) if model is None else None
    start = walker.env_steps
    stored = 0
    last: dict[str, float] = {}
    current: Plan | None = None

    def replan() -> Plan:
        assert model is not None
        obs, nxt, steps = model.tables(n_actions)
        return plan(purpose.batch(obs), nxt, steps, agent_cfg.gamma)

    def record(
        obs: np.ndarray, node: int, next_obs: np.ndarray, k: int, _r: float, _t: bool
    ) -> None:
        nonlocal stored, last
        if model is not None:
            model.add(obs, node, next_obs, k)
            return
        assert replay is not None
        replay.add(obs, node, purpose(obs, next_obs), next_obs, False, k)
        stored += 1
        if stored < agent_cfg.learning_starts or stored % agent_cfg.train_freq:
            return
        batch = replay.sample(agent_cfg.batch_size, rng)
        if len(agents) == 1:
            last = agents[0].update(batch)
            td = agents[0].td_errors.astype(np.float64)
        else:
            full = batch.reward
            td = np.zeros(len(full))
            for i, agent in enumerate(agents):
                batch.reward = full[:, i : i + 1]
                last = agent.update(batch)
                td += agent.td_errors / len(agents)
        replay.update_priorities(batch.indices, td)
        if log is not None and (agents[0].updates - 1) % 250 == 0:
            step = walker.env_steps
            for tag, value in last.items():
                log(tag, value, step)

    def greedy(skill: int, obs: np.ndarray) -> int:
        if model is None:
            if len(agents) == 1:
                return int(agents[0].q_values(obs)[0, skill].argmax())
            return int(agents[skill].q_values(obs)[0, 0].argmax())
        state = model.index.get(obs.tobytes())
        choice = None
        if current is not None and state is not None and state < current.q.shape[1]:
            choice = current.greedy(skill, state)
        return int(rng.integers(n_actions)) if choice is None else choice

    walker.on_decision = record
    next_plan = cfg.steps / cfg.replans
    try:
        while (done := walker.env_steps - start) < cfg.steps:
            before = walker.env_steps
            if dag.skills and rng.random() < cfg.explore_mix:
                walker.run(explorer.select(walker.obs, dag, rng))
            else:
                skill = int(rng.integers(n_skills))
                frac = min(1.0, done / max(1.0, cfg.epsilon_fraction * cfg.steps))
                eps = cfg.epsilon_start + frac * (cfg.epsilon_end - cfg.epsilon_start)
                for _ in range(cfg.option_length):
                    if rng.random() < eps:
                        node = int(rng.integers(n_actions))
                    else:
                        node = greedy(skill, walker.obs)
                    if walker.run(node).ended:
                        break
            if progress is not None:
                progress(walker.env_steps - before)
            if model is not None and walker.env_steps - start >= next_plan:
                current = replan()
                next_plan += cfg.steps / cfg.replans
    finally:
        walker.on_decision = None
    walker.flush()
    if model is None:
        return agents, []
    return agents, fit(agents, replan(), model, cfg, agent_cfg, seed, log, walker.env_steps)


def fit(
    agents: list[DQN],
    target: Plan,
    model: EmpiricalModel,
    cfg: SkillLearningConfig,
    agent_cfg: DQNConfig,
    seed: int,
    log: Log | None,
    step: int,
) -> list[PlanTable]:
    """Fit the level's network(s) to the final plan and return the plan tables; log the fit
    and the model's size."""
    obs, _, _ = model.tables(agents[0].q.n_actions)
    n_skills = target.q.shape[0]
    jobs = (
        [(agents[0], list(range(n_skills)), list(range(n_skills)))]
        if len(agents) == 1
        else [(agent, [0], [i]) for i, agent in enumerate(agents)]
    )
    for i, (agent, heads, plan_heads) in enumerate(jobs):
        stats = fit_network(
            agent.q, heads, obs, target, plan_heads, cfg.fit_steps, agent_cfg.lr, seed + i
        )
        agent.target.load_state_dict(agent.q.state_dict())
        if log is not None:
            for tag, value in stats.items():
                log(tag, value, step)
    if log is not None:
        log("skills/model_states", float(model.n_states), step)
        log("skills/model_transitions", float(len(model.outcomes)), step)
        log("skills/plan_iterations", float(target.iterations), step)
    return [plan_table(obs, target, plan_heads) for _, _, plan_heads in jobs]
