#!/usr/bin/env bash
# The Python package's tests in a fresh virtual environment: `pip install ./python[test]`,
# pytest against the release binary, then the worked example on a small grid.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
venv="$(mktemp -d)/venv"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check "./python[test]"
export ROTORSWEEP_BIN="$PWD/target/release/rotorsweep"
export MPLBACKEND=Agg
"$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
work="$(mktemp -d)"
"$venv/bin/python" examples/python/chaos_map.py --n 6 --backend cpu --out "$work/chaos_map" >/dev/null
test -s "$work/chaos_map/chaos_map.nc"
echo "python: package tests and examples/python/chaos_map.py passed"
rm -rf "$work" "$(dirname "$venv")"
