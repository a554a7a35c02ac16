#!/usr/bin/env bash
# Installs what rotorsweep's tests and main job need on Debian 12 (run as root, or with sudo).
# Idempotent: packages already present are left alone.
set -euo pipefail

packages=(
  # Software GPU adapters: Vulkan (lavapipe); GL (llvmpipe through EGL) for the GL backend.
  mesa-vulkan-drivers libvulkan1 libegl1 libegl-mesa0 libgl1-mesa-dri
  # A single-node Slurm cluster for the job-array round trip (scripts/slurm-local.sh).
  slurm-wlm munge
  # The Python package's tests, in a fresh virtual environment (scripts/test-python.sh).
  python3 python3-venv python3-pip
  # The report page rendered in a real browser (tests/report.rs), headless.
  chromium
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get -o DPkg::Lock::Timeout=300 update -qq
  $sudo apt-get -o DPkg::Lock::Timeout=300 install -y -qq --no-install-recommends "${missing[@]}"
fi
echo "setup: all packages present (${packages[*]})"
