#!/bin/bash
# A rip sweep as a Slurm job array: one array task per shard, then one job that merges them.
#
#   sbatch --array=1-16 docs/cluster/sweep.sbatch
#   sbatch --dependency=afterok:<array job id> --wrap \
#     'rip sweep merge sweep-shards/* --out sweep-merged'
#
# Every task runs the same command with its own --shard K/N; the shards are deterministic slices,
# so the merged result is byte for byte what one machine running the whole sweep would write.
#SBATCH --job-name=rip-sweep
#SBATCH --cpus-per-task=8
#SBATCH --time=00:30:00
#SBATCH --output=sweep-shards/%a.log

set -euo pipefail
N=${SLURM_ARRAY_TASK_COUNT:?submit with --array=1-N}
K=${SLURM_ARRAY_TASK_ID:?submit with --array=1-N}
# rayon uses the CPUs Slurm gave the task.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
rip sweep examples/paper-rip-tuned.toml \
  --set pid.kp=0.5,1,2,4 --set pid.ki=0,5,10,20 --set pid.kd=0.02,0.05,0.1 \
  --seeds 1..50 --shard "$K/$N" --quiet --out "sweep-shards/$K"
