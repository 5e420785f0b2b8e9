#!/usr/bin/env bash
# The test command: sets up the machine, then builds and runs every test in the workspace.
set -euo pipefail
cd "$(dirname "$0")/.."
# Each step's wall time (from .ci/run's start under CI).
t0=${CI_T0:-$(date +%s)}
step() { local e=$(( $(date +%s) - t0 )); echo "test.sh: $((e / 60))m$((e % 60))s: $*"; }
step setup
./scripts/setup.sh
# Two cores: keep rustc from starving the tests that share the machine.
export CARGO_BUILD_JOBS="${CARGO_BUILD_JOBS:-2}"
# The conventions of DEVELOPERS.md, enforced: formatting, module cycles and the crate graph
# (no package links a binary package; the pure crates never reach iceoryx2) first.
step lints
cargo fmt --all -- --check
python3 scripts/check-module-cycles.py
python3 scripts/check-crate-graph.py
# Clippy lints the workspace's crates while they build: clippy-driver as the compiler of
# workspace members (what `cargo clippy` does, but producing code), so every lint of
# [workspace.lints] and clippy.toml is an error in the same pass that builds the binaries,
# tests, examples and benches. `cargo clippy` would check every dependency a second time
# (about 2 of a fresh CI run's minutes; docs/reliability.md). Plain `cargo build` or
# `cargo test` afterwards rebuilds only the workspace's crates.
RUSTC_WORKSPACE_WRAPPER="$(command -v clippy-driver)"
export RUSTC_WORKSPACE_WRAPPER
export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
# The systemd units of deploy/ must pass systemd-analyze verify.
step deploy checks
./deploy/verify-units.sh
./deploy/test-install.sh
# The end-to-end tests run the workspace's binaries from target/debug.
step "build and clippy: binaries, tests, examples, benches"
cargo build --workspace --all-targets --quiet
# Doc tests first, so the run ends with nextest's summary of the whole suite.
step doc tests
cargo test --workspace --doc --quiet
step nextest
cargo nextest run --workspace --profile ci "$@"
