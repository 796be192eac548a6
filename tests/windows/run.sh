#!/usr/bin/env bash
# The Windows binaries of the packaged FMUs (issue 11), tested on this machine:
#   * each FMU holds binaries/linux64/<id>.so and binaries/win64/<id>.dll, the DLLs are one file;
#   * x86_64-w64-mingw32-objdump -p of the DLL: it imports system DLLs only and exports the 44
#     fmi2 and the 75 fmi3 functions and nothing else;
#   * the same C master (tests/windows/loader.c), built with gcc and with mingw, loads each
#     binary from the unzipped FMU by its standard path and runs the paper's 50 s loop (l = 0
#     and l = 1, every step, each double as the 16 hex digits of its bits): the file written
#     under wine must be byte-identical to the Linux one; FMU states serialized on one platform
#     are restored on the other and must continue with the same bits.
# Usage: tests/windows/run.sh   (after build/package.sh; sets up wine with build/windows-toolchain.sh)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
here="$root/tests/windows"
out="$root/target/windows-test"
stop="${STOP_TIME:-50}"
every="${RECORD_EVERY:-1}"
t() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(t)" 'BEGIN { printf "%.1f s", b - a }'; }
fail() { echo "tests/windows/run.sh: FAILED: $*" >&2; exit 1; }
started="$(t)"

build/windows-toolchain.sh

echo "== unzip the FMUs"
rm -rf "$out/fmu"
mkdir -p "$out"
for id in Helicopter2DOF QuantizedAdaptiveController; do
    mkdir -p "$out/fmu/$id"
    unzip -q "target/fmu/$id.fmu" -d "$out/fmu/$id"
    for b in "linux64/$id.so" "win64/$id.dll"; do
        [[ -f "$out/fmu/$id/binaries/$b" ]] || fail "target/fmu/$id.fmu has no binaries/$b"
    done
done
dll="$out/fmu/Helicopter2DOF/binaries/win64/Helicopter2DOF.dll"
cmp -s "$dll" "$out/fmu/QuantizedAdaptiveController/binaries/win64/QuantizedAdaptiveController.dll" \
    || fail "the two FMUs hold different DLLs (one library serves both models)"

echo "== objdump -p of the DLL"
x86_64-w64-mingw32-objdump -p "$dll" >"$out/objdump.txt"
imports="$(awk '/DLL Name:/ {print $3}' "$out/objdump.txt" | sort -u)"
echo "imported DLLs: $(echo $imports)"
# What every Windows 10 or later has; libgcc and winpthread are linked statically.
system_dlls=" KERNEL32.dll msvcrt.dll ntdll.dll USERENV.dll WS2_32.dll bcryptprimitives.dll ADVAPI32.dll api-ms-win-core-synch-l1-2-0.dll "
for d in $imports; do
    [[ $system_dlls == *" $d "* ]] || fail "the DLL imports $d, which is not a system DLL"
done
# Exports: the lines of the [Ordinal/Name Pointer] Table.
exports="$(awk '/\[Ordinal\/Name Pointer\] Table/ {on = 1; next} on && /^[ \t]*\[/ {print $NF; next} on {on = 0}' "$out/objdump.txt" | sort)"
# The names `export_fmus!` expands: `fn fmiXName` for the functions written out, and one line
# per function of the signature lists, `            fmiXName(...`.
names() { { grep -ho "fn fmi$1[A-Za-z0-9]*" "$2" | cut -c4-; grep -ho "^            fmi$1[A-Za-z0-9]*(" "$2" | tr -d ' ('; } | sort -u; }
fmi2_names="$(names 2 crates/fmu-core/src/fmi2/exports.rs)"
fmi3_names="$(names 3 crates/fmu-core/src/fmi3/exports.rs)"
[[ $(echo "$fmi2_names" | wc -l) == 44 ]] || fail "expected the 44 fmi2 functions in crates/fmu-core/src/fmi2/exports.rs, found $(echo "$fmi2_names" | wc -l)"
[[ $(echo "$fmi3_names" | wc -l) == 75 ]] || fail "expected the 75 fmi3 functions in crates/fmu-core/src/fmi3/exports.rs, found $(echo "$fmi3_names" | wc -l)"
expected="$(printf '%s\n%s\n' "$fmi2_names" "$fmi3_names" | sort)"
if [[ $exports != "$expected" ]]; then
    diff <(echo "$expected") <(echo "$exports") >&2 || true
    fail "the DLL's exports are not exactly the 44 fmi2 and 75 fmi3 functions (< missing, > extra)"
