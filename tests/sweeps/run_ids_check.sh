#!/usr/bin/env bash
# The run ids of every cell of every sweep in sweeps/ are pinned in tests/sweeps/run_ids.txt: a
# change to settings, presets or the run-id hash that moves one fails here. Changing one on
# purpose means regenerating the list in the same commit:
#   bash tests/sweeps/run_ids_check.sh build/bin/qwr . --write
# Usage: run_ids_check.sh QWR_BINARY SOURCE_DIR [--write]
set -euo pipefail
qwr="$(realpath "${1:?usage: run_ids_check.sh QWR_BINARY SOURCE_DIR [--write]}")"
src="$(realpath "${2:?usage: run_ids_check.sh QWR_BINARY SOURCE_DIR [--write]}")"
pinned="$src/tests/sweeps/run_ids.txt"
tmp="$(mktemp -d /tmp/qwr-run-ids.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
{
  echo "# sweep file | cell index | label | env | seed | run id (regenerate: see run_ids_check.sh)"
  for f in "$src"/sweeps/*.toml; do
    # the dry run's table: index, label (may hold spaces), env, seed, budget, run id, status
    "$qwr" sweep "$f" --db "$tmp/none.sqlite" --dry-run |
      awk -v file="sweeps/$(basename "$f")" '
        NR == 1 || $1 !~ /^[0-9]+$/ { next }
        { n = NF; id = $(n - 1); seed = $(n - 3); env = $(n - 4); label = $2
          for (i = 3; i <= n - 5; i++) label = label " " $i
          print file " | " $1 " | " label " | " env " | " seed " | " id }'
  done
} > "$tmp/now.txt"
if [ "${3:-}" = --write ]; then
  cp "$tmp/now.txt" "$pinned"
  echo "run_ids_check: wrote $(grep -vc '^#' "$pinned") run ids to $pinned"
  exit 0
fi
[ -f "$pinned" ] || { echo "run_ids_check: FAILED: $pinned is missing" >&2; exit 1; }
if ! diff -u "$pinned" "$tmp/now.txt" > "$tmp/diff.txt"; then
  echo "run_ids_check: FAILED: run ids differ from $pinned (- pinned, + now):" >&2
  grep '^[-+][^-+]' "$tmp/diff.txt" >&2 || cat "$tmp/diff.txt" >&2
  echo "if the change is on purpose, regenerate the list in the same commit (see the script)" >&2
  exit 1
fi
echo "run_ids_check: $(grep -vc '^#' "$pinned") run ids of $(ls "$src"/sweeps/*.toml | wc -l) sweeps unchanged"
