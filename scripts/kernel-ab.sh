#!/usr/bin/env bash
# The plain-sweep kernel of this checkout against another commit's (default f1fe015), side by
# side on the same adapters: builds that commit's `cargo bench --bench throughput` in a git
# worktree (its own target directory), then runs the two bench binaries alternately, RUNS
# times each (default 3), and prints every throughput line tagged `old` or `new`.
#
#   scripts/kernel-ab.sh [REV]   # RUNS=5, ROTORSWEEP_BENCH_INSTANCES=8192 apply; OLD_TARGET=DIR
#                                # builds the old one there (reuse a target of similar deps)
set -euo pipefail
rev=${1:-f1fe015}
runs=${RUNS:-3}
root=$(git rev-parse --show-toplevel)
work=${KERNEL_AB_DIR:-$root/target/kernel-ab}
mkdir -p "$work"
tree="$work/tree-$rev"
[ -d "$tree" ] || git -C "$root" worktree add --detach "$tree" "$rev" >/dev/null
# The bench executable of the checkout in $1, built into target directory $2.
bench_binary() {
    (cd "$1" && CARGO_TARGET_DIR="$2" cargo bench --bench throughput --no-run 2>&1) |
        sed -n 's/.*Executable benches\/throughput.rs (\(.*\))/\1/p' | tail -1
}
old=$(bench_binary "$tree" "${OLD_TARGET:-$work/target-$rev}")
new=$(bench_binary "$root" "${CARGO_TARGET_DIR:-$root/target}")
case $old in /*) ;; *) old="$tree/$old" ;; esac
case $new in /*) ;; *) new="$root/$new" ;; esac
echo "# old: $rev ($old)"
echo "# new: $(git -C "$root" rev-parse --short HEAD) ($new)"
for i in $(seq "$runs"); do
    for side in old new; do
        bin=${!side}
        "$bin" 2>/dev/null | sed "s/^/$side run=$i /"
    done
done
