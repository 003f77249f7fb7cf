#!/usr/bin/env bash
# Runs the critic/actor-step benchmark binary twice: (a) glibc malloc as shipped, (b) glibc malloc
# told to keep freed memory (GLIBC_TUNABLES applies to a whole process, so ours is measured in
# both processes and every ratio is quoted within one process). The binary must be built with
# -DQWR_BENCH_PEERS=ON (scripts/setup.sh --bench-peers installs libtorch). One thread
# everywhere; OpenBLAS (libtorch's BLAS) picks its own kernels for this CPU, as it does for users
# who do not set OPENBLAS_CORETYPE.
#   scripts/bench_peers.sh BUILD_DIR [extra Google Benchmark flags...]
set -euo pipefail
if [ $# -lt 1 ]; then
  echo "usage: scripts/bench_peers.sh BUILD_DIR [benchmark flags...]" >&2
  exit 2
fi
bin="$1/bench/critic_step_benchmark"
shift
if [ ! -x "$bin" ]; then
  echo "bench_peers.sh: $bin not found (build the critic_step_benchmark target)" >&2
  exit 2
fi
cache="$1/CMakeCache.txt"
if ! grep -qx 'QWR_BENCH_PEERS:BOOL=ON' "$cache" 2> /dev/null; then
  echo "bench_peers.sh: $1 is not configured with -DQWR_BENCH_PEERS=ON (see $cache): its" \
    "critic_step_benchmark has no libtorch peer" >&2
  exit 2
fi
filter='BM_(CriticStep|CriticTargets|ActorStep)/(ours|ours_bf16|libtorch)/|BM_BackendGemm/256x256x6144'
flags=(--benchmark_filter="$filter" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true)
tuned='glibc.malloc.mmap_threshold=268435456:glibc.malloc.trim_threshold=1073741824'
for mode in default tuned; do
  echo "== ($mode malloc) $(uptime)"
  if [ "$mode" = tuned ]; then
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 \
      GLIBC_TUNABLES="$tuned" nice -n 0 "$bin" "${flags[@]}" "$@"
  else
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE -u GLIBC_TUNABLES OPENBLAS_NUM_THREADS=1 \
      OMP_NUM_THREADS=1 nice -n 0 "$bin" "${flags[@]}" "$@"
  fi
done
echo "== done $(uptime)"
