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

cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DQWR_WERROR=ON -DQWR_BUILD_TESTS=ON \
  -DQWR_BUILD_BENCH=ON "${launcher[@]}"
cmake --build "$build" -j "$(nproc)"
step_done release-build
(cd "$build" && ctest --output-on-failure -j "$(nproc)")
step_done release-ctest

if [ "${QWR_SKIP_SANITIZERS:-0}" = 1 ]; then
  echo "test.sh: QWR_SKIP_SANITIZERS=1: no sanitizer build, no fuzzing"
  print_times
  exit 0
fi

# the sanitizer build: clang, Debug (assertions, line tables for the sanitizers' stack traces)
# at -O1 so that the training in the tests finishes in seconds; every object also carries
# libFuzzer's coverage hooks, so that the fuzz targets share the build. Only the libraries and
# the test executables it runs are built, in unity batches (far fewer compiler runs; nothing of
# the Release build's code changes), with Ninja, which keeps both cores busy to the end where
# Make's per-directory order left one idle for a quarter of the build. The long claims tests
# stay in the Release run only.
sanitize="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
# a sanitizer build folder made by an older test.sh with Make is reconfigured for Ninja
if [ -f "$asan_build/CMakeCache.txt" ] &&
  ! grep -qx "CMAKE_GENERATOR:INTERNAL=Ninja" "$asan_build/CMakeCache.txt"; then
  echo "test.sh: $asan_build was configured for another generator: configuring it for Ninja"
  rm -rf "$asan_build/CMakeCache.txt" "$asan_build/CMakeFiles"
fi
cmake -S . -B "$asan_build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS_DEBUG="-gline-tables-only -O1" \
  -DCMAKE_CXX_FLAGS="$sanitize -fsanitize=fuzzer-no-link" \
  -DCMAKE_EXE_LINKER_FLAGS="$sanitize" -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=16 \
  -DQWR_WERROR=ON -DQWR_BUILD_TESTS=ON -DQWR_BUILD_BENCH=OFF -DQWR_FUZZ=ON "${launcher[@]}"
unit_tests=(qwr core_tests db_tests sweeps_tests reports_tests nn_tests replay_tests qwr_tests
  awr_tests sac_tests ppo_tests harness_tests harness_unit_tests fuzz_sweep_spec fuzz_set
  fuzz_checkpoint)
# (the target list is read once: grep -q on a pipe would end cmake early, which pipefail fails)
targets="$(cmake --build "$asan_build" --target help)"
available=()
for t in "${unit_tests[@]}"; do
  # (Ninja lists "name: phony", Make "... name")
  if grep -qxE "(\.\.\. )?$t(: phony)?" <<< "$targets"; then available+=("$t"); fi
done
if [ ${#available[@]} -eq 0 ]; then
  echo "test.sh: none of the sanitizer build's test targets exist: ${unit_tests[*]}" >&2
  exit 1
fi
cmake --build "$asan_build" -j "$(nproc)" --target "${available[@]}"
step_done sanitizer-build
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# the unit test executables that were built, plus the fuzz regression replays
# (Catch2 cases register as "<executable>:<case name>")
regex="^($(printf '%s|' "${available[@]}" | sed 's/|$//')):|^fuzz: "
(cd "$asan_build" && ctest --output-on-failure -j "$(nproc)" -R "$regex" -LE 'slurm|claims')
step_done sanitizer-ctest

# fuzzing: each target from its regression inputs (the seed corpus) for a few seconds; a crash
# leaves its input in the artifacts folder, to be added to tests/fuzz/regressions/<target>/
for target in fuzz_sweep_spec fuzz_set fuzz_checkpoint; do
  corpus="$asan_build/fuzz-corpus/$target"
  artifacts="$asan_build/fuzz-artifacts/$target/"
  mkdir -p "$corpus" "$artifacts"
  cp -f tests/fuzz/regressions/"$target"/* "$corpus"/ 2> /dev/null || true
  if ! ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=0" "$asan_build/tests/fuzz/$target" \
    -max_total_time="$fuzz_seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$artifacts" "$corpus" > "$asan_build/fuzz-$target.log" 2>&1; then
    tail -n 60 "$asan_build/fuzz-$target.log" >&2
    echo "test.sh: fuzzing $target found a crash: $(ls "$artifacts"); add it to" \
      "tests/fuzz/regressions/$target/ and fix it" >&2
    exit 1
  fi
  grep -E "^stat::number_of_executed_units|^#[0-9]+ +DONE" "$asan_build/fuzz-$target.log" || true
done
step_done fuzzing
print_times
echo "test.sh: all tests passed (Release, ASan+UBSan Debug, ${fuzz_seconds} s of fuzzing per target)"
