#!/usr/bin/env bash
# The Table 1 campaign: runs the cells of sweeps/paper-mujoco.toml in the priority order of
# sweeps/campaign-order.txt, in the background, into a database and checkpoint folder outside
# the work tree, so that interrupted cells resume on the next start (on this machine) and
# finished ones are committed as shards.
#
#   scripts/campaign.sh start [--jobs N] [--deadline DURATION]
#       builds qwr from the committed tree (a dirty tree is refused), copies the binary and its
#       data to $QWR_CAMPAIGN_DIR/versions/<code version>/{bin/qwr,share/qwr} (linked as
#       $QWR_CAMPAIGN_DIR/bin/qwr-<code version>) and runs the groups of the order file one after
#       another with that private copy (a rebuild never changes what runs). One campaign per
#       folder: a second start reports the first. Cells done in results/table1.sqlite are
#       skipped; cells started earlier by a plain `qwr sweep ... --db $QWR_CAMPAIGN_DIR/table1.sqlite`
#       are adopted (same database, same checkpoint folder). With --deadline (wall time, e.g.
#       3h) a cell starts only if it is predicted to end by then, and running cells stop at an
#       iteration boundary when it comes.
#   scripts/campaign.sh status     every cell's state (done, running k/N, partial k/N, todo),
#                                  core-hours spent and left, when the running cells finish
#   scripts/campaign.sh stop       interrupts cleanly: the cells checkpoint and exit 75
#   scripts/campaign.sh merge      writes the finished cells not yet committed as a new shard
#                                  results/shards/<host>-<date>.sqlite (never rewritten), then
#                                  rebuilds results/table1.sqlite, results/table1/ and the
#                                  README's results table from every shard
#
# Environment: QWR_CAMPAIGN_DIR (default /var/lib/qwr/campaign); for tests and other sweeps
# QWR_CAMPAIGN_SWEEP, QWR_CAMPAIGN_ORDER, QWR_CAMPAIGN_RESULTS (the results folder, default
# results/), QWR_CAMPAIGN_BINARY (use this qwr instead of building one; it is copied all the
# same) and QWR_CAMPAIGN_README (the file whose results table merge rewrites).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dir="${QWR_CAMPAIGN_DIR:-/var/lib/qwr/campaign}"
sweep="${QWR_CAMPAIGN_SWEEP:-$root/sweeps/paper-mujoco.toml}"
order="${QWR_CAMPAIGN_ORDER:-$root/sweeps/campaign-order.txt}"
results="${QWR_CAMPAIGN_RESULTS:-$root/results}"
readme="${QWR_CAMPAIGN_README:-$root/README.md}"
db="$dir/table1.sqlite"
lock="$dir/campaign.lock"
state="$dir/campaign.state"  # pid, start time, binary, jobs, deadline of the running campaign
log="$dir/campaign.log"

die() {
  echo "campaign: $*" >&2
  exit "${2:-2}"
}
usage() {
  die "usage: campaign.sh start [--jobs N] [--deadline DURATION] | status | stop | merge"
}

# true while a campaign holds the folder's lock
running() {
  [ -e "$lock" ] || return 1
  ! flock -n "$lock" true
}

describe_running() {
  local pid since bin jobs deadline
  read -r pid since bin jobs deadline < "$state" || true
  echo "a campaign is running in $dir: pid $pid since $(date -d "@$since" '+%F %T'), $jobs" \
    "job(s), binary $bin${deadline:+, deadline $(date -d "@$deadline" '+%F %T')}; log $log"
}

# the binary of the running campaign, else the newest one in the folder
campaign_binary() {
  local bin=""
  if running && [ -f "$state" ]; then read -r _ _ bin _ < "$state" || true; fi
  if [ -z "$bin" ]; then bin="$(ls -t "$dir"/bin/qwr-* 2> /dev/null | head -n 1 || true)"; fi
  [ -n "$bin" ] && [ -x "$bin" ] || die "no campaign binary in $dir/bin yet: run 'campaign.sh start'" 1
  echo "$bin"
}

