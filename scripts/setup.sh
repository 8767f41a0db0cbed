#!/usr/bin/env bash
# Installs every Debian 12 package handtrack needs to build, test and run.
# Idempotent and non-interactive: packages already present are skipped.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git
  libeigen3-dev libopencv-dev libassimp-dev libopenexr-dev libtbb-dev
  libegl-dev libgl-dev libegl1-mesa-dev libegl-mesa0 libgl1-mesa-dri libhdf5-dev
  libcxxopts-dev libgtest-dev libbenchmark-dev libyaml-cpp-dev
  nlohmann-json3-dev libopenvdb-dev libboost-dev libmeshoptimizer-dev
  zlib1g-dev pybind11-dev python3-dev python3-numpy python3-h5py python3-matplotlib time
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
