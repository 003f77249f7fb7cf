#!/usr/bin/env bash
# qwr installs like a program (issue 24, item 3): `cmake --install BUILD --prefix P` puts
# P/bin/qwr and its data in P/share/qwr; the installed binary, run from anywhere, finds the
# MuJoCo models and the reference results there, also after the prefix is moved; with the data
# gone it says where it looked and names QWR_DATA_DIR, which then points it at the data; no path
# of the source tree is compiled into it.
# Usage: install.sh BUILD_DIR SOURCE_DIR CMAKE
set -euo pipefail
build="$(realpath "${1:?usage: install.sh BUILD_DIR SOURCE_DIR CMAKE}")"
src="$(realpath "${2:?usage: install.sh BUILD_DIR SOURCE_DIR CMAKE}")"
cmake="${3:-cmake}"
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" install
unset QWR_DATA_DIR

"$cmake" --install "$build" --prefix "$tmp/p" > "$tmp/install.log" ||
  fail "cmake --install failed: $(cat "$tmp/install.log")"
for f in bin/qwr share/qwr/models/hopper.xml share/qwr/models/humanoid.xml \
  share/qwr/reference-results.csv share/qwr/reference-checks.csv; do
  [ -e "$tmp/p/$f" ] || fail "no $f under the prefix"
done
cmp -s "$src/reports/reference-results.csv" "$tmp/p/share/qwr/reference-results.csv" ||
  fail "the installed reference results differ from the source's"
# the build tree is laid out the same way
[ -x "$build/bin/qwr" ] && [ -f "$build/share/qwr/models/hopper.xml" ] ||
  fail "the build has no bin/qwr beside share/qwr"

# nothing of the source tree is compiled in
for path in "$src/envs/mujoco/models" "$src/reports"; do
  ! grep -a -q -F "$path" "$tmp/p/bin/qwr" || fail "the binary holds the source path $path"
done

# the installed binary, from another folder, after the prefix moved: a Hopper run and a report
mv "$tmp/p" "$tmp/moved"
qwr="$tmp/moved/bin/qwr"
cd "$tmp"
"$qwr" envs Hopper > hopper.out 2>&1 || fail "the moved install cannot make Hopper: $(cat hopper.out)"
"$qwr" run --algo random --env Hopper --steps 1000 --db "$tmp/r.sqlite" --quiet ||
  fail "the moved install cannot run Hopper"
"$qwr" report --db "$tmp/r.sqlite" --out "$tmp/report" > report.out 2>&1 ||
  fail "the moved install cannot write a report: $(cat report.out)"

# the data gone: the error names where it looked and the variable
mv "$tmp/moved/share" "$tmp/data-elsewhere"
rc=0
"$qwr" envs Hopper > /dev/null 2> missing.err || rc=$?
[ "$rc" = 1 ] || fail "without its data the binary exited $rc, not 1"
grep -q -F "$tmp/moved/share/qwr/models/hopper.xml" missing.err ||
  fail "the error does not name where it looked: $(cat missing.err)"
grep -q "QWR_DATA_DIR" missing.err || fail "the error does not name QWR_DATA_DIR"
# the variable is the one way to point it elsewhere
QWR_DATA_DIR="$tmp/data-elsewhere/qwr" "$qwr" envs Hopper > /dev/null ||
  fail "QWR_DATA_DIR does not point the binary at its data"
QWR_DATA_DIR="$tmp/data-elsewhere/qwr" "$qwr" report --db "$tmp/r.sqlite" --out "$tmp/report2" \
  > /dev/null 2>&1 || fail "QWR_DATA_DIR does not give the report its reference results"
echo "install: OK"
