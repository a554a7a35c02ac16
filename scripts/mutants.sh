#!/usr/bin/env bash
# Mutation testing (cargo-mutants) of the modules whose answers users rely on: the analysis
# (observables, classes, spectra, attractors, hysteresis, run-up bins), verify, a model
# file's element laws, statics and reading (rotor), the force laws of the model, the RK4
# stability guard, the refined map's selection, the instances (setup, twin, reference,
# observer), the results (columns, writer, reader, shards) and the partition of a run into
# batches. Each mutant is built with the incremental `mutants` profile and judged by the
# library's unit tests (.cargo/mutants.toml): about 7 s a mutant on a 2-core machine with
# nothing else running. docs/testing.md records the summary and explains every survivor.
#
#   scripts/mutants.sh                    every module, the summary table at the end
#   scripts/mutants.sh analysis guard     some of them
#   scripts/mutants.sh --in-diff REV      only the lines changed since REV (what CI runs)
#   scripts/mutants.sh --shard K/N guard  every N-th mutant from the K-th (a sample; with
#                                         --no-shuffle the same one each time)
#
# Outcomes land in target/mutants/MODULE/mutants.out; the exit status is non-zero when a
# mutant was missed (a timed-out one counts as noticed).
set -euo pipefail
cd "$(dirname "$0")/.."

diff_base=""
shard=""
while [ $# -gt 0 ]; do
  case "$1" in
    --in-diff) diff_base="${2:?--in-diff needs a revision}"; shift 2 ;;
    --shard) shard="${2:?--shard needs K/N}"; shift 2 ;;
    *) break ;;
  esac
done

# The cargo-mutants filters of each module (the globs are cargo-mutants' own).
order=(analysis verify rotor force-laws guard refine instance results partition)
filters() {
  case "$1" in
    analysis) args=(--file 'src/analysis/*.rs') ;;
    verify) args=(--file 'src/verify/*.rs') ;;
    rotor) args=(--file 'src/rotor/*.rs') ;;
    force-laws) args=(--file src/model/rhs.rs --re ' in (rub_force|rub_law|rub_gap|bearing_forces|stator_force)$') ;;
    guard) args=(--file src/plan/stability.rs) ;;
    refine) args=(--file src/plan/refine.rs) ;;
    instance) args=(--file 'src/instance/*.rs') ;;
    results) args=(--file 'src/results/*.rs') ;;
    partition) args=(--file src/runner/partition.rs) ;;
    *) echo "error: no module '$1' (one of: ${order[*]})" >&2; exit 2 ;;
  esac
}
modules=("$@")
[ ${#modules[@]} -gt 0 ] || modules=("${order[@]}")
for m in "${modules[@]}"; do filters "$m"; done

diff_file=""
if [ -n "$diff_base" ]; then
  if ! git rev-parse --verify -q "$diff_base^{commit}" >/dev/null; then
    echo "mutants: $diff_base is not in this checkout (a shallow clone?): no change to test"
    exit 0
  fi
  diff_file="$(mktemp)"
  git diff "$diff_base" -- src > "$diff_file"
  if [ ! -s "$diff_file" ]; then
    echo "mutants: no change to src/ since $diff_base"
    exit 0
  fi
fi

if ! command -v cargo-mutants >/dev/null; then
  cargo install --locked cargo-mutants@27.1.0
fi

status=0
summary=()
for m in "${modules[@]}"; do
  out="target/mutants/$m"
  # An earlier run's outcome files would be counted when this one finds no mutant to test.
  rm -rf "$out/mutants.out" "$out/mutants.out.old"
  mkdir -p "$out"
  filters "$m"
  [ -z "$diff_file" ] || args+=(--in-diff "$diff_file")
  [ -z "$shard" ] || args+=(--shard "$shard")
  set +e
  cargo mutants --no-shuffle --output "$out" "${args[@]}"
  rc=$?
  set -e
  # cargo-mutants exits 0 (all caught), 2 (some missed) or 3 (some timed out — then also
  # when some were missed: it said 3 with 7 missed). A timeout is a mutant the tests noticed
  # (it made them hang: `i += 1` turned into `i *= 1`); a missed one fails, counted from
  # missed.txt rather than read from the exit code.
  case $rc in 0|2|3) ;; *) echo "error: cargo mutants failed ($rc) on $m" >&2; exit $rc ;; esac
  count() {
    local f="$out/mutants.out/$1.txt"
    if [ -f "$f" ]; then grep -c . "$f" || true; else echo 0; fi
  }
  [ "$(count missed)" -eq 0 ] || status=1
  summary+=("$(printf '| %-10s | %6s | %6s | %8s | %7s |' "$m" "$(count caught)" "$(count missed)" "$(count unviable)" "$(count timeout)")")
done

echo
echo "| module     | caught | missed | unviable | timeout |"
echo "|------------|--------|--------|----------|---------|"
printf '%s\n' "${summary[@]}"
exit $status
