#!/usr/bin/env bash
# End-to-end test of `qwr sweep` with the real binary on this machine:
#   1. a sweep file with an out-of-range override is refused at planning time (exit 2, file:line)
#      and writes nothing;
#   2. --dry-run lists every cell as todo;
#   3. a small sweep (random + qwr quick on ChainGrid, 2 seeds, tiny budgets, --jobs 2) is
#      SIGKILLed mid-way: no `qwr run` child survives it (PDEATHSIG: they checkpoint, exit 75);
#   4. the same command again finishes the sweep: every cell done exactly once, evals per run ==
#      iterations, PRAGMA integrity_check ok, --dry-run reports every cell done;
#   5. a cell that fails at run time (its checkpoint path is a folder) is retried, reported, and
#      makes the sweep exit 1 while the other cells complete.
#
# Usage: local_sweep.sh QWR_BINARY      (QWR_SWEEP_KEEP=1 keeps the temporary folder)
set -euo pipefail

qwr="$(realpath "${1:?usage: local_sweep.sh QWR_BINARY}")"
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" local_sweep
need sqlite3 "the sqlite3 CLI"
sweep_pid=""


# qwr processes working in our temporary folder
our_processes() {
  local p
  for p in /proc/[0-9]*; do
    [ "$(readlink "$p/exe" 2> /dev/null)" = "$qwr" ] || continue
    if tr '\0' ' ' < "$p/cmdline" 2> /dev/null | grep -qF "$tmp/"; then echo "${p#/proc/}"; fi
  done
}

