#!/usr/bin/env bash
# Issue 21 items 3 and 4, end to end with the real binary:
#  - a sweep adopts a run started by hand: `qwr run --preset quick --steps 3000`, then
#    `qwr sweep quick.toml --only label=QWR-LSE --only env=Hopper --only seed=0` makes it a member
#    of sweep `quick` under label QWR-LSE (its own row keeps label qwr-quick), and
#    `qwr report --sweep quick` finds it there; a second sweep adopts it under its own label;
#  - stale cells: the test rewrites the run's `results_version=` in its provenance. As older code
#    stored it (one number, 2) the run is stale: `--dry-run` says stale, `qwr verify` and a hand
#    `qwr run` refuse it, a plain sweep reports and skips it, reports label it apart; another
#    suite's version does not make it stale, its algorithm's does. `--rerun-stale` archives its
#    rows (never deleted), retrains it to the same numbers, reports show the archive apart, and
#    `qwr db merge` carries membership and archives.
# Usage: adopt_stale.sh QWR_BINARY SOURCE_DIR
set -euo pipefail
qwr="$(realpath "${1:?usage: adopt_stale.sh QWR_BINARY SOURCE_DIR}")"
src="$(realpath "${2:?usage: adopt_stale.sh QWR_BINARY SOURCE_DIR}")"
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" adopt_stale
need sqlite3 "the sqlite3 CLI"
cd "$tmp"
db="$tmp/runs.sqlite"
q() { sqlite3 "$db" "$1"; }
only=(--only label=QWR-LSE --only env=Hopper --only seed=0)
# the demo sweep at the hand run's budget (its cells and run ids are sweeps/quick.toml's)
sed 's/^budget = .*/budget = 3000/' "$src/sweeps/quick.toml" > quick.toml
sed -e 's/^name = .*/name = "quick-again"/' -e 's/^label = "QWR-LSE"/label = "QWR again"/' \
  quick.toml > quick-again.toml

# ---- item 4: adoption ----
"$qwr" run --preset quick --steps 3000 --db "$db" --quiet
id="$(q "select run_id from runs")"
[ "$(q "select label || ' ' || ifnull(sweep, 'none') from runs")" = "qwr-quick none" ] || fail "hand run row"
"$qwr" sweep quick.toml "${only[@]}" --db "$db" --dry-run | grep -q "$id.*done" || fail "dry run does not say done"
"$qwr" sweep quick.toml "${only[@]}" --db "$db" 2> sweep.err || fail "sweep: $(cat sweep.err)"
[ "$(q "select sweep || '|' || label from sweep_runs where run_id = '$id'")" = "quick|QWR-LSE" ] ||
  fail "the sweep did not adopt the hand run: $(q "select * from sweep_runs")"
[ "$(q "select label from runs")" = "qwr-quick" ] || fail "the run's own label changed"
"$qwr" report --db "$db" --sweep quick --out report > /dev/null || fail "report --sweep quick"
grep -q "^$id,qwr,QWR-LSE," report/runs.csv || fail "report --sweep quick lacks the run as QWR-LSE: $(cat report/runs.csv)"
"$qwr" sweep quick-again.toml "${only[@]/QWR-LSE/QWR again}" --db "$db" 2> /dev/null || fail "second sweep"
[ "$(q "select group_concat(sweep || ':' || label, ' ') from (select * from sweep_runs order by sweep)")" = "quick:QWR-LSE quick-again:QWR again" ] ||
  fail "two memberships: $(q "select * from sweep_runs")"

