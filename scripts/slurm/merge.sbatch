#!/usr/bin/env bash
# The job after a shard array (scripts/slurm/submit makes it depend on the array with afterok):
# joins WORK/shards/0 ... WORK/shards/N-1 into OUT with `simple merge`, byte for byte the files
# of a single-machine run.
#   sbatch --dependency=afterok:ARRAY ... merge.sbatch WORK N OUT
#SBATCH --job-name=simple-merge
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
work=${1:?usage: merge.sbatch WORK N OUT}
n=${2:?usage: merge.sbatch WORK N OUT}
out=${3:?usage: merge.sbatch WORK N OUT}
shards=()
for ((k = 0; k < n; k++)); do shards+=("$work/shards/$k"); done
echo "merge.sbatch: $n shards into $out, job ${SLURM_JOB_ID:-?} on $(hostname), $(date -u +%FT%TZ)"
exec "$work/bin/simple" merge "${shards[@]}" --out "$out"