# the private copy of a clean build of HEAD (or of $QWR_CAMPAIGN_BINARY)
private_binary() {
  local built version
  if [ -n "${QWR_CAMPAIGN_BINARY:-}" ]; then
    built="$QWR_CAMPAIGN_BINARY"
  else
    [ -z "$(git -C "$root" status --porcelain)" ] ||
      die "the work tree has uncommitted changes (git status): commit or stash them; the campaign runs only a build of a committed tree"
    local build="$root/build-campaign" launcher=()
    if command -v ccache > /dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
    nice -n 10 cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DQWR_BUILD_TESTS=OFF \
      -DQWR_BUILD_BENCH=OFF "${launcher[@]}" > "$dir/build.log" 2>&1 ||
      die "configure failed: $dir/build.log" 1
    nice -n 10 cmake --build "$build" -j "$(nproc)" --target qwr >> "$dir/build.log" 2>&1 ||
      die "build failed: $dir/build.log" 1
    built="$build/bin/qwr"
    # configure stamps the code version: it must be HEAD's
    "$built" --version | grep -q "($(git -C "$root" rev-parse --short=12 HEAD))" ||
      die "$built is not a build of HEAD ($("$built" --version))" 1
  fi
  version="$("$built" --version | sed -n 's/.*(\(.*\)).*/\1/p')"
  [ -n "$version" ] || die "cannot read the code version of $built" 1
  # the binary with its data (core/data.h: share/qwr above the binary's folder), as an install
  # lays them out; the link in bin/ resolves to it, so the copy finds its own data
  local data="${QWR_DATA_DIR:-}"
  [ -n "$data" ] || data="$(cd "$(dirname "$(realpath "$built")")/.." && pwd)/share/qwr"
  [ -d "$data" ] || die "no data folder $data beside $built (a build's build/bin/qwr or an installed PREFIX/bin/qwr has one)" 1
  local home="$dir/versions/$version"
  if [ ! -x "$home/bin/qwr" ] || ! cmp -s "$built" "$home/bin/qwr" ||
    ! diff -r -q "$data" "$home/share/qwr" > /dev/null 2>&1; then
    rm -rf "$home.tmp.$$"
    mkdir -p "$home.tmp.$$/bin" "$home.tmp.$$/share"
    cp "$built" "$home.tmp.$$/bin/qwr"
    cp -r "$data" "$home.tmp.$$/share/qwr"
    rm -rf "$home"
    mv "$home.tmp.$$" "$home"
  fi
  mkdir -p "$dir/bin"
  local copy="$dir/bin/qwr-$version"
  ln -sfn "../versions/$version/bin/qwr" "$copy"
  # the sweep and the order as this version planned them
  cp "$sweep" "$dir/bin/$(basename "$sweep" .toml)-$version.toml"
  cp "$order" "$dir/bin/order-$version.txt"
  echo "$copy"
}

# seconds of "90", "45m", "3h", "1h30m", "1d"; fails on anything else
duration_seconds() {
  local rest="$1" total=0 value unit
  [[ "$rest" =~ ^[0-9]+$ || "$rest" =~ ^([0-9]+[dhms])+$ ]] || return 1
  while [[ "$rest" =~ ^([0-9]+)([dhms]?)(.*)$ ]]; do
    value=$((10#${BASH_REMATCH[1]}))
    unit="${BASH_REMATCH[2]}"
    rest="${BASH_REMATCH[3]}"
    case "$unit" in
      d) value=$((value * 86400)) ;;
      h) value=$((value * 3600)) ;;
      m) value=$((value * 60)) ;;
    esac
    total=$((total + value))
  done
  [ "$total" -gt 0 ] || return 1
  echo "$total"
}

