#!/usr/bin/env bash
# The test suite, as CI runs it: set-up, then every test in release mode.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-debian.sh
cargo test --release
