#!/usr/bin/env bash
# Runs the aero-fmu Rust tests (unit and FFI) built for Windows x64 on the debug aero_fmu.dll under wine64; fails on any failure.
# The FFI tests include the state machine, hostile arguments, argument checks, FMU states, the
# caught panic and random calls. Self-contained and idempotent: sets up the toolchain with
# build/windows-toolchain.sh (cached), builds into target/win64-tests, makes its own wine prefix
# target/windows-test/rust-prefix. Linux-only tests (nm on the .so) are cfg(unix); the DLL's
# exports are checked with objdump by tests/windows/run.sh.
# Usage: tests/windows/rust-tests.sh [TEST ARGS]   (passed to every test executable, e.g. a filter)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
# The toolchain directory as build/windows-toolchain.sh has it.
cargo="${AERO_WINDOWS_TOOLCHAIN:-$root/target/windows-toolchain}/bin/cargo"
target=(-Zbuild-std=std,panic_abort,test --target x86_64-pc-windows-gnu --target-dir "$root/target/win64-tests" -p aero-fmu)
log="$root/target/win64-tests/wine-tests.log"
t() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(t)" 'BEGIN { printf "%.1f s", b - a }'; }
start="$(t)"

build/windows-toolchain.sh
# `cargo test` does not rebuild the cdylib that the FFI tests load; build it first.
s="$(t)"
"$cargo" build --quiet "${target[@]}"
"$cargo" test --no-run --quiet "${target[@]}" --tests
echo "rust-tests: windows build: $(since "$s")"

s="$(t)"
# shellcheck source=tests/windows/wine-env.sh
source "$root/tests/windows/wine-env.sh"
wine_prefix "$root/target/windows-test/rust-prefix"
wine_server_hold
echo "rust-tests: wine prefix: $(since "$s")"

s="$(t)"
status=0
CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUNNER="$WINE" "$cargo" test --no-fail-fast "${target[@]}" --tests -- "$@" 2>&1 \
    | tr -d '\r' | tee "$log" || status=$?
run="$(since "$s")"

# One line per test executable: its last "test result" (fmu_state's child process prints one
# of its own first).
awk '
    function flush() {
        if (name != "") { printf "  %-18s %s\n", name, result; n++; P += p; F += f; I += i; X += (p + f + i == 0 && result ~ /^no/) }
        name = ""; result = "no test result (crashed?)"; p = f = i = 0
    }
    /^ *Running / { flush(); name = $2; sub(/.*\//, "", name); sub(/\.rs$/, "", name); if (name == "unittests") name = "unit tests" }
    /^test result:/ { result = $0; sub(/^test result: /, "", result); sub(/ 0 measured;/, "", result); p = $4; f = $6; i = $8 }
    END { flush(); printf "rust-tests: %d test executables under wine: %d passed, %d failed, %d ignored, %d without a result\n", n, P, F, I, X }
' "$log"
echo "rust-tests: wine run: $run; total: $(since "$start") (log: $log)"
exit $status