# the groups of the order file: "LABELS ENV" per line
groups() {
  grep -v '^[[:space:]]*\(#\|$\)' "$1"
}

cmd_start() {
  local jobs=1 deadline=""
  while [ $# -gt 0 ]; do
    case "$1" in
      --jobs) jobs="${2:?--jobs needs a number}"; shift 2 ;;
      --deadline) deadline="${2:?--deadline needs a duration}"; shift 2 ;;
      *) usage ;;
    esac
  done
  [[ "$jobs" =~ ^[1-9][0-9]*$ ]] || die "--jobs must be a positive number, got '$jobs'"
  mkdir -p "$dir"
  if running; then
    describe_running
    return 0
  fi
  local deadline_at=""
  if [ -n "$deadline" ]; then
    local seconds
    seconds="$(duration_seconds "$deadline")" ||
      die "--deadline '$deadline' is not a duration: whole numbers with units d, h, m, s (e.g. 45m, 3h, 1h30m) or seconds"
    deadline_at=$(($(date +%s) + seconds))
  fi
  local bin
  bin="$(private_binary)"
  # the runner is a copy too: bash reads a script as it goes, and the work tree may change
  local runner="$dir/bin/campaign-${bin##*/qwr-}.sh"
  cp "${BASH_SOURCE[0]}" "$runner.tmp.$$" && mv "$runner.tmp.$$" "$runner"
  QWR_CAMPAIGN_DIR="$dir" QWR_CAMPAIGN_SWEEP="$sweep" QWR_CAMPAIGN_ORDER="$order" \
    QWR_CAMPAIGN_RESULTS="$results" setsid nohup bash "$runner" _run "$bin" "$jobs" \
    "$deadline_at" < /dev/null >> "$log" 2>&1 &
  # wait until the runner holds the lock (or has died)
  local pid=$! waited=0
  while ! running && kill -0 "$pid" 2> /dev/null && [ $waited -lt 100 ]; do
    sleep 0.1
    waited=$((waited + 1))
  done
  if running; then
    describe_running
    echo "status: scripts/campaign.sh status   stop: scripts/campaign.sh stop"
  else
    die "the campaign did not start; see $log" 1
  fi
}

# the background runner: holds the lock for as long as it runs
cmd_run() {
  local bin="$1" jobs="$2" deadline_at="$3"
  local version="${bin##*/qwr-}"
  local snap_sweep="$dir/bin/$(basename "$sweep" .toml)-$version.toml"
  local snap_order="$dir/bin/order-$version.txt"
  exec 9> "$lock"
  # wait a little: `running` takes the lock for an instant to test it, and under load the
  # instant can be long enough that a runner which gave up at once would never start
  flock -w 10 9 || exit 0
  # setsid gave the runner a scheduler autogroup of its own; nice values act only inside an
  # autogroup, so builds started from other sessions would share the campaign's core as equals:
  # raise this group's weight (root only; otherwise it stays at the default)
  echo -5 > /proc/self/autogroup 2> /dev/null || true
  echo "$$ $(date +%s) $bin $jobs $deadline_at" > "$state"
  local stopping=0 child=""
  trap 'stopping=1; [ -z "$child" ] || kill -TERM "$child" 2> /dev/null || true' TERM INT HUP
  echo "=== $(date '+%F %T') campaign started: $bin, $jobs job(s)${deadline_at:+, deadline $(date -d "@$deadline_at" '+%F %T')}"
  local done_in=()
  [ ! -f "$results/table1.sqlite" ] || done_in=(--done-in "$results/table1.sqlite")
  local labels env rc
  while read -r labels env; do
    [ "$stopping" = 0 ] || break
    local args=(sweep "$snap_sweep" --only "label=$labels" --only "env=$env" --jobs "$jobs"
      --db "$db" "${done_in[@]}")
    if [ -n "$deadline_at" ]; then
      local left=$((deadline_at - $(date +%s)))
      if [ "$left" -le 0 ]; then
        echo "=== $(date '+%F %T') deadline reached"
        break
      fi
      args+=(--deadline "${left}s")
    fi
    echo "=== $(date '+%F %T') group: $labels on $env"
    "$bin" "${args[@]}" &
    child=$!
    # a trapped signal interrupts wait: wait again until the sweep has exited
    rc=0
    while true; do
      wait "$child" && rc=0 || rc=$?
      kill -0 "$child" 2> /dev/null || break
    done
    child=""
    echo "=== $(date '+%F %T') group $labels on $env: sweep exit code $rc"
  done < <(groups "$snap_order")
  if [ "$stopping" = 1 ]; then
    echo "=== $(date '+%F %T') campaign stopped (exit 75): cells resume on the next start"
    rm -f "$state"
    exit 75
  fi
  echo "=== $(date '+%F %T') campaign finished its order"
  rm -f "$state"
}

