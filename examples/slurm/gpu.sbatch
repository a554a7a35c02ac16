#!/bin/bash
# One shard of a sweep per array task, on the GPU Slurm allocated to the task.
#   sbatch --array=0-63%8 examples/slurm/gpu.sbatch SPEC.toml RESULTS_DIR 64
# wgpu's Vulkan backend ignores CUDA_VISIBLE_DEVICES, so the allocated GPU is mapped to its
# PCI bus id and passed as --adapter (rotorsweep info lists the ids it sees).
#SBATCH --job-name=rotorsweep-gpu
#SBATCH --gres=gpu:1
#SBATCH --cpus-per-task=2
#SBATCH --output=rotorsweep-%A_%a.out
set -euo pipefail
spec=$1 out=$2 shards=$3
gpu=${SLURM_JOB_GPUS:-${CUDA_VISIBLE_DEVICES:-0}}
gpu=${gpu%%,*}
adapter=()
if command -v nvidia-smi >/dev/null; then
  bus=$(nvidia-smi --query-gpu=pci.bus_id --format=csv,noheader -i "$gpu" | head -n 1)
  [ -n "$bus" ] && adapter=(--adapter "$bus")
fi
echo "shard ${SLURM_ARRAY_TASK_ID}/${shards} on GPU ${gpu} ${adapter[*]:-}"
exec "${ROTORSWEEP:-rotorsweep}" sweep "$spec" --out "$out" --shards "$shards" --backend gpu "${adapter[@]}"
