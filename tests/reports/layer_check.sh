#!/usr/bin/env bash
# The reports layer as docs/architecture.md documents it: reports/ reads only the database, so
# no file of it includes algorithms/, envs/, harness/ or render/ (the numbers it shows but does
# not compute, and the clips of --videos, come in ReportData from the application). Fails naming
# each offending file:line.
# Usage: layer_check.sh REPORTS_DIR
set -euo pipefail
dir="${1:?usage: layer_check.sh REPORTS_DIR}"
shopt -s nullglob
files=("$dir"/*.h "$dir"/*.cc)
if [[ ${#files[@]} -eq 0 ]]; then
  echo "layer_check: no .h or .cc file in $dir" >&2
  exit 1
fi
if hits="$(grep -nE '^[[:space:]]*#[[:space:]]*include[[:space:]]*"(algorithms|envs|harness|render)/' "${files[@]}")"; then
  echo "layer_check: reports/ must not include algorithms/, envs/, harness/ or render/ (docs/architecture.md, Layers):" >&2
  echo "$hits" >&2
  exit 1
fi
echo "layer_check: ${#files[@]} files of $dir include nothing from algorithms/, envs/, harness/ or render/"
