#!/usr/bin/env bash
# Fit Coulomb friction and a thrust-gain scale of the true plant to the l = 0
# hardware row of Table I, predict the other rows, draw the Fig. 9 analogue (results/calibration;
# README "The hardware calibration"). Sets up the venv and builds the FMUs and aero-fmu-run first.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/build/setup-venv.sh"
"$root/build/package.sh" >&2
cd "$root"
exec "$root/.venv/bin/python" -m experiment.calibrate "$@"
