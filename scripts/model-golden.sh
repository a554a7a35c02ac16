#!/usr/bin/env bash
# The paper's rotor as a model file against the hand-written model: each example spec swept
# twice on the CPU, as written (the hand-written model) and with
# `model = "models/chen2010.toml"` put in front (its presets and aliases kt, kr, … are the
# paper's names), in f64 and f32; instances.csv compared cell by cell (the columns both
# have: the hand-written model writes kt and kr even when they are not axes). Prints, per
# spec and precision, the classes that changed, the other text cells that differ, the
# largest relative difference of each number over the responses periodic both ways, and
# how far the others (tori and chaos, whose trajectories rounding separates) moved.
#
#   scripts/model-golden.sh                      the constant-speed examples
#   scripts/model-golden.sh examples/small.toml  some of them
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin="$PWD/target/release/rotorsweep"
model="$PWD/models/chen2010.toml"
specs=("$@")
[ ${#specs[@]} -gt 0 ] || specs=(examples/small.toml examples/speed_kt_kr.toml examples/map_kt_kr.toml examples/chaos_map_speed_kr.toml examples/cascade.toml)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for spec in "${specs[@]}"; do
  name="$(basename "$spec" .toml)"
  cp "$spec" "$work/$name-hand.toml"
  { echo "model = \"$model\""; cat "$spec"; } > "$work/$name-model.toml"
  for precision in f64 f32; do
    for variant in hand model; do
      "$bin" sweep "$work/$name-$variant.toml" --out "$work/$name-$variant-$precision" \
        --backend cpu --precision "$precision" 2> "$work/log" \
        || { cat "$work/log"; exit 1; }
      grep '^done' "$work/log" | sed "s/^/$name $variant $precision: /"
    done
    python3 - "$work/$name-hand-$precision/instances.csv" "$work/$name-model-$precision/instances.csv" "$name $precision" <<'PY'
import csv, math, statistics, sys
hand, model, label = sys.argv[1:]
a = list(csv.reader(open(hand)))
b = list(csv.reader(open(model)))
# The hand-written model writes kt and kr always; a model file its axes only.
extra = [c for c in a[0] if c not in b[0]]
assert set(extra) <= {"kt", "kr"} and all(c in a[0] for c in b[0]), f"{label}: {a[0]} {b[0]}"
keep = [a[0].index(c) for c in b[0]]
a = [[r[i] for i in keep] for r in a]
cls = a[0].index("class")
# Periodic responses (P<n> both ways) compare cell by cell; the others (tori, chaos) follow
# trajectories that rounding separates, so only how many differ and by how much typically.
worst, text, changes, other = {}, {}, [], []
for ra, rb in zip(a[1:], b[1:]):
    periodic = ra[cls].startswith("P") and rb[cls].startswith("P")
    if ra[cls] != rb[cls]:
        changes.append(f"{ra[0]}: {ra[cls]} -> {rb[cls]}")
    for name, x, y in zip(a[0], ra, rb):
        try:
            u, v = float(x), float(y)
        except ValueError:
            if x != y:
                text[name] = text.get(name, 0) + 1
            continue
        if math.isnan(u) and math.isnan(v):
            continue
        d = abs(u - v) / max(abs(u), abs(v), 1e-9)
        if periodic:
            worst[name] = max(worst.get(name, 0.0), d)
        elif name == "p2p_x_um":
            other.append(d)
rows = len(a) - 1
print(f"{label}: {rows} instances, {rows - len(other)} periodic both ways")
print(f"  class changes: {changes or 'none'}; other text cells that differ: {text or 'none'}")
print("  periodic, largest relative difference: " + (", ".join(f"{k} {v:.1e}" for k, v in worst.items() if v > 0) or "none"))
if other:
    print(f"  the other {len(other)}: p2p_x relative difference median {statistics.median(other):.1e}, largest {max(other):.1e}")
PY
  done
done
