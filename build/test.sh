#!/usr/bin/env bash
# Every test: the Rust suite (unit, FFI through the real shared library, modelDescription
# freshness, the fmi crate as importer), valgrind memcheck of the FFI suite, the Windows DLL
# under wine and the aarch64 library under qemu (imports, exports, the paper loop
# byte-identical to x86-64 Linux in both FMI versions, FMU states across platforms, the runner
# built for aarch64, and the Rust test suite built for each platform on its debug library), and
# the Python suite (fmpy validation, plant vs scipy, closed loop vs the independent reference,
# libcosim, the main job).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/build/system-deps.sh"
"$root/build/setup-venv.sh"
"$root/build/package.sh"
cd "$root"
# `cargo test` does not rebuild the cdylib that the FFI tests load; build it first.
cargo build --workspace --quiet
cargo test --workspace
# The core's public API is documented: missing docs are an error (#![deny(missing_docs)]), and
# so is any rustdoc warning.
RUSTDOCFLAGS="-D warnings" cargo doc -p fmu-core --no-deps --quiet
# The two crates another project depends on package as crates.io would take them: the core
# (with its export_fmus! macro) and the packager, each built from its packaged sources alone.
cargo package -p fmu-core -p fmu-packager --offline --allow-dirty --quiet
"$root/build/valgrind.sh"
for platform in windows aarch64; do
    "$root/tests/platforms/run.sh" "$platform"
    "$root/tests/platforms/rust-tests.sh" "$platform"
done
"$root/.venv/bin/python" -m pytest tests/python -q "$@"
