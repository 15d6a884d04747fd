#!/usr/bin/env bash
# One shard of an rsmc Monte Carlo study per Slurm array task.
#
#   sbatch --array=1-N tools/slurm/montecarlo-array.sh STUDY.toml OUT_DIR
#   # when every task is done (or: sbatch --dependency=afterok:JOBID ...):
#   rsmc merge OUT_DIR/shard-* --out OUT_DIR/merged
#
# Task K of N runs `rsmc montecarlo STUDY --shard K/N --out OUT_DIR/shard-K`: samples
# [(K-1)·S/N, K·S/N) of the study's S, each drawn from (seed, index) alone, so the merge is
# exactly the files of one unsharded run. A task that is cut short resumes where it stopped
# when resubmitted (`sbatch --array=K ...`). Set RSMC to the binary if it is not on PATH.
#SBATCH --job-name=rsmc-mc
#SBATCH --cpus-per-task=2
#SBATCH --output=rsmc-mc-%A_%a.out
set -euo pipefail
study=${1:?usage: sbatch --array=1-N montecarlo-array.sh STUDY.toml OUT_DIR}
out=${2:?usage: sbatch --array=1-N montecarlo-array.sh STUDY.toml OUT_DIR}
k=${SLURM_ARRAY_TASK_ID:?run this as a Slurm array job (sbatch --array=1-N)}
n=${SLURM_ARRAY_TASK_COUNT:?run this as a Slurm array job (sbatch --array=1-N)}
if [ "${SLURM_ARRAY_TASK_MIN:-1}" != 1 ]; then
  echo "montecarlo-array.sh: the array must be 1-N (got min ${SLURM_ARRAY_TASK_MIN})" >&2
  exit 2
fi
# give every core of the allocation to the shard
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-${RAYON_NUM_THREADS:-}}
exec "${RSMC:-rsmc}" montecarlo "$study" --shard "$k/$n" --out "$out/shard-$k"
