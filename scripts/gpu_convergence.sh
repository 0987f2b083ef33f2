#!/usr/bin/env bash
# The particle-size study (docs/scoop.md, "The particle size") on a machine
# with a GPU: forms the convergence piles that are missing
# (scenes/convergence/pile_<size>.json into out/convergence/pile_<size>/,
# where the scoop scenes look for them), runs each size's sweep
# (sweep_<size>.json, 27 scoops: one-step, coordinated and optimised at
# l = 30, 60, 90 mm, three replicas each) into $OUT/<size>, then `scoop
# convergence` of the sizes into $OUT/summary (convergence.{json,md,png}).
# Finished runs are kept: run it again to go on where it stopped.
#
#   SCOOP_BIN=.gpu/scoop bash scripts/gpu_convergence.sh   (after scripts/gpu_prepare.sh)
#
# SCOOP_SIZES (default "r6 r4p5 r3"), SCOOP_JOBS (scoops side by side on
# the adapter, default 4), SCOOP_SHARD (a shard i/n of every sweep, for a
# partial run) and SCOOP_GPU_ADAPTER (default hardware; software for a dry
# run on a CPU) change what runs. Also writes $OUT/diagnostics.txt (the
# Vulkan set-up, scripts/gpu_env.sh), $OUT/adapters.txt, each pile's
# pile.json and pile.png as $OUT/pile_<size>.{json,png}, the log
# $OUT/convergence.log and the wall times $OUT/times.txt.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
OUT="${OUT:-./out/convergence-gpu}"
SIZES="${SCOOP_SIZES:-r6 r4p5 r3}"
JOBS="${SCOOP_JOBS:-4}"
ADAPTER="${SCOOP_GPU_ADAPTER:-hardware}"
mkdir -p "$OUT"
# shellcheck source=scripts/gpu_env.sh
source scripts/gpu_env.sh
log="$OUT/convergence.log"
"$BIN" adapters 2>>"$log" | tee "$OUT/adapters.txt"
stamp() { echo "$1 $(( $(date +%s) - start ))" >>"$OUT/times.txt"; }
start=$(date +%s)
folders=()
for size in $SIZES; do
    scene="scenes/convergence/pile_${size}.json"
    [ -f "$scene" ] || { echo "gpu_convergence: no $scene (SCOOP_SIZES: r6, r4p5, r3)" >&2; exit 2; }
    pile="out/convergence/pile_${size}"
    if [ ! -f "$pile/pile.ckpt" ]; then
        "$BIN" pile "$scene" --out "$pile" --adapter "$ADAPTER" 2>>"$log"
        stamp "pile_${size}"
    fi
    cp "$pile/pile.json" "$OUT/pile_${size}.json"
    cp "$pile/pile.png" "$OUT/pile_${size}.png"
    if [ -n "${SCOOP_SHARD:-}" ]; then
        "$BIN" sweep "scenes/convergence/sweep_${size}.json" --out "$OUT/$size" \
            --shard "$SCOOP_SHARD" --adapter "$ADAPTER" 2>>"$log"
    else
        "$BIN" sweep "scenes/convergence/sweep_${size}.json" --out "$OUT/$size" \
            --jobs "$JOBS" --adapter "$ADAPTER" 2>>"$log"
    fi
    stamp "sweep_${size}"
    folders+=("$OUT/$size")
done
if [ "${#folders[@]}" -ge 2 ]; then
    "$BIN" convergence "${folders[@]}" --out "$OUT/summary" 2>>"$log"
    stamp convergence
    echo "wrote $OUT/summary/convergence.md" >&2
else
    echo "gpu_convergence: one size run; scoop convergence needs two (SCOOP_SIZES)" >&2
fi
