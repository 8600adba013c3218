#!/bin/bash
# A Slurm job array running one sweep in 8 shards, one shard a task.
#   sbatch deploy/slurm-sweep.sbatch            (from the chimney checkout)
# then, when all tasks are done:
#   chimney merge out/alpha_mu --out out/alpha_mu
#SBATCH --job-name=chimney-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=out/slurm-%A_%a.log
set -euo pipefail
# chimney reads SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT to pick its shard.
./target/release/chimney batch worlds/sweeps/alpha_mu.toml --jobs "${SLURM_CPUS_PER_TASK:-1}" --out out/alpha_mu
