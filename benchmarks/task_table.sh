#!/usr/bin/env bash
# The solve/baseline benchmark of docs/RESULTS.md: a 3-level DAG per seed, then every method on
# every benchmark task with 10 seeds and the preset's task budget (the same for all methods).
# One job per run, JOBS at a time (default: the number of cores); a task run waits until its DAG's
# discover run is complete (a DAG is saved level by level); a run whose metrics.json says
# "complete" is skipped and one stopped with a checkpoint (metrics.json "interrupted", or
# "running" after a kill -9 or a reboot) continues from it with resume=true, so the script can be
# stopped and started again (a checkpoint that the current lash refuses, for example one written
# under another config, starts its run afresh). Each finished run prints how many are done and
# the remaining time at the mean run time so far.
# Usage: benchmarks/task_table.sh            then: python benchmarks/task_table.py
# Subsets: ENVS="doorkey16_short" METHODS="lash lash_l1 lash_random_walk" SEEDS="0 1 2"
# (on the same DAGs: lash_frontier solve.explore=frontier, lash_latent solve.explore=latent
# (lash_latent_primitives the same over the primitives alone, discovery still counted;
# lash_latent_mixed with half its ε-decisions uniform over the whole set, solve.uniform_share=0.5),
# lash_planned solve.mode=planned, lash_planned_frontier both; baselines frontier_planned and
# latent are the last two without skills)
# A baseline name with _total (dqn_total, ...) runs it at LaSH's total env steps: the budget plus
# the discovery steps of the same seed's DAG (equal_total=). TOTALS=<records.csv> takes those
# steps from the committed records of the same seed's LaSH run instead (its pretrain_env_steps,
# the row whose path is <task>/lash/seed<s>, or lash/seed<s> in a CSV of one task), so no DAG is
# made for them.
# DISCOVER="skills.learner=dqn" adds overrides to every discover run; TASKS="doorkey16_goal"
# keeps only those task presets (DAGs are still made for their env); doorkey16_grid's other tasks
# run on its DAGs when named: TASKS="doorkey16_grid doorkey16_grid_key doorkey16_grid_goal". LAYOUTS="0 1 2 3 4" runs every
# env preset on each env.layout_seed, in folders .../layout<L>/... (unset: the preset's own layout).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=${ROOT:-outputs/bench}
SEEDS=${SEEDS:-"0 1 2 3 4 5 6 7 8 9"}
ENVS=${ENVS:-"doorkey16_short doorkey8 fourrooms"}
METHODS=${METHODS:-"lash lash_l1 lash_random_walk random dqn rnd dceo"}
DISCOVER=${DISCOVER:-""}
TASKS=${TASKS:-""}
LAYOUTS=${LAYOUTS:-""}
TOTALS=${TOTALS:-""}
JOBS=${JOBS:-$(nproc)}
COMMON="progress=false"

wanted() { [[ " $METHODS " == *" $1 "* ]]; }
# a DAG per seed only when a method uses one (LaSH's rows, or a baseline at equal total steps)
needs_dag() { [[ " $METHODS " == *" lash"* || ( -z $TOTALS && " $METHODS " == *"_total "* ) ]]; }

