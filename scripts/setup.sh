#!/usr/bin/env bash
# Installs every dependency of qwr from Debian packages. Idempotent and non-interactive; run as
# root (or with sudo available). Flags:
#   --bench-peers   also install libtorch + OpenBLAS for the optional benchmark peer, and BLIS
#                   and oneDNN for the GEMM backend benchmark
#   --slurm         also install slurm-wlm + munge for the Slurm integration test
#   --browser       also install chromium for the report rendering test
set -euo pipefail

# (a bare Debian root has none of them: MuJoCo's CMake package needs the OpenGL development
# files, clang's sanitizers and libFuzzer their runtimes; scripts/fresh-check.sh proves the list
# complete)
packages=(
  build-essential cmake ninja-build pkg-config git clang clang-format procps hostname ccache
  libeigen3-dev libmujoco-dev libqhull-dev libsqlite3-dev sqlite3 libfmt-dev catch2
  libbenchmark-dev libcli11-dev libtomlplusplus-dev python3 python3-numpy libxsmm-dev
  libgl-dev libopengl-dev libglx-dev libclang-rt-dev
)
for arg in "$@"; do
  case "$arg" in
    --bench-peers)
      # libtorch for the peer; the other GEMM candidates for bench/gemm_backend_benchmark
      packages+=(libtorch-dev libopenblas0-pthread libopenblas-dev libblis-dev libdnnl-dev) ;;
    --slurm) packages+=(slurm-wlm munge) ;;
    --browser) packages+=(chromium) ;;
    *) echo "setup.sh: unknown flag '$arg' (valid: --bench-peers, --slurm, --browser)" >&2; exit 2 ;;
  esac
done

# only the missing ones, so that a second run is a no-op
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup.sh: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
echo "setup.sh: installing ${missing[*]}"
# refresh the package lists when they are missing or older than a day
if [ -z "$(find /var/lib/apt/lists -maxdepth 1 -name '*Packages*' -mtime -1 2>/dev/null | head -1)" ]; then
  $sudo apt-get update -q
fi
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
