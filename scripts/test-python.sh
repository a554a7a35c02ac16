#!/usr/bin/env bash
# The Python package tested as a user installs it, in fresh virtual environments, with no
# ROTORSWEEP_BIN and nothing of this checkout on PATH:
#  1. `pip install "./python[test]"`: maturin builds the rotorsweep command into the venv's
#     bin/ (reusing target/, or CARGO_TARGET_DIR when set); pytest; the README's one-line
#     sweep; `rotorsweep` on an activated venv's shell; the worked example.
#  2. `pip wheel ./python`, installed into a second venv with no Rust toolchain reachable: a
#     sweep, opened through xarray's engine.
set -euo pipefail
cd "$(dirname "$0")/.."
unset ROTORSWEEP_BIN
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# Sweeps without `out` keep their results in a temporary folder: this one.
export TMPDIR="$work"
quietly() { "$@" >"$work/log" 2>&1 || { cat "$work/log"; return 1; }; }

venv="$work/venv"
python3 -m venv "$venv"
quietly "$venv/bin/pip" install --disable-pip-version-check "./python[test]"
# The venv and the system's tools only: the command must be the one the package installed.
user_path="$venv/bin:/usr/local/bin:/usr/bin:/bin"
found="$(PATH="$user_path" command -v rotorsweep)"
[ "$found" = "$venv/bin/rotorsweep" ] || { echo "rotorsweep found at '$found', not in the venv" >&2; exit 1; }
PATH="$user_path" MPLBACKEND=Agg "$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
# The README's install check, word for word, and the command on an activated venv's shell.
quietly env PATH="$user_path" "$venv/bin/python" -c "import rotorsweep; rotorsweep.sweep({'axes': {'speed': [500.0, 900.0], 'kt': [2.5e7], 'kr': [0.0]}}, backend='cpu')"
quietly env -i HOME="$HOME" TMPDIR="$work" PATH=/usr/bin:/bin bash -c "source '$venv/bin/activate' && rotorsweep --version"
quietly env PATH="$user_path" "$venv/bin/python" examples/python/chaos_map.py --n 6 --backend cpu --out "$work/chaos_map"
test -s "$work/chaos_map/chaos_map.nc"

# The wheel, into a venv on a machine without Rust (no cargo, rustc or rustup reachable).
quietly "$venv/bin/pip" wheel --disable-pip-version-check --no-deps ./python -w "$work/dist"
bare="$work/bare"
python3 -m venv "$bare"
bare_env=(env -i HOME="$HOME" TMPDIR="$work" PATH="$bare/bin")
"${bare_env[@]}" /bin/bash -c '! command -v cargo && ! command -v rustc && ! command -v rustup' >/dev/null \
  || { echo "a Rust toolchain is reachable in the bare venv" >&2; exit 1; }
quietly "${bare_env[@]}" "$bare/bin/pip" install --disable-pip-version-check "$work"/dist/rotorsweep-*.whl
quietly "${bare_env[@]}" "$bare/bin/python" -c "
import xarray as xr, rotorsweep
ds = rotorsweep.sweep({'axes': {'speed': [500.0, 900.0], 'kt': [2.5e7], 'kr': [0.0]}}, backend='cpu', progress=False)
again = xr.open_dataset(ds.attrs['source'], engine='rotorsweep')
xr.testing.assert_identical(again, ds)
assert rotorsweep.find_binary() == '$bare/bin/rotorsweep', rotorsweep.find_binary()
"
echo "python: pip install ./python (the command built in), its tests, the example, and the wheel without Rust passed"
