#!/usr/bin/env bash
# Builds the release libraries for x86-64 Linux (the normal toolchain), and for x86-64 Windows and
# aarch64 Linux (the cross toolchain of build/cross-toolchain.sh, set up in the build tree on the
# first run), and writes the helicopter FMUs, target/fmu/<model>.fmu (FMI 2.0) and
# target/fmu/fmi3/<model>.fmu (FMI 3.0), each with the three binaries, the SSPs of the closed
# loop beside them (and refreshes
# modelDescription/*.xml and modelDescription/fmi3/*.xml), and the re-exported Reference FMUs
# of examples/ under target/fmu/examples/ and target/fmu/examples/fmi3/. Stops if any platform
# cannot be built.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
# The examples under examples/, each a library of its own packaged by its own command.
# Found by their manifests, so that a new example needs no line here.
mapfile -t examples < <(for m in "$root"/examples/*/Cargo.toml; do sed -n 's/^name = "\(.*\)"$/\1/p' "$m" | head -n1; done)
cargo build --release --workspace --quiet
cargo build --release --quiet --examples "${examples[@]/#/-p}"
# Packaging needs the linkers only; the tests also set up wine and qemu (--run).
"$root/build/cross-toolchain.sh" windows aarch64
# std is built from its sources for each target (-Zbuild-std): no prebuilt std of this
# compiler's version exists here for either. panic_abort is only there to satisfy std's build;
# the profile's panic = "unwind" stays, so that every export can catch panics.
# Each into the target dir where the packager looks for that platform's library by default
# (`fmu_packager::command::run`: target/win64, target/aarch64), so that no path is given twice.
for build in x86_64-pc-windows-gnu:win64 aarch64-unknown-linux-gnu:aarch64; do
    "$root/target/cross-toolchain/bin/cargo" build --release --quiet -Zbuild-std=std,panic_abort \
        --target "${build%%:*}" --target-dir "$root/target/${build#*:}" -p aero-fmu "${examples[@]/#/-p}"
done
"$root/target/release/aero-fmu-package" "$@"
# docs/variables/<model>.md, from the same variable tables (committed: a test fails when stale).
"$root/target/release/aero-fmu-variables"
for e in "${examples[@]}"; do
    "$root/target/release/examples/package-$e" --out "$root/target/fmu/examples"
done
