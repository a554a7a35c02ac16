#!/bin/bash
# One host with several GPUs, without a scheduler: GNU parallel runs one shard per GPU.
#   examples/slurm/parallel.sh SPEC.toml RESULTS_DIR 4
# Shard i uses adapter i (see `rotorsweep info`); rerunning skips the shards already complete,
# so the files, not parallel's joblog, decide what is left.
set -euo pipefail
spec=$1 out=$2 gpus=$3
seq 0 $((gpus - 1)) | parallel -j "$gpus" --line-buffer \
  "${ROTORSWEEP:-rotorsweep}" sweep "$spec" --out "$out" --shards "$gpus" --shard '{}/'"$gpus" --backend gpu --adapter '{}'
"${ROTORSWEEP:-rotorsweep}" merge "$out"
