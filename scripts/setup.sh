#!/usr/bin/env bash
# Set-up shared by the main job and the tests: system packages, the Python venv, the FMUs.
# Idempotent: a second run only rebuilds what changed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

# fmi-sys runs bindgen at build time, which needs libclang.
# (grep the captured list: `ldconfig -p | grep -q` fails under pipefail when grep exits early.)
LIBS="$(ldconfig -p 2>/dev/null || true)"
if ! grep -q 'libclang\(-[0-9.]*\)\?\.so' <<<"$LIBS"; then
    echo "== installing libclang-dev (bindgen of fmi-sys)"
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libclang-dev >/dev/null
fi

# The Python side (FMPy master, Pinocchio reference, numpy, matplotlib, pytest), pinned.
VENV="$ROOT/.venv"
STAMP="$VENV/.requirements"
if [ ! -x "$VENV/bin/python" ] || ! cmp -s tests/requirements.txt "$STAMP"; then
    echo "== creating the Python venv in .venv"
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install -q --disable-pip-version-check -r tests/requirements.txt
    cp tests/requirements.txt "$STAMP"
fi

echo "== building the FMUs (release)"
cargo run -q --release -p fmu-build
