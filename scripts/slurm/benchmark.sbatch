#!/usr/bin/env bash
# One task of a Slurm job array running the benchmark's units (issue 31): shard K/N of
# `python -m simple_bimanual.benchmark run`, K from SLURM_ARRAY_TASK_ID. Run
# `scripts/benchmark plan` once on the login node first (it builds `simple` and prepares the
# lerobot venv, so that the tasks do not race to install it), then e.g.
#
#   sbatch --array=1-8 --cpus-per-task=2 --mem-per-cpu=2G --time=08:00:00 \
#     scripts/slurm/benchmark.sbatch 8 --stage 2
#
# from the repository's root. Units are resumable folders under the benchmark's WORK (a
# requeued or resubmitted task skips what is done); a unit whose inputs another shard makes is
# left for a later pass: submit the stage again, or run `scripts/benchmark` once the array
# is over, which also writes the report.
#SBATCH --job-name=simple-benchmark
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
n=${1:?usage: benchmark.sbatch N [ARGS of simple_bimanual.benchmark run...]}
shift
k=${SLURM_ARRAY_TASK_ID:?run this as a job array (sbatch --array=1-N)}
venv=${SIMPLE_LEROBOT_VENV:-$HOME/.cache/simple-bimanual/lerobot-0.6.1-py3.12}
export SIMPLE_BIN=${SIMPLE_BIN:-$PWD/target/release/simple}
echo "benchmark.sbatch: shard $k/$n on $(hostname), $(date -u +%FT%TZ)"
exec "$venv/bin/python" -m simple_bimanual.benchmark run --shard "$k/$n" \
  --jobs "${SLURM_CPUS_PER_TASK:-2}" "$@"
