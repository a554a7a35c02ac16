#!/usr/bin/env bash
# The test suite, as CI runs it: set-up, then every test in release mode. The GPU tests run
# on both software adapters (Vulkan: lavapipe, GL: llvmpipe) and fail if either is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-debian.sh
export ROTORSWEEP_REQUIRE_GPU="${ROTORSWEEP_REQUIRE_GPU:-vulkan+f64,gl}"
# The report is rendered in headless Chromium (installed by the set-up) and must not be blank.
export ROTORSWEEP_REQUIRE_CHROMIUM="${ROTORSWEEP_REQUIRE_CHROMIUM:-1}"
# The real Slurm round trip needs root (it starts munged, slurmctld and slurmd on loopback).
if [ "$(id -u)" -eq 0 ]; then
  export ROTORSWEEP_REQUIRE_SLURM="${ROTORSWEEP_REQUIRE_SLURM:-1}"
fi
# lavapipe complains on stderr without a private runtime directory.
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
  export XDG_RUNTIME_DIR="$(mktemp -d)"
  chmod 0700 "$XDG_RUNTIME_DIR"
fi
# .cargo/config.toml builds for x86-64-v3 (AVX2, FMA); on an older x86 CPU build for baseline.
if [ "$(uname -m)" = x86_64 ] && ! { grep -qw avx2 /proc/cpuinfo && grep -qw fma /proc/cpuinfo; }; then
  export RUSTFLAGS="${RUSTFLAGS:--C target-cpu=x86-64}"
fi
cargo test --release
# The Python package (python/), in a fresh virtual environment, against the release build.
scripts/test-python.sh
