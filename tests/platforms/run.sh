#!/usr/bin/env bash
# The FMUs' binaries for another platform, tested on this machine under what runs them here:
#   windows  binaries/win64 (FMI 2.0), x86_64-windows (FMI 3.0): x86_64-pc-windows-gnu DLLs, wine64
#   aarch64  binaries/aarch64-linux (both versions): aarch64-unknown-linux-gnu .so, qemu-aarch64
# For the platform named:
#   * every packaged FMU, FMI 2.0 and 3.0, the models and the examples, holds the platform's
#     binary beside the x86-64 Linux one, the same file in both versions of a model;
#   * each binary's header names the platform's processor; it depends on the system's libraries
#     only (Windows: system DLLs; aarch64: the C library, libgcc_s -- GCC's unwinder, which the
#     exports' catch_unwind needs -- and the dynamic loader) and exports the 44 fmi2 and the 75
#     fmi3 functions and nothing else;
#   * the same C master (tests/platforms/loader.c), built with gcc for x86-64 and for the
#     platform, runs the paper's 50 s loop (l = 0 and l = 1, every step, each double as the 16
#     hex digits of its bits) on the helicopter FMUs of each FMI version: the file written on
#     the platform must be byte-identical to the x86-64 one, which must equal the native
#     runner's CSV; FMU states serialized on one platform are restored on the other and must
#     continue with the same bits;
#   * aarch64: the native runner built for aarch64 writes the same full-precision CSVs as on
#     x86-64 (the Table I runs and the 3-FMU loop with every AeroDAQ effect on).
# Usage: tests/platforms/run.sh windows|aarch64   (after build/package.sh; sets up the runner
# with build/cross-toolchain.sh --run)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
here="$root/tests/platforms"
platform="${1:?usage: tests/platforms/run.sh windows|aarch64}"
out="$root/target/platform-test/$platform"
stop="${STOP_TIME:-50}"
every="${RECORD_EVERY:-1}"
t() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(t)" 'BEGIN { printf "%.1f s", b - a }'; }
fail() { echo "tests/platforms/run.sh $platform: FAILED: $*" >&2; exit 1; }
started="$(t)"

build/cross-toolchain.sh --run "$platform"
case "$platform" in
    windows) folders=(win64 x86_64-windows); ext=dll; tools=x86_64-w64-mingw32 ;;
    aarch64) folders=(aarch64-linux aarch64-linux); ext=so; tools=aarch64-linux-gnu ;;
    *) fail "unknown platform $platform (windows, aarch64)" ;;
esac

