#!/usr/bin/env bash
# The GPU benchmark of the Performance issue, for a machine with a GPU:
# builds the release binary and runs the bed at 10k, 100k and 1M spheres on
# the hardware adapter. Writes $OUT/bench.json (OUT defaults to ./out) and
# $OUT/bench.txt (the key=value lines) and $OUT/bench.log (the log).
# Extra arguments go to `scoop bench` (e.g. --steps 2000).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
OUT="${OUT:-./out}"
mkdir -p "$OUT"
# shellcheck source=scripts/setup.sh
source scripts/setup.sh
cargo build --release --quiet
./target/release/scoop adapters 2>>"$OUT/bench.log" | tee "$OUT/adapters.txt"
./target/release/scoop bench --particles 10000,100000,1000000 --adapter hardware \
    --out "$OUT/bench.json" "$@" 2>>"$OUT/bench.log" | tee "$OUT/bench.txt"
echo "wrote $OUT/bench.json" >&2
