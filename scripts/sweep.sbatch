#!/bin/bash
# One shard of a gaitlab sweep per task of a Slurm job array; each shard writes its own folder,
# and `gaitlab sweep merge` joins them.
#
#   sbatch --array=0-15 scripts/sweep.sbatch OUT push --scenario walk-in-place --directions 8
#   sbatch --dependency=afterok:JOBID --wrap "gaitlab sweep merge OUT/shard-* --out OUT"
#
# The shard is the array task (SLURM_ARRAY_TASK_ID less SLURM_ARRAY_TASK_MIN, of
# SLURM_ARRAY_TASK_COUNT), so --array must be contiguous; cells are deterministic, so the merged
# result is the single-process one whatever the array size. A resubmitted array resumes: the
# finished cells of each shard are kept. Set GAITLAB to the binary when it is not on PATH.
#SBATCH --job-name=gaitlab-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=gaitlab-sweep-%A_%a.log
set -euo pipefail
out=${1:?usage: sbatch --array=0-N scripts/sweep.sbatch OUT push|gait [options]}
kind=${2:?usage: sbatch --array=0-N scripts/sweep.sbatch OUT push|gait [options]}
shift 2
exec "${GAITLAB:-gaitlab}" sweep "$kind" "$@" \
    --out "$out/shard-${SLURM_ARRAY_TASK_ID:?not a job-array task}" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --resume
