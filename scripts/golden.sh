#!/usr/bin/env bash
# Fingerprints every results file of a small run of each kind (constant speed, series and λ,
# starts, offsets, continuation, ramps with casing, constant-speed casing, shards and merge,
# simulate, verify, plot, paper --quick), on the CPU backend and on a software GPU adapter.
# A refactoring that must not change behaviour prints the same fingerprints before and after:
#   scripts/golden.sh > before.txt; (change); scripts/golden.sh > after.txt; diff before.txt after.txt
# manifest.json, summary.json and verify.json are fingerprinted without the fields that differ
# from run to run (timings, run id, the manifest's own digest, the adapter's driver string).
set -euo pipefail
cd "$(dirname "$0")/.."
# ROTORSWEEP_GOLDEN_BIN runs another build (an earlier commit's); ROTORSWEEP_GOLDEN_KEEP keeps
# the results directories there for a closer look.
if [ -z "${ROTORSWEEP_GOLDEN_BIN:-}" ]; then cargo build --release --quiet; fi
bin="${ROTORSWEEP_GOLDEN_BIN:-$PWD/target/release/rotorsweep}"
if [ -n "${ROTORSWEEP_GOLDEN_KEEP:-}" ]; then
  work="$ROTORSWEEP_GOLDEN_KEEP"; rm -rf "$work"; mkdir -p "$work"
else
  work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
fi
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
  export XDG_RUNTIME_DIR="$work/xdg"; mkdir -m 0700 "$XDG_RUNTIME_DIR"
fi
gpu="${ROTORSWEEP_GOLDEN_GPU:-vulkan}"

spec() { cat > "$work/$1.toml"; }

spec constant <<'T'
preset = "paper_printed"
[axes]
speed = [500.0, 900.0, 1300.0, 1700.0]
kt = [2.5e6, 2.5e7]
kr = [0.0, 2.5e7]
[integration]
transient_revs = 30
sampled_revs = 20
T
spec cascade <<'T'
preset = "fig6e"
[axes]
speed = { start = 1200.0, stop = 1600.0, num = 5 }
[integration]
transient_revs = 20
sampled_revs = 30
[outputs]
series = true
series_samples_per_rev = 32
lyapunov = true
T
spec starts <<'T'
preset = "paper_literal_friction"
[axes]
speed = [1015.9, 1047.6]
kr = [4.06e7, 6.8e7]
kt = [2.5e7]
[initial]
samples = 4
seed = 1
disk_um = 60.0
disk_mm_s = 100.0
[integration]
transient_revs = 30
sampled_revs = 30
[outputs]
lyapunov = true
T
spec offsets <<'T'
[axes]
speed = [1000.0]
kr = [0.0, 2.5e7]
x0_um = [-20.0, 0.0, 20.0]
vy0_mm_s = [0.0, 50.0]
[integration]
transient_revs = 20
sampled_revs = 20
T
spec continuation <<'T'
preset = "paper_literal_friction"
[axes]
speed = { start = 1000.0, stop = 1300.0, num = 6 }
kr = [6.8e7]
kt = [2.5e7]
[continuation]
axis = "speed"
direction = "both"
[integration]
transient_revs = 20
sampled_revs = 20
[outputs]
lyapunov = true
T
spec ramp <<'T'
preset = "paper_printed"
[ramp]
from = 900.0
to = 1400.0
bin_width = 25.0
[axes]
ramp_rate = [2000.0, 5000.0]
kt = [2.5e7]
kr = [0.0, 2.5e7]
[integration]
steps_per_rev = 256
transient_revs = 10
[outputs]
series = true
series_samples_per_rev = 32
casing_acceleration = true
T
spec coast <<'T'
preset = "paper_printed"
[ramp]
from = 1400.0
to = 900.0
bin_width = 25.0
[axes]
ramp_rate = [4000.0]
kt = [2.5e7]
kr = [2.5e7]
[integration]
transient_revs = 10
[outputs]
series = true
series_samples_per_rev = 16
T
spec casing <<'T'
preset = "fig6b"
[axes]
speed = [1000.0, 1500.0]
[integration]
transient_revs = 20
sampled_revs = 16
[outputs]
series = true
series_samples_per_rev = 16
casing_acceleration = true
T

# Prints "sha256  relative path" for every file under $1 (JSON files normalised).
fingerprint() {
  (cd "$1" && find . -type f ! -name '.rotorsweep*' | LC_ALL=C sort | while read -r f; do
    case "$f" in
      *manifest.json|*summary.json|*verify.json|*claims.json|*sweep.json)
        python3 - "$f" <<'P' | sha256sum | sed "s|-\$|$2/${f#./}|";;
import json, sys
VOLATILE = {"timings", "run_id", "integrity", "driver", "elapsed_s", "wall_s", "seconds"}
def clean(v):
    if isinstance(v, dict):
        return {k: clean(x) for k, x in v.items() if k not in VOLATILE and not k.endswith("_s") or k in ("t_end_s", "sample_dt_s", "steady_from_s")}
    if isinstance(v, list):
        return [clean(x) for x in v]
    return v
print(json.dumps(clean(json.load(open(sys.argv[1]))), sort_keys=True))
P
      *claims.md) sed -E 's/, [0-9.]+ s\)/)/' "$f" | sha256sum | sed "s|-\$|$2/${f#./}|";;
      *) sha256sum "$f" | sed "s|  \./|  $2/|";;
    esac
  done)
}

run() { "$bin" "$@" >/dev/null 2>"$work/last.err" || { cat "$work/last.err" >&2; exit 1; }; }

for name in constant cascade starts offsets continuation ramp coast casing; do
  run sweep "$work/$name.toml" --out "$work/cpu-$name" --backend cpu
  fingerprint "$work/cpu-$name" "cpu/$name"
  run sweep "$work/$name.toml" --out "$work/gpu-$name" --backend gpu --gpu-backend "$gpu"
  fingerprint "$work/gpu-$name" "gpu/$name"
done
run sweep "$work/constant.toml" --out "$work/cpu64-constant" --backend cpu --precision f64
fingerprint "$work/cpu64-constant" "cpu64/constant"

# Shards and merge (the merged files must equal the single run's).
for s in 0 1 2; do
  run sweep "$work/starts.toml" --out "$work/shards" --backend cpu --shard "$s/3"
done
run merge "$work/shards"
fingerprint "$work/shards" "shards/starts"

# verify and plot on finished directories.
run verify "$work/cpu-constant" --samples 4
run verify "$work/cpu-starts" --samples 3
run verify "$work/cpu-ramp" --samples 2
fingerprint "$work/cpu-constant" "verify/constant" | grep verify.json
fingerprint "$work/cpu-starts" "verify/starts" | grep verify.json
fingerprint "$work/cpu-ramp" "verify/ramp" | grep verify.json
run plot "$work/cpu-ramp" --kind orbit --speeds 1000,1200
fingerprint "$work/cpu-ramp" "plot/ramp" | grep orbit

# simulate: constant speed on both methods, a ramp.
run simulate --rpm 3000 --t-end 0.3 --out "$work/sim-rkf45"
run simulate --speed 1500 --method rk4 --preset fig6e --t-end 0.2 --out "$work/sim-rk4"
run simulate --ramp-from 900 --ramp-to 1300 --ramp-rate 4000 --method rk4 --out "$work/sim-ramp"
for d in sim-rkf45 sim-rk4 sim-ramp; do fingerprint "$work/$d" "$d"; done

run paper --quick --out "$work/paper"
fingerprint "$work/paper" "paper"