# ---- item 3: stale cells ----
evals_before="$(q "select group_concat(mean_return, ' ') from (select mean_return from evals order by env_steps)")"
set_version() {  # the first provenance line is results_version=
  q "update runs set provenance = 'results_version=$1' || substr(provenance, instr(provenance, char(10)))"
}
state() { "$qwr" sweep quick.toml "${only[@]}" --db "$db" --dry-run | grep "$id" | awk '{print $NF}'; }
set_version "core:3,qwr:3,mujoco:3,minatar:2"
[ "$(state)" = done ] || fail "another suite's version made the run stale: $(state)"
set_version "core:3,qwr:2,mujoco:3"
[ "$(state)" = stale ] || fail "its algorithm's version did not make the run stale: $(state)"
set_version 3
[ "$(state)" = done ] || fail "results_version=3 of older code is not every component at 3: $(state)"
set_version 2
[ "$(state)" = stale ] || fail "results_version=2 is not stale: $(state)"
set +e
"$qwr" verify --db "$db" "$id" > verify.out 2>&1
rc=$?
set -e
[ "$rc" = 2 ] || fail "verify of a stale run exited $rc: $(cat verify.out)"
grep -q "results versions core:2,qwr:2,mujoco:2" verify.out || fail "verify: $(cat verify.out)"
set +e
"$qwr" run --preset quick --steps 3000 --db "$db" --quiet > run.out 2>&1
rc=$?
set -e
[ "$rc" = 2 ] && grep -q -- "--rerun-stale" run.out || fail "a hand run of a stale run: exit $rc $(cat run.out)"
"$qwr" sweep quick.toml "${only[@]}" --db "$db" 2> sweep.err || fail "plain sweep: $(cat sweep.err)"
grep -q "1 stale cell.*skipped; pass --rerun-stale" sweep.err || fail "plain sweep: $(cat sweep.err)"
[ "$(q "select count(*) from evals")" = 3 ] && [ "$(q "select count(*) from archived_runs")" = 0 ] ||
  fail "a plain sweep touched the stale run"
"$qwr" report --db "$db" --sweep quick --out report > /dev/null
grep -q "^$id,qwr,QWR-LSE \[results v2\]," report/runs.csv || fail "stale run not labelled apart: $(cat report/runs.csv)"
# --rerun-stale: archived, retrained to the same numbers (nothing a run computes changed)
"$qwr" sweep quick.toml "${only[@]}" --db "$db" --rerun-stale 2> sweep.err || fail "rerun-stale: $(cat sweep.err)"
[ "$(q "select count(*) || ' ' || archive || ' ' || status from archived_runs")" = "1 core:2,qwr:2,mujoco:2 done" ] ||
  fail "archive: $(q "select run_id, archive, status from archived_runs")"
[ "$(q "select group_concat(mean_return, ' ') from (select mean_return from archived_evals order by env_steps)")" = "$evals_before" ] ||
  fail "the archived evaluations are not the stored ones"
[ "$(q "select group_concat(mean_return, ' ') from (select mean_return from evals order by env_steps)")" = "$evals_before" ] ||
  fail "the retrained run differs from the archived one"
[ "$(q "select status || ' ' || substr(provenance, 1, instr(provenance, char(10)) - 1) from runs")" = "done results_version=core:3,qwr:3,mujoco:3" ] ||
  fail "retrained run: $(q "select status, provenance from runs")"
ls "$db.checkpoints/$id.ckpt.stale" > /dev/null || fail "the stale checkpoint was not kept aside"
[ "$(state)" = done ] || fail "after --rerun-stale: $(state)"
"$qwr" report --db "$db" --sweep quick --out report > /dev/null
grep -q "^$id,qwr,QWR-LSE," report/runs.csv || fail "report lacks the retrained run"
grep -q "^\"$id@core:2,qwr:2,mujoco:2\",qwr,\"QWR-LSE \[results v2\] \[archived core:2,qwr:2,mujoco:2\]\"," report/runs.csv ||
  fail "report lacks the archive shown apart: $(cat report/runs.csv)"
# merge carries membership and archives
"$qwr" db merge "$db" --into merged.sqlite > /dev/null
[ "$(sqlite3 merged.sqlite "select count(*) from sweep_runs") $(sqlite3 merged.sqlite "select count(*) from archived_evals")" = "2 3" ] ||
  fail "merge lost membership or archives"
echo "adopt_stale: ok"