# what a baseline at equal total steps is given: the seed's DAG, or its LaSH run's discovery steps
total_of() {
  [[ -n $TOTALS ]] || { echo "$ROOT/dags/$1/seed$3/dag"; return; }
  python3 - "$TOTALS" "$2/lash/seed$3" "${1#"${1%%/*}"}/lash/seed$3" <<'PY'
import csv, sys
records, path, within = sys.argv[1], sys.argv[2], sys.argv[3].lstrip("/")
rows = list(csv.DictReader(open(records)))
steps = [r["pretrain_env_steps"] for r in rows if r["path"] == path]
steps = steps or [r["pretrain_env_steps"] for r in rows if r["path"] == within]
sys.exit(f"TOTALS={records}: no one LaSH run {path}") if len(steps) != 1 else print(steps[0])
PY
}

jobs() {
  # Each env's DAGs, then its tasks: a solve job of seed s starts long after DAG s is done.
  # doorkey16_short and doorkey16_goal share one MDP (layout 0, 100-step episodes): one DAG set.
  for layout in ${LAYOUTS:-preset}; do
  at=""; lay=""
  [[ $layout == preset ]] || { at="/layout$layout"; lay=" env.layout_seed=$layout"; }
  for env in $ENVS; do
    preset="experiment=$env$lay"; [[ $env == fourrooms ]] && preset="env=fourrooms$lay"
    needs_dag && for s in $SEEDS; do
      echo "$ROOT/dags/$env$at/seed$s discover $preset seed=$s levels=3${DISCOVER:+ $DISCOVER}"
    done
    exps=$env; [[ $env == doorkey16_short ]] && exps="doorkey16_short doorkey16_goal"
    # doorkey16_grid's other tasks, on its DAGs, only when TASKS names them
    if [[ $env == doorkey16_grid ]]; then
      for t in doorkey16_grid_key doorkey16_grid_goal; do
        [[ " $TASKS " == *" $t "* ]] && exps+=" $t"
      done
    fi
    [[ $env == fourrooms ]] && exps=""
    for exp in $exps; do
      [[ -z $TASKS || " $TASKS " == *" $exp "* ]] || continue
      for s in $SEEDS; do
        dag="dag=$ROOT/dags/$env$at/seed$s/dag"
        wanted lash && echo "$ROOT/$exp$at/lash/seed$s solve experiment=$exp$lay seed=$s $dag"
        wanted lash_frontier && echo "$ROOT/$exp$at/lash_frontier/seed$s solve experiment=$exp$lay seed=$s $dag solve.explore=frontier"
        wanted lash_latent && echo "$ROOT/$exp$at/lash_latent/seed$s solve experiment=$exp$lay seed=$s $dag solve.explore=latent"
        wanted lash_latent_mixed && echo "$ROOT/$exp$at/lash_latent_mixed/seed$s solve experiment=$exp$lay seed=$s $dag solve.explore=latent solve.uniform_share=0.5"
        wanted lash_latent_primitives && echo "$ROOT/$exp$at/lash_latent_primitives/seed$s solve experiment=$exp$lay seed=$s $dag solve.explore=latent solve.actions=primitives"
        wanted lash_planned && echo "$ROOT/$exp$at/lash_planned/seed$s solve experiment=$exp$lay seed=$s $dag solve.mode=planned"
        wanted lash_planned_frontier && echo "$ROOT/$exp$at/lash_planned_frontier/seed$s solve experiment=$exp$lay seed=$s $dag solve.mode=planned solve.explore=frontier"
        wanted lash_l1 && echo "$ROOT/$exp$at/lash_l1/seed$s solve experiment=$exp$lay seed=$s $dag solve.levels=1"
        wanted lash_random_walk && echo "$ROOT/$exp$at/lash_random_walk/seed$s solve experiment=$exp$lay seed=$s $dag solve.mode=random_walk"
        for b in random frontier frontier_planned latent dqn rnd dceo; do
          wanted $b && echo "$ROOT/$exp$at/$b/seed$s baseline experiment=$exp$lay seed=$s baseline=$b"
          if wanted ${b}_total; then
            total=$(total_of "$env$at" "$exp$at" "$s") || exit 1
            echo "$ROOT/$exp$at/${b}_total/seed$s baseline experiment=$exp$lay seed=$s baseline=$b equal_total=$total"
          fi
        done
      done
    done
  done
  done
  # paper Fig. 2 right: episodic return of solve (augmented) against primitive DQN on FourRooms
  [[ " $ENVS " == *" fourrooms "* ]] || return 0
  for s in $SEEDS; do
    wanted lash && echo "$ROOT/fourrooms/lash/seed$s solve env=fourrooms seed=$s dag=$ROOT/dags/fourrooms/seed$s/dag budget=50000"
    wanted dqn && echo "$ROOT/fourrooms/dqn/seed$s baseline env=fourrooms seed=$s baseline=dqn budget=50000"
  done
  return 0  # (the last test above may be false)
}

complete() { grep -qs '"status": "complete"' "$1/metrics.json"; }
# stopped part-way, with a checkpoint to continue from
resumable() {
  [[ -f $1/checkpoint.safetensors ]] && grep -qs '"status": "\(interrupted\|running\)"' "$1/metrics.json"
}

run_one() {
  dir=$1; shift
  if complete "$dir"; then echo "skip $dir"; return 0; fi
  for arg in "$@"; do  # a task run waits for its DAG's discover run to finish all its levels
    [[ $arg == dag=* || $arg == equal_total=*/* ]] || continue
    discover=$(dirname "${arg#*=}")
    until complete "$discover"; do
      if grep -qs '"status": "\(failed\|interrupted\)"' "$discover/metrics.json"; then
        echo "FAILED $dir (its DAG $discover did not complete)"; return 0
      fi
      sleep 5
    done
  done
  start=$(date +%s)
  ok=""
  if resumable "$dir"; then
    echo "resume $dir"
    lash "$@" $COMMON "hydra.run.dir=$dir" resume=true >> "$dir.log" 2>&1 && ok=1 || ok=0
    if (( !ok )) && grep -qs "resume=true:" "$dir.log"; then
      echo "restart $dir ($(grep -h "resume=true:" "$dir.log" | tail -1))"
      ok=""
    fi
  fi
  if [[ -z $ok ]]; then
    rm -rf "$dir"
    lash "$@" $COMMON "hydra.run.dir=$dir" > "$dir.log" 2>&1 && ok=1 || ok=0
  fi
  if (( ok )); then
    seconds=$(( $(date +%s) - start ))
    echo "$seconds" >> "$LEDGER"
    # remaining time: the mean run so far, times the runs left, over the parallel jobs
    read -r n eta < <(awk -v total="$PENDING" -v jobs="$JOBS" \
      '{s += $1} END {printf "%d %.0f\n", NR, s / NR * (total - NR) / jobs / 60}' "$LEDGER")
    echo "done $dir in $seconds s [$n/$PENDING, about $eta min left]"
  else
    echo "FAILED $dir (see $dir.log)"
  fi
}
export -f run_one complete resumable
export COMMON JOBS

mkdir -p "$ROOT"
PLAN=$(jobs)
PENDING=0
while read -r dir _; do complete "$dir" || PENDING=$((PENDING + 1)); done <<< "$PLAN"
LEDGER=$(mktemp)
trap 'rm -f "$LEDGER"' EXIT
export PENDING LEDGER
echo "$PENDING of $(wc -l <<< "$PLAN") runs to do, $JOBS at a time"
xargs -P "$JOBS" -L 1 bash -c 'mkdir -p "$(dirname "$0")"; run_one "$0" "$@"' <<< "$PLAN"
