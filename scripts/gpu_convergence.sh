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
# Each sweep runs its scoops side by side in one engine (`--batch`, the
# number of worlds chosen from the adapter; SCOOP_BATCH=K to choose it,
# SCOOP_BATCH=off for SCOOP_JOBS processes instead, default 4). First, the
# Batch benchmark (docs/performance.md): the methods sweep with replicas
# on the default pile (15 scoops) with `--jobs $SCOOP_JOBS` and with
# `--batch`, each into a folder of its own, their wall times in
# $OUT/times.txt (SCOOP_BATCH_BENCH=0 skips it).
#
# SCOOP_SIZES (default "r6 r4p5 r3"), SCOOP_SHARD (a shard i/n of every
# sweep, for a partial run) and SCOOP_GPU_ADAPTER (default hardware;
# software for a dry run on a CPU) change what runs. Also writes
# $OUT/diagnostics.txt (the Vulkan set-up, scripts/gpu_env.sh),
# $OUT/adapters.txt, each pile's pile.json and pile.png as
# $OUT/pile_<size>.{json,png}, the log $OUT/convergence.log and the wall
# times $OUT/times.txt.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
OUT="${OUT:-./out/convergence-gpu}"
SIZES="${SCOOP_SIZES:-r6 r4p5 r3}"
JOBS="${SCOOP_JOBS:-4}"
BATCH="${SCOOP_BATCH:-auto}"
# side_by_side: how a whole sweep runs; in_shard: how a shard of it does
case "$BATCH" in
    off) side_by_side=(--jobs "$JOBS"); in_shard=() ;;
    auto) side_by_side=(--batch); in_shard=(--batch) ;;
    *) side_by_side=(--batch "$BATCH"); in_shard=(--batch "$BATCH") ;;
esac
ADAPTER="${SCOOP_GPU_ADAPTER:-hardware}"
mkdir -p "$OUT"
# shellcheck source=scripts/gpu_env.sh
source scripts/gpu_env.sh
log="$OUT/convergence.log"
"$BIN" adapters 2>>"$log" | tee "$OUT/adapters.txt"
stamp() { echo "$1 $(( $(date +%s) - start ))" >>"$OUT/times.txt"; }
start=$(date +%s)
if [ "${SCOOP_BATCH_BENCH:-1}" != 0 ]; then
    if [ ! -f out/pile/pile.ckpt ]; then
        "$BIN" pile scenes/pile.json --out out/pile --adapter "$ADAPTER" 2>>"$log"
        stamp pile_default
    fi
    t0=$(date +%s)
    "$BIN" sweep scenes/sweeps/methods_replicas.json --out "$OUT/bench_jobs" --no-animation \
        --jobs "$JOBS" --adapter "$ADAPTER" 2>>"$log"
    echo "bench methods_replicas --jobs $JOBS: $(( $(date +%s) - t0 )) s" >>"$OUT/times.txt"
    t0=$(date +%s)
    "$BIN" sweep scenes/sweeps/methods_replicas.json --out "$OUT/bench_batch" --no-animation \
        "${side_by_side[@]}" --adapter "$ADAPTER" 2>>"$log"
    echo "bench methods_replicas ${side_by_side[*]}: $(( $(date +%s) - t0 )) s" >>"$OUT/times.txt"
    stamp batch_bench
fi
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
            --shard "$SCOOP_SHARD" "${in_shard[@]}" --adapter "$ADAPTER" 2>>"$log"
    else
        "$BIN" sweep "scenes/convergence/sweep_${size}.json" --out "$OUT/$size" \
            "${side_by_side[@]}" --adapter "$ADAPTER" 2>>"$log"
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
