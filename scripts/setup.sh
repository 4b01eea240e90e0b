#!/usr/bin/env bash
# Set-up shared by the main job and the tests: system packages, the Python venv, the FMUs.
# Idempotent: a second run only rebuilds what changed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

# System packages: libclang for fmi-sys (it runs bindgen at build time), oneTBB for Ecos's
# native library (ecospy's libecosc.so links libtbb.so.12), valgrind and a C compiler for the
# memory test (tests/test_memory.py builds tests/memcheck_driver.c and runs it under memcheck).
# (grep the captured list: `ldconfig -p | grep -q` fails under pipefail when grep exits early.)
LIBS="$(ldconfig -p 2>/dev/null || true)"
MISSING=()
grep -q 'libclang\(-[0-9.]*\)\?\.so' <<<"$LIBS" || MISSING+=(libclang-dev)
grep -q 'libtbb\.so\.12 ' <<<"$LIBS" || MISSING+=(libtbb12)
command -v valgrind >/dev/null || MISSING+=(valgrind)
command -v cc >/dev/null || MISSING+=(gcc libc6-dev)
if [ "${#MISSING[@]}" -gt 0 ]; then
    echo "== installing ${MISSING[*]} (bindgen of fmi-sys; Ecos's libecosc.so; the memory test)"
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${MISSING[@]}" >/dev/null
fi

# The Python side (FMPy, libcosim and Ecos masters, Pinocchio reference, numpy, matplotlib, pytest), pinned.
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
