#!/usr/bin/env bash
# Builds every sketch in firmware/ for the Arduino Uno (atmega328p, 16 MHz) with Debian's
# gcc-avr, avr-libc and arduino-core-avr, the way `arduino-cli compile --fqbn arduino:avr:uno`
# does (the core's platform.txt recipes: same flags, the .ino turned into a .cpp with the
# Arduino.h include, prototypes and #line directives), with the sketch's own code built with
# -Wall -Wextra -Werror. Prints each sketch's flash and RAM use (avr-size) against the Uno's
# limits. Then builds the simulator harness (firmware/sim/avr-board.c) on libsimavr.
#
#   scripts/build-firmware.sh                         # every sketch + the harness -> target/firmware
#   scripts/build-firmware.sh --out DIR               # elsewhere
#   scripts/build-firmware.sh --sketch bh1750 --name bh1750-highres -DBH1750_LOW_RES=0
#                                                     # one test build: DIR/bh1750-highres/bh1750.elf
#   scripts/build-firmware.sh --no-sim                # sketches only
#   scripts/build-firmware.sh --src DIR --sketch bh1750 --name NAME
#                                                     # DIR/bh1750/bh1750.ino (a test build
#                                                     # with a defect) -> OUT/NAME/bh1750.elf
#
# Install the toolchain with scripts/setup.sh (apt: gcc-avr avr-libc arduino-core-avr simavr
# libsimavr-dev). Outputs: DIR/<name>/<sketch>.{elf,hex,ino.cpp}, DIR/avr-board.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="$ROOT/target/firmware"
ONLY=""
NAME=""
SRC="$ROOT/firmware"
DEFINES=()
SIM=1
while [ $# -gt 0 ]; do
  case "$1" in
    --out) OUT="$2"; shift 2 ;;
    --sketch) ONLY="$2"; shift 2 ;;
    --name) NAME="$2"; shift 2 ;;
    --no-sim) SIM=0; shift ;;
    --src) SRC="$2"; shift 2 ;;
    -D*) DEFINES+=("$1"); shift ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "build-firmware.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
if [ -n "$NAME" ] && [ -z "$ONLY" ]; then
  echo "build-firmware.sh: --name needs --sketch" >&2; exit 2
fi

# The Debian-packaged Arduino AVR core (1.8.7), board arduino:avr:uno (boards.txt).
AVR="${ARDUINO_AVR_DIR:-/usr/share/arduino/hardware/arduino/avr}"
CORE="$AVR/cores/arduino"
VARIANT="$AVR/variants/standard"
WIRE="$AVR/libraries/Wire/src"
MCU=atmega328p
F_CPU=16000000L
FLASH_MAX=32256   # uno.upload.maximum_size (the bootloader takes the rest)
RAM_MAX=2048      # uno.upload.maximum_data_size
# arduino-cli's runtime.ide.version.
ARDUINO_VERSION=10607
for tool in avr-gcc avr-g++ avr-gcc-ar avr-objcopy avr-size; do
  command -v "$tool" >/dev/null || { echo "build-firmware.sh: $tool missing (scripts/setup.sh installs gcc-avr)" >&2; exit 1; }
done
[ -f "$CORE/Arduino.h" ] || { echo "build-firmware.sh: no Arduino core at $AVR (apt-get install arduino-core-avr)" >&2; exit 1; }

# platform.txt: compiler.{c,cpp,S}.flags and compiler.c.elf.flags; the warning level is
# arduino-cli's default ("none": -w) for the core and library, "all" + -Werror for the sketch.
COMMON=(-mmcu=$MCU -DF_CPU=$F_CPU -DARDUINO=$ARDUINO_VERSION -DARDUINO_AVR_UNO -DARDUINO_ARCH_AVR)
CFLAGS=(-c -g -Os -std=gnu11 -ffunction-sections -fdata-sections -MMD -flto -fno-fat-lto-objects)
CXXFLAGS=(-c -g -Os -std=gnu++11 -fpermissive -fno-exceptions -ffunction-sections -fdata-sections
  -fno-threadsafe-statics -Wno-error=narrowing -MMD -flto)
SFLAGS=(-c -g -x assembler-with-cpp -flto -MMD)
LDFLAGS=(-w -Os -g -flto -fuse-linker-plugin -Wl,--gc-sections -mmcu=$MCU)
SKETCH_WARN=(-Wall -Wextra -Werror)
INCLUDES=(-I"$CORE" -I"$VARIANT")
# Debian's gcc-avr 5.4 float.h defines DECIMAL_DIG only for C99, not C++11 (gcc >= 7 does,
# the Arduino IDE ships 7.3); the core's WString.cpp needs it. Its value is gcc's own.
CORE_FIX=(-DDECIMAL_DIG=__DECIMAL_DIG__)

mkdir -p "$OUT"

