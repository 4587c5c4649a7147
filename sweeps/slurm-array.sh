#!/usr/bin/env bash
# A sweep spread over a Slurm job array: array task I of N runs shard I/N into its own folder;
# a job that depends on the array merges the shards. Submit from the repository root:
#   sbatch --array=1-8 sweeps/slurm-array.sh sweeps/every-solver.toml results/my-sweep
#   sbatch --dependency=afterok:<array job id> --wrap \
#     'target/release/graspbench merge --out results/my-sweep/merged results/my-sweep/shard-*'
# A failed or preempted array task can simply be resubmitted: it resumes its shard.
#SBATCH --job-name=graspbench-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
config=${1:?usage: slurm-array.sh CONFIG.toml RESULTS_DIR}
results=${2:?usage: slurm-array.sh CONFIG.toml RESULTS_DIR}
i=${SLURM_ARRAY_TASK_ID:?run as a Slurm array job}
n=${SLURM_ARRAY_TASK_COUNT:?run as a Slurm array job}
out="$results/shard-$i"
resume=()
if [[ -f "$out/plan.json" ]]; then
  resume=(--resume)
fi
# Build once on the login node (cargo build --release -p grasp-workbench) so array tasks do not
# compile concurrently.
target/release/graspbench sweep "$config" --out "$out" --shard "$i/$n" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" "${resume[@]}"
