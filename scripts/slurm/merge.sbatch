#!/bin/bash
#SBATCH --job-name=workloop-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=workloop-merge-%j.out
#
# Merges the shards of a sweep once the array job is done. Usage:
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID --kill-on-invalid-dep=yes \
#       scripts/slurm/merge.sbatch SHARD_DIR OUT.h5 [--grid]
#
# `workloop merge` refuses (exit 2, one line) unless every run appears exactly once and all
# shards come from the same spec and base config.
set -euo pipefail
dir=${1:?usage: merge.sbatch SHARD_DIR OUT.h5 [MERGE OPTIONS]}
out=${2:?usage: merge.sbatch SHARD_DIR OUT.h5 [MERGE OPTIONS]}
shift 2
exec "${WORKLOOP:-workloop}" merge -o "$out" "$@" "$dir"/shard-*.h5
