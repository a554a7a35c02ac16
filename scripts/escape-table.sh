#!/usr/bin/env bash
# The escape rate at 1047.6 rad/s, kt 2.5e7, kr 6.8e7, the printed friction sign (docs/model.md
# §11.2) at several run lengths and seeds, against a long run's hazard over the same
# revolutions; and the count of regular attractors at each. Prints a Markdown table and the
# misses of the 90 % intervals (Binomial(n, 0.1) allows at most the 95 % quantile).
#
#   scripts/escape-table.sh [SEEDS] [STARTS] [LONG_STARTS]   (defaults 10, 128, 1024)
#
# The long run (seed 1000, 1500 + 150 revolutions) gives the reference: its own escapes
# observed over the same revolutions as each shorter run (truncated at 100, censored at that
# run's until_rev), estimated the same way. Runs on the CPU backend.
set -euo pipefail
cd "$(dirname "$0")/.."
seeds="${1:-10}"
starts="${2:-128}"
long_starts="${3:-1024}"
cargo build --release --quiet
bin="$PWD/target/release/rotorsweep"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

spec() { # seed samples transient
  cat <<EOF
preset = "paper_literal_friction"
[axes]
speed = [1047.6]
kr = [6.8e7]
kt = [2.5e7]
[initial]
samples = $2
seed = $1
[integration]
transient_revs = $3
sampled_revs = 150
[outputs]
lyapunov = true
plots = false
EOF
}

run() { # name seed samples transient
  spec "$2" "$3" "$4" > "$work/$1.toml"
  "$bin" sweep "$work/$1.toml" --out "$work/$1" --backend cpu > /dev/null 2>&1
}

run long 1000 "$long_starts" 1500
for transient in 100 300 600 1000; do
  for seed in $(seq 1 "$seeds"); do
    run "t${transient}-s${seed}" "$seed" "$starts" "$transient"
  done
done

python3 - "$work" "$seeds" <<'EOF'
import csv, math, sys
from pathlib import Path

work, seeds = Path(sys.argv[1]), int(sys.argv[2])

def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))

def grouped_rate(k, n):
    return -math.log1p(-k / n) / 25 if k < n else math.inf

# The long run observed as each shorter run is: its starts at risk at 100, censored at c.
long = [int(r["chaotic_until_rev"]) for r in rows(work / "long" / "instances.csv")]
def reference(c):
    risk = [t for t in long if t > 100]
    k = sum(t <= c for t in risk)
    n = sum(math.ceil((min(t, c) - 100) / 25) for t in risk)
    s = lambda x: sum(t > x for t in long)
    return grouped_rate(k, n), math.log(s(100) / max(s(c), 1)) / (c - 100)

def binom_quantile(n, p, q):
    total = 0.0
    for x in range(n + 1):
        total += math.comb(n, x) * p**x * (1 - p) ** (n - x)
        if total >= q:
            return x
    return n

print("| transient | observed | reference κ (long run) | κ of each seed [1/rev] | intervals missing it | regular attractors |")
print("|---|---|---|---|---|---|")
all_misses = 0
for transient in (100, 300, 600, 1000):
    kappas, misses, regular, until = [], 0, [], None
    for seed in range(1, seeds + 1):
        out = work / f"t{transient}-s{seed}"
        (e,) = rows(out / "escapes.csv")
        until = int(e["until_rev"])
        ref, _ = reference(until)
        rate, lo, hi = (float(e[c]) for c in ("escape_rate_per_rev", "escape_rate_lo", "escape_rate_hi"))
        kappas.append(rate)
        misses += not (lo <= ref <= hi)
        regular.append(sum(a["kind"] == "regular" for a in rows(out / "attractors.csv")))
    ref, ratio = reference(until)
    all_misses += misses
    print(
        f"| {transient} | 100–{until} | {ref:.4f} (ln S ratio {ratio:.4f}) | "
        f"{', '.join(f'{k:.4f}' for k in kappas)} | {misses} of {seeds} "
        f"(allowed ≤ {binom_quantile(seeds, 0.1, 0.95)}) | {sorted(set(regular))} |"
    )
n = 4 * seeds
print(f"\nmisses in all: {all_misses} of {n} (Binomial({n}, 0.1) at 95 %: ≤ {binom_quantile(n, 0.1, 0.95)})")
EOF
