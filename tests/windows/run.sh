#!/usr/bin/env bash
# Exploration for issue 11: builds aero_fmu.dll with the toolchain of build/windows-toolchain.sh,
# checks its imports and exports, and runs the same C master (tests/windows/loader.c) on the
# Linux .so (gcc, dlopen) and on the DLL under wine64 (mingw, LoadLibrary), comparing the
# closed-loop values byte for byte (l = 0 and l = 1, 50 s, every step), and FMU states
# serialized on one platform restored on the other.
# Usage: tests/windows/run.sh [--skip-build]   (expects target/fmu/*.fmu from build/package.sh)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
here="$root/tests/windows"
out="$root/target/windows-test"
tc="$root/target/windows-toolchain"
dll="$root/target/win64/x86_64-pc-windows-gnu/release/aero_fmu.dll"
stop="${STOP_TIME:-50}"
every="${RECORD_EVERY:-1}"
t() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(t)" 'BEGIN { printf "%.1f s", b - a }'; }

build/windows-toolchain.sh
if [[ ${1:-} != --skip-build ]]; then
    s="$(t)"
    "$tc/bin/cargo" build --release -Zbuild-std=std,panic_abort --target x86_64-pc-windows-gnu \
        --target-dir target/win64 -p aero-fmu
    echo "windows build: $(since "$s")"
fi
[[ -f $dll ]] || { echo "no $dll" >&2; exit 1; }

echo "== objdump -p $dll"
mkdir -p "$out"
x86_64-w64-mingw32-objdump -p "$dll" >"$out/objdump.txt"
imports="$(awk '/DLL Name:/ {print $3}' "$out/objdump.txt" | sort -u)"
echo "imported DLLs: $(echo $imports)"
# Exports: the lines of the [Ordinal/Name Pointer] Table.
exports="$(awk '/\[Ordinal\/Name Pointer\] Table/ {on = 1; next} on && /^[ \t]*\[/ {print $NF; next} on {on = 0}' "$out/objdump.txt")"
echo "exports: $(echo "$exports" | wc -l) ($(echo "$exports" | grep -c '^fmi2') fmi2*); others: $(echo "$exports" | grep -v '^fmi2' | tr '\n' ' ')"

echo "== unzip the FMUs, add binaries/win64"
rm -rf "$out/fmu"
for id in Helicopter2DOF QuantizedAdaptiveController; do
    mkdir -p "$out/fmu/$id"
    unzip -q "target/fmu/$id.fmu" -d "$out/fmu/$id"
    mkdir -p "$out/fmu/$id/binaries/win64"
    cp "$dll" "$out/fmu/$id/binaries/win64/$id.dll"
done

rm -f "$out/bcryptprimitives.dll"
echo "== build the master for both platforms and the test-only bcryptprimitives stand-in"
gcc -O2 -std=c99 -D_POSIX_C_SOURCE=200809L -Wall -Wextra -o "$out/loader" "$here/loader.c" -ldl
x86_64-w64-mingw32-gcc -O2 -Wall -Wextra -o "$out/loader.exe" "$here/loader.c"
mkdir -p "$out/standin"   # not beside loader.exe: the prefix's copy must be the one found
x86_64-w64-mingw32-gcc -O2 -Wall -shared -o "$out/standin/bcryptprimitives.dll" "$here/bcryptprimitives.c" -ladvapi32 -s

echo "== wine prefix"
export WINEPREFIX="$out/wineprefix" WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml="
wine=/usr/lib/wine/wine64
if [[ ! -f $WINEPREFIX/system.reg ]]; then
    s="$(t)"
    "$wine" wineboot --init >/dev/null 2>&1
    /usr/lib/wine/wineserver64 -w
    echo "wineboot: $(since "$s")"
fi
cp "$out/standin/bcryptprimitives.dll" "$WINEPREFIX/drive_c/windows/system32/bcryptprimitives.dll"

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
    cmp "$out/linux_l$l.state.plant" "$out/wine_l$l.state.plant" && cmp "$out/linux_l$l.state.controller" "$out/wine_l$l.state.controller" \
        && echo "serialized FMU states: byte-identical on both platforms" || echo "serialized FMU states differ"
    # FMU state serialized on Linux restored on Windows, and the reverse.
    "$wine" "$out/loader.exe" resume "$P" "$C" "$l" "$stop" "$every" "$out/wine_from_linux_l$l.hex" "$out/linux_l$l.state" | tr -d '\r'
    "$out/loader" resume "$P" "$C" "$l" "$stop" "$every" "$out/linux_from_wine_l$l.hex" "$out/wine_l$l.state"
    skip=$(( $(wc -l <"$out/linux_l$l.hex") - $(wc -l <"$out/wine_from_linux_l$l.hex") ))
    tail -n +$((skip + 1)) "$out/linux_l$l.hex" >"$out/linux_tail_l$l.hex"
    for f in wine_from_linux linux_from_wine; do
        if cmp -s "$out/linux_tail_l$l.hex" "$out/${f}_l$l.hex"; then echo "$f: continues with the same bits"; else echo "$f: DIFFERS"; fail=1; fi
    done
done
exit $fail
