#!/usr/bin/env bash
# The GPU benchmark of the Performance issue, for a machine with a GPU:
# builds the release binary and runs the bed at 10k, 100k and 1M spheres on
# the hardware adapter. Writes $OUT/bench.json (OUT defaults to ./out) and
# $OUT/bench.txt (the key=value lines) and $OUT/bench.log (the log).
# Extra arguments go to `scoop bench` (e.g. --steps 2000). Then (unless
# SCOOP_BENCH_SCOOP=0) it forms the default pile and runs the optimised scoop
# on the GPU: $OUT/pile/pile.json and $OUT/optimised/summary.json hold the wall times.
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
# A whole scoop on the GPU (the Performance issue's target 4): the default
# pile formed, then the optimised scoop; wall times in the summaries.
if [ "${SCOOP_BENCH_SCOOP:-1}" = "1" ]; then
    ./target/release/scoop pile scenes/pile.json --out "$OUT/pile" --adapter hardware 2>>"$OUT/bench.log" || true
    mkdir -p out/pile && cp "$OUT/pile/pile.ckpt" out/pile/pile.ckpt
    ./target/release/scoop run scenes/optimised.json --out "$OUT/optimised" --adapter hardware \
        2>>"$OUT/bench.log" | tee "$OUT/scoop.txt"
fi