cleanup() {
  local rc=$?
  set +e
  [ -n "$sweep_pid" ] && kill -KILL "$sweep_pid" 2> /dev/null
  for pid in $(our_processes); do kill -KILL "$pid" 2> /dev/null; done
  if [ "$rc" -ne 0 ]; then
    for log in "$tmp"/*.out "$tmp"/logs/*.log; do
      [ -f "$log" ] || continue
      echo "---- last lines of $log" >&2
      tail -n 15 "$log" >&2
    done
  fi
  if [ "${QWR_SWEEP_KEEP:-0}" = 1 ]; then echo "local_sweep: kept $tmp"; else rm -rf "$tmp"; fi
  exit "$rc"
}
trap cleanup EXIT

q() { sqlite3 -batch -noheader "$db" "$1"; }

# 1. planning errors exit 2, name the file and line, and write no database
cat > "$tmp/bad.toml" << 'EOF'
name = "bad"
envs = ["ChainGrid"]
seeds = 1
budget = 400

[[entry]]
label = "QWR"
algo = "qwr"
preset = "quick"
[entry.overrides]
gamma = 2.0
EOF
set +e
"$qwr" sweep "$tmp/bad.toml" --db "$tmp/bad.sqlite" > "$tmp/bad.out" 2>&1
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "an out-of-range override exited $rc, want 2: $(cat "$tmp/bad.out")"
grep -qF "$tmp/bad.toml:6:" "$tmp/bad.out" ||
  fail "the planning error does not name $tmp/bad.toml:6: $(cat "$tmp/bad.out")"
grep -q "gamma" "$tmp/bad.out" || fail "the planning error does not name 'gamma': $(cat "$tmp/bad.out")"
[ ! -e "$tmp/bad.sqlite" ] || fail "a refused sweep created its database"

# the sweep: 2 entries x 1 env x 2 seeds = 4 cells; qwr does 12 iterations of 250 steps (long
# enough that a cell seen mid-run is still running when the sweep is killed)
cat > "$tmp/sweep.toml" << 'EOF'
name = "local-e2e"
envs = ["ChainGrid"]
seeds = 2
budget = 3000

[[entry]]
label = "Random"
algo = "random"
preset = "quick"
[entry.overrides]
steps_per_iteration = 250

[[entry]]
label = "QWR"
algo = "qwr"
preset = "quick"
[entry.overrides]
steps_per_iteration = 250
n_critic_steps = 150
n_actor_steps = 150
hidden = "32,32"
EOF
db="$tmp/results.sqlite"
sweep=("$qwr" sweep "$tmp/sweep.toml" --db "$db" --jobs 2 --log-dir "$tmp/logs")
cells=4
iterations=12  # budget / steps_per_iteration, for every cell

# 2. a dry run writes nothing and lists every cell as todo
"${sweep[@]}" --dry-run > "$tmp/dry1.out"
[ "$(grep -c ' todo$' "$tmp/dry1.out")" -eq "$cells" ] || fail "dry run: want $cells todo cells"
[ ! -e "$db" ] || fail "--dry-run created the database"

# 3. SIGKILL the runner once a qwr cell has recorded an iteration (so its children are mid-run)
"${sweep[@]}" > "$tmp/run1.out" 2>&1 &
sweep_pid=$!
started=""
for _ in $(seq 600); do
  kill -0 "$sweep_pid" 2> /dev/null || break
  if [ -f "$db" ]; then
    started="$(q "SELECT count(*) FROM runs WHERE algo = 'qwr' AND status = 'running' AND iterations >= 1;" 2> /dev/null || true)"
    [ "${started:-0}" -ge 1 ] && break
  fi
  sleep 0.1
done
kill -0 "$sweep_pid" 2> /dev/null || fail "the sweep ended before it could be killed mid-way"
[ "${started:-0}" -ge 1 ] || fail "no qwr cell recorded an iteration within 60 s"
children="$(pgrep -P "$sweep_pid" | tr '\n' ' ')"
[ -n "$children" ] || fail "the running sweep has no child processes"
kill -KILL "$sweep_pid"
wait "$sweep_pid" 2> /dev/null || true
sweep_pid=""
for _ in $(seq 300); do
  [ -z "$(our_processes)" ] && break
  sleep 0.1
done
left="$(our_processes)"
[ -z "$left" ] || fail "processes survived the SIGKILLed sweep: $(for p in $left; do tr '\0' ' ' < /proc/$p/cmdline; echo; done)"
interrupted="$(q "SELECT count(*) FROM runs WHERE status = 'interrupted';")"
[ "$interrupted" -ge 1 ] || fail "no run was left interrupted by the children ($(q "SELECT run_id, status FROM runs;"))"

# 4. the same command finishes the sweep; every cell exactly once
"${sweep[@]}" > "$tmp/run2.out" 2>&1 || fail "the second sweep exited $?"
[ "$(q "SELECT count(*) FROM runs;")" -eq "$cells" ] || fail "want $cells runs: $(q "SELECT run_id, status FROM runs;")"
[ "$(q "SELECT count(*) FROM runs WHERE status = 'done' AND sweep = 'local-e2e' AND env_steps >= budget_steps;")" -eq "$cells" ] ||
  fail "not every run is done: $(q "SELECT run_id, status, env_steps FROM runs;")"
[ "$(q "SELECT count(*) FROM runs WHERE iterations = $iterations;")" -eq "$cells" ] ||
  fail "want $iterations iterations per run: $(q "SELECT run_id, iterations FROM runs;")"
mismatch="$(q "SELECT r.run_id FROM runs r WHERE (SELECT count(*) FROM evals e WHERE e.run_id = r.run_id) != r.iterations;")"
[ -z "$mismatch" ] || fail "runs whose eval count differs from their iterations: $mismatch"
dup="$(q "SELECT run_id, env_steps FROM evals GROUP BY run_id, env_steps HAVING count(*) > 1;")"
[ -z "$dup" ] || fail "duplicate evaluations: $dup"
[ "$(q "PRAGMA integrity_check;")" = ok ] || fail "integrity_check: $(q "PRAGMA integrity_check;")"
[ "$(q "SELECT count(*) FROM sweeps WHERE name = 'local-e2e';")" -eq 1 ] || fail "the sweep is not recorded"
"${sweep[@]}" --dry-run > "$tmp/dry2.out"
[ "$(grep -c ' done$' "$tmp/dry2.out")" -eq "$cells" ] || fail "dry run after the sweep: want $cells done cells"
# the dry-run ids are the ids `qwr run` stored
planned="$(awk '$1 ~ /^[0-9]+$/ {print $(NF-1)}' "$tmp/dry2.out" | sort | tr '\n' ' ')"
stored="$(q "SELECT run_id FROM runs ORDER BY run_id;" | tr '\n' ' ')"
[ "$planned" = "$stored" ] || fail "dry-run ids [$planned] differ from the stored ids [$stored]"
# a third run has nothing left to do
"${sweep[@]}" > "$tmp/run3.out" 2>&1 || fail "the third sweep exited $?"
grep -q "$cells already done, 0 to run" "$tmp/run3.out" || fail "the third sweep ran cells: $(cat "$tmp/run3.out")"

# 5. a run-time failure: cell 0's checkpoint path is a folder, so its `qwr run` exits 1
db2="$tmp/fail.sqlite"
run0="$(awk '$1 == "0" {print $(NF-1)}' "$tmp/dry2.out")"
mkdir -p "$tmp/ckpt/$run0.ckpt"
set +e
"$qwr" sweep "$tmp/sweep.toml" --db "$db2" --jobs 2 --retries 1 --log-dir "$tmp/logs2" \
  --checkpoint-dir "$tmp/ckpt" > "$tmp/fail.out" 2>&1
rc=$?
set -e
[ "$rc" -eq 1 ] || fail "a sweep with a failing cell exited $rc, want 1"
grep -q "failed: cell 0 " "$tmp/fail.out" || fail "the failing cell is not reported: $(cat "$tmp/fail.out")"
grep -q "attempt 1 of 2" "$tmp/fail.out" || fail "the failing cell was not retried"
[ "$(grep -c '^=== .* attempt ' "$tmp"/logs2/0-*.log)" -eq 2 ] || fail "want 2 attempts in cell 0's log"
db="$db2"
[ "$(q "SELECT count(*) FROM runs WHERE status = 'done';")" -eq $((cells - 1)) ] ||
  fail "the other cells did not complete: $(q "SELECT run_id, status FROM runs;")"
[ "$(q "SELECT status FROM runs WHERE run_id = '$run0';")" != done ] || fail "cell 0 is done"
echo "local_sweep: OK"
