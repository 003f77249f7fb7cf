#!/usr/bin/env bash
# An entry without a preset (or with preset = "") runs the algorithm's declared defaults, as
# sweeps/spec.h promises, end to end with the real binary: the plan resolves it for an algorithm
# without a `paper` preset (awr), the child `qwr run` gets `--preset defaults` (not its own
# default, QWR's `paper`), and the stored runs have the planned ids and preset `defaults`.
# Usage: default_preset.sh QWR_BINARY
set -euo pipefail
qwr="$(realpath "${1:?usage: default_preset.sh QWR_BINARY}")"
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" default_preset
need sqlite3 "the sqlite3 CLI"

cat > "$tmp/sweep.toml" << 'TOML'
name = "defaults-e2e"
envs = ["ChainGrid"]
seeds = 1
budget = 200

[[entry]]
label = "AWR"
algo = "awr"
[entry.overrides]
steps_per_iteration = 100
critic_steps = 5
actor_steps = 5
batch_size = 16
hidden = "8"

[[entry]]
label = "QWR"
algo = "qwr"
preset = ""
[entry.overrides]
steps_per_iteration = 100
n_critic_steps = 5
n_actor_steps = 5
batch_size = 16
hidden = "8"
TOML
db="$tmp/r.sqlite"
"$qwr" sweep "$tmp/sweep.toml" --db "$db" --dry-run > "$tmp/dry.out" 2>&1 ||
  fail "the dry run failed: $(cat "$tmp/dry.out")"
"$qwr" sweep "$tmp/sweep.toml" --db "$db" --jobs 1 --log-dir "$tmp/logs" > "$tmp/run.out" 2>&1 ||
  fail "the sweep failed: $(cat "$tmp/run.out")"

q() { sqlite3 -batch -noheader "$db" "$1"; }
[ "$(q "SELECT count(*) FROM runs WHERE status = 'done' AND preset = 'defaults'")" = 2 ] ||
  fail "want 2 done runs with preset 'defaults': $(q 'SELECT algo, preset, status FROM runs')"
while IFS='|' read -r run_id algo; do
  grep -qE " $run_id +done" <("$qwr" sweep "$tmp/sweep.toml" --db "$db" --dry-run) ||
    fail "stored $algo run $run_id is not a planned cell listed as done"
done < <(q "SELECT run_id, algo FROM runs")
# the qwr run is the declared defaults, not qwr's paper preset
want="$("$qwr" run --algo qwr --env ChainGrid --preset defaults --set steps_per_iteration=100 \
  --set n_critic_steps=5 --set n_actor_steps=5 --set batch_size=16 --set hidden=8 --steps 200 \
  --db "$tmp/one.sqlite" --quiet > /dev/null 2>&1 &&
  sqlite3 -batch -noheader "$tmp/one.sqlite" 'SELECT run_id FROM runs')"
[ "$(q "SELECT run_id FROM runs WHERE algo = 'qwr'")" = "$want" ] ||
  fail "the qwr cell is not qwr run --preset defaults"
echo "default_preset: both entries ran their algorithm's defaults"
