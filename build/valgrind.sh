#!/usr/bin/env bash
# The FFI test suite under valgrind memcheck: zero errors and nothing definitely lost.
# The memory-in-use test is skipped here (valgrind replaces the allocator whose statistics it
# reads, and checks for leaks itself); it runs without valgrind in `cargo test`. The random-call drivers
# (FMI 2.0 and 3.0) run a reduced number of sequences (AERO_FMU_RANDOM_CASES), the FMI 3.0
# comparisons and AeroDAQ's 3-FMU loop 1 s loops (AERO_FMU_LOOP_SECONDS), to keep the time
# reasonable.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
command -v valgrind >/dev/null || { echo "valgrind is not installed" >&2; exit 1; }
cargo build --quiet
mapfile -t bins < <(cargo test --no-run --message-format=json --test ffi --test state_machine --test fmu_state --test robustness --test random_calls --test model_exchange --test hostile_arguments --test fmi3 --test fmi3_state_machine \
  --test fmi3_random_calls --test caught_panic --test fmi3_caught_panic --test daq --test every_fmu 2>/dev/null |
  python3 -c 'import sys, json
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["kind"] == ["test"]:
        print(m["executable"])')
[ "${#bins[@]}" -eq 14 ] || { echo "expected 14 test binaries, found ${#bins[@]}" >&2; exit 1; }
export AERO_FMU_RANDOM_CASES="${AERO_FMU_RANDOM_CASES:-8}"
export AERO_FMU_LOOP_SECONDS="${AERO_FMU_LOOP_SECONDS:-1}"
for b in "${bins[@]}"; do
  echo "valgrind: $(basename "$b")"
  valgrind --quiet --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite \
    --show-leak-kinds=definite "$b" --test-threads=1 --skip ten_thousand_instantiate -q
done
echo "valgrind: 0 errors, 0 bytes definitely lost"
