#!/usr/bin/env bash
# The main job: build the FMUs, then run the paper's closed-loop experiment (Figs. 5-8 and the
# Table I sweep) through fmpy. Options are passed on to experiment/run.py (see --help).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/build/setup-venv.sh"
"$root/build/package.sh"
cd "$root"
exec "$root/.venv/bin/python" -m experiment.run "$@"