fi
echo "exports: the 44 fmi2 and 75 fmi3 functions and nothing else"

echo "== build the master for both platforms; the wine prefix"
gcc -O2 -std=c99 -D_POSIX_C_SOURCE=200809L -Wall -Wextra -o "$out/loader" "$here/loader.c" -ldl
x86_64-w64-mingw32-gcc -O2 -Wall -Wextra -o "$out/loader.exe" "$here/loader.c"
# shellcheck source=tests/windows/wine-env.sh
source "$here/wine-env.sh"
wine_prefix "$out/wineprefix"
wine_server_hold
wine="$WINE"

P="$out/fmu/Helicopter2DOF" C="$out/fmu/QuantizedAdaptiveController"
fail=0
for l in 0 1; do
    echo "== l = $l, $stop s, every ${every}th step"
    s="$(t)"; "$out/loader" run "$P" "$C" "$l" "$stop" "$every" "$out/linux_l$l.hex" "$out/linux_l$l.state"; echo "linux: $(since "$s")"
    s="$(t)"; "$wine" "$out/loader.exe" run "$P" "$C" "$l" "$stop" "$every" "$out/wine_l$l.hex" "$out/wine_l$l.state" | tr -d '\r'; echo "wine: $(since "$s")"
    if cmp "$out/linux_l$l.hex" "$out/wine_l$l.hex"; then
        echo "l = $l: byte-identical ($(wc -l <"$out/linux_l$l.hex") rows, $(md5sum <"$out/linux_l$l.hex" | cut -c1-12))"
    else
        fail=1
        python3 "$here/compare_hex.py" "$out/linux_l$l.hex" "$out/wine_l$l.hex" || true
    fi
    # The Linux values are those of the native runner, which equals the fmpy main job to the bit
    # (runner/tests): so the DLL's values are the main job's.
    "$root/target/release/aero-fmu-run" --l "$l" --stop-time "$stop" --record-every "$every" --out "$out/runner" >/dev/null
    python3 "$here/compare_hex.py" --csv "$out/runner/closed_loop_l$l.csv" "$out/linux_l$l.hex" \
        | sed 's/^/loader on the .so vs aero-fmu-run: /' || fail=1
    if cmp "$out/linux_l$l.state.plant" "$out/wine_l$l.state.plant" && cmp "$out/linux_l$l.state.controller" "$out/wine_l$l.state.controller"; then
        echo "serialized FMU states: byte-identical on both platforms"
    else
        echo "serialized FMU states differ"; fail=1
    fi
    # FMU state serialized on Linux restored on Windows, and the reverse.
    "$wine" "$out/loader.exe" resume "$P" "$C" "$l" "$stop" "$every" "$out/wine_from_linux_l$l.hex" "$out/linux_l$l.state" | tr -d '\r'
    "$out/loader" resume "$P" "$C" "$l" "$stop" "$every" "$out/linux_from_wine_l$l.hex" "$out/wine_l$l.state"
    skip=$(( $(wc -l <"$out/linux_l$l.hex") - $(wc -l <"$out/wine_from_linux_l$l.hex") ))
    tail -n +$((skip + 1)) "$out/linux_l$l.hex" >"$out/linux_tail_l$l.hex"
    for f in wine_from_linux linux_from_wine; do
        if cmp -s "$out/linux_tail_l$l.hex" "$out/${f}_l$l.hex"; then echo "$f: continues with the same bits"; else echo "$f: DIFFERS"; fail=1; fi
    done
done
echo "tests/windows/run.sh: $( ((fail)) && echo FAILED || echo passed ) in $(since "$started")"
exit $fail
