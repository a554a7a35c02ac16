#!/usr/bin/env bash
# The GPU measurements of the README's performance table, in one command (at most 8 minutes):
# `rotorsweep info`, the throughput workload at 10^4, 10^5 and 10^6 instances (f32, and f64
# where the adapter has it) and the 64 × 64 speed × kr chaos map, into one JSON file.
#
#   scripts/gpu-bench.sh [--quick] [--bin DIR] [--loader DIR] [--out FILE] [-- BENCH FLAGS…]
#
#   --quick       10^3 and 10^4 instances and a 16 × 16 map (CI runs this on lavapipe)
#   --bin DIR     use DIR/rotorsweep (e.g. a stripped copy on a machine without cargo);
#                 default: build it with cargo
#   --loader DIR  unpack the .deb files in DIR (a Vulkan loader, libvulkan1 …) to / first,
#                 when no libvulkan is installed (a machine that reaches no registry)
#   --out FILE    the JSON file (default gpu-bench.json)
# Flags after -- go to `rotorsweep bench` (e.g. --adapter 1, --backend cpu).
set -euo pipefail
cd "$(dirname "$0")/.."
quick=0 bin="" loader="" out=gpu-bench.json extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --bin) bin=$2; shift ;;
    --loader) loader=$2; shift ;;
    --out) out=$2; shift ;;
    --) shift; extra=("$@"); break ;;
    *) echo "gpu-bench: unknown flag $1 (see the header of $0)" >&2; exit 2 ;;
  esac
  shift
done
if [ -n "$loader" ] && ! ldconfig -p 2>/dev/null | grep -q libvulkan.so.1; then
  for f in "$loader"/*.deb; do dpkg -x "$f" /; done
  ldconfig
fi
if [ -z "$bin" ]; then
  cargo build --release --quiet
  bin=target/release
fi
rs="$bin/rotorsweep"
[ -x "$rs" ] || { echo "gpu-bench: no executable $rs" >&2; exit 1; }
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
  export XDG_RUNTIME_DIR="$(mktemp -d)"
fi
map=examples/chaos_map_speed_kr.toml
instances=1e4,1e5,1e6
if [ "$quick" = 1 ]; then
  instances=1e3,1e4
  map=$(mktemp --suffix=.toml)
  sed -e 's/num = 64/num = 16/g' -e 's/transient_revs = 100/transient_revs = 20/' \
      -e 's/sampled_revs = 150/sampled_revs = 20/' examples/chaos_map_speed_kr.toml > "$map"
fi
echo "== rotorsweep info"
"$rs" info
"$rs" info --json > "$out.info"
echo "== rotorsweep bench (instances $instances, map $map)"
timeout 480 "$rs" bench --instances "$instances" --precisions f32,f64 --map "$map" \
  --json "$out.bench" "${extra[@]}"
# One file: the adapters, then the measurements.
{ printf '{\n"info": '; cat "$out.info"; printf ',\n"bench": '; cat "$out.bench"; printf '\n}\n'; } > "$out"
rm -f "$out.info" "$out.bench"
[ "$quick" = 1 ] && rm -f "$map"
echo "gpu-bench: wrote $out"
