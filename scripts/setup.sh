#!/usr/bin/env bash
# Installs what building and testing lightseek needs on a fresh Debian machine: libclang for
# iceoryx2's bindgen, the AVR toolchain, Arduino core and simavr for the firmware, and
# cargo-nextest. Idempotent; quiet when everything is there.
set -euo pipefail
need_apt=()
command -v clang >/dev/null 2>&1 || need_apt+=(clang)
ls /usr/lib/llvm-*/lib/libclang*.so* >/dev/null 2>&1 || need_apt+=(libclang-dev)
command -v pkg-config >/dev/null 2>&1 || need_apt+=(pkg-config)
command -v python3 >/dev/null 2>&1 || need_apt+=(python3)
python3 -m pip --version >/dev/null 2>&1 || need_apt+=(python3-pip)
command -v systemd-analyze >/dev/null 2>&1 || need_apt+=(systemd)
# The sensor sketches: built for the Uno and run on an emulated one (scripts/build-firmware.sh).
for pkg in gcc-avr avr-libc arduino-core-avr simavr libsimavr-dev libelf-dev; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}"
fi
# The official Python MCAP reader: the recorder's torn-file test opens repaired files with it.
python3 -c 'import importlib.metadata as m, sys; sys.exit(not m.version("mcap").startswith("1.6."))' 2>/dev/null || PIP_BREAK_SYSTEM_PACKAGES=1 PIP_ROOT_USER_ACTION=ignore python3 -m pip install --quiet --disable-pip-version-check "mcap==1.6.*"
# Eclipse Cyclone DDS for Python: the independent ROS 2 peer of the ros2-bridge interop test.
python3 -c 'import importlib.metadata as m, sys; sys.exit(not m.version("cyclonedds").startswith("11."))' 2>/dev/null || PIP_BREAK_SYSTEM_PACKAGES=1 PIP_ROOT_USER_ACTION=ignore python3 -m pip install --quiet --disable-pip-version-check "cyclonedds==11.*"
# Eclipse Zenoh for Python: the fleet link's interop test runs its router and reads the fleet
# message with an independent decoder.
python3 -c 'import importlib.metadata as m, sys; sys.exit(not m.version("eclipse-zenoh").startswith("1.10."))' 2>/dev/null || PIP_BREAK_SYSTEM_PACKAGES=1 PIP_ROOT_USER_ACTION=ignore python3 -m pip install --quiet --disable-pip-version-check "eclipse-zenoh==1.10.*"
# The test command checks formatting and lints.
cargo fmt --version >/dev/null 2>&1 || rustup component add rustfmt
cargo clippy --version >/dev/null 2>&1 || rustup component add clippy
if ! cargo nextest --version >/dev/null 2>&1; then
  cargo install cargo-nextest --locked
fi
