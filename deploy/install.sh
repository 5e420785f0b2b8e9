#!/usr/bin/env bash
# Installs lightseek on the robot's Raspberry Pi (or into --root for a staged image):
# service user, binaries (the three daemons and the ops-only `lightseek`, as
# scripts/cross-build.sh builds them with the deploy profile), /etc/lightseek configs,
# systemd units, udev rules. Idempotent:
# running it again updates binaries and units and keeps edited configs. --uninstall undoes it.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/.." && pwd)"
root="/"
bin_dir="$repo/target/aarch64-unknown-linux-gnu/deploy"
motor="opencr"
systemctl_on=1
uninstall=0
usage() {
  cat <<USAGE
usage: $0 [--bin-dir DIR] [--motor opencr|xl430] [--root DIR] [--no-systemctl] [--uninstall]
  --bin-dir DIR    where the built binaries are (default: $bin_dir)
  --motor MODE     opencr (default: the OpenCR board) or xl430 (the wheels directly via a U2D2)
  --root DIR       install into DIR instead of / (a staged image; implies --no-systemctl)
  --no-systemctl   do not reload udev/systemd or enable the units
  --uninstall      stop and remove everything this script installed (configs too)
USAGE
}
while [ $# -gt 0 ]; do
  case "$1" in
    --bin-dir) bin_dir="$2"; shift 2 ;;
    --motor) motor="$2"; shift 2 ;;
    --root) root="$2"; systemctl_on=0; shift 2 ;;
    --no-systemctl) systemctl_on=0; shift ;;
    --uninstall) uninstall=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "unknown option: $1"; usage; exit 2 ;;
  esac
done
case "$motor" in opencr|xl430) ;; *) echo "--motor must be opencr or xl430, got '$motor'"; exit 2 ;; esac
[ "$(id -u)" -eq 0 ] || [ "$root" != "/" ] || { echo "run as root (sudo $0 ...)"; exit 1; }

bins="lightseekd sensor-driver motor-bridge lightseek"
units="lightseek.target lightseekd.service lightseek-sensor-driver.service lightseek-motor-bridge.service lightseek-record.service"
# The ROS 2 bridge (docs/ros2.md): installed when built, never enabled here (off by default:
# `systemctl enable --now lightseek-ros2-bridge`).
ros2_unit="lightseek-ros2-bridge.service"
# The fleet link (docs/fleet.md): the same, installed when built, enabled by the user once its
# config names this robot (`systemctl enable --now lightseek-fleet-link`).
fleet_unit="lightseek-fleet-link.service"
p() { printf '%s%s' "${root%/}" "$1"; }
unitdir="$(p /etc/systemd/system)"
dropin="$unitdir/lightseek-motor-bridge.service.d/u2d2.conf"

if [ "$uninstall" -eq 1 ]; then
  if [ "$systemctl_on" -eq 1 ]; then
    systemctl disable --now lightseek.target $units 2>/dev/null || true
  fi
  if [ "$systemctl_on" -eq 1 ]; then systemctl disable --now $ros2_unit $fleet_unit 2>/dev/null || true; fi
  for u in $units $ros2_unit $fleet_unit; do rm -f "$unitdir/$u"; done
  rm -f "$dropin"; rmdir "$(dirname "$dropin")" 2>/dev/null || true
  for b in $bins ros2-bridge fleet-link; do rm -f "$(p /usr/local/bin/$b)"; done
  rm -f "$(p /etc/udev/rules.d/99-lightseek.rules)"
  rm -rf "$(p /etc/lightseek)" "$(p /usr/local/share/doc/lightseek)"
  if [ "$systemctl_on" -eq 1 ]; then
    systemctl daemon-reload; udevadm control --reload || true
    if id lightseek >/dev/null 2>&1; then userdel lightseek || true; fi
  fi
  echo "lightseek removed from $root"
  exit 0
fi

for b in $bins; do
  [ -x "$bin_dir/$b" ] || { echo "missing $bin_dir/$b: build first (scripts/cross-build.sh) or pass --bin-dir"; exit 1; }
