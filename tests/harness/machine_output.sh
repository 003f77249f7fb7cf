#!/usr/bin/env bash
# Output for programs (issue 24, item 4), end to end with the real binary: `--json` on run, eval,
# db ls and db show is one JSON document on stdout whose fields match the database; `db ls` is
# sorted by label, env and seed, filters by env, label, status and sweep, and its label column
# fits the longest label; a unique run-id prefix works wherever a run id does; `db export
# --long` is one tidy CSV whose numbers are the stored ones.
# Usage: machine_output.sh QWR_BINARY
set -euo pipefail
qwr="$(realpath "${1:?usage: machine_output.sh QWR_BINARY}")"
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" machine_output
need python3 python3
db="$tmp/results.sqlite"
cd "$tmp"

# python3 -c CHECK FILE...: the check reads the files as sys.argv[1:] and fails by assertion
check() {
  local code="$1"
  shift
  python3 -c "import json, sys, csv
$code" "$@" || fail "check failed on $*: $code"
}

# three runs: two seeds of Random (seed 1 first, to see the sort) and one QWR with a long label
long_label="QWR-with-a-label-longer-than-the-old-column"
"$qwr" run --algo random --env ChainGrid --seed 1 --steps 1k --db "$db" --label Random --quiet
"$qwr" run --algo random --env ChainGrid --seed 0 --steps 1k --db "$db" --label Random --quiet
"$qwr" run --algo qwr --env ChainGrid --preset quick --set n_critic_steps=5 --set n_actor_steps=5 \
  --steps 1000 --db "$db" --label "$long_label" --json > run.json 2> run.err ||
  fail "qwr run --json failed: $(cat run.err)"
# stdout is the record alone; the start line and the progress stay on stderr
[ "$(wc -l < run.json)" = 1 ] || fail "qwr run --json printed more than one line: $(cat run.json)"
grep -q "^run .*: qwr preset quick on ChainGrid" run.err || fail "no start line on stderr"
check '
r = json.load(open(sys.argv[1]))
assert r["status"] == "done" and r["exit_code"] == 0, r
assert r["env_steps"] == 1000 and r["budget_steps"] == 1000 and r["iterations"] == 2, r
assert r["label"] == "'"$long_label"'" and r["env"] == "ChainGrid" and r["seed"] == 0, r
assert isinstance(r["last_eval"], float) or isinstance(r["last_eval"], int), r
assert len(r["run_id"]) == 16 and r["checkpoint"].endswith(r["run_id"] + ".ckpt"), r
assert r["database"] == "'"$db"'", r' run.json
id="$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["run_id"])' run.json)"

# a done run again: the same record, nothing trained
"$qwr" run --algo qwr --env ChainGrid --preset quick --set n_critic_steps=5 --set n_actor_steps=5 \
  --steps 1000 --db "$db" --label "$long_label" --json --quiet > again.json
check '
a, b = (json.load(open(f)) for f in sys.argv[1:])
assert a == b, (a, b)' run.json again.json
# a refused run: a record with the error and the exit code main returns
rc=0
"$qwr" run --algo nope --env ChainGrid --db "$db" --json > refused.json 2> refused.err || rc=$?
[ "$rc" = 2 ] || fail "a bad --algo with --json exited $rc, not 2"
grep -q "unknown algorithm 'nope'" refused.err || fail "the error did not reach stderr"
check '
r = json.load(open(sys.argv[1]))
assert r["exit_code"] == 2 and "nope" in r["error"], r' refused.json

# db ls --json: every run, sorted by label, env, seed; the filters
"$qwr" db ls --db "$db" --json > ls.json
check '
runs = json.load(open(sys.argv[1]))
keys = [(r["label"], r["env"], r["seed"]) for r in runs]
assert keys == [("'"$long_label"'", "ChainGrid", 0), ("Random", "ChainGrid", 0),
                ("Random", "ChainGrid", 1)], keys
assert all(r["status"] == "done" for r in runs), runs' ls.json
"$qwr" db ls --db "$db" --json --label Random --status done --env ChainGrid > random.json
check '
runs = json.load(open(sys.argv[1]))
assert [r["seed"] for r in runs] == [0, 1] and {r["label"] for r in runs} == {"Random"}, runs' \
  random.json
"$qwr" db ls --db "$db" --json --status failed > failed.json
check 'assert json.load(open(sys.argv[1])) == []' failed.json
for bad in "--status finished:did you mean 'failed'" "--env Hoper:did you mean 'Hopper'" \
  "--label random:did you mean 'Random'" "--sweep none:unknown sweep"; do
  flag="${bad%%:*}"
  want="${bad#*:}"
  rc=0
  # shellcheck disable=SC2086  # the flag and its value are two words
  "$qwr" db ls --db "$db" $flag > /dev/null 2> bad.err || rc=$?
  [ "$rc" = 2 ] || fail "db ls $flag exited $rc, not 2"
  grep -qF "$want" bad.err || fail "db ls $flag did not say '$want': $(cat bad.err)"
