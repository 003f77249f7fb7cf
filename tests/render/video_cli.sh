#!/usr/bin/env bash
# `qwr video` end to end with the real binary (issue 28): a short Hopper run and a short
# Breakout run become animated WebP files (RIFF/WEBP with an animation chunk); a run without a
# checkpoint, an unknown run, an env without a renderer and a machine without OSMesa (the
# library hidden through $QWR_OSMESA_LIBRARY) get clear messages and exit codes 1 and 2.
# Usage: video_cli.sh QWR_BINARY
set -euo pipefail
qwr="$(realpath "${1:?usage: video_cli.sh QWR_BINARY}")"
source "$(dirname "${BASH_SOURCE[0]}")/../lib.sh" video_cli
cd "$tmp"
db="$tmp/runs.sqlite"

# the run id of the run a `qwr run` line trained ("run <id>: ...")
train() {
  "$qwr" run --algo random --steps 200 --db "$db" --quiet "$@" > /dev/null
  "$qwr" run --dry-run --algo random --steps 200 --db "$db" "$@" |
    sed -n '1s/^run \([0-9a-f]\{16\}\):.*/\1/p'
}
# runs `qwr video ARGS...`, recording its exit code in $rc and its stderr in video.err
video() {
  rc=0
  "$qwr" video --db "$db" "$@" > video.out 2> video.err || rc=$?
}
# an animated WebP: RIFF....WEBPVP8X with the animation flag, and an ANIM chunk
is_animated_webp() {
  [ "$(head -c 4 "$1")" = RIFF ] && [ "$(head -c 16 "$1" | tail -c 8)" = WEBPVP8X ] &&
    grep -q ANIM "$1"
}

hopper="$(train --env Hopper --env-set time_limit=30)"
[ -n "$hopper" ] || fail "no run id for the Hopper run"
video "$hopper" --out hopper.webp --episodes 2
[ "$rc" = 0 ] || fail "qwr video Hopper exited $rc: $(cat video.err)"
is_animated_webp hopper.webp || fail "hopper.webp is no animated WebP"
grep -q "^hopper.webp: .* Hopper seed 0 .* 2 episodes" video.out ||
  fail "qwr video says: $(cat video.out)"

breakout="$(train --env Breakout --env-set time_limit=20)"
video "${breakout:0:8}" --out breakout.webp
[ "$rc" = 0 ] || fail "qwr video Breakout exited $rc: $(cat video.err)"
is_animated_webp breakout.webp || fail "breakout.webp is no animated WebP"
# the default file is named after the run
(cd "$tmp" && "$qwr" video --db "$db" "$breakout" > /dev/null) ||
  fail "qwr video without --out failed"
[ -s "$tmp/$breakout.webp" ] || fail "no $breakout.webp by default"

# a machine without OSMesa: exit 1, naming the library and the package
QWR_OSMESA_LIBRARY=/nonexistent/libOSMesa.so.8 video "$hopper" --out nogl.webp
[ "$rc" = 1 ] || fail "without OSMesa qwr video exited $rc, not 1"
grep -q "libOSMesa.so.8 cannot be loaded" video.err && grep -q libosmesa6 video.err ||
  fail "without OSMesa the message is: $(cat video.err)"
[ ! -e nogl.webp ] || fail "a file was written without OSMesa"

# a checkpoint that is gone: exit 1, naming the run and --checkpoint
video "$hopper" --checkpoint "$tmp/none.ckpt"
[ "$rc" = 1 ] || fail "a missing checkpoint exited $rc, not 1"
grep -q "run $hopper has no checkpoint to play (expected at $tmp/none.ckpt)" video.err ||
  fail "a missing checkpoint says: $(cat video.err)"

# an unknown run, and an env that has no renderer: exit 2
video 0123456789abcdef
[ "$rc" = 2 ] || fail "an unknown run exited $rc, not 2"
chain="$(train --env ChainGrid)"
video "$chain"
[ "$rc" = 2 ] || fail "ChainGrid exited $rc, not 2"
grep -q "ChainGrid (toy) has no renderer" video.err || fail "ChainGrid says: $(cat video.err)"
video "$hopper" --episodes 0
[ "$rc" = 2 ] || fail "--episodes 0 exited $rc, not 2"
echo "video_cli: ok"