# The core and Wire once per output directory (they take no sketch options).
build_core() {
  local dir="$OUT/core"
  if [ -f "$dir/core.a" ] && [ -f "$dir/wire.stamp" ]; then return; fi
  rm -rf "$dir"; mkdir -p "$dir"
  local src obj
  for src in "$CORE"/*.c "$CORE"/*.cpp "$CORE"/*.S; do
    obj="$dir/$(basename "$src").o"
    case "$src" in
      *.c) avr-gcc -w "${CFLAGS[@]}" "${COMMON[@]}" "${INCLUDES[@]}" "$src" -o "$obj" ;;
      *.cpp) avr-g++ -w "${CXXFLAGS[@]}" "${COMMON[@]}" "${CORE_FIX[@]}" "${INCLUDES[@]}" "$src" -o "$obj" ;;
      *.S) avr-gcc "${SFLAGS[@]}" "${COMMON[@]}" "${INCLUDES[@]}" "$src" -o "$obj" ;;
    esac
    avr-gcc-ar rcs "$dir/core.a" "$obj"
  done
  mkdir -p "$dir/wire"
  avr-g++ -w "${CXXFLAGS[@]}" "${COMMON[@]}" "${INCLUDES[@]}" -I"$WIRE" "$WIRE/Wire.cpp" -o "$dir/wire/Wire.cpp.o"
  avr-gcc -w "${CFLAGS[@]}" "${COMMON[@]}" "${INCLUDES[@]}" -I"$WIRE" "$WIRE/utility/twi.c" -o "$dir/wire/twi.c.o"
  touch "$dir/wire.stamp"
}

# The .ino -> .cpp step of arduino-cli: Arduino.h first, then a prototype for every
# top-level function (each after a #line naming its definition) just before the first
# function definition, and #line directives so errors name the .ino's own lines.
preprocess() {
  local ino="$1" cpp="$2"
  awk -v file="$ino" '
    { lines[NR] = $0 }
    /^[A-Za-z_][A-Za-z0-9_]*[ *&]+[A-Za-z_][A-Za-z0-9_]*[ ]*\([^;]*\)[ ]*(const[ ]*)?\{[ ]*$/ {
      if (!first) first = NR
      proto = $0; sub(/[ ]*\{[ ]*$/, ";", proto)
      nproto++; pline[nproto] = NR; ptext[nproto] = proto
    }
    END {
      print "#include <Arduino.h>"
      printf "#line 1 \"%s\"\n", file
      for (i = 1; i < first || (first == 0 && i <= NR); i++) print lines[i]
      if (first) {
        for (p = 1; p <= nproto; p++) { printf "#line %d \"%s\"\n%s\n", pline[p], file, ptext[p] }
        printf "#line %d \"%s\"\n", first, file
        for (i = first; i <= NR; i++) print lines[i]
      }
    }' "$ino" > "$cpp"
}

build_sketch() {
  local sketch="$1" name="$2"; shift 2
  local ino="$SRC/$sketch/$sketch.ino" dir="$OUT/$name"
  [ -f "$ino" ] || { echo "build-firmware.sh: no sketch $ino" >&2; exit 1; }
  mkdir -p "$dir"
  preprocess "$ino" "$dir/$sketch.ino.cpp"
  local libs=() incs=()
  if grep -q '#include <Wire.h>' "$ino"; then libs=("$OUT/core/wire/Wire.cpp.o" "$OUT/core/wire/twi.c.o"); incs=(-I"$WIRE"); fi
  avr-g++ "${SKETCH_WARN[@]}" "${CXXFLAGS[@]}" "${COMMON[@]}" "$@" "${INCLUDES[@]}" "${incs[@]}" \
    "$dir/$sketch.ino.cpp" -o "$dir/$sketch.ino.cpp.o"
  # The outputs are written under a temporary name and renamed into place: a board or a
  # stack may be reading the previous ELF while another test rebuilds it (the builds hold
  # a lock, the readers do not), and a rename never shows a reader half a file.
  avr-gcc "${LDFLAGS[@]}" -o "$dir/$sketch.elf.tmp$$" "$dir/$sketch.ino.cpp.o" "${libs[@]}" "$OUT/core/core.a" -L"$OUT" -lm
  avr-objcopy -O ihex -R .eeprom "$dir/$sketch.elf.tmp$$" "$dir/$sketch.hex.tmp$$"
  mv -f "$dir/$sketch.hex.tmp$$" "$dir/$sketch.hex"
  mv -f "$dir/$sketch.elf.tmp$$" "$dir/$sketch.elf"
  # recipe.size.regex: flash = .text + .data; RAM = .data + .bss + .noinit.
  avr-size -A "$dir/$sketch.elf" | awk -v n="$name" -v fm=$FLASH_MAX -v rm=$RAM_MAX -v d="$*" '
    $1 == ".text" || $1 == ".data" { flash += $2 }
    $1 == ".data" || $1 == ".bss" || $1 == ".noinit" { ram += $2 }
    END {
      printf "%-22s flash %5d / %d bytes (%2d%%), RAM %4d / %d bytes (%2d%%)%s\n", n, flash, fm, 100 * flash / fm, ram, rm, 100 * ram / rm, (d == "" ? "" : "  [" d "]")
      if (flash > fm || ram > rm) exit 1
    }'
}

build_core
if [ -n "$ONLY" ]; then
  build_sketch "$ONLY" "${NAME:-$ONLY}" "${DEFINES[@]}"
else
  for ino in "$SRC"/*/*.ino; do
    sketch="$(basename "$(dirname "$ino")")"
    [ "$(basename "$ino" .ino)" = "$sketch" ] || continue
    build_sketch "$sketch" "$sketch" "${DEFINES[@]}"
  done
fi

# The harness: C on libsimavr (static library from libsimavr-dev, needs libelf).
if [ "$SIM" = 1 ]; then
  if [ -f /usr/include/simavr/sim_avr.h ]; then
    src="$ROOT/firmware/sim/avr-board.c"
    if [ ! -x "$OUT/avr-board" ] || [ "$src" -nt "$OUT/avr-board" ]; then
      gcc -O2 -std=gnu11 -Wall -Wextra -Werror -I/usr/include/simavr -o "$OUT/avr-board.tmp$$" "$src" \
        -lsimavr -lelf -lutil -lm
      mv -f "$OUT/avr-board.tmp$$" "$OUT/avr-board"
    fi
    echo "avr-board              $OUT/avr-board"
  else
    echo "build-firmware.sh: libsimavr-dev not installed: harness not built" >&2
  fi
fi
