#!/bin/bash
# One shard of a sweep per array task, on the CPU backend.
#   sbatch --array=0-63%16 examples/slurm/cpu.sbatch SPEC.toml RESULTS_DIR 64
# Resubmit what is missing:  sbatch --array=$(rotorsweep missing RESULTS_DIR) examples/slurm/cpu.sbatch SPEC.toml RESULTS_DIR 64
# The shard index comes from SLURM_ARRAY_TASK_ID; the shard count is the third argument and
# must equal the array's full size. Threads: SLURM_CPUS_PER_TASK.
#SBATCH --job-name=rotorsweep
#SBATCH --cpus-per-task=4
#SBATCH --output=rotorsweep-%A_%a.out
set -euo pipefail
spec=$1 out=$2 shards=$3
exec "${ROTORSWEEP:-rotorsweep}" sweep "$spec" --out "$out" --shards "$shards" --backend cpu
