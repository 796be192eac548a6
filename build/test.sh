#!/usr/bin/env bash
# Every test: the Rust suite (unit, FFI through the real shared library, modelDescription
# freshness) and the Python suite (fmpy validation, plant vs scipy, closed loop vs the
# independent reference, the main job).
set -euo pipefail
if ! command -v valgrind >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    apt-get update -qq && apt-get install -y -qq valgrind >/dev/null
  else
    echo "valgrind is needed for the memory tests: apt-get install valgrind" >&2; exit 1
  fi
fi
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/build/setup-venv.sh"
"$root/build/package.sh"
cd "$root"
# `cargo test` does not rebuild the cdylib that the FFI tests load; build it first.
cargo build --workspace --quiet
cargo test --workspace
"$root/build/valgrind.sh"
"$root/.venv/bin/python" -m pytest tests/python -q "$@"
