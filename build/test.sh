#!/usr/bin/env bash
# Every test: the Rust suite (unit, FFI through the real shared library, modelDescription
# freshness, the fmi crate as importer), valgrind memcheck of the FFI suite, the Windows DLL
# under wine (imports, exports, the paper loop byte-identical to Linux, FMU states across
# platforms, and the Rust test suite built for Windows on the debug DLL), and the Python suite (fmpy validation, plant vs scipy, closed loop vs the
# independent reference, libcosim, the main job).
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
"$root/build/valgrind.sh"
"$root/tests/windows/run.sh"
"$root/tests/windows/rust-tests.sh"
"$root/.venv/bin/python" -m pytest tests/python -q "$@"
