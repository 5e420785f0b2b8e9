#!/usr/bin/env bash
# Runs one or all fuzz targets (nightly + cargo-fuzz): fuzz/run.sh [TARGET] [SECONDS]
# The corpus in fuzz/corpus/<target> is the seed; new inputs go to fuzz/target/corpus/<target>
# so the repository's corpus stays small (minimise into it with `cargo fuzz cmin`).
set -euo pipefail
cd "$(dirname "$0")"
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
secs="${2:-600}"
targets="${1:-lux_parser dxl_host_parser dxl_device config fleet_link}"
[ "$targets" = all ] && targets="lux_parser dxl_host_parser dxl_device config fleet_link"
for t in $targets; do
  mkdir -p "target/corpus/$t"
  echo "== $t for $secs s"
  cargo +nightly fuzz run -O "$t" "target/corpus/$t" "corpus/$t" -- -max_total_time="$secs" -rss_limit_mb=2048 2>&1 | tail -n 4
done
