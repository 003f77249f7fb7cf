#!/usr/bin/env bash
# Folds finished shard databases into the committed Table 1 results and regenerates its report:
# qwr db merge into results/table1.sqlite, a checkpoint out of WAL (journal mode delete, so that
# no -wal file sits beside the committed file), then qwr report into results/table1/.
# Usage: scripts/table1_merge.sh QWR_BINARY SHARD.sqlite...
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
qwr="${1:?usage: table1_merge.sh QWR_BINARY SHARD.sqlite...}"
shift
db="$root/results/table1.sqlite"
mkdir -p "$root/results"
"$qwr" db merge "$@" --into "$db"
sqlite3 "$db" "PRAGMA wal_checkpoint(TRUNCATE); PRAGMA journal_mode=DELETE;" > /dev/null
"$qwr" report --db "$db" --out "$root/results/table1"
[ ! -e "$db-wal" ] || { echo "table1_merge: $db-wal is still there" >&2; exit 1; }
echo "table1_merge: merged $# shard(s); commit results/table1.sqlite and results/table1/"
