#!/usr/bin/env bash
# What `cmake -S . -B build` builds must not depend on what else is installed. The default
# configuration is generated (configure only) with CMAKE_LIBRARY_PATH and CMAKE_INCLUDE_PATH
# pointing at empty stand-ins of the benchmark peers' libraries (libopenblas.so, libblis.so,
# libdnnl.so) and headers, which find_library and find_path would pick up; it fails if a
# generated link line or compile flag names one of them, or if the configure summary does not
# report the peers off.
# Usage: default_configuration.sh SOURCE_DIR [CMAKE]
set -euo pipefail
if [ $# -lt 1 ] || [ ! -f "$1/CMakeLists.txt" ]; then
  echo "usage: default_configuration.sh SOURCE_DIR [CMAKE] (SOURCE_DIR holds CMakeLists.txt)" >&2
  exit 2
fi
src="$(cd "$1" && pwd)"
cmake="${2:-cmake}"
work="$(mktemp -d "${TMPDIR:-/tmp}/qwr_default_config.XXXXXX")"
trap 'rm -rf "$work"' EXIT
stand="$work/peer-stand-ins"
mkdir -p "$stand/lib" "$stand/include/oneapi/dnnl"
for f in lib/libopenblas.so lib/libblis.so lib/libdnnl.so include/cblas.h include/blis.h \
  include/oneapi/dnnl/dnnl.hpp; do
  : > "$stand/$f"
done
paths=(-DCMAKE_LIBRARY_PATH="$stand/lib" -DCMAKE_INCLUDE_PATH="$stand/include")

# the stand-ins are what a search finds first (else this test could not fail)
mkdir -p "$work/probe"
cat > "$work/probe/CMakeLists.txt" << 'PROBE'
cmake_minimum_required(VERSION 3.22)
project(probe NONE)
find_library(P_OPENBLAS openblas)
find_library(P_BLIS blis)
find_library(P_DNNL dnnl)
find_path(P_CBLAS cblas.h)
find_path(P_DNNL_INC oneapi/dnnl/dnnl.hpp)
message(STATUS "probe: ${P_OPENBLAS} ${P_BLIS} ${P_DNNL} ${P_CBLAS} ${P_DNNL_INC}")
PROBE
probe="$("$cmake" -S "$work/probe" -B "$work/probe/build" "${paths[@]}" | grep '^-- probe: ')"
for want in lib/libopenblas.so lib/libblis.so lib/libdnnl.so include; do
  if ! grep -q "$stand/$want" <<< "$probe"; then
    echo "default_configuration.sh: the stand-in $stand/$want is not what CMake finds ($probe)" >&2
    exit 1
  fi
done

log="$work/configure.log"
if ! "$cmake" -S "$src" -B "$work/build" -G "Unix Makefiles" "${paths[@]}" > "$log" 2>&1; then
  cat "$log" >&2
  echo "default_configuration.sh: the default configuration failed" >&2
  exit 1
fi
failed=0
mapfile -t links < <(find "$work/build" -name link.txt)
if [ ${#links[@]} -lt 10 ]; then
  echo "default_configuration.sh: only ${#links[@]} link.txt files generated; expected every" \
    "executable of the default build" >&2
  failed=1
fi
# a link line or compile flags naming a stand-in, or a peer library by name
pattern="$stand|(lib|-l)(openblas|blis|dnnl)"
if grep -lE "$pattern" "${links[@]}" > "$work/named" 2> /dev/null; then
  while read -r f; do
    echo "default_configuration.sh: ${f#"$work/build/"} names a benchmark peer:" >&2
    grep -oE "[^ ]*($pattern)[^ ]*" "$f" | sort -u | sed 's/^/    /' >&2
  done < "$work/named"
  failed=1
fi
if find "$work/build" -name flags.make -exec grep -lE "$pattern|QWR_BENCH_HAVE_(OPENBLAS|BLIS|DNNL)" {} + \
  > "$work/flagged"; then
  sed 's/^/default_configuration.sh: compile flags name a benchmark peer: /' "$work/flagged" >&2
  failed=1
fi
summary="$(grep -E '^--   benchmark peers ' "$log" || true)"
if [ -z "$summary" ]; then
  echo "default_configuration.sh: the configure output has no '  benchmark peers' summary line" >&2
  failed=1
elif ! grep -qE '^--   benchmark peers +OFF ' <<< "$summary"; then
  echo "default_configuration.sh: the summary reports a peer on: $summary" >&2
  failed=1
fi
if [ "$failed" -ne 0 ]; then
  grep -E '^-- ' "$log" | tail -n 12 >&2
  exit 1
fi
echo "default configuration: ${#links[@]} link lines, none names a benchmark peer; $summary"
