#!/bin/bash
#SBATCH --job-name=workloop-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=workloop-sweep-%A_%a.out
#
# One shard of a sweep per array task. Usage (K shards, tasks 0..K-1):
#
#   sbatch --array=0-$((K-1)) scripts/slurm/sweep.sbatch SWEEP.toml SHARD_DIR K
#
# Shard i writes SHARD_DIR/shard-i.h5. A task that was killed or timed out resumes from its
# journal when resubmitted; resubmit exactly the unfinished shards with
#
#   sbatch --array=$(workloop missing SWEEP.toml SHARD_DIR --shard-count K) scripts/slurm/sweep.sbatch SWEEP.toml SHARD_DIR K
#
# Failed runs are recorded in the shard file and do not fail the task (--allow-failures), so
# an afterok merge job still runs. Threads per task follow --cpus-per-task. Set WORKLOOP to
# the binary if `workloop` is not on PATH.
set -euo pipefail
spec=${1:?usage: sweep.sbatch SWEEP.toml SHARD_DIR SHARD_COUNT}
dir=${2:?usage: sweep.sbatch SWEEP.toml SHARD_DIR SHARD_COUNT}
count=${3:?usage: sweep.sbatch SWEEP.toml SHARD_DIR SHARD_COUNT}
: "${SLURM_ARRAY_TASK_ID:?run this as an array job: sbatch --array=0-$((count - 1)) ...}"
mkdir -p "$dir"
exec "${WORKLOOP:-workloop}" sweep "$spec" -o "$dir/shard-$SLURM_ARRAY_TASK_ID.h5" \
  --shard-count "$count" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --resume --allow-failures --quiet
