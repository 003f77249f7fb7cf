#!/usr/bin/env bash
# End-to-end test of scripts/campaign.sh and `qwr sweep --deadline` on a toy sweep, in a
# temporary QWR_CAMPAIGN_DIR, with the clock of the deadline driven by the test (QWR_CLOCK_FILE):
#   1. a deadline: a cell predicted not to fit is not started; a running cell stops at an
#      iteration boundary when the test moves the clock past the deadline (exit 75, status
#      interrupted, checkpoint written); the same sweep again resumes it, and its evaluations
#      equal those of an uninterrupted run bit for bit;
#   2. campaign.sh start runs the order's groups in the background with a private copy of the
#      binary, skipping the cell the committed results hold; a second start reports the first;
#      stop interrupts it cleanly (exit 75 in its log); a new start resumes and finishes; status
#      lists every cell done;
#   3. merge writes the finished cells as a new shard (not the committed one), rebuilds the
#      results database from every shard and the README's table; a second merge adds no shard.
# Only processes this test started are ever signalled.
# Usage: campaign_test.sh QWR_BINARY SOURCE_DIR   (QWR_CAMPAIGN_TEST_KEEP=1 keeps the folder)
set -euo pipefail
qwr="$(realpath "${1:?usage: campaign_test.sh QWR_BINARY SOURCE_DIR}")"
src="$(realpath "${2:?usage: campaign_test.sh QWR_BINARY SOURCE_DIR}")"
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" campaign_test
started=()

