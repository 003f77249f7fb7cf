#!/usr/bin/env bash
# The cost table of docs/results.md: one iteration of each Table-1 label on an env (default
# Hopper) at the paper presets, into a scratch database; prints CPU and wall seconds per label.
# Usage: scripts/label_costs.sh [QWR_BINARY] [DB] [ENV]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
qwr=${1:-$root/build/bin/qwr}
db=${2:-$(mktemp -d)/costs.sqlite}
env=${3:-Hopper}
run() { "$qwr" run --env "$env" --seed 0 --db "$db" --quiet "$@"; }
run --algo qwr --preset paper --label QWR-LSE --steps 1000
run --algo awr --preset trax --label AWR-trax --steps 1000
run --algo awr --preset matched --label AWR --steps 1000
run --algo awr --preset peng --label AWR-Peng --steps 2048
run --algo random --preset paper --label Random --steps 1000
echo "label|env steps|CPU seconds|wall seconds"
sqlite3 "$db" "select r.label, i.env_steps, round(i.cpu_seconds, 1), round(i.wall_seconds, 1)
               from runs r join iterations i using (run_id) order by r.label"
