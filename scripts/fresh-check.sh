#!/usr/bin/env bash
# The README's two commands on a machine that has nothing else. Builds a bare Debian 12 root
# (mmdebstrap --variant=apt bookworm, plus only git and ca-certificates), puts a clean clone of
# HEAD in it and runs, as root in a chroot with /proc, /sys (and its cgroup mounts), /dev,
# /dev/pts and /dev/shm mounted, `scripts/demo.sh` and then `scripts/test.sh`, exactly as the
# README says. Prints the wall time of each (and of test.sh's setup.sh step) and `uptime`
# before and after; exits non-zero if either fails, or if the Release ctest does not show the
# Slurm and the Chromium tests run and passed inside the root. Uncommitted changes are not
# part of the check (it clones HEAD).
#
# The root is unmounted and removed on every exit path. The mmdebstrap output (nothing of the
# project) is cached as a tarball, rebuilt when older than a week.
# Usage: scripts/fresh-check.sh   (as root; mmdebstrap is installed from Debian if missing)
#   QWR_FRESH_CACHE=DIR   the tarball's folder (default /var/cache/qwr)
#   QWR_FRESH_WORK=DIR    where the root is unpacked (default /var/tmp)
#   QWR_FRESH_KEEP_LOGS=DIR  copy the logs there before the root goes
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cache="${QWR_FRESH_CACHE:-/var/cache/qwr}"
work="${QWR_FRESH_WORK:-/var/tmp}"
suite=bookworm
tarball="$cache/$suite-apt-git.tar"

say() { echo "fresh-check: $*"; }
die() {
  echo "fresh-check: FAILED: $*" >&2
  exit 1
}
[ "$(id -u)" -eq 0 ] || die "needs root (mmdebstrap, mount, chroot); run it as root"
rev="$(git -C "$repo" rev-parse HEAD)"
if [ -n "$(git -C "$repo" status --porcelain --untracked-files=no)" ]; then
  say "note: the work tree has uncommitted changes; the check runs HEAD ($rev) without them"
fi

if ! command -v mmdebstrap > /dev/null; then
  say "installing mmdebstrap (Debian package) on this host"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends mmdebstrap ||
    die "cannot install mmdebstrap"
fi

# the host's apt sources and options (a mirror or snapshot it can reach, e.g. Valid-Until
# settings) serve the root too: mmdebstrap writes them into it
sources=()
for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
  [ -s "$f" ] && sources+=("$f")