cleanup() {
  local rc=$?
  set +e
  # the campaign runner and its sweeps were started here: stop them by the folder's script
  QWR_CAMPAIGN_DIR="$tmp/campaign" bash "$src/scripts/campaign.sh" stop > /dev/null 2>&1
  for pid in "${started[@]}"; do kill -TERM "$pid" 2> /dev/null; done
  if [ "$rc" -ne 0 ]; then
    for log in "$tmp"/*.out "$tmp"/campaign/campaign.log; do
      [ -f "$log" ] && { echo "---- $log" >&2; tail -n 25 "$log" >&2; }
    done
  fi
  if [ "${QWR_CAMPAIGN_TEST_KEEP:-0}" = 1 ]; then echo "kept $tmp"; else rm -rf "$tmp"; fi
  exit "$rc"
}
trap cleanup EXIT

q() { sqlite3 -batch -noheader "$1" "$2"; }
# waits (polling, up to 120 s) until the sqlite query on the database prints a non-empty value
# other than 0
wait_for() {
  local db="$1" sql="$2" what="$3" i
  for i in $(seq 1 1200); do
    local v=""
    [ -f "$db" ] && v="$(q "$db" "$sql" 2> /dev/null || true)"
    if [ -n "$v" ] && [ "$v" != 0 ]; then return 0; fi
    sleep 0.1
  done
  fail "timed out waiting for $what"
}

# a toy sweep: 60 short QWR iterations per cell on ChainGrid, two seeds; and a random cell
cat > "$tmp/toy.toml" << 'EOF'
name = "toy"
envs = ["ChainGrid"]
seeds = 2
budget = 30000
[[entry]]
label = "Q"
algo = "qwr"
preset = "quick"
[entry.overrides]
n_critic_steps = 40
n_actor_steps = 40
[[entry]]
label = "R"
algo = "random"
preset = "quick"
EOF
printf 'Q,R ChainGrid\n' > "$tmp/order.txt"

# 1. the deadline, on the clock of the test
echo 1000000 > "$tmp/clock"
export QWR_CLOCK_FILE="$tmp/clock"
# nothing measured yet: the stated default (60 s per iteration) of 60 iterations does not fit 30m
"$qwr" sweep "$tmp/toy.toml" --only label=Q --only seed=0 --db "$tmp/d.sqlite" --deadline 30m \
  > "$tmp/unfit.out" 2>&1 && fail "a sweep with a cell that does not fit exited 0"
grep -q "predicted to take .* before the deadline: not started" "$tmp/unfit.out" ||
  fail "the unfit cell was not reported: $(cat "$tmp/unfit.out")"
[ "$(q "$tmp/d.sqlite" "select count(*) from iterations")" = 0 ] || fail "the unfit cell ran"
# 2 days fit; the test moves the clock past the deadline once an iteration is stored
"$qwr" sweep "$tmp/toy.toml" --only label=Q --only seed=0 --db "$tmp/d.sqlite" --deadline 2d \
  > "$tmp/deadline.out" 2>&1 &
sweep=$!
started+=("$sweep")
wait_for "$tmp/d.sqlite" "select count(*) from iterations" "the first iteration"
echo $((1000000 + 3 * 86400)) > "$tmp/clock"
rc=0
wait "$sweep" || rc=$?
[ "$rc" = 75 ] || fail "the sweep stopped by its deadline exited $rc, not 75"
stopped_at="$(q "$tmp/d.sqlite" "select iterations from runs")"
[ "$stopped_at" -ge 1 ] && [ "$stopped_at" -lt 60 ] || fail "stopped after $stopped_at iterations"
[ "$(q "$tmp/d.sqlite" "select status from runs")" = interrupted ] || fail "status is not interrupted"
q "$tmp/d.sqlite" "select message from runs" | grep -q "stopped at the deadline after iteration" ||
  fail "the message does not say the deadline stopped it"
grep -q "predicted .*, actual " "$tmp/deadline.out" || fail "no predicted against actual time"
ls "$tmp"/d.sqlite.checkpoints/*.ckpt > /dev/null || fail "no checkpoint"
unset QWR_CLOCK_FILE
"$qwr" sweep "$tmp/toy.toml" --only label=Q --only seed=0 --db "$tmp/d.sqlite" > "$tmp/resume.out" 2>&1 ||
  fail "the resumed sweep failed"
"$qwr" sweep "$tmp/toy.toml" --only label=Q --only seed=0 --db "$tmp/ref.sqlite" > "$tmp/ref.out" 2>&1 ||
  fail "the reference sweep failed"
evals="select env_steps, quote(mean_return), quote(std_return) from evals order by env_steps"
[ "$(q "$tmp/d.sqlite" "$evals")" = "$(q "$tmp/ref.sqlite" "$evals")" ] ||
  fail "the run resumed after its deadline differs from an uninterrupted run"
[ "$(q "$tmp/d.sqlite" "select count(*) from evals")" = 60 ] || fail "the resumed run has not 60 evals"

# 2. the campaign
export QWR_CAMPAIGN_DIR="$tmp/campaign" QWR_CAMPAIGN_BINARY="$qwr" QWR_CAMPAIGN_SWEEP="$tmp/toy.toml"
export QWR_CAMPAIGN_ORDER="$tmp/order.txt" QWR_CAMPAIGN_RESULTS="$tmp/results"
export QWR_CAMPAIGN_README="$tmp/README.md"
campaign() { bash "$src/scripts/campaign.sh" "$@"; }
db="$tmp/campaign/table1.sqlite"
# the committed results hold R seed 1 already (made with its own shard)
mkdir -p "$tmp/results/shards"
"$qwr" sweep "$tmp/toy.toml" --only label=R --only seed=1 --db "$tmp/results/shards/old.sqlite" \
  > "$tmp/old.out" 2>&1 || fail "the committed cell's sweep failed"
cp "$tmp/results/shards/old.sqlite" "$tmp/results/table1.sqlite"
printf 'intro\n<!-- table1:begin -->\nold\n<!-- table1:end -->\noutro\n' > "$QWR_CAMPAIGN_README"

campaign start > "$tmp/start1.out" 2>&1 || fail "start failed: $(cat "$tmp/start1.out")"
grep -q "a campaign is running in $QWR_CAMPAIGN_DIR" "$tmp/start1.out" || fail "start did not say it runs"
ls "$QWR_CAMPAIGN_DIR"/bin/qwr-* > /dev/null || fail "no private copy of the binary"
# the private copy carries its data (issue 24): it loads a MuJoCo model from its own folder
for copy in "$QWR_CAMPAIGN_DIR"/bin/qwr-*; do
  env -u QWR_DATA_DIR "$copy" envs Hopper > /dev/null 2> "$tmp/copy.err" ||
    fail "the private copy $copy does not find its data: $(cat "$tmp/copy.err")"
  [ -f "$(realpath "$copy" | xargs dirname)/../share/qwr/reference-results.csv" ] ||
    fail "no reference results beside the private copy"
done
campaign start > "$tmp/start2.out" 2>&1 || fail "a second start failed"
grep -q "a campaign is running in" "$tmp/start2.out" || fail "a second start did not report the first"
[ "$(pgrep -fc "$QWR_CAMPAIGN_DIR/bin/campaign-" || true)" -le 1 ] || fail "two runners"
wait_for "$db" "select count(*) from iterations" "the campaign's first iteration"
campaign stop > "$tmp/stop.out" 2>&1 || fail "stop failed"
grep -q "campaign stopped (exit 75)" "$QWR_CAMPAIGN_DIR/campaign.log" || fail "no clean stop in the log"
[ "$(q "$db" "select count(*) from runs where status = 'interrupted'")" = 1 ] ||
  fail "the stopped cell is not interrupted: $(q "$db" "select label, seed, status from runs")"
IFS='|' read -r stopped_label stopped_seed stopped_id < <(q "$db" "select label, seed, run_id from runs where status = 'interrupted'")
campaign status > "$tmp/status1.out" 2>&1 || fail "status failed"
grep -q "partial " "$tmp/status1.out" || fail "status does not show the partial cell"
grep -q "core-hours: " "$tmp/status1.out" || fail "status shows no core-hours"

campaign start > "$tmp/start3.out" 2>&1 || fail "the second start failed"
for i in $(seq 1 1200); do
  grep -q "campaign finished its order" "$QWR_CAMPAIGN_DIR/campaign.log" && break
  sleep 0.1
done
grep -q "campaign finished its order" "$QWR_CAMPAIGN_DIR/campaign.log" || fail "the campaign did not finish"
[ "$(q "$db" "select count(*) from runs where status = 'done'")" = 3 ] ||
  fail "not 3 cells done: $(q "$db" "select label, seed, status from runs")"
[ "$(q "$db" "select count(*) from runs where label = 'R' and seed = 1")" = 0 ] ||
  fail "the cell done in the committed results was run again"
# the interrupted cell resumed to the bits of an uninterrupted run of it
"$qwr" sweep "$tmp/toy.toml" --only "label=$stopped_label" --only "seed=$stopped_seed" \
  --db "$tmp/ref2.sqlite" > "$tmp/ref2.out" 2>&1 || fail "the second reference sweep failed"
of_stopped="select env_steps, quote(mean_return), quote(std_return) from evals where run_id = '$stopped_id' order by env_steps"
[ "$(q "$db" "$of_stopped")" = "$(q "$tmp/ref2.sqlite" "$of_stopped")" ] ||
  fail "the campaign's stopped and resumed cell ($stopped_label seed $stopped_seed) differs from an uninterrupted run"
campaign status > "$tmp/status2.out" 2>&1 || fail "status failed"
grep -q "4 cells, 4 done, 0 to run" "$tmp/status2.out" || fail "status: $(cat "$tmp/status2.out")"

# 3. merge: one new shard, the results rebuilt from every shard, the README's table
campaign merge > "$tmp/merge1.out" 2>&1 || fail "merge failed: $(cat "$tmp/merge1.out")"
shards=("$tmp"/results/shards/*.sqlite)
[ ${#shards[@]} = 2 ] || fail "not one new shard: ${shards[*]}"
new="$(ls "$tmp"/results/shards/*.sqlite | grep -v old.sqlite)"
case "$new" in */"$(hostname)-$(date +%F)".sqlite) ;; *) fail "shard name $new" ;; esac
[ "$(q "$new" "select count(*) from runs")" = 3 ] || fail "the shard does not hold the 3 new runs"
[ "$(q "$new" "select count(*) from runs where checkpoint_path != ''")" = 0 ] || fail "machine paths in the shard"
[ "$(q "$tmp/results/table1.sqlite" "select count(*) from runs where status = 'done'")" = 4 ] ||
  fail "the rebuilt results do not hold all 4 runs"
[ "$(q "$tmp/results/table1.sqlite" "PRAGMA journal_mode")" = delete ] || fail "results left in WAL"
[ -f "$tmp/results/table1/index.html" ] || fail "no report"
grep -q "^| ChainGrid | Q | 2 | " "$QWR_CAMPAIGN_README" || fail "README table: $(cat "$QWR_CAMPAIGN_README")"
grep -q "^outro$" "$QWR_CAMPAIGN_README" || fail "the README lost what follows its table"
before="$(md5sum "$new")"
campaign merge > "$tmp/merge2.out" 2>&1 || fail "the second merge failed"
grep -q "no finished run that the shards do not hold already" "$tmp/merge2.out" || fail "second merge wrote"
[ "$(ls "$tmp"/results/shards/*.sqlite | wc -l)" = 2 ] || fail "the second merge added a shard"
[ "$(md5sum "$new")" = "$before" ] || fail "a shard was rewritten"
echo "campaign_test: deadline, start/stop/resume, status and merge passed"
