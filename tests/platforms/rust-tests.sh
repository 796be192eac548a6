#!/usr/bin/env bash
# The aero-fmu Rust tests (unit and FFI: the state machines of both versions, hostile arguments,
# argument checks, FMU states, the caught panic, random calls, Model Exchange, the thread test,
# no allocation per step, every packaged FMU) built for another platform on its debug library,
# and run here under what runs that platform's programs; fails on any failure.
#   windows  x86_64-pc-windows-gnu under wine64, in its own prefix target/platform-test/windows/rust-prefix
#   aarch64  aarch64-unknown-linux-gnu under qemu-aarch64 (qemu-user)
# Self-contained and idempotent: sets up the toolchain with build/cross-toolchain.sh (cached) and
# builds into target/<platform>-tests. Linux-only tests (nm on the .so) are cfg(unix); the DLL's
# exports are checked by tests/platforms/run.sh.
# Usage: tests/platforms/rust-tests.sh windows|aarch64 [TEST ARGS]   (passed to every test
# executable, e.g. a filter)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
platform="${1:?usage: tests/platforms/rust-tests.sh windows|aarch64 [TEST ARGS]}"
shift
cargo="${AERO_CROSS_TOOLCHAIN:-$root/target/cross-toolchain}/bin/cargo"
case "$platform" in
    windows) triple=x86_64-pc-windows-gnu ;;
    aarch64) triple=aarch64-unknown-linux-gnu
             # qemu translates every instruction: the debug build optimised (its assertions,
             # overflow checks and test hooks stay) runs the suite several times faster, and
             # panics the tests cause on purpose are not symbolised under the emulator.
             export CARGO_PROFILE_DEV_OPT_LEVEL=1 RUST_BACKTRACE=0 ;;
    *) echo "rust-tests: unknown platform $platform (windows, aarch64)" >&2; exit 2 ;;
esac
target=(-Zbuild-std=std,panic_abort,test --target "$triple" --target-dir "$root/target/$platform-tests" -p aero-fmu)
log="$root/target/$platform-tests/tests.log"
t() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(t)" 'BEGIN { printf "%.1f s", b - a }'; }
start="$(t)"

build/cross-toolchain.sh --run "$platform"
# `cargo test` does not rebuild the cdylib that the FFI tests load; build it first.
s="$(t)"
"$cargo" build --quiet "${target[@]}"
"$cargo" test --no-run --quiet "${target[@]}" --tests
echo "rust-tests: $platform build: $(since "$s")"

s="$(t)"
if [[ $platform == windows ]]; then
    # shellcheck source=tests/platforms/wine-env.sh
    source "$root/tests/platforms/wine-env.sh"
    wine_prefix "$root/target/platform-test/windows/rust-prefix"
    wine_server_hold
    export CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUNNER="$WINE"
    echo "rust-tests: wine prefix: $(since "$s")"
else
    # qemu-user cannot follow an exec of an aarch64 program (no binfmt_misc here): the tests that
    # run themselves again as a child process start it through AERO_TEST_RUNNER.
    export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER="qemu-aarch64 -L /usr/aarch64-linux-gnu"
    export AERO_TEST_RUNNER="$CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER"
fi

s="$(t)"
status=0
"$cargo" test --no-fail-fast "${target[@]}" --tests -- "$@" 2>&1 | tr -d '\r' | tee "$log" || status=$?
run="$(since "$s")"

# One line per test executable: its last "test result" (fmu_state's child process prints one
# of its own first).
awk -v platform="$platform" '
    function flush() {
        if (name != "") { printf "  %-18s %s\n", name, result; n++; P += p; F += f; I += i; X += (p + f + i == 0 && result ~ /^no/) }
        name = ""; result = "no test result (crashed?)"; p = f = i = 0
    }
    /^ *Running / { flush(); name = $2; sub(/.*\//, "", name); sub(/\.rs$/, "", name); if (name == "unittests") name = "unit tests" }
    /^test result:/ { result = $0; sub(/^test result: /, "", result); sub(/ 0 measured;/, "", result); p = $4; f = $6; i = $8 }
    END { flush(); printf "rust-tests: %d test executables on %s: %d passed, %d failed, %d ignored, %d without a result\n", n, platform, P, F, I, X }
' "$log"
echo "rust-tests: $platform run: $run; total: $(since "$start") (log: $log)"
exit $status
