#!/usr/bin/env bash
# Runs `systemd-analyze verify` on every lightseek unit, in a throw-away root that holds the
# distribution's units and stand-ins for the binaries, so no install is needed. Any warning
# (an unknown key, a bad value) fails the check.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
command -v systemd-analyze >/dev/null || { echo "systemd-analyze not found (apt-get install systemd)"; exit 1; }
root="$(mktemp -d)"
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/usr/local/bin" "$root/etc/systemd/system" "$root/lib/systemd"
cp -r /lib/systemd/system "$root/lib/systemd/system"
for b in motor-bridge sensor-driver lightseekd lightseek ros2-bridge fleet-link; do
  printf '#!/bin/sh\n' > "$root/usr/local/bin/$b"
  chmod +x "$root/usr/local/bin/$b"
done
cp "$here"/systemd/*.service "$here"/systemd/*.target "$root/etc/systemd/system/"
units=$(cd "$here/systemd" && ls *.service *.target)
out="$(cd "$root/etc/systemd/system" && SYSTEMD_LOG_LEVEL=notice systemd-analyze verify --root="$root" $units 2>&1)" || {
  echo "$out"; echo "systemd-analyze verify failed"; exit 1; }
if [ -n "$out" ]; then echo "$out"; echo "systemd-analyze verify reported problems"; exit 1; fi
echo "systemd units: $(echo $units | wc -w) verified"