done
# --sweep: the members of a sweep under its labels
cat > sweep.toml << 'TOML'
name = "pair"
envs = ["ChainGrid"]
seeds = 1
budget = 1000

[[entry]]
label = "Uniform"
algo = "random"
preset = ""
[entry.overrides]
steps_per_iteration = 250
TOML
"$qwr" sweep sweep.toml --db "$db" > sweep.out 2>&1 || fail "the sweep failed: $(cat sweep.out)"
"$qwr" db ls --db "$db" --sweep pair --json > pair.json
check '
runs = json.load(open(sys.argv[1]))
assert [(r["label"], r["seed"]) for r in runs] == [("Uniform", 0)], runs' pair.json

# the text table: the label column is as wide as the longest label, and the env column starts
# at the same place on every line
"$qwr" db ls --db "$db" > ls.txt
python3 - ls.txt "$long_label" << 'PY' || fail "db ls columns: $(cat ls.txt)"
import sys
lines = open(sys.argv[1]).read().splitlines()
label = sys.argv[2]
header = lines[0]
env_at = header.index(" env ") + 1
assert env_at == 17 + len(label) + 1, (env_at, header)
for line in lines[1:]:
    assert line[env_at:].startswith("ChainGrid "), line
assert any(line[17:].startswith(label + " ") for line in lines[1:]), lines
PY

# a unique prefix wherever a run id goes: db show, eval, verify
prefix="${id:0:6}"
"$qwr" db show "$prefix" --db "$db" --json > show.json
check '
r = json.load(open(sys.argv[1]))
assert r["run_id"] == "'"$id"'", r
assert r["settings"]["n_critic_steps"] == "5" and r["settings"]["steps_per_iteration"] == "500", r
assert "results_version" in r["provenance"], r
assert [e["env_steps"] for e in r["evals"]] == [500, 1000], r
assert r["evals"][-1]["mean_return"] == r["last_eval"], r' show.json
"$qwr" db show "$prefix" --db "$db" | grep -q "^run $id$" || fail "db show PREFIX"
"$qwr" eval "$prefix" --db "$db" --episodes 3 --json > eval.json
check '
r = json.load(open(sys.argv[1]))
assert r["run_id"] == "'"$id"'" and r["episodes"] == 3 and r["env_steps"] == 1000, r
assert isinstance(r["mean_return"], (int, float)) and isinstance(r["std_return"], (int, float)), r
' eval.json
"$qwr" verify "$prefix" --db "$db" --iterations 1 --quiet > verify.out || fail "verify PREFIX"
rc=0
"$qwr" db show zzzz --db "$db" > /dev/null 2> missing.err || rc=$?
[ "$rc" = 2 ] && grep -q "no run 'zzzz'" missing.err || fail "db show of no run: $rc"

# the long CSV: a header, tidy rows sorted by label, env, seed, and the stored numbers
"$qwr" db export --long - --db "$db" > long.csv
"$qwr" db export --long long-file.csv --db "$db" > /dev/null
cmp -s long.csv long-file.csv || fail "db export --long - and --long FILE differ"
python3 - long.csv show.json "$long_label" << 'PY' || fail "db export --long"
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1], newline="")))
show = json.load(open(sys.argv[2]))
assert list(rows[0].keys()) == ["run_id", "label", "env", "seed", "env_steps", "metric", "value"]
keys = [(r["label"], r["env"], int(r["seed"])) for r in rows]
assert keys == sorted(keys), "not sorted by label, env, seed"
assert {r["label"] for r in rows} == {sys.argv[3], "Random", "Uniform"}
mine = [r for r in rows if r["run_id"] == show["run_id"]]
evals = [(int(r["env_steps"]), float(r["value"])) for r in mine if r["metric"] == "eval_return"]
assert evals == [(e["env_steps"], e["mean_return"]) for e in show["evals"]], evals
metrics = {r["metric"] for r in mine}
assert {"eval_return", "eval_return_std", "critic_loss", "episode_return",
        "episode_length"} <= metrics, metrics
PY
rc=0
"$qwr" db export --db "$db" > /dev/null 2> export.err || rc=$?
[ "$rc" = 2 ] && grep -q -- "--csv DIR" export.err || fail "db export without --csv or --long: $rc"
echo "machine_output: OK"