cmd_status() {
  if running; then describe_running; else echo "no campaign is running in $dir"; fi
  [ -f "$db" ] || { echo "no campaign database yet ($db)"; return 0; }
  local bin
  bin="$(campaign_binary)"
  local version="${bin##*/qwr-}"
  local snap_sweep="$dir/bin/$(basename "$sweep" .toml)-$version.toml"
  local snap_order="$dir/bin/order-$version.txt"
  [ -f "$snap_sweep" ] || snap_sweep="$sweep"
  [ -f "$snap_order" ] || snap_order="$order"
  local done_in=()
  [ ! -f "$results/table1.sqlite" ] || done_in=(--done-in "$results/table1.sqlite")
  local labels env
  while read -r labels env; do
    echo
    echo "== $labels on $env"
    "$bin" sweep "$snap_sweep" --only "label=$labels" --only "env=$env" --db "$db" \
      "${done_in[@]}" --dry-run | grep -v '^only: '
  done < <(groups "$snap_order")
}

cmd_stop() {
  if ! running; then
    echo "no campaign is running in $dir"
    return 0
  fi
  local pid
  read -r pid _ < "$state"
  describe_running
  echo "stopping it: the running cells checkpoint and exit 75"
  kill -TERM "$pid"
  # the cells finish writing their checkpoints; then the runner releases the lock
  local waited=0
  while running; do
    sleep 1
    waited=$((waited + 1))
    [ $waited -lt 600 ] || die "the campaign (pid $pid) has not stopped after 10 minutes" 1
  done
  tail -n 3 "$log"
}

