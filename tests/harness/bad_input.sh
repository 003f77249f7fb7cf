#!/usr/bin/env bash
# The smaller bad-input cases of issue 26, item 10, end to end with the real binary: what each
# one did before is in its comment. `qwr run --dry-run` escapes control and bidirectional
# characters in what it echoes; a resume with another --threads names the count to pass; a
# database in a read-only folder is called that (with root and setpriv only: root writes
# everywhere); a folder given as a sweep file is named as one; seeds -0 and 0 are one run; `qwr
# task --quiet` is quiet; the largest --steps is counted without overflow and a larger one refused.
# Usage: bad_input.sh QWR_BINARY
set -euo pipefail
qwr="$(realpath "${1:?usage: bad_input.sh QWR_BINARY}")"
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" bad_input
need sqlite3 "the sqlite3 CLI"
cd "$tmp"
export LC_ALL=C
run=(--algo random --env PointMass --preset quick --quiet)

# the run id of a dry run's start line ("run <id>: ...")
run_id() {
  "$qwr" run --dry-run --db "$tmp/none.sqlite" "$@" | sed -n '1s/^run \([0-9a-f]\{16\}\):.*/\1/p'
}
# runs `qwr ARGS...` expecting exit CODE; its stderr is left in err.txt, its stdout in out.txt
expect() {
  local code="$1" got=0
  shift
  "$qwr" "$@" > out.txt 2> err.txt || got=$?
  [ "$got" = "$code" ] || fail "qwr $*: exit $got, not $code: $(cat err.txt)"
}

# --dry-run: ESC, BEL, C1 CSI, and the RTL override and LTR isolate (U+202E, U+2066) of a label
# and a checkpoint folder were echoed raw (only bytes below 0x20 were escaped)
esc=$'\033' bel=$'\a' csi=$'\302\233' rtl=$'\342\200\256' lri=$'\342\201\246'
expect 0 run "${run[@]}" --dry-run --db "db${esc}[2J.sqlite" --label "L${rtl}R" \
  --checkpoint-dir "c${esc}]0;t${bel}${lri}${csi}d"
for raw in "$esc" "$bel" "$csi" "$rtl" "$lri"; do
  if grep -qF "$raw" out.txt; then fail "the dry run echoes a control character raw: $(od -c out.txt)"; fi
done
grep -qF 'label L\u202eR' out.txt || fail "no escaped label in the dry run: $(cat out.txt)"
grep -qF 'db\x1b[2J.sqlite' out.txt || fail "no escaped database path: $(cat out.txt)"
grep -qF 'c\x1b]0;t\x07\u2066\u009bd/' out.txt || fail "no escaped checkpoint: $(cat out.txt)"

# --threads: a resume with another count said "use a build with that backend (-DQWR_PORTABLE=ON
# is Eigen)"; it names the count to pass, and the run stays done at its budget
db="$tmp/threads.sqlite"
expect 0 run "${run[@]}" --db "$db" --steps 1000 --threads 2
expect 1 run "${run[@]}" --db "$db" --steps 2000
grep -q "checkpoint computed with 2 GEMM threads (backend '.* threads=2'), this run uses 1 " \
  err.txt || fail "the thread mismatch does not name the counts: $(cat err.txt)"
grep -qF "pass --threads 2 to \`qwr run\` to resume it" err.txt ||
  fail "the thread mismatch does not say what to pass: $(cat err.txt)"
if grep -q "QWR_PORTABLE" err.txt; then fail "a thread mismatch suggests a build: $(cat err.txt)"; fi
[ "$(sqlite3 "$db" "SELECT status || ' ' || budget_steps FROM runs")" = "done 1000" ] ||
  fail "the refused extension changed the run: $(sqlite3 "$db" 'SELECT * FROM runs')"
expect 0 run "${run[@]}" --db "$db" --steps 2000 --threads 2
[ "$(sqlite3 "$db" "SELECT status || ' ' || env_steps FROM runs")" = "done 2000" ] ||
  fail "--threads 2 did not extend the run"

# a read-only folder: was "not a usable qwr database (attempt to write a readonly database)" for
# a stored database and "cannot open: unable to open database file" for a new one
if [ "$(id -u)" = 0 ] && [ -x /usr/bin/setpriv ]; then
  chmod 755 "$tmp"
  mkdir ro
  expect 0 run "${run[@]}" --db ro/r.sqlite --steps 500
  chown 65534 ro/r.sqlite
  chmod 555 ro
  before="$(ls -la ro)"
  as_nobody=(/usr/bin/setpriv --reuid=65534 --regid=65534 --clear-groups)
  for target in ro/r.sqlite ro/new.sqlite; do
    code=0
    "${as_nobody[@]}" "$qwr" run "${run[@]}" --db "$target" --steps 1000 2> err.txt || code=$?
    [ "$code" = 1 ] || fail "run into $target in a read-only folder: exit $code: $(cat err.txt)"
    grep -qF "database $target: its folder $tmp/ro is read-only for this user" err.txt ||
      fail "run into $target: the read-only folder is not named: $(cat err.txt)"
    if grep -q "not a usable\|unable to open" err.txt; then fail "a raw SQLite error: $(cat err.txt)"; fi
  done
  code=0
  "${as_nobody[@]}" "$qwr" db merge --into ro/m.sqlite ro/r.sqlite 2> err.txt || code=$?
  [ "$code" = 1 ] && grep -qF "database ro/m.sqlite: its folder $tmp/ro is read-only" err.txt ||
    fail "merge into a read-only folder: exit $code: $(cat err.txt)"
  [ "$(ls -la ro)" = "$before" ] || fail "the read-only folder changed: $(ls -la ro)"
  chmod 755 ro