echo "== the binaries in the FMUs"
rm -rf "$out/fmu"
mkdir -p "$out"
libraries=()
for fmu in target/fmu/*.fmu target/fmu/examples/*.fmu target/fmu/fmi3/*.fmu target/fmu/examples/fmi3/*.fmu; do
    case "$fmu" in */fmi3/*) v=3 ;; *) v=2 ;; esac
    id="$(basename "$fmu" .fmu)"
    dir="$out/fmu/fmi$v/$id"
    mkdir -p "$dir"
    unzip -q "$fmu" -d "$dir"
    linux="$( ((v == 2)) && echo linux64 || echo x86_64-linux)"
    for b in "$linux/$id.so" "${folders[v - 2]}/$id.$ext"; do
        [[ -f "$dir/binaries/$b" ]] || fail "$fmu has no binaries/$b"
    done
    libraries+=("$dir/binaries/${folders[v - 2]}/$id.$ext")
done
# One library per crate: a model's two versions hold the same file, and so do the models of one
# library (the helicopter's three; each example its own).
for lib in "${libraries[@]}"; do
    twin="${lib/\/fmi2\//\/fmi3\/}"
    twin="${twin/\/${folders[0]}\//\/${folders[1]}\/}"
    [[ $lib == "$twin" ]] || cmp -s "$lib" "$twin" || fail "$lib and $twin differ: a model's FMI 2.0 and 3.0 FMUs must hold the same library"
done
h="$out/fmu/fmi2/Helicopter2DOF/binaries/${folders[0]}/Helicopter2DOF.$ext"
for id in QuantizedAdaptiveController AeroDAQ; do
    cmp -s "$h" "$out/fmu/fmi2/$id/binaries/${folders[0]}/$id.$ext" || fail "the $id binary differs from Helicopter2DOF's (one library serves the three models)"
done
echo "${#libraries[@]} binaries, each a model's in both versions"

# The names `export_fmus!` expands: `fn fmiXName` for the functions written out, and one line
# per function of the signature lists, `            fmiXName(...`.
names() { { grep -ho "fn fmi$1[A-Za-z0-9]*" "$2" | cut -c4-; grep -ho "^            fmi$1[A-Za-z0-9]*(" "$2" | tr -d ' ('; } | sort -u; }
fmi2_names="$(names 2 crates/fmu-core/src/fmi2/exports.rs)"
fmi3_names="$(names 3 crates/fmu-core/src/fmi3/exports.rs)"
[[ $(echo "$fmi2_names" | wc -l) == 44 ]] || fail "expected the 44 fmi2 functions in crates/fmu-core/src/fmi2/exports.rs, found $(echo "$fmi2_names" | wc -l)"
[[ $(echo "$fmi3_names" | wc -l) == 75 ]] || fail "expected the 75 fmi3 functions in crates/fmu-core/src/fmi3/exports.rs, found $(echo "$fmi3_names" | wc -l)"
expected="$(printf '%s\n%s\n' "$fmi2_names" "$fmi3_names" | sort)"
for lib in $(for l in "${libraries[@]}"; do echo "$l"; done | grep /fmi2/); do
    name="${lib#"$out/fmu/"}"
    if [[ $platform == windows ]]; then
        "$tools-objdump" -p "$lib" >"$out/header.txt"
        grep -q "^Magic.*020b" "$out/header.txt" && grep -q "^architecture: i386:x86-64" <("$tools-objdump" -f "$lib") || fail "$name is not a PE32+ x86-64 DLL"
        imports="$(awk '/DLL Name:/ {print $3}' "$out/header.txt" | sort -u)"
        # What every Windows 10 or later has; libgcc and winpthread are linked statically.
        allowed=" KERNEL32.dll msvcrt.dll ntdll.dll USERENV.dll WS2_32.dll bcryptprimitives.dll ADVAPI32.dll api-ms-win-core-synch-l1-2-0.dll "
        exports="$(awk '/\[Ordinal\/Name Pointer\] Table/ {on = 1; next} on && /^[ \t]*\[/ {print $NF; next} on {on = 0}' "$out/header.txt" | sort)"
    else
        "$tools-readelf" -h "$lib" | grep -q "Machine: *AArch64" || fail "$name is not an AArch64 ELF: $("$tools-readelf" -h "$lib" | grep Machine)"
        imports="$("$tools-readelf" -d "$lib" | awk '/\(NEEDED\)/ {gsub(/[][]/, "", $NF); print $NF}' | sort -u)"
        allowed=" libc.so.6 libm.so.6 libgcc_s.so.1 ld-linux-aarch64.so.1 "
        exports="$("$tools-nm" -D --defined-only "$lib" | awk '{print $NF}' | sort)"
    fi
    for d in $imports; do
        [[ $allowed == *" $d "* ]] || fail "$name depends on $d, which is not a system library"
    done
    if [[ $exports != "$expected" ]]; then
        diff <(echo "$expected") <(echo "$exports") >&2 || true
        fail "$name does not export exactly the 44 fmi2 and 75 fmi3 functions (< missing, > extra)"
    fi
    echo "$name: depends on $(echo $imports); exports the 44 fmi2 and 75 fmi3 functions and nothing else"
done

echo "== the master for both platforms"
gcc -O2 -std=c99 -D_POSIX_C_SOURCE=200809L -Wall -Wextra -ffp-contract=off -o "$out/loader" "$here/loader.c" -ldl
if [[ $platform == windows ]]; then
    "$tools-gcc" -O2 -Wall -Wextra -ffp-contract=off -o "$out/loader.exe" "$here/loader.c"
    master="$out/loader.exe"
    # shellcheck source=tests/platforms/wine-env.sh
    source "$here/wine-env.sh"
    wine_prefix "$out/wineprefix"
    wine_server_hold
    on() { "$WINE" "$@" | tr -d '\r'; }
else
    "$tools-gcc" -O2 -std=c99 -D_POSIX_C_SOURCE=200809L -Wall -Wextra -ffp-contract=off -o "$out/loader-aarch64" "$here/loader.c" -ldl
    master="$out/loader-aarch64"
    on() { qemu-aarch64 -L /usr/aarch64-linux-gnu "$@"; }
fi

status=0
runner="$out/runner"
"$root/target/release/aero-fmu-run" --l 0 1 --stop-time "$stop" --record-every "$every" --out "$runner" >/dev/null
for v in 2 3; do
    P="$out/fmu/fmi$v/Helicopter2DOF" C="$out/fmu/fmi$v/QuantizedAdaptiveController"
    for l in 0 1; do
        x="$out/x86_64_fmi${v}_l$l" p="$out/${platform}_fmi${v}_l$l"
        echo "== FMI $v.0, l = $l, $stop s, every ${every}th step"
        s="$(t)"; "$out/loader" run "$P" "$C" "$l" "$stop" "$every" "$x.hex" "$x.state"; echo "x86-64: $(since "$s")"
        s="$(t)"; on "$master" run "$P" "$C" "$l" "$stop" "$every" "$p.hex" "$p.state"; echo "$platform: $(since "$s")"
        if cmp "$x.hex" "$p.hex"; then
            echo "byte-identical ($(wc -l <"$x.hex") rows, $(md5sum <"$x.hex" | cut -c1-12))"
        else
            status=1
            python3 "$here/compare_hex.py" "$x.hex" "$p.hex" || true
        fi
        # The x86-64 values are those of the native runner, which equals the fmpy main job to
        # the bit (runner/tests): so the platform's values are the main job's.
        python3 "$here/compare_hex.py" --csv "$runner/closed_loop_l$l.csv" "$x.hex" \
            | sed 's/^/loader on x86-64 vs aero-fmu-run: /' || status=1
        if cmp "$x.state.plant" "$p.state.plant" && cmp "$x.state.controller" "$p.state.controller"; then
            echo "serialized FMU states: byte-identical on both platforms"
        else
            echo "serialized FMU states differ"; status=1
        fi
        # An FMU state serialized on x86-64 restored on the platform, and the reverse.
        on "$master" resume "$P" "$C" "$l" "$stop" "$every" "${p}_from_x86_64.hex" "$x.state"
        "$out/loader" resume "$P" "$C" "$l" "$stop" "$every" "${x}_from_$platform.hex" "$p.state"
        skip=$(( $(wc -l <"$x.hex") - $(wc -l <"${p}_from_x86_64.hex") ))
        tail -n +$((skip + 1)) "$x.hex" >"$x.tail.hex"
        for f in "${p}_from_x86_64" "${x}_from_$platform"; do
            if cmp -s "$x.tail.hex" "$f.hex"; then echo "$(basename "$f"): continues with the same bits"; else echo "$(basename "$f"): DIFFERS"; status=1; fi
        done
    done
done

if [[ $platform == aarch64 ]]; then
    echo "== the native runner built for aarch64"
    s="$(t)"
    target/cross-toolchain/bin/cargo build --release --quiet -Zbuild-std=std,panic_abort \
        --target aarch64-unknown-linux-gnu --target-dir target/aarch64 -p aero-fmu-run
    echo "build: $(since "$s")"
    arm_runner=target/aarch64/aarch64-unknown-linux-gnu/release/aero-fmu-run
    # Every AeroDAQ effect on: saturation, both encoders (rounded down), the rate filter,
    # noise on angles and rates, a delay.
    effects=(--daq --param AeroDAQ.voltage_limit=10 --param AeroDAQ.encoder_counts=2048 --param AeroDAQ.yaw_encoder_counts=4096
             --param AeroDAQ.encoder_floor=true --param AeroDAQ.rate_filter_cutoff=50 --param AeroDAQ.noise_angle_std=1e-4
             --param AeroDAQ.noise_rate_std=1e-3 --param AeroDAQ.noise_seed=7 --param AeroDAQ.delay_samples=2)
    for run in "table" "daq"; do
        args=(--stop-time "$stop" --record-every 1)
        [[ $run == daq ]] && args+=(--l 1 "${effects[@]}")
        s="$(t)"
        "$root/target/release/aero-fmu-run" "${args[@]}" --out "$out/runner-x86_64-$run" >/dev/null
        on "$arm_runner" "${args[@]}" --out "$out/runner-aarch64-$run" >/dev/null
        for csv in "$out/runner-x86_64-$run"/*.csv; do
            other="$out/runner-aarch64-$run/$(basename "$csv")"
            if cmp -s "$csv" "$other"; then
                echo "$run $(basename "$csv"): byte-identical ($(wc -l <"$csv") rows)"
            else
                echo "$run $(basename "$csv"): DIFFERS"; status=1
            fi
        done
        echo "$run: $(since "$s")"
    done
fi
echo "tests/platforms/run.sh $platform: $( ((status)) && echo FAILED || echo passed ) in $(since "$started")"
exit $status