cmd_merge() {
  [ -f "$db" ] || die "no campaign database at $db: nothing to merge" 1
  local bin
  bin="$(campaign_binary)"
  mkdir -p "$results/shards"
  local tmp
  tmp="$(mktemp -d "${TMPDIR:-/tmp}/qwr-campaign-merge.XXXXXX")"
  trap 'rm -rf "$tmp"' RETURN
  # the finished runs not yet in a committed shard at the same env steps
  sqlite3 "$db" ".backup '$tmp/new.sqlite'"
  local committed=()
  for s in "$results"/shards/*.sqlite; do [ -e "$s" ] && committed+=("$s"); done
  local attach="" n=0
  {
    echo "PRAGMA foreign_keys = ON;"
    echo "DELETE FROM runs WHERE status != 'done' OR env_steps < budget_steps;"
    for s in "${committed[@]}"; do
      n=$((n + 1))
      echo "ATTACH DATABASE '$s' AS s$n;"
      echo "DELETE FROM runs WHERE run_id IN (SELECT r.run_id FROM s$n.runs r WHERE r.status = 'done' AND r.env_steps >= runs.env_steps AND r.run_id = runs.run_id);"
      echo "DETACH DATABASE s$n;"
    done
    # paths of this machine mean nothing elsewhere; the lease is over
    echo "UPDATE runs SET checkpoint_path = '', lease_host = '', lease_pid = 0;"
    echo "UPDATE sweeps SET file_path = 'sweeps/' || name || '.toml';"
    echo "DELETE FROM sweeps WHERE name NOT IN (SELECT sweep FROM runs WHERE sweep IS NOT NULL);"
  } > "$tmp/select.sql"
  sqlite3 "$tmp/new.sqlite" < "$tmp/select.sql"
  local fresh
  fresh="$(sqlite3 "$tmp/new.sqlite" 'SELECT count(*) FROM runs')"
  if [ "$fresh" -gt 0 ]; then
    sqlite3 "$tmp/new.sqlite" "VACUUM; PRAGMA journal_mode=DELETE;" > /dev/null
    local base="$results/shards/$(hostname)-$(date +%F)" shard k=1
    shard="$base.sqlite"
    while [ -e "$shard" ]; do
      k=$((k + 1))
      shard="$base-$k.sqlite"
    done
    cp "$tmp/new.sqlite" "$shard"
    echo "campaign: wrote $fresh finished run(s) to $shard:"
    sqlite3 -separator ' ' "$shard" \
      "SELECT '  ' || label, env, 'seed', seed, printf('%.2f core-hours', cpu_seconds / 3600) FROM runs ORDER BY env, label, seed"
  else
    echo "campaign: no finished run that the shards do not hold already"
  fi
  rebuild
}

# results/table1.sqlite, its report and the README's table, from every shard
# (with the campaign's binary, or $QWR_CAMPAIGN_BINARY: after a change to the report code,
# `QWR_CAMPAIGN_BINARY=build/bin/qwr scripts/campaign.sh merge` writes the report anew)
rebuild() {
  local bin="${QWR_CAMPAIGN_BINARY:-}"
  [ -n "$bin" ] || bin="$(campaign_binary)"
  local shards=()
  for s in "$results"/shards/*.sqlite; do [ -e "$s" ] && shards+=("$s"); done
  [ ${#shards[@]} -gt 0 ] || die "no shards in $results/shards" 1
  local tmp
  tmp="$(mktemp -d "${TMPDIR:-/tmp}/qwr-campaign-rebuild.XXXXXX")"
  "$bin" db merge "${shards[@]}" --into "$tmp/table1.sqlite" > /dev/null
  sqlite3 "$tmp/table1.sqlite" "PRAGMA wal_checkpoint(TRUNCATE); PRAGMA journal_mode=DELETE;" > /dev/null
  [ ! -e "$tmp/table1.sqlite-wal" ] || die "$tmp/table1.sqlite-wal is still there" 1
  mv "$tmp/table1.sqlite" "$results/table1.sqlite"
  rm -rf "$tmp"
  "$bin" report --db "$results/table1.sqlite" --out "$results/table1" > /dev/null
  if [ -f "$readme" ] && grep -q '^<!-- table1:begin -->' "$readme"; then
    # the report's results_table.md between the markers (tests/results/table1_check.sh checks it)
    python3 - "$readme" "$results/table1/results_table.md" <<'EOF'
import sys
readme, table = sys.argv[1], sys.argv[2]
lines = open(table, encoding="utf-8").read()
text = open(readme, encoding="utf-8").read()
head, rest = text.split("<!-- table1:begin -->\n", 1)
_, tail = rest.split("<!-- table1:end -->", 1)
open(readme, "w", encoding="utf-8").write(
    head + "<!-- table1:begin -->\n" + lines + "<!-- table1:end -->" + tail)
EOF
  fi
  echo "campaign: rebuilt $results/table1.sqlite from ${#shards[@]} shard(s), its report and the README's table; commit results/ and README.md"
}

case "${1:-}" in
  start) shift; cmd_start "$@" ;;
  status) cmd_status ;;
  stop) cmd_stop ;;
  merge) cmd_merge ;;
  _run) shift; cmd_run "$@" ;;
  *) usage ;;
esac
