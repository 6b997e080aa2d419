#!/usr/bin/env bash
# Regenerates the shipped model files from lock-step simulation (docs/training.md):
#   config/models/hard_drive.yaml          pooled classifier for config/hard_drive.yaml
#   config/models/sliding_object_1dof.yaml per-assistance classifier for the 1-DOF scenario
#   config/models/sliding_object_1dof_pooled.yaml  the pooled one, for OIR's comparison
# Training data (THMS §IV-B, AGR §2.5): per scenario, trials recorded without assistance and
# under every forced assistance (so the pooled HMMs see data "recorded under every assistance"
# and the agreement thresholds see correct and wrong assistance), all seeded.
#
#   config/models/make_models.sh [TELEASSIST_BINARY] [TRIALS_PER_ASSISTANCE]
#
# Defaults: build/default/tools/teleassist/teleassist, 6 trials per assistance. Deterministic:
# the same binary and arguments give the same files (the seeds are fixed below).
set -euo pipefail
cd "$(dirname "$0")/../.."
tool=${1:-build/default/tools/teleassist/teleassist}
trials=${2:-6}
work=${WORK:-build/models}
rm -rf "$work"

record() {  # record CONFIG NAME SEED ASSISTANCE...
  local config=$1 name=$2 seed=$3
  shift 3
  mkdir -p "$work/$name/all"
  for assistance in "$@"; do
    "$tool" simulate --config "$config" --trials "$trials" --seed "$seed" \
      --assistance "$assistance" --correction off --out "$work/$name/$assistance"
    for f in "$work/$name/$assistance"/*.csv; do
      ln -s "../$assistance/$(basename "$f")" "$work/$name/all/${assistance}_$(basename "$f")"
    done
    seed=$((seed + 1000))
  done
}

record config/hard_drive.yaml hard_drive 1000 none transportation positioning carrying
"$tool" train --config config/hard_drive.yaml --recordings "$work/hard_drive/all" \
  --mode pooled --seed 1 --out config/models/hard_drive.yaml

record config/sliding_object_1dof.yaml sliding_object_1dof 5000 none positioning
"$tool" train --config config/sliding_object_1dof.yaml --recordings "$work/sliding_object_1dof/all" \
  --mode per_assistance --seed 1 --out config/models/sliding_object_1dof.yaml
"$tool" train --config config/sliding_object_1dof.yaml --recordings "$work/sliding_object_1dof/all" \
  --mode pooled --seed 1 --out config/models/sliding_object_1dof_pooled.yaml
