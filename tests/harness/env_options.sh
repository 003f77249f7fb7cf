#!/usr/bin/env bash
# Environment options (issue 24, item 6), end to end with the real binary: `qwr envs NAME` lists
# them; `--env-set` at a default leaves the run id what it was, a non-default value moves it and
# takes effect (Freeway episodes truncated at time_limit=50, in training and in `qwr verify`'s
# retraining from the stored settings); bad keys and values are refused with exit 2 naming the
# key, the environment and the valid keys or range; a sweep entry's env_overrides reach its
# cells and its runs.
# Usage: env_options.sh QWR_BINARY
set -euo pipefail
qwr="$(realpath "${1:?usage: env_options.sh QWR_BINARY}")"
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" env_options
need python3 python3
cd "$tmp"

# the run id of a dry run's start line ("run <id>: ...")
run_id() {
  "$qwr" run --dry-run --db "$tmp/none.sqlite" "$@" | sed -n '1s/^run \([0-9a-f]\{16\}\):.*/\1/p'
}

# `qwr envs NAME` lists each option with its type, default and range
"$qwr" envs Breakout > breakout.txt
grep -Eq '^  time_limit +int +2000 +\[1, 1000000\]: ' breakout.txt ||
  fail "qwr envs Breakout lists no time_limit: $(cat breakout.txt)"
grep -Eq '^  sticky_prob +double +0.1 +\[0, 1\]: ' breakout.txt ||
  fail "qwr envs Breakout lists no sticky_prob: $(cat breakout.txt)"
grep -Eq '^  ramping +bool +true +true\|false: ' breakout.txt ||
  fail "qwr envs Breakout lists no ramping: $(cat breakout.txt)"
"$qwr" envs HalfCheetah | grep -Eq '^  reset_noise_scale +double +0.1 +\[0, 1\]: ' ||
  fail "qwr envs HalfCheetah lists no reset_noise_scale of 0.1"
"$qwr" envs Hopper | grep -Eq '^  reset_noise_scale +double +0.005 +\[0, 1\]: ' ||
  fail "qwr envs Hopper lists no reset_noise_scale of 0.005"
"$qwr" envs PointMass | grep -q '^options: none$' || fail "qwr envs PointMass lists options"

# a default value is no option at all; another value is another run
base=(--algo random --env Freeway --preset paper --steps 300)
none="$(run_id "${base[@]}")"
[ -n "$none" ] || fail "no run id in the dry run"
[ "$(run_id "${base[@]}" --env-set time_limit=2000 --env-set sticky_prob=0.10)" = "$none" ] ||
  fail "default-valued --env-set changed the run id"
set50="$(run_id "${base[@]}" --env-set time_limit=50)"
[ "$set50" != "$none" ] || fail "--env-set time_limit=50 kept the run id"
[ "$(run_id "${base[@]}" --env-set time_limit=51)" != "$set50" ] || fail "50 and 51 are one run"
"$qwr" run --dry-run --db none.sqlite "${base[@]}" --env-set time_limit=50 |
  grep -q "settings not at their declared defaults: .*env.time_limit=50" ||
  fail "the start line does not show env.time_limit=50"

# refused with exit 2, naming the key, the environment and what is valid
expect_usage() {
  local what="$1"
  shift
  local code=0
  "$qwr" run --dry-run --db none.sqlite "$@" > out.txt 2> err.txt || code=$?
  [ "$code" = 2 ] || fail "$what: exit $code, not 2: $(cat err.txt)"
}
expect_usage "unknown key" "${base[@]}" --env-set time_limt=50
grep -q "unknown option of environment Freeway 'time_limt' (did you mean 'time_limit'?)" err.txt ||
  fail "unknown key: $(cat err.txt)"
grep -q "valid: sticky_prob, ramping, time_limit" err.txt || fail "no valid keys: $(cat err.txt)"
expect_usage "out of range" "${base[@]}" --env-set time_limit=0
grep -q "environment Freeway: parameter 'time_limit' = 0 is out of range \[1, 1000000\]" err.txt ||
  fail "out of range: $(cat err.txt)"
expect_usage "not a number" "${base[@]}" --env-set sticky_prob=often
grep -q "environment Freeway: parameter 'sticky_prob' expects a number in \[0, 1\]" err.txt ||
  fail "not a number: $(cat err.txt)"
