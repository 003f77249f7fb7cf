#!/usr/bin/env bash
# Installs dependencies, builds with warnings as errors, checks formatting and runs every test;
# then a Debug build with AddressSanitizer + UndefinedBehaviorSanitizer (clang) runs the unit
# tests, and a short libFuzzer run of the sweep file parser, the --set parser and the
# checkpoint reader (QWR_FUZZ_SECONDS each, default 20) looks for crashes.
# Usage: scripts/test.sh [build-dir]   (default: build-ci; the sanitizer build goes to
#        <build-dir>-asan). QWR_SKIP_SANITIZERS=1 runs the Release part only.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build-ci}"
asan_build="$build-asan"
fuzz_seconds="${QWR_FUZZ_SECONDS:-20}"
cd "$root"

# wall time of each step, printed at the end ("test.sh: time <step> <seconds> s")
times=()
step_start=$(date +%s)
step_done() {
  local now
  now=$(date +%s)
  times+=("$1 $((now - step_start))")
  step_start=$now
}
print_times() {
  local t total=0
  for t in "${times[@]}"; do
    echo "test.sh: time ${t% *} ${t##* } s"
    total=$((total + ${t##* }))
  done
  echo "test.sh: time total $total s (load: $(cut -d' ' -f1-3 /proc/loadavg))"
}
# the times so far also when a step fails
trap 'rc=$?; if [ "$rc" -ne 0 ]; then step_done failed-step; print_times; fi' EXIT

bash scripts/setup.sh --browser --slurm
step_done setup.sh

# formatting: every C++ source must match .clang-format
mapfile -t sources < <(git ls-files '*.cc' '*.h' 2>/dev/null || find . -name '*.cc' -o -name '*.h')
if [ ${#sources[@]} -gt 0 ]; then
  clang-format --dry-run --Werror "${sources[@]}"
fi
step_done clang-format

# a compiler cache, when there is one, makes a rebuild of unchanged sources free
launcher=()
if command -v ccache > /dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

# both builds use Ninja, which keeps both cores busy to the end (Make's per-directory order left
# one idle for a quarter of a build); a folder configured by an older test.sh for Make is
# reconfigured
ninja_folder() {
  if [ -f "$1/CMakeCache.txt" ] &&
    ! grep -qx "CMAKE_GENERATOR:INTERNAL=Ninja" "$1/CMakeCache.txt"; then
    echo "test.sh: $1 was configured for another generator: configuring it for Ninja"
    rm -rf "$1/CMakeCache.txt" "$1/CMakeFiles"
  fi
}
ninja_folder "$build"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DQWR_WERROR=ON -DQWR_BUILD_TESTS=ON \
  -DQWR_BUILD_BENCH=ON "${launcher[@]}"
cmake --build "$build" -j "$(nproc)"
step_done release-build
(cd "$build" && ctest --output-on-failure --no-tests=error -j "$(nproc)")
step_done release-ctest

if [ "${QWR_SKIP_SANITIZERS:-0}" = 1 ]; then
  echo "test.sh: QWR_SKIP_SANITIZERS=1: no sanitizer build, no fuzzing"
  print_times
  exit 0
fi

# the sanitizer build: clang, Debug (assertions, line tables for the sanitizers' stack traces)
# at -O1 so that the training in the tests finishes in seconds; every object also carries
# libFuzzer's coverage hooks (-DQWR_FUZZ=ON), so that the fuzz targets share the build. Only
# the libraries and the test executables it runs are built, in unity batches (far fewer
# compiler runs; nothing of the Release build's code changes). The long claims tests stay in
# the Release run only.
sanitize="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
ninja_folder "$asan_build"
cmake -S . -B "$asan_build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS_DEBUG="-gline-tables-only -O1" \
  -DCMAKE_CXX_FLAGS="$sanitize" \
  -DCMAKE_EXE_LINKER_FLAGS="$sanitize" -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=16 \
  -DQWR_WERROR=ON -DQWR_BUILD_TESTS=ON -DQWR_BUILD_BENCH=OFF -DQWR_FUZZ=ON "${launcher[@]}"
# the unit test executables marked SANITIZER in their CMakeLists.txt, the fuzz targets and qwr
cmake --build "$asan_build" -j "$(nproc)" --target sanitizer_tests
step_done sanitizer-build
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# their tests (label sanitizer), plus the fuzz regression replays (label fuzz)
(cd "$asan_build" &&
  ctest --output-on-failure --no-tests=error -j "$(nproc)" -L '^(sanitizer|fuzz)$')
step_done sanitizer-ctest

# fuzzing: the three targets at once (one core each would leave one idle for a third of the
# time), each from its regression inputs (the seed corpus) for QWR_FUZZ_SECONDS; a crash leaves
# its input in the artifacts folder, to be added to tests/fuzz/regressions/<target>/
fuzz_targets=(fuzz_sweep_spec fuzz_set fuzz_checkpoint)
pids=()
for target in "${fuzz_targets[@]}"; do
  corpus="$asan_build/fuzz-corpus/$target"
  artifacts="$asan_build/fuzz-artifacts/$target/"
  mkdir -p "$corpus" "$artifacts"
  cp -f tests/fuzz/regressions/"$target"/* "$corpus"/ 2> /dev/null || true
  ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=0" "$asan_build/tests/fuzz/$target" \
    -max_total_time="$fuzz_seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$artifacts" "$corpus" > "$asan_build/fuzz-$target.log" 2>&1 &
  pids+=($!)
done
crashed=()
for i in "${!fuzz_targets[@]}"; do
  target="${fuzz_targets[$i]}"
  if ! wait "${pids[$i]}"; then crashed+=("$target"); fi
  echo "$target: $(grep -E "^stat::number_of_executed_units" "$asan_build/fuzz-$target.log")"
done
for target in "${crashed[@]}"; do
  tail -n 60 "$asan_build/fuzz-$target.log" >&2
  echo "test.sh: fuzzing $target found a crash: $(ls "$asan_build/fuzz-artifacts/$target/");" \
    "add it to tests/fuzz/regressions/$target/ and fix it" >&2
done
if [ ${#crashed[@]} -gt 0 ]; then exit 1; fi
step_done fuzzing
print_times
echo "test.sh: all tests passed (Release, ASan+UBSan Debug, ${fuzz_seconds} s of fuzzing per target)"
