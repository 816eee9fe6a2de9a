#!/usr/bin/env bash
# Installs the Debian 12 packages dsc needs, only those that are missing.
# Run as root (or with sudo available). Idempotent and quiet when nothing is missing.
set -euo pipefail
PKGS=(build-essential cmake ccache pkg-config
      libtorch-dev libopenblas-dev libeigen3-dev libnanoflann-dev libfaiss-dev
      libembree-dev libtbb-dev libcli11-dev nlohmann-json3-dev libspdlog-dev
      libcairo2-dev libgtest-dev libbenchmark-dev
      libopen3d-dev libceres-dev
      libbz2-dev liblz4-dev libzstd-dev libsqlite3-dev
      cyclonedds-dev cyclonedds-tools   # dsc ros2: ROS 2 over DDS (Eclipse Cyclone DDS, C API and idlc)
      clang libclang-rt-14-dev libomp-dev llvm-14   # clang, libFuzzer, its OpenMP, llvm-symbolizer: `make fuzz`
      pybind11-dev python3-dev python3-pytest   # Python bindings and their tests
      python3-numpy python3-rosbag python3-sensor-msgs python3-roslz4 python3-lz4 python3-zstandard)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
echo "dsc setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
