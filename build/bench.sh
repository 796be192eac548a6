#!/usr/bin/env bash
# Per-step cost of both FMUs (issue 8): the plain C baselines, the release shared library
# through dlopen, and the Rust instance called directly, pinned to one core, in one run of
# about a minute. Options go to the bench (--help lists them): --cpu N, --quick, ...
# Run it on an otherwise idle machine: a build beside it moves every figure.
set -euo pipefail
cd "$(dirname "$0")/.."
# The bench loads target/release/libaero_fmu.so, which `cargo run` of the bench does not
# refresh (it builds the library only as its dependency).
cargo build --release -p aero-fmu
exec cargo run --release -p aero-fmu-bench -- "$@"
