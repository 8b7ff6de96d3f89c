#!/usr/bin/env bash
# scripts/setup.sh: install what is missing (Debian 12 packages only), configure and build.
#
#   scripts/setup.sh [--no-build] [--slurm] [--build-dir DIR]
#
# Idempotent: installs only missing packages (apt-get update only when a package is unknown or
# the package lists are empty), then configures a Release build in build/ and builds it.
# --slurm also installs the single-node Slurm used by the Slurm CI test (docs/slurm.md).
set -euo pipefail
cd "$(dirname "$0")/.."

build=1
slurm=0
build_dir=build
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) build=0 ;;
    --slurm) slurm=1 ;;
    --build-dir) build_dir="$2"; shift ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done

# Why each package is here: third_party/README.md.
packages=(
  build-essential cmake git
  libtorch-dev libopenblas0-pthread
  libyaml-cpp-dev libspdlog-dev libfmt-dev libcli11-dev nlohmann-json3-dev zlib1g-dev catch2
  python3 python3-numpy python3-scipy python3-matplotlib python3-yaml python3-statsmodels
  python3-pytest python3-torch
)
if [ "$slurm" = 1 ]; then
  packages+=(slurm-wlm slurmctld slurmd slurm-client munge)
fi

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup.sh: installing ${missing[*]}"
  sudo=""
  if [ "$(id -u)" != 0 ]; then
    command -v sudo >/dev/null || { echo "setup.sh: need root or sudo to install packages" >&2; exit 1; }
    sudo=sudo
  fi
  export DEBIAN_FRONTEND=noninteractive
  lists=$(find /var/lib/apt/lists -maxdepth 1 -name '*Packages*' 2>/dev/null | head -n 1)
  need_update=0
  [ -n "$lists" ] || need_update=1
  for p in "${missing[@]}"; do
    apt-cache show "$p" >/dev/null 2>&1 || need_update=1
  done
  if [ "$need_update" = 1 ]; then
    $sudo apt-get update -qq
  fi
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# LibTorch calls libblas.so.3: make sure the alternative points at OpenBLAS, not the reference
# BLAS (about 3.6x slower per DQN update; docs/performance.md).
blas=$(readlink -f /usr/lib/x86_64-linux-gnu/libblas.so.3 2>/dev/null || true)
case "$blas" in
  *openblas*) ;;
  *) echo "setup.sh: warning: libblas.so.3 resolves to '$blas', not OpenBLAS" >&2 ;;
esac

if [ "$build" = 1 ]; then
  jobs=$(nproc 2>/dev/null || echo 2)
  if [ ! -f "$build_dir/CMakeCache.txt" ]; then
    cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release >/dev/null
  fi
  cmake --build "$build_dir" -j "$jobs"
fi
