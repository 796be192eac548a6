#!/usr/bin/env bash
# Builds the release library and writes target/fmu/Helicopter2DOF.fmu and
# target/fmu/QuantizedAdaptiveController.fmu (and refreshes modelDescription/*.xml).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
cargo build --release --workspace --quiet
"$root/target/release/aero-fmu-package" "$@"
