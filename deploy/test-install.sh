#!/usr/bin/env bash
# Checks install.sh into a throw-away root: the files land with the right modes, a second run
# changes nothing and keeps an edited config, --motor xl430 adds the U2D2 drop-in, and
# --uninstall removes everything.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
t="$(mktemp -d)"
trap 'rm -rf "$t"' EXIT
mkdir -p "$t/bin" "$t/root"
for b in lightseekd sensor-driver motor-bridge lightseek ros2-bridge fleet-link; do printf '#!/bin/sh\n' > "$t/bin/$b"; chmod +x "$t/bin/$b"; done
fail() { echo "install test: $*"; exit 1; }
"$here/install.sh" --root "$t/root" --bin-dir "$t/bin" >/dev/null
for f in usr/local/bin/lightseekd usr/local/bin/motor-bridge etc/lightseek/lightseekd.toml \
         etc/lightseek/motor-bridge.toml etc/systemd/system/lightseek.target \
         etc/systemd/system/lightseekd.service etc/udev/rules.d/99-lightseek.rules \
         etc/systemd/system/lightseek-record.service etc/lightseek/record.toml \
         usr/local/bin/ros2-bridge etc/systemd/system/lightseek-ros2-bridge.service etc/lightseek/ros2.toml \
         usr/local/bin/fleet-link etc/systemd/system/lightseek-fleet-link.service etc/lightseek/fleet-link.toml; do
  [ -e "$t/root/$f" ] || fail "missing $f"
done
[ "$(stat -c %a "$t/root/usr/local/bin/lightseekd")" = 755 ] || fail "binary mode"
[ "$(stat -c %a "$t/root/etc/lightseek/lightseekd.toml")" = 644 ] || fail "config mode"
grep -q 'mode = "opencr"' "$t/root/etc/lightseek/motor-bridge.toml" || fail "opencr config"
# The ROS 2 bridge ships off: network control disabled in its config.
grep -A2 '^\[cmd_vel\]' "$t/root/etc/lightseek/ros2.toml" | grep -q 'enabled = false' || fail "ros2 cmd_vel on"
# Nothing world-writable.
[ -z "$(find "$t/root" -perm -o+w ! -type l)" ] || fail "world-writable files: $(find "$t/root" -perm -o+w ! -type l)"
echo 'rate_hz = 200.0' >> "$t/root/etc/lightseek/lightseekd.toml"
before="$(cd "$t/root" && find . -type f | sort | xargs md5sum)"
"$here/install.sh" --root "$t/root" --bin-dir "$t/bin" >/dev/null
after="$(cd "$t/root" && find . -type f | sort | xargs md5sum)"
[ "$before" = "$after" ] || fail "second run changed files"
"$here/install.sh" --root "$t/root" --bin-dir "$t/bin" --motor xl430 >/dev/null
[ -e "$t/root/etc/systemd/system/lightseek-motor-bridge.service.d/u2d2.conf" ] || fail "no U2D2 drop-in"
"$here/install.sh" --root "$t/root" --uninstall >/dev/null
left="$(find "$t/root" -type f)"
[ -z "$left" ] || fail "left behind: $left"
if "$here/install.sh" --root "$t/root" --bin-dir "$t/bin" --motor foo >/dev/null 2>&1; then fail "accepted --motor foo"; fi
# The lab's binary copied in as lightseek is not installed on the robot.
printf '#!/bin/sh\n# lightseek-lab bench --quick\n' > "$t/bin/lightseek"
if "$here/install.sh" --root "$t/root" --bin-dir "$t/bin" >/dev/null 2>&1; then fail "installed the lab as lightseek"; fi
[ ! -e "$t/root/usr/local/bin/lightseek" ] || fail "a refused install left files"
echo "install script: install, idempotent re-run, xl430 drop-in, uninstall, ops-only lightseek: ok"
