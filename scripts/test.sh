#!/usr/bin/env bash
# Every test: formatting and clippy, the Rust unit and integration tests of the workspace, then the Python tests
# (FMPy co-simulation, FMI conformance, Pinocchio reference, fmpy validate).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
echo "== cargo fmt --check (rustfmt.toml)"
cargo fmt --all --check
echo "== cargo clippy -D warnings"
cargo clippy -q --workspace --all-targets --release -- -D warnings
echo "== cargo test (release profile: shares the FMU build's artifacts)"
cargo test -q --release --workspace
echo "== pytest"
.venv/bin/python -m pytest -q tests
