#!/usr/bin/env bash
# One short loopback run with aarch64 binaries under qemu-user: lightseekd and tb3-sim
# cross-built for the Pi, talking over iceoryx2 to the host's sensor-driver and motor-bridge,
# orchestrated by the host's `lightseek-lab demo`. The two serial drivers run natively because
# qemu-user does not implement the termios2 ioctl that serialport uses to set the baud rate
# ("Function not implemented"); on the Pi they run natively anyway. Passes when every process
# runs and stops cleanly and the robot moved towards the lamp. Run scripts/cross-build.sh
# first (CI does).
set -euo pipefail
cd "$(dirname "$0")/.."
target_dir="${CARGO_TARGET_DIR:-target}"
arm="$target_dir/aarch64-unknown-linux-gnu/deploy"
host="${HOST_BIN_DIR:-target/release}"
secs="${1:-20}"
for b in lightseekd sensor-driver motor-bridge tb3-sim; do
  [ -x "$arm/$b" ] || { echo "missing $arm/$b: run scripts/cross-build.sh"; exit 1; }
done
[ -x "$host/lightseek-lab" ] || cargo build --release -p lightseek-lab
wrap="$(mktemp -d)"
out="$(mktemp -d)"
trap 'rm -rf "$wrap" "$out"' EXIT
for b in lightseekd tb3-sim; do
  printf '#!/bin/sh\nexec qemu-aarch64-static -L /usr/aarch64-linux-gnu %s "$@"\n' "$(realpath "$arm/$b")" > "$wrap/$b"
  chmod +x "$wrap/$b"
done
for b in lightseek-lab sensor-driver motor-bridge; do
  [ -x "$host/$b" ] || cargo build --release --bins
  cp "$host/$b" "$wrap/$b"
done
"$wrap/lightseek-lab" demo --duration "$secs" --out "$out" > "$out/demo.txt" 2>&1 || { cat "$out/demo.txt"; tail -n 20 "$out"/logs/*.log; exit 1; }
python3 - "$out/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
codes = {name: p["exit_code"] for name, p in s["processes"]}
assert all(c == 0 for c in codes.values()), f"unclean exits: {codes}"
assert s["min_distance_m"] < 1.95, f"the robot did not approach the lamp: {s['min_distance_m']}"
print(f"qemu aarch64 loopback: {s['duration_s']:.0f} s, {s['rows']} truth rows, closest {s['min_distance_m']:.2f} m, exits {codes}")
PY
