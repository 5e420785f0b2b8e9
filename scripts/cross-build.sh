#!/usr/bin/env bash
# Cross-builds lightseek for the robot's Raspberry Pi (64-bit OS, aarch64-unknown-linux-gnu)
# with the `deploy` profile (release without debug info), into
# target/aarch64-unknown-linux-gnu/deploy: the three daemons, the ops tool `lightseek`
# (status, check-config, record, replay, recover), the ROS 2 bridge, the fleet link and
# tb3-sim (for scripts/qemu-loopback.sh; not installed on the robot).
#   scripts/cross-build.sh            the binaries
#   scripts/cross-build.sh --test     also run the pure crates' tests under qemu-user (same profile)
#   scripts/cross-build.sh --deps     only install what the build needs (CI, before building in the background)
# Installs what it needs: the rustup target, Debian's gcc-aarch64-linux-gnu (linker and the
# sysroot bindgen needs for iceoryx2) and qemu-user-static.
set -euo pipefail
cd "$(dirname "$0")/.."
target=aarch64-unknown-linux-gnu
need=()
command -v aarch64-linux-gnu-gcc >/dev/null 2>&1 || need+=(gcc-aarch64-linux-gnu libc6-dev-arm64-cross)
command -v qemu-aarch64-static >/dev/null 2>&1 || need+=(qemu-user-static)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}"
fi
rustup target list --installed | grep -qx "$target" || rustup target add "$target"
[ "${1:-}" = "--deps" ] && exit 0
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER="qemu-aarch64-static -L /usr/aarch64-linux-gnu"
export CC_aarch64_unknown_linux_gnu=aarch64-linux-gnu-gcc
# iceoryx2 runs bindgen on its C headers: point clang at the target's sysroot.
export BINDGEN_EXTRA_CLANG_ARGS_aarch64_unknown_linux_gnu="--sysroot=/usr/aarch64-linux-gnu"
export CARGO_BUILD_JOBS="${CARGO_BUILD_JOBS:-2}"
# The fleet link links Zenoh (~200 more crates): built for the robot, not in CI's --test run,
# where it would add its whole Zenoh build to the critical path (docs/fleet.md, "Footprint").
fleet=(-p fleet-link)
if [ "${1:-}" = "--test" ]; then
  fleet=()
  # The pure crates' tests, run on emulated aarch64 (qemu-user has no pty termios ioctls),
  # built with the binaries' profile, so the dependencies both need build once; their doc
  # tests run on the host (scripts/test.sh).
  LIGHTSEEK_NO_PTY=1 cargo test --profile deploy --target "$target" --tests \
    -p lightseek-tb3 -p lightseek-core -p lightseek-control -p lightseek-dxl -p lightseek-lux -p lightseek-world -p lightseek-emu \
    -p lightseek-fleet --quiet
  shift
fi
# The lab (lightseek-lab: simulate, demo, bench, ...) is a laptop's and is not built here.
cargo build --profile deploy --target "$target" --bins \
  -p lightseekd -p sensor-driver -p motor-bridge -p lightseek -p ros2-bridge -p tb3-sim "${fleet[@]}" "$@"
echo "aarch64 binaries: target/$target/deploy/{lightseekd,sensor-driver,motor-bridge,lightseek,ros2-bridge,tb3-sim${fleet:+,fleet-link}}"
