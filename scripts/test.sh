#!/usr/bin/env bash
# Every test: formatting, clippy and rustdoc warnings, the Rust unit and integration tests of the workspace, then the Python tests
# (FMPy co-simulation, FMI conformance, Pinocchio reference, fmpy validate).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
# Every temporary file of the run (FMPy's extracted FMUs, the fuzzer's and the masters' work
# directories) under one directory that goes with the run, even when a test leaves one behind.
TMPDIR="$(mktemp -d "${TMPDIR:-/tmp}/mfosc-test.XXXXXX")"
export TMPDIR
trap 'rm -rf "$TMPDIR"' EXIT
echo "== cargo fmt --check (rustfmt.toml)"
cargo fmt --all --check
echo "== cargo test (release profile: shares the FMU build's artifacts)"
cargo test -q --release --workspace
# clippy and rustdoc beside pytest; no test runs cargo (they use the binaries built above),
# so none waits for the lock they hold.
echo "== cargo clippy -D warnings, cargo doc -D warnings (in the background, reported after pytest)"
clippy_log="$(mktemp)"
(cargo clippy -q --workspace --all-targets --release -- -D warnings &&
    RUSTDOCFLAGS="-D warnings" cargo doc -q --workspace --no-deps) >"$clippy_log" 2>&1 &
clippy_pid=$!
# one worker per core, each taking whole modules (a module's fixtures run once, on one worker)
echo "== pytest (pytest-xdist: -n auto --dist loadfile)"
pytest_status=0
.venv/bin/python -m pytest -q -n auto --dist loadfile tests || pytest_status=$?
clippy_status=0
wait "$clippy_pid" || clippy_status=$?
if [ "$clippy_status" -ne 0 ]; then
    echo "== cargo clippy or cargo doc failed:"
    cat "$clippy_log"
fi
rm -f "$clippy_log"
[ "$pytest_status" -eq 0 ] && [ "$clippy_status" -eq 0 ]
