#!/usr/bin/env bash
# The no-hardware demo: sets up the machine, builds, then runs the whole stack (tb3-sim with
# fake devices on pseudo-terminals, motor-bridge, sensor-driver, lightseekd) on one mission.
# Report in out/demo: trace.csv, summary.json, figures, logs/. Extra flags go to
# `lightseek-lab demo` (e.g. --motor xl430, --design classic, --duration 60).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cargo build --release --bins
exec ./target/release/lightseek-lab demo --out out/demo "$@"
