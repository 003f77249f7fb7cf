#!/usr/bin/env bash
# Installs dependencies, builds with warnings as errors, checks formatting and runs every test.
# Usage: scripts/test.sh [build-dir]   (default: build-ci)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build-ci}"
cd "$root"

bash scripts/setup.sh --browser --slurm

# formatting: every C++ source must match .clang-format
mapfile -t sources < <(git ls-files '*.cc' '*.h' 2>/dev/null || find . -name '*.cc' -o -name '*.h')
if [ ${#sources[@]} -gt 0 ]; then
  clang-format --dry-run --Werror "${sources[@]}"
fi

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DQWR_WERROR=ON -DQWR_BUILD_TESTS=ON \
  -DQWR_BUILD_BENCH=ON
cmake --build "$build" -j "$(nproc)"
cd "$build"
ctest --output-on-failure -j "$(nproc)"
