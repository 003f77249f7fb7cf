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
  libgl-dev libopengl-dev libglx-dev libclang-rt-dev universal-ctags libwebp-dev libosmesa6-dev
)
# Node.js and npm for the copy-paste detector (below), unless the machine has its own npm
if ! command -v npm > /dev/null; then packages+=(nodejs npm); fi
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
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup.sh: all ${#packages[@]} packages present"
else
  export DEBIAN_FRONTEND=noninteractive
  echo "setup.sh: installing ${missing[*]}"
  # refresh the package lists when they are missing or older than a day
  if [ -z "$(find /var/lib/apt/lists -maxdepth 1 -name '*Packages*' -mtime -1 2>/dev/null | head -1)" ]; then
    $sudo apt-get update -q
  fi
  $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# jscpd, the copy-paste detector of tests/structure/structure_check.sh, at one pinned version
# from the npm registry into $QWR_TOOLS_DIR (default /usr/local/lib/qwr-tools), where CMake
# finds it
jscpd_version=5.4.2
tools="${QWR_TOOLS_DIR:-/usr/local/lib/qwr-tools}"
if ! grep -qs "\"version\": \"$jscpd_version\"" "$tools/node_modules/jscpd/package.json"; then
  echo "setup.sh: installing jscpd $jscpd_version into $tools"
  $sudo mkdir -p "$tools"
  $sudo npm install --prefix "$tools" --no-save --no-audit --no-fund --loglevel=error \
    "jscpd@$jscpd_version"
fi
"$tools/node_modules/.bin/jscpd" --version > /dev/null
