#!/usr/bin/env bash
# Builds the release libraries for Linux (the normal toolchain) and for Windows (the cross
# toolchain of build/windows-toolchain.sh, set up in the build tree on the first run), and
# writes the helicopter FMUs, target/fmu/<model>.fmu (FMI 2.0) and target/fmu/fmi3/<model>.fmu
# (FMI 3.0), each with both binaries, the SSPs of the closed loop beside them (and refreshes
# modelDescription/*.xml and modelDescription/fmi3/*.xml), and the re-exported Reference FMUs
# of examples/ under target/fmu/examples/ and target/fmu/examples/fmi3/. Stops if either
# platform cannot be built.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
# The examples under examples/, each a library of its own packaged by its own command.
# Found by their manifests, so that a new example needs no line here.
mapfile -t examples < <(for m in "$root"/examples/*/Cargo.toml; do sed -n 's/^name = "\(.*\)"$/\1/p' "$m" | head -n1; done)
cargo build --release --workspace --quiet
cargo build --release --quiet --examples "${examples[@]/#/-p}"
# Packaging needs the mingw linker only; the tests (build/test.sh) also set up wine.
"$root/build/windows-toolchain.sh" --no-wine
# std is built from its sources for the target (-Zbuild-std): no prebuilt Windows std of this
# compiler's version exists here. panic_abort is only there to satisfy std's build; the
# profile's panic = "unwind" stays, so that every export can catch panics.
"$root/target/windows-toolchain/bin/cargo" build --release --quiet -Zbuild-std=std,panic_abort \
    --target x86_64-pc-windows-gnu --target-dir "$root/target/win64" -p aero-fmu "${examples[@]/#/-p}"
win="$root/target/win64/x86_64-pc-windows-gnu/release"
"$root/target/release/aero-fmu-package" --win-lib "$win/aero_fmu.dll" "$@"
for e in "${examples[@]}"; do
    "$root/target/release/examples/package-$e" --win-lib "$win/${e//-/_}.dll" --out "$root/target/fmu/examples"
done