expect_usage "not a bool" "${base[@]}" --env-set ramping=maybe
grep -q "parameter 'ramping' expects true|false, got 'maybe'" err.txt || fail "bool: $(cat err.txt)"
expect_usage "no options" --algo random --env PointMass --env-set time_limit=5
grep -q "PointMass has no options" err.txt || fail "toy env: $(cat err.txt)"
expect_usage "malformed" "${base[@]}" --env-set time_limit
grep -q "malformed assignment 'time_limit'" err.txt || fail "malformed: $(cat err.txt)"
expect_usage "an env option through --set" "${base[@]}" --set env.time_limit=50
grep -q "'env.time_limit' is an environment option: set it with --env-set" err.txt ||
  fail "--set env.time_limit: $(cat err.txt)"

# the option takes effect: Freeway never ends by itself before step 2501, so every training
# episode of time_limit=50 is truncated at exactly 50 steps
db="$tmp/results.sqlite"
"$qwr" run "${base[@]}" --env-set time_limit=50 --eval-episodes 1 --db "$db" --quiet
python3 - "$db" "$set50" << 'PY' || fail "the episodes of time_limit=50 are not 50 steps long"
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
(settings,) = con.execute("SELECT settings FROM runs WHERE run_id = ?", (sys.argv[2],)).fetchone()
assert "env.time_limit=50\n" in settings, settings
lengths = [l for (l,) in con.execute("SELECT length FROM episodes WHERE run_id = ?", (sys.argv[2],))]
assert len(lengths) == 6 and set(lengths) == {50}, lengths
PY
# verify retrains from the stored settings: the env it builds must be the same
"$qwr" verify "$set50" --db "$db" --iterations all --quiet > verify.txt ||
  fail "qwr verify of the time_limit=50 run: $(cat verify.txt)"
# an extension resumes from the checkpoint into the same env: its episodes are 50 steps too
"$qwr" run --algo random --env Freeway --preset paper --steps 600 --env-set time_limit=50 \
  --eval-episodes 1 --db "$db" --quiet
python3 - "$db" "$set50" << 'PY' || fail "the extension's episodes are not 50 steps long"
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
lengths = [l for (l,) in con.execute("SELECT length FROM episodes WHERE run_id = ?", (sys.argv[2],))]
assert len(lengths) == 12 and set(lengths) == {50}, lengths
PY

# a sweep entry's env_overrides: its cells carry them (run ids as --env-set's), its runs use them
cat > env.toml << 'TOML'
name = "env-options"
envs = ["Freeway"]
seeds = 1
budget = 300
[[entry]]
label = "plain"
algo = "random"
preset = "paper"
[[entry]]
label = "short"
algo = "random"
preset = "paper"
[entry.env_overrides]
time_limit = 50
TOML
"$qwr" sweep env.toml --db sweep.sqlite --dry-run > plan.txt
grep -q " plain .* $none " plan.txt || fail "the plain cell is not run $none: $(cat plan.txt)"
grep -q " short .* $set50 " plan.txt || fail "the short cell is not run $set50: $(cat plan.txt)"
"$qwr" sweep env.toml --db sweep.sqlite --jobs 1 > sweep.txt 2>&1 ||
  fail "the env-options sweep failed: $(cat sweep.txt)"
python3 - sweep.sqlite "$none" "$set50" << 'PY' || fail "the sweep's runs did not use their options"
import sqlite3, sys
con = sqlite3.connect(sys.argv[1])
def lengths(run):
    return [l for (l,) in con.execute("SELECT length FROM episodes WHERE run_id = ?", (run,))]
assert set(lengths(sys.argv[3])) == {50}, lengths(sys.argv[3])
assert lengths(sys.argv[2]) == [], lengths(sys.argv[2])  # 300 steps end no 2000-step episode
PY
cat > bad.toml << 'TOML'
name = "bad"
envs = ["Freeway"]
seeds = 1
budget = 300
[[entry]]
label = "bad"
algo = "random"
[entry.env_overrides]
time_limit = 0
TOML
code=0
"$qwr" sweep bad.toml --db sweep.sqlite --dry-run > out.txt 2> err.txt || code=$?
[ "$code" = 2 ] || fail "a bad env_overrides value: exit $code"
grep -q "entry 'bad' on Freeway: environment Freeway: parameter 'time_limit' = 0 is out of range" \
  err.txt || fail "a bad env_overrides value: $(cat err.txt)"
echo "env_options: ok"
