#!/usr/bin/env bash
# Creates .venv with the pinned Python packages of requirements.txt (once; again when the
# requirements change).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="$root/.venv"
stamp="$venv/.requirements"
if [ -x "$venv/bin/python" ] && cmp -s "$root/requirements.txt" "$stamp"; then
  exit 0
fi
echo "setting up $venv (pinned packages from requirements.txt)" >&2
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check -r "$root/requirements.txt"
cp "$root/requirements.txt" "$stamp"
