#!/usr/bin/env bash
# The GPU benchmark of the Performance issue, for a machine with a GPU:
# runs the bed at 10k, 100k and 1M spheres on the hardware adapter, then
# (unless SCOOP_BENCH_SCOOP=0) forms the default pile and runs the optimised
# scoop on the GPU (the issue's target 4), then the scaling series: beds of
# SCOOP_GPU_LAYERS lattice layers (default 16; 0 skips it) at
# SCOOP_GPU_SCALING spheres (default 10k, 100k, 1M), which all settle to the
# same contacts per sphere (`scoop bench --layers`; SCOOP_GPU_LAYERS_SETTLE
# and SCOOP_GPU_LAYERS_STEPS, default 4000 and 300).
#
# Writes into $OUT (default ./out): diagnostics.txt first (what the machine
# offers a Vulkan program: GPU, driver, manifests, libraries), bench.json,
# bench.txt (the key=value lines), bench_in_turn.txt (the first case with
# SCOOP_OVERLAP_BATCHES=0), bench.log (the log), adapters.txt, after the
# scoop pile.json and
# scoop_summary.json (the wall times) and scoop.txt, and last
# bench_layers.json and bench_layers.txt (the scaling series). The pile's
# and the scoop's full outputs go to $RUNS/pile and $RUNS/optimised (RUNS
# defaults to $OUT). Extra arguments go to the first `scoop bench` (e.g.
# --steps 2000).
#
# Builds the release binary first (scripts/setup.sh installs what it needs),
# unless SCOOP_BIN names a binary built elsewhere (scripts/gpu_prepare.sh
# makes one for a machine with no Rust and no network, with the Vulkan
# loader beside it: unpacked in .gpu/root, used from there when the machine
# has no loader; the packages in .gpu/debs). Where NVIDIA's Vulkan manifest
# is missing but its driver library is there, the script writes one. SCOOP_GPU_PARTICLES and SCOOP_GPU_ADAPTER change the cases and
# the adapter (a dry run on a CPU: SCOOP_GPU_ADAPTER=software).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
OUT="${OUT:-./out}"
RUNS="${RUNS:-$OUT}"
PARTICLES="${SCOOP_GPU_PARTICLES:-10000,100000,1000000}"
SCALING="${SCOOP_GPU_SCALING:-10000,100000,1000000}"
LAYERS="${SCOOP_GPU_LAYERS:-16}"
ADAPTER="${SCOOP_GPU_ADAPTER:-hardware}"
mkdir -p "$OUT" "$RUNS"
# shellcheck source=scripts/gpu_env.sh
source scripts/gpu_env.sh
"$BIN" adapters 2>>"$OUT/bench.log" | tee "$OUT/adapters.txt"
"$BIN" bench --particles "$PARTICLES" --adapter "$ADAPTER" \
    --out "$OUT/bench.json" "$@" 2>>"$OUT/bench.log" | tee "$OUT/bench.txt"
echo "wrote $OUT/bench.json" >&2
# the same first case with the batches in turn rather than overlapped (the
# default on a GPU): what overlapping the host's encoding and readback with
# the adapter's work gains there (bench_in_turn.txt against bench.txt)
if [ "${SCOOP_GPU_OVERLAP_AB:-1}" = "1" ]; then
    SCOOP_OVERLAP_BATCHES=0 "$BIN" bench --particles "${PARTICLES%%,*}" --adapter "$ADAPTER" \
        "$@" 2>>"$OUT/bench.log" | tee "$OUT/bench_in_turn.txt"
fi
if [ "${SCOOP_BENCH_SCOOP:-1}" = "1" ]; then
    # scenes/optimised.json starts from out/pile/pile.ckpt (formed there if missing)
    if "$BIN" pile scenes/pile.json --out "$RUNS/pile" --adapter "$ADAPTER" 2>>"$OUT/bench.log"; then
        cp "$RUNS/pile/pile.json" "$OUT/pile.json"
        if [ "$(realpath "$RUNS/pile")" != "$(realpath -m out/pile)" ]; then
            mkdir -p out/pile && cp "$RUNS/pile/pile.ckpt" out/pile/pile.ckpt
        fi
    fi
    "$BIN" run scenes/optimised.json --out "$RUNS/optimised" --adapter "$ADAPTER" \
        2>>"$OUT/bench.log" | tee "$OUT/scoop.txt"
    cp "$RUNS/optimised/summary.json" "$OUT/scoop_summary.json"
fi
if [ -n "$LAYERS" ] && [ "$LAYERS" != "0" ]; then
    # 4000 steps settle these beds to about 3.9 contacts a sphere at every size
    "$BIN" bench --particles "$SCALING" --layers "$LAYERS" --adapter "$ADAPTER" \
        --settle "${SCOOP_GPU_LAYERS_SETTLE:-4000}" --steps "${SCOOP_GPU_LAYERS_STEPS:-300}" \
        --out "$OUT/bench_layers.json" 2>>"$OUT/bench.log" | tee "$OUT/bench_layers.txt"
    echo "wrote $OUT/bench_layers.json" >&2
fi
