#!/usr/bin/env bash
# The main job: install dependencies, build, run the demo sweep (sweeps/quick.toml: QWR-LSE, AWR
# and Random on Hopper; the memorizing AWR, QWR-LSE and the behaviour policy on the two chains of
# the state-determines-action case; `quick` presets, 3 seeds, two cells at a time), then write
# the report with its verdict (degenerate_verdict.csv) and, in its Videos section, a clip of the
# median seed of QWR-LSE and of AWR on Hopper (`qwr report --videos`). Re-running continues where
# it stopped; finished cells are not repeated.
# Usage: scripts/demo.sh [out-dir]   (default: demo/)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/demo}"
build="$root/build-demo"
cd "$root"

bash scripts/setup.sh --browser
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DQWR_BUILD_TESTS=OFF -DQWR_BUILD_BENCH=OFF
cmake --build "$build" -j "$(nproc)" --target qwr
qwr="$build/bin/qwr"

mkdir -p "$out"
db="$out/results.sqlite"
start=$(date +%s)
status=0
"$qwr" sweep sweeps/quick.toml --jobs 2 --db "$db" || status=$?
sweep_seconds=$(( $(date +%s) - start ))
report_start=$(date +%s)
"$qwr" report --db "$db" --out "$out/report" --sweep quick --videos
report_seconds=$(( $(date +%s) - report_start ))
# the run of the report's QWR-LSE clip on Hopper (its median seed), for the `qwr video` line below
hopper_run="$(grep -m1 '^Hopper,QWR-LSE,' "$out/report/videos.csv" 2> /dev/null | cut -d, -f3 || true)"
"$qwr" db --db "$db" ls
echo
echo "state determines action (Theorem 1), $out/report/degenerate_verdict.csv:"
cut -d, -f1-7 "$out/report/degenerate_verdict.csv"
echo
echo "qwr sweep step: $sweep_seconds s with --jobs 2 on $(nproc) cores (load: $(cut -d' ' -f1-3 /proc/loadavg))"
echo "qwr report step (with its videos): $report_seconds s"
echo "demo finished in $(( $(date +%s) - start )) s after the build (sweep exit code $status)"
echo "  database:  $db   (qwr db --db $db ls | show RUN | export --csv DIR)"
echo "  report:    $out/report/index.html   (and report.md, CSVs, videos/ of the Hopper runs)"
echo "  a video:   $qwr video ${hopper_run:-RUN_ID} --db $db --out hopper.webp   (any browser plays it)"
echo "  cell logs: $db.logs/"
echo "  binary:    $qwr   (with its data in $build/share/qwr)"
echo "  to call it qwr:  export PATH=\"$build/bin:\$PATH\"   or install it:"
echo "                   cmake --install $build --prefix ~/.local   (puts bin/qwr and share/qwr there)"
exit "$status"