else
  echo "bad_input: not root or no setpriv: the read-only folder case is not exercised" >&2
fi

# a folder as the sweep file: was "d:1:1: sweep is missing key 'name'"
mkdir sweepdir
expect 2 sweep sweepdir --dry-run --db sweep.sqlite
grep -qF "sweep file 'sweepdir' is a folder" err.txt || fail "folder as sweep file: $(cat err.txt)"

# seeds -0 and 0 (already one run id: pinned): --seed, and a sweep file's seeds
zero="$(run_id "${run[@]}" --seed 0)"
[ -n "$zero" ] && [ "$(run_id "${run[@]}" --seed=-0)" = "$zero" ] && \
  [ "$(run_id "${run[@]}" --seed 00)" = "$zero" ] || fail "--seed -0, 00 and 0 are not one run"
cat > seeds.toml << 'TOML'
name = "seeds"
envs = ["PointMass"]
seeds = [-0, 1]
budget = 500
[[entry]]
label = "R"
algo = "random"
preset = "quick"
TOML
expect 0 sweep seeds.toml --dry-run --db sweep.sqlite
grep -Eq "^ +0 +R +PointMass +0 +500 +$zero +todo$" out.txt ||
  fail "a sweep's seed -0 is not the run of --seed 0 ($zero): $(cat out.txt)"
sed -i 's/seeds = \[-0, 1\]/seeds = [0, -0]/' seeds.toml
expect 2 sweep seeds.toml --dry-run --db sweep.sqlite
grep -qF "seed 0 is listed twice in 'seeds'" err.txt || fail "seeds 0 and -0: $(cat err.txt)"

# qwr task --quiet: was refused ("The following argument was not expected: --quiet")
sed -i 's/seeds = \[0, -0\]/seeds = [0]/' seeds.toml
expect 0 sweep seeds.toml --db sweep.sqlite --slurm slurm
expect 0 task --manifest slurm/manifest --index 0 --db slurm/shard-q.sqlite --quiet
[ ! -s err.txt ] || fail "qwr task --quiet printed: $(cat err.txt)"
[ "$(sqlite3 slurm/shard-q.sqlite "SELECT status FROM runs WHERE run_id = '$zero'")" = done ] ||
  fail "qwr task --quiet did not train its cell"
expect 0 task --manifest slurm/manifest --index 0 --db slurm/shard-loud.sqlite \
  --checkpoint-dir loud-checkpoints
grep -q " | iter 1/1 | 500/500 steps | " err.txt || fail "qwr task without --quiet: $(cat err.txt)"

# the largest --steps: was "in -18446744073709550 iterations of 500"; a dry run and a training
# stopped at its --stop-at deadline count its iterations right, a larger one is refused
big=9223372036854775807
expect 0 run "${run[@]}" --dry-run --db huge.sqlite --steps "$big"
grep -qF "budget $big env steps in 18446744073709552 iterations of 500" out.txt ||
  fail "the largest --steps: $(cat out.txt)"
grep -q "expected time [0-9]*h for 18446744073709552 iterations left" out.txt ||
  fail "the expected time of the largest --steps: $(cat out.txt)"
loud=(--algo random --env PointMass --preset quick)
expect 75 run "${loud[@]}" --db huge.sqlite --steps "$big" --stop-at "$(($(date +%s) + 4))"
grep -qF " | iter 1/18446744073709552 | 500/$big steps | " err.txt ||
  fail "the progress line of the largest --steps: $(cat err.txt)"
[ "$(sqlite3 huge.sqlite "SELECT status || ' ' || budget_steps FROM runs")" = "interrupted $big" ] ||
  fail "the stopped run of the largest --steps: $(sqlite3 huge.sqlite 'SELECT * FROM runs')"
for steps in 9223372036854775808 1e30; do
  expect 2 run "${run[@]}" --dry-run --db huge.sqlite --steps "$steps"
  grep -qF -- "--steps $steps is out of range [1, $big]" err.txt || fail "--steps $steps: $(cat err.txt)"
done
echo "bad_input: ok"