done
# The robot gets the ops tool only (status, check-config, record, replay, recover). The lab's
# binary (lightseek-lab, linking the simulator and tb3-sim) copied in as lightseek: refused.
if grep -qa 'lightseek-lab bench --quick' "$bin_dir/lightseek"; then
  echo "$bin_dir/lightseek is the lab's binary (lightseek-lab): build the robot's with scripts/cross-build.sh"
  exit 1
fi

# One unprivileged user for every process: iceoryx2 services are only openable by their owner.
if [ "$root" = "/" ]; then
  id lightseek >/dev/null 2>&1 || useradd --system --user-group --no-create-home --shell /usr/sbin/nologin lightseek
  usermod -a -G dialout lightseek
fi

install -d -m 0755 "$(p /usr/local/bin)" "$unitdir" "$(p /etc/udev/rules.d)" "$(p /usr/local/share/doc/lightseek)"
install -d -m 0755 "$(p /etc/lightseek)"
for b in $bins; do install -m 0755 "$bin_dir/$b" "$(p /usr/local/bin/$b)"; done
for u in $units; do install -m 0644 "$here/systemd/$u" "$unitdir/$u"; done
install -m 0644 "$here/udev/99-lightseek.rules" "$(p /etc/udev/rules.d/99-lightseek.rules)"
install -m 0644 "$repo/README.md" "$(p /usr/local/share/doc/lightseek/README.md)"
# Configs: installed once; an edited config is never overwritten.
for c in lightseekd sensor-driver motor-bridge record; do
  src="$here/config/$c.toml"
  [ "$c" = motor-bridge ] && src="$here/config/motor-bridge-$motor.toml"
  dst="$(p /etc/lightseek/$c.toml)"
  [ -e "$dst" ] || install -m 0644 "$src" "$dst"
done
if [ -x "$bin_dir/ros2-bridge" ]; then
  install -m 0755 "$bin_dir/ros2-bridge" "$(p /usr/local/bin/ros2-bridge)"
  install -m 0644 "$here/systemd/$ros2_unit" "$unitdir/$ros2_unit"
  install -m 0644 "$repo/docs/ros2.md" "$(p /usr/local/share/doc/lightseek/ros2.md)"
  [ -e "$(p /etc/lightseek/ros2.toml)" ] || install -m 0644 "$here/config/ros2.toml" "$(p /etc/lightseek/ros2.toml)"
fi
if [ -x "$bin_dir/fleet-link" ]; then
  install -m 0755 "$bin_dir/fleet-link" "$(p /usr/local/bin/fleet-link)"
  install -m 0644 "$here/systemd/$fleet_unit" "$unitdir/$fleet_unit"
  install -m 0644 "$repo/docs/fleet.md" "$(p /usr/local/share/doc/lightseek/fleet.md)"
  [ -e "$(p /etc/lightseek/fleet-link.toml)" ] || install -m 0644 "$here/config/fleet-link.toml" "$(p /etc/lightseek/fleet-link.toml)"
fi
if [ "$motor" = xl430 ]; then
  install -d -m 0755 "$(dirname "$dropin")"
  printf '[Unit]\n# U2D2 mode: bind to the U2D2 instead of the OpenCR.\nBindsTo=\nAfter=\nBindsTo=dev-u2d2.device\nAfter=dev-u2d2.device\n' > "$dropin"
  chmod 0644 "$dropin"
else
  rm -f "$dropin"; rmdir "$(dirname "$dropin")" 2>/dev/null || true
fi

if [ "$systemctl_on" -eq 1 ]; then
  udevadm control --reload && udevadm trigger --subsystem-match=tty || true
  systemctl daemon-reload
  systemctl enable lightseek.target lightseekd.service lightseek-sensor-driver.service lightseek-motor-bridge.service \
    lightseek-record.service
  echo "installed; start with: systemctl start lightseek.target"
else
  echo "installed into $root (no systemctl)"
fi
