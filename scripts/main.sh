#!/usr/bin/env bash
# The main job: build the FMUs, run the default closed-loop co-simulation, write
# out/closed_loop.csv and out/closed_loop.png, print a summary.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"
exec "$ROOT/.venv/bin/python" "$ROOT/scripts/run.py" "$@"
