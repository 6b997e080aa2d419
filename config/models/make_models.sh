#!/usr/bin/env bash
# Regenerates the shipped model files from lock-step simulation (docs/training.md):
#   config/models/hard_drive.yaml          pooled classifier for config/hard_drive.yaml
#   config/models/sliding_object_1dof.yaml per-assistance classifier for the 1-DOF scenario
#   config/models/sliding_object_1dof_pooled.yaml  the pooled one, for OIR's comparison
# Training data (THMS §IV-B, AGR §2.5): per scenario, trials recorded without assistance and
# under every forced assistance (so the pooled HMMs see data "recorded under every assistance"
# and the agreement thresholds see correct and wrong assistance), each by every named operator
# profile and by a drawn training population, all seeded.
#
#   config/models/make_models.sh [TELEASSIST_BINARY] [TRIALS_PER_PROFILE] [POPULATION_TRIALS]
#
# Defaults: build/default/tools/teleassist/teleassist, 8 trials per profile and 20 population
# operators per assistance (hard drive: 4 assistances x 44 trials; 1-DOF: 2 x 44 trials), the
# shipped files' arguments. They give the hard drive 335 CT and 335 CA but only 81 CP sequences
# (78 CP executions with fewer than 2 symbols skipped: CP's |x_m| and |ẋ_m| lie below the
# first K-means thresholds; hand-chosen thresholds gave 157 CP sequences but recognised worse,
# docs/decisions.md), and the 1-DOF object 221 transportation, 213 positioning sequences pooled.
# JOBS (default 2) recordings run in parallel; run it under `nice`.
# Deterministic: the same binary and arguments give the same files.
#
# Seeds (docs/training.md "Seeds"): training trial seeds are >= 1 000 000 (hard drive
# 1 000 000-1 999 999, 1-DOF 2 000 000-2 999 999) and the training populations are drawn with
# population seeds 7001 (hard drive) and 7002 (1-DOF). Evaluations use trial seeds below
# 1 000 000 and any other population seed; the model files record the training seeds and
# `teleassist eval` refuses to evaluate on them.
set -euo pipefail
cd "$(dirname "$0")/../.."
tool=${1:-build/default/tools/teleassist/teleassist}
per_profile=${2:-8}
population=${3:-20}
jobs=${JOBS:-2}
work=${WORK:-build/models}
rm -rf "$work"

pids=()
run_limited() {  # runs "$@" in the background, at most $jobs at a time
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
  "$@" > /dev/null &
  pids+=($!)
}
wait_all() {
  for p in "${pids[@]}"; do wait "$p"; done
  pids=()
}

record() {  # record CONFIG NAME BASE_SEED POPULATION_SEED ASSISTANCE...
  local config=$1 name=$2 base=$3 population_seed=$4
  shift 4
  local a=0
  for assistance in "$@"; do
    local source=0
    for profile in nominal firm gentle; do
      run_limited "$tool" simulate --config "$config" --trials "$per_profile" \
        --seed $((base + a * 10000 + source * 1000)) --operator "$profile" \
        --assistance "$assistance" --correction off --out "$work/$name/$assistance/$profile"
      source=$((source + 1))
    done
    run_limited "$tool" simulate --config "$config" --population "$population" \
      --population-seed "$population_seed" --seed $((base + a * 10000 + source * 1000)) \
      --assistance "$assistance" --correction off --out "$work/$name/$assistance/population"
    a=$((a + 1))
  done
  wait_all
  mkdir -p "$work/$name/all"
  for assistance in "$@"; do
    for f in "$work/$name/$assistance"/*/*.csv; do
      local source
      source=$(basename "$(dirname "$f")")
      ln -s "../$assistance/$source/$(basename "$f")" \
        "$work/$name/all/${assistance}_${source}_$(basename "$f")"
    done
  done
}

record config/hard_drive.yaml hard_drive 1000000 7001 none transportation positioning carrying
"$tool" train --config config/hard_drive.yaml --recordings "$work/hard_drive/all" \
  --mode pooled --seed 1 --out config/models/hard_drive.yaml

record config/sliding_object_1dof.yaml sliding_object_1dof 2000000 7002 none positioning
"$tool" train --config config/sliding_object_1dof.yaml --recordings "$work/sliding_object_1dof/all" \
  --mode per_assistance --seed 1 --out config/models/sliding_object_1dof.yaml
"$tool" train --config config/sliding_object_1dof.yaml --recordings "$work/sliding_object_1dof/all" \
  --mode pooled --seed 1 --out config/models/sliding_object_1dof_pooled.yaml
