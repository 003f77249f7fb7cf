#!/usr/bin/env bash
# Kill-at-random-moment test over `qwr sweep` (issue 13): a sweep SIGKILLed twice at random
# moments (sometimes the runner alone, whose children then checkpoint and stop; sometimes the
# runner and every child at once), then rerun until it is complete, must leave every table
# equal to the tables of the same sweep run without interruption, in the same place.
#
# Compared: every column of every table except those that name a time, a host, a pid or
# provenance:
#   runs:            lease_host, lease_pid, lease_heartbeat, provenance, created, started,
#                    finished, wall_seconds, cpu_seconds
#   iterations:      wall_seconds, cpu_seconds, recorded
#   evals:           wall_seconds
#   iteration_stats: the value of the time/* keys (they are wall-clock measurements)
#   episodes:        (none)
#   sweeps:          created
# Doubles are compared with 17 significant digits (exact for IEEE doubles).
#
# Usage: killed_sweep_tables.sh QWR_BINARY   ($QWR_TEST_KILL_SEED replays a failure's moments)
set -euo pipefail

qwr="$(realpath "${1:?usage: killed_sweep_tables.sh QWR_BINARY}")"
command -v sqlite3 > /dev/null || { echo "killed_sweep: FAILED: the sqlite3 CLI is missing" >&2; exit 1; }
tmp="$(mktemp -d /tmp/qwr-killed-sweep.XXXXXX)"
seed="${QWR_TEST_KILL_SEED:-$(od -An -N2 -tu2 /dev/urandom | tr -d ' ')}"
RANDOM="$seed"
echo "killed_sweep: QWR_TEST_KILL_SEED=$seed"
sweep_pid=""

fail() {
  echo "killed_sweep: FAILED (QWR_TEST_KILL_SEED=$seed): $*" >&2
  exit 1
}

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
    for log in "$tmp"/*.out "$tmp"/work/results.sqlite.logs/*/*.log; do
      [ -f "$log" ] || continue
      echo "---- last lines of $log" >&2
      tail -n 15 "$log" >&2
    done
  fi
  if [ "${QWR_SWEEP_KEEP:-0}" = 1 ]; then echo "killed_sweep: kept $tmp"; else rm -rf "$tmp"; fi
  exit "$rc"
}
trap cleanup EXIT

# 2 entries x 1 env x 2 seeds = 4 cells of 5 iterations each
cat > "$tmp/sweep.toml" << 'TOML'
name = "killed"
envs = ["ChainGrid"]
seeds = 2
budget = 1250

[[entry]]
label = "QWR"
algo = "qwr"
preset = "quick"
[entry.overrides]
steps_per_iteration = 250
n_critic_steps = 120
n_actor_steps = 120
hidden = "32,32"

[[entry]]
label = "AWR"
algo = "awr"
preset = "quick"
[entry.overrides]
steps_per_iteration = 250
critic_steps = 60
actor_steps = 120
TOML
work="$tmp/work"
db="$work/results.sqlite"
sweep=("$qwr" sweep "$tmp/sweep.toml" --db "$db" --jobs 2)

# every table, without the columns listed above
dump() {
  sqlite3 -batch -noheader "$db" "
    SELECT 'runs', run_id, algo, preset, label, env, suite, seed, settings, budget_steps, status,
           message, env_steps, iterations, checkpoint_path, sweep FROM runs ORDER BY run_id;
    SELECT 'iterations', run_id, iteration, env_steps FROM iterations ORDER BY run_id, iteration;
    SELECT 'evals', run_id, iteration, env_steps, printf('%.17g', mean_return),
           printf('%.17g', std_return), episodes FROM evals ORDER BY run_id, env_steps;
    SELECT 'iteration_stats', run_id, iteration, env_steps, key,
           CASE WHEN key LIKE 'time/%' THEN '(time)' ELSE printf('%.17g', value) END
      FROM iteration_stats ORDER BY run_id, iteration, key;
    SELECT 'episodes', run_id, iteration, episode, env_steps, printf('%.17g', return), length
      FROM episodes ORDER BY run_id, episode;
    SELECT 'sweeps', name, file_path, spec FROM sweeps ORDER BY name;"
}

# the uninterrupted sweep
mkdir -p "$work"
start=$(date +%s%N)
"${sweep[@]}" > "$tmp/ref.out" 2>&1 || fail "the uninterrupted sweep exited $?: $(cat "$tmp/ref.out")"
duration_ms=$((($(date +%s%N) - start) / 1000000))
dump > "$tmp/ref.tables"
[ "$(grep -c '^evals|' "$tmp/ref.tables")" -eq 20 ] || fail "the reference sweep has no 20 evaluations"
rm -rf "$work"
mkdir -p "$work"

# two kills at random moments within the uninterrupted sweep's duration
for round in 1 2; do
  "${sweep[@]}" > "$tmp/killed$round.out" 2>&1 &
  sweep_pid=$!
  delay_ms=$((RANDOM % (duration_ms > 0 ? duration_ms : 1)))
  all=$((RANDOM % 2))
  echo "killed_sweep: round $round: SIGKILL after $delay_ms ms of $duration_ms, $([ $all = 1 ] && echo "runner and children" || echo "runner only")"
  sleep "$(printf '%d.%03d' $((delay_ms / 1000)) $((delay_ms % 1000)))"
  if [ "$all" = 1 ]; then
    for pid in $(our_processes); do kill -KILL "$pid" 2> /dev/null || true; done
  fi
  kill -KILL "$sweep_pid" 2> /dev/null || true
  wait "$sweep_pid" 2> /dev/null || true
  sweep_pid=""
  # the children of a runner killed alone checkpoint and stop
  for _ in $(seq 600); do
    [ -z "$(our_processes)" ] && break
    sleep 0.1
  done
  [ -z "$(our_processes)" ] || fail "qwr processes outlived the killed sweep"
done

# rerun until complete
for attempt in 1 2 3 4 5; do
  set +e
  "${sweep[@]}" > "$tmp/rerun$attempt.out" 2>&1
  rc=$?
  set -e
  [ "$rc" -eq 0 ] && break
  [ "$rc" -eq 75 ] || fail "rerun $attempt exited $rc: $(cat "$tmp/rerun$attempt.out")"
done
[ "$rc" -eq 0 ] || fail "the sweep did not complete in 5 reruns"
[ "$(sqlite3 "$db" "PRAGMA integrity_check;")" = ok ] || fail "integrity_check is not ok"
dump > "$tmp/killed.tables"
if ! diff "$tmp/ref.tables" "$tmp/killed.tables" > "$tmp/tables.diff"; then
  head -n 40 "$tmp/tables.diff" >&2
  fail "the tables of the killed sweep differ from the uninterrupted sweep's"
fi
echo "killed_sweep: OK ($(wc -l < "$tmp/ref.tables") rows equal)"
