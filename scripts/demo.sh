#!/usr/bin/env bash
# The main job: install dependencies, build, run the demo sweep (QWR-LSE, AWR and Random on
# Hopper and the continuous-start chain, `quick` presets, 2 seeds, two cells at a time), then
# write the report. Re-running continues where it stopped; finished cells are not repeated.
# Usage: scripts/demo.sh [out-dir]   (default: demo/)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/demo}"
build="$root/build-demo"
cd "$root"

bash scripts/setup.sh --browser
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DQWR_BUILD_TESTS=OFF -DQWR_BUILD_BENCH=OFF
cmake --build "$build" -j "$(nproc)" --target qwr
qwr="$build/harness/app/qwr"

mkdir -p "$out"
db="$out/results.sqlite"
start=$(date +%s)
status=0
"$qwr" sweep sweeps/quick.toml --jobs 2 --db "$db" || status=$?
"$qwr" report --db "$db" --out "$out/report" --sweep quick
"$qwr" db --db "$db" ls
echo
echo "demo finished in $(( $(date +%s) - start )) s (sweep exit code $status)"
echo "  database:  $db   (qwr db --db $db ls | show RUN | export --csv DIR)"
echo "  report:    $out/report/index.html   (and report.md, CSVs)"
echo "  cell logs: $db.logs/"
exit "$status"
