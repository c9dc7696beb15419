#!/usr/bin/env bash
# Runs `simple reproduce` as a Slurm job array: task K of N runs shard K/N into shards/K.
# Submit from the repository root after building (cargo build --release --bin simple):
#   jobid=$(sbatch --parsable --array=0-7 scripts/slurm/reproduce.sbatch)
#   sbatch --dependency=afterok:$jobid --wrap \
#     "target/release/simple merge shards/* --out results"
# The merged results/ are byte for byte those of a single-machine run with the same seed.
#SBATCH --job-name=simple-reproduce
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=00:30:00
#SBATCH --output=shards/slurm-%A_%a.out
set -euo pipefail
k=${SLURM_ARRAY_TASK_ID:?run this as a job array}
n=${SLURM_ARRAY_TASK_COUNT:?run this as a job array}
mkdir -p shards
exec target/release/simple reproduce --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --out "shards/$k" "$@"
