#!/usr/bin/env bash
# Proves the README's promise on this machine as if it were new: the Debian packages that
# build/system-deps.sh installs are removed first, then both README commands run in a fresh clone
# of the committed HEAD with an empty target dir, an empty CARGO_HOME (every crate downloaded
# again), a new venv and no pip cache. The packages that were installed before are reinstalled at
# the end, whatever the outcome.
#
# Not part of every CI run (it takes 40-50 minutes and changes the machine's packages); run it
# as root before resolving anything that adds a system dependency or a toolchain:
#   build/fresh-machine-check.sh [WORKDIR]
# binutils stays: gcc, which the Rust toolchain links with, depends on it, so a machine that can
# build Rust at all has it.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
[ "$(id -u)" = 0 ] || { echo "run as root: it removes and reinstalls Debian packages" >&2; exit 1; }
work="${1:-$(mktemp -d /tmp/aero-fmu-fresh.XXXXXX)}"
mkdir -p "$work"
log="$work/log"

# What system-deps.sh brings in: valgrind, and libclang-dev with what it depends on; and what
# cross-toolchain.sh brings in: the mingw-w64 and aarch64 cross compilers, the aarch64 C
# library, wine64 and qemu-user (the libraries they pull in from elsewhere, fonts and the like,
# stay).
removable=(valgrind libclang-dev libclang-14-dev libclang1-14 libclang-common-14-dev libclang-rt-14-dev
  gcc-mingw-w64-x86-64 gcc-mingw-w64-x86-64-posix gcc-mingw-w64-x86-64-posix-runtime
  gcc-mingw-w64-x86-64-win32 gcc-mingw-w64-x86-64-win32-runtime gcc-mingw-w64-base
  binutils-mingw-w64-x86-64 mingw-w64-x86-64-dev mingw-w64-common libz-mingw-w64 wine64 libwine
  gcc-aarch64-linux-gnu gcc-12-aarch64-linux-gnu cpp-aarch64-linux-gnu cpp-12-aarch64-linux-gnu
  binutils-aarch64-linux-gnu libc6-dev-arm64-cross libc6-arm64-cross linux-libc-dev-arm64-cross
  libgcc-12-dev-arm64-cross libgcc-s1-arm64-cross qemu-user)
before=()
for p in "${removable[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" && before+=("$p")
done
restore() {
  local rc=$?
  if [ ${#before[@]} -gt 0 ]; then
    echo "restoring ${before[*]}" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${before[@]}" >/dev/null
  fi
  if [ $rc -eq 0 ]; then echo "fresh-machine check passed (log: $log)" >&2; else echo "fresh-machine check FAILED (log: $log)" >&2; fi
}
trap restore EXIT
if [ ${#before[@]} -gt 0 ]; then
  echo "removing ${before[*]}" >&2
  DEBIAN_FRONTEND=noninteractive apt-get remove -y -qq "${before[@]}" >/dev/null
fi
for p in "${removable[@]}"; do
  if dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    echo "$p is still installed" >&2
    exit 1
  fi
done

rm -rf "$work/aero-fmu" "$work/cargo-home"
git clone --quiet "$root" "$work/aero-fmu"
cd "$work/aero-fmu"
unset CARGO_TARGET_DIR VIRTUAL_ENV
export CARGO_HOME="$work/cargo-home" PIP_NO_CACHE_DIR=1
mkdir -p "$CARGO_HOME"
echo "fresh clone of $(git rev-parse --short HEAD) in $work/aero-fmu; output in $log" >&2
{
  echo "== build/experiment.sh"
  time build/experiment.sh
  echo "== build/test.sh"
  time build/test.sh
} >"$log" 2>&1
tail -n 5 "$log" >&2