done
aptopts=()
for f in /etc/apt/apt.conf.d/*; do
  if [ -f "$f" ] && grep -q '^[[:space:]]*Acquire::' "$f"; then aptopts+=(--aptopt="$f"); fi
done

# the bare root, as mmdebstrap makes it (cached)
if [ -z "$(find "$tarball" -mtime -7 2> /dev/null)" ]; then
  mkdir -p "$cache"
  say "building the bare $suite root with mmdebstrap (cached as $tarball)"
  start=$(date +%s)
  mmdebstrap --variant=apt --format=tar --include=git,ca-certificates "${aptopts[@]}" "$suite" \
    "$tarball.part" "${sources[@]}" || die "mmdebstrap failed"
  mv "$tarball.part" "$tarball"
  say "mmdebstrap: $(($(date +%s) - start)) s, $(du -h "$tarball" | cut -f1)"
fi

root="$(mktemp -d "$work/qwr-fresh.XXXXXX")"
mounts=()
cleanup() {
  local rc=$?
  set +e
  if [ -n "${QWR_FRESH_KEEP_LOGS:-}" ] && [ -d "$root/root/logs" ]; then
    mkdir -p "$QWR_FRESH_KEEP_LOGS" && cp -a "$root/root/logs/." "$QWR_FRESH_KEEP_LOGS/"
  fi
  # processes still running inside the root (a daemon a test left) would hold the mounts
  for p in /proc/[0-9]*; do
    if [ "$(readlink "$p/root" 2> /dev/null)" = "$root" ]; then kill -KILL "${p#/proc/}"; fi
  done
  for ((i = ${#mounts[@]} - 1; i >= 0; i--)); do
    umount -R "${mounts[i]}" 2> /dev/null || umount -R -l "${mounts[i]}"
  done
  # nothing of the host may stay mounted below the root when it is removed
  if grep -qF " $root/" /proc/self/mounts; then
    echo "fresh-check: still mounted below $root, not removed:" >&2
    grep -F " $root/" /proc/self/mounts >&2
    [ "$rc" -eq 0 ] && rc=1
  else
    rm -rf --one-file-system "$root"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

tar -C "$root" -xf "$tarball"
cp /etc/resolv.conf "$root/etc/resolv.conf"
# the network's certificate authorities, like its resolver: the ones this host added to Debian's
# store (an egress proxy's CA, without which npm cannot reach its registry from the root)
if compgen -G "/usr/local/share/ca-certificates/*.crt" > /dev/null; then
  mkdir -p "$root/usr/local/share/ca-certificates"
  cp /usr/local/share/ca-certificates/*.crt "$root/usr/local/share/ca-certificates/"
  chroot "$root" update-ca-certificates > /dev/null
fi
# the names a fresh Debian machine resolves locally (localhost for the Slurm test's daemons)
if [ ! -s "$root/etc/hosts" ]; then
  printf '127.0.0.1\tlocalhost\n127.0.1.1\t%s\n::1\tlocalhost ip6-localhost ip6-loopback\n' \
    "$(hostname)" > "$root/etc/hosts"
fi

# packages install without starting their services (a chroot has no init; a daemon left running
# would hold the root's mounts)
printf '#!/bin/sh\nexit 101\n' > "$root/usr/sbin/policy-rc.d"
chmod 755 "$root/usr/sbin/policy-rc.d"

# a clean clone of HEAD where a new user would put it
git clone --quiet --no-hardlinks "$repo" "$root/root/qwr"
git -C "$root/root/qwr" checkout --quiet --detach "$rev"
mkdir -p "$root/root/logs"

mount_in() {
  mounts+=("$root$2")
  mount "${@:3}" "$1" "$root$2"
}
mount_in proc /proc -t proc
mount_in sysfs /sys -t sysfs
# the host's cgroup hierarchy, as systemd mounts it on a real machine (slurmd needs it)
mount --rbind /sys/fs/cgroup "$root/sys/fs/cgroup"
mount --make-rslave "$root/sys/fs/cgroup"
mount_in /dev /dev --bind
mount_in /dev/pts /dev/pts --bind
mount_in shm /dev/shm -t tmpfs -o mode=1777
# (the /sys mount above is unmounted recursively, its cgroup mounts with it)

# runs one README command in the root as root, with a login-like environment and no tty input;
# each command gets a compiler cache of its own, so that test.sh's builds are timed from nothing
# (demo.sh's objects never serve them)
in_root() {
  env -i HOME=/root USER=root LOGNAME=root SHELL=/bin/bash TERM=dumb LANG=C.UTF-8 \
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    ${NODE_EXTRA_CA_CERTS:+NODE_EXTRA_CA_CERTS="$NODE_EXTRA_CA_CERTS"} \
    CCACHE_DIR="/root/.cache/ccache-$2" \
    chroot "$root" /bin/bash -c "cd /root/qwr && $1" < /dev/null
}

timed() {
  local name="$1" log="$root/root/logs/$1.log" start rc=0
  say "== $name: uptime before: $(uptime)"
  start=$(date +%s)
  in_root "scripts/$name.sh" "$name" 2>&1 | tee "$log" || rc=$?
  seconds[$name]=$(($(date +%s) - start))
  say "== $name: exit $rc after ${seconds[$name]} s; uptime after: $(uptime)"
  return "$rc"
}
declare -A seconds
status=0
failed=""
timed demo || { status=$? && failed=demo; }
if [ "$status" -eq 0 ]; then timed test || { status=$? && failed=test; }; fi

report() {
  local m s
  for name in demo test; do
    [ -n "${seconds[$name]:-}" ] || continue
    m=$((seconds[$name] / 60))
    s=$((seconds[$name] % 60))
    say "$name.sh wall time: ${m} min ${s} s (${seconds[$name]} s)"
  done
  grep -h "^test.sh: time " "$root/root/logs/test.log" 2> /dev/null | sed 's/^/fresh-check:   /'
}
report
[ "$status" -eq 0 ] || die "scripts/$failed.sh failed in the bare root (exit $status)"

# the Release ctest ran the Slurm and the Chromium tests inside the root, and they passed
for name in "sweeps: a job array on a real single-node Slurm cluster merges every cell" \
  "reports_tests: ?The HTML report renders in headless Chromium"; do
  if ! grep -E "Test +#[0-9]+: $name.* Passed " "$root/root/logs/test.log" > /dev/null; then
    die "the ctest output does not show '$name' run and passed"
  fi
  say "ran and passed inside the root: $name"
done
say "passed: demo.sh and test.sh as root on bare Debian $suite at $rev"
