#!/bin/bash
# litmus's conformance run and a dump, sharded over a Slurm job array; merge when it is done:
#
#   sbatch --wait examples/ci/slurm.sbatch
#   litmus conform merge litmus-results/conform litmus-results/parts
#   litmus dump merge litmus-results/frames litmus-results/parts
#
# Each task takes shard (SLURM_ARRAY_TASK_ID - MIN) / STEP + 1 of SLURM_ARRAY_TASK_COUNT with
# `--shard auto`, writing to litmus-results/parts/task-ID/{conform,frames}; `merge` finds those
# folders below parts/. The environment sbatch was given passes on to the tasks (Slurm's
# --export=ALL): LITMUS (the binary), LITMUS_OUT (the results folder), LITMUS_SCENE and
# LITMUS_FRAMES (the dump), LITMUS_CONFORM_ARGS (more conform options: a baseline, filters).
# tests/it/slurm.rs submits this very file to a one-node cluster it starts itself.
#SBATCH --job-name=litmus
#SBATCH --array=0-2
#SBATCH --cpus-per-task=1
#SBATCH --output=litmus-%A_%a.log
set -euo pipefail
set -f # LITMUS_CONFORM_ARGS may hold globs (--filter 'litmus.lighting.*'): words, not paths
litmus=${LITMUS:-litmus}
out=${LITMUS_OUT:-litmus-results}/parts/task-$SLURM_ARRAY_TASK_ID

# A conformance failure fails the task, but only after the dump: the merge shows all of it.
status=0
# shellcheck disable=SC2086
"$litmus" conform --shard auto --jobs "${SLURM_CPUS_PER_TASK:-1}" ${LITMUS_CONFORM_ARGS:-} \
    --out "$out/conform" || status=$?
"$litmus" dump "${LITMUS_SCENE:-examples/default.toml}" --frames "${LITMUS_FRAMES:-120}" \
    --orbit 360 --shard auto --quiet --out "$out/frames"
exit "$status"
