# The start every shell test shares, sourced after `set -euo pipefail`:
#   source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" NAME
# - fail MESSAGE...: prints "NAME: FAILED: MESSAGE" on stderr and exits 1;
# - need COMMAND WHAT: fails with "WHAT is missing" unless COMMAND is on the PATH;
# - $tmp: a fresh folder under /tmp, removed on exit (a test that sets its own EXIT trap removes
#   it there).
test_name="${1:?usage: source tests/lib.sh NAME}"
fail() {
  echo "$test_name: FAILED: $*" >&2
  exit 1
}
need() {
  command -v "$1" > /dev/null || fail "$2 is missing"
}
tmp="$(mktemp -d "/tmp/qwr-$test_name.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
