#!/usr/bin/env bash
# One task of a Slurm job array: runs shard K/N of a shardable `simple` subcommand (`reproduce`,
# later `sweep`) into WORK/shards/K. Submitted by scripts/slurm/submit, which makes the folders
# first (Slurm opens --output before this script runs) and sets --array, --cpus-per-task,
# --mem-per-cpu, --time and --output:
#   sbatch ... shard.sbatch SUBCOMMAND WORK N [ARGS...]
# N comes as an argument rather than from SLURM_ARRAY_TASK_COUNT, so that resubmitting only
# some tasks (--array=3,5) still runs shards 3/N and 5/N.
#
# Preemption: scancel, `scontrol requeue` and a preempting job send SIGTERM; `simple` keeps its
# finished fragments, removes its temporary files and exits at once (code 130). A requeued
# task starts again with the same index, and --resume runs only its missing units.
#SBATCH --job-name=simple-shard
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
sub=${1:?usage: shard.sbatch SUBCOMMAND WORK N [ARGS...]}
work=${2:?usage: shard.sbatch SUBCOMMAND WORK N [ARGS...]}
n=${3:?usage: shard.sbatch SUBCOMMAND WORK N [ARGS...]}
shift 3
k=${SLURM_ARRAY_TASK_ID:?run this as a job array (scripts/slurm/submit)}
cpus=${SLURM_CPUS_PER_TASK:?submit with --cpus-per-task (scripts/slurm/submit does)}
echo "shard.sbatch: simple $sub shard $k/$n, job ${SLURM_ARRAY_JOB_ID:-?}_$k on $(hostname)," \
  "$cpus CPUs, run $((${SLURM_RESTART_COUNT:-0} + 1)), $(date -u +%FT%TZ)"
# exec: the SIGTERM that Slurm sends to the task goes straight to `simple`.
exec "$work/bin/simple" "$sub" --shard "$k/$n" --jobs "$cpus" --resume --out "$work/shards/$k" "$@"
