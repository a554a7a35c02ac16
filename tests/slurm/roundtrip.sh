#!/usr/bin/env bash
# A real Slurm round trip on a single-node cluster on loopback: a 4-shard array of a small
# sweep, one shard's output deleted and resubmitted through `missing`, a merge job, and a
# byte-for-byte comparison with a single-process run. Run as root:
#   tests/slurm/roundtrip.sh path/to/rotorsweep
set -euo pipefail
bin=$(realpath "$1")
repo=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
chmod 0755 "$work"
trap '"$repo"/scripts/slurm-local.sh stop >/dev/null; rm -rf "$work"' EXIT
"$repo"/scripts/slurm-local.sh start
cd "$work"
cat > spec.toml <<'SPEC'
[axes]
speed = [700.0, 1100.0, 1500.0, 1900.0]
kr = [0.0, 2.5e7, 1.25e8]
kt = [2.5e6, 2.5e7]
[integration]
steps_per_rev = 128
transient_revs = 20
sampled_revs = 20
[outputs]
series = true
series_samples_per_rev = 8
lyapunov = true
plots = false
SPEC
"$bin" sweep spec.toml --out single --backend cpu --threads 1
export ROTORSWEEP="$bin"
sbatch --wait --array=0-3 --cpus-per-task=1 --output="$work/array-%A_%a.out" \
  "$repo"/examples/slurm/cpu.sbatch spec.toml results 4 >/dev/null
[ -z "$("$bin" missing results)" ] || { echo "shards missing after the array"; cat array-*.out; exit 1; }
rm results/shard-0002-of-0004.bin
missing=$("$bin" missing results)
[ "$missing" = 2 ] || { echo "missing said '$missing', expected 2"; exit 1; }
sbatch --wait --array="$missing" --cpus-per-task=1 --output="$work/resubmit-%A_%a.out" \
  "$repo"/examples/slurm/cpu.sbatch spec.toml results 4 >/dev/null
[ -z "$("$bin" missing results)" ] || { echo "shard 2 still missing"; exit 1; }
sbatch --wait --output="$work/merge-%j.out" "$repo"/examples/slurm/merge.sbatch results >/dev/null
for f in instances.csv poincare.npy series.npy; do
  cmp "single/$f" "results/$f" || { echo "$f differs"; cat merge-*.out; exit 1; }
done
echo "slurm round trip: 4 shards, shard 2 resubmitted, merged output identical to one process"
