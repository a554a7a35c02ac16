#!/bin/bash
# Joins the shards once the array is done (afterany: a failed shard does not leave this
# pending; merge itself refuses an incomplete set and says which shards to resubmit).
#   job=$(sbatch --parsable --array=0-63 examples/slurm/cpu.sbatch SPEC.toml RESULTS_DIR 64)
#   sbatch --dependency=afterany:$job examples/slurm/merge.sbatch RESULTS_DIR
#SBATCH --job-name=rotorsweep-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=rotorsweep-merge-%j.out
set -euo pipefail
exec "${ROTORSWEEP:-rotorsweep}" merge "$1"
