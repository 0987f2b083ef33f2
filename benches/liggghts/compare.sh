#!/usr/bin/env bash
# Scoop against LIGGGHTS 3.8 on the same bed, side by side on this machine
# (the Performance issue's comparison). Installs Debian's `liggghts` (and
# Open MPI) if missing, exports the bed with `scoop bench-export`, runs
# LIGGGHTS on 1 rank and on 2 ranks, then `scoop bench` on the software
# adapter, and prints one key=value line each plus the ratio of Scoop to the
# faster LIGGGHTS run.
#
# Environment: N (spheres, default 30000), SETTLE (default 3000), STEPS
# (timed, default 500), OUT (folder, default out/liggghts), RANKS (default "1 2"),
# LAYERS (the bed in at most this many lattice layers, as `scoop bench
# --layers`; default: as high as half its width).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
N="${N:-30000}"
SETTLE="${SETTLE:-3000}"
STEPS="${STEPS:-500}"
OUT="${OUT:-out/liggghts}"
RANKS="${RANKS:-1 2}"
shape=()
[ -z "${LAYERS:-}" ] || shape=(--layers "$LAYERS")
# shellcheck source=scripts/setup.sh
source scripts/setup.sh

# shellcheck source=benches/liggghts/packages.sh
source benches/liggghts/packages.sh
need liggghts:liggghts mpirun:openmpi-bin

cargo build --release --quiet
mkdir -p "$OUT"
./target/release/scoop bench-export --particles "$N" "${shape[@]}" --out "$OUT"

best=0
for np in $RANKS; do
    log="$OUT/liggghts_np$np.log"
    if [ "$np" -eq 1 ]; then
        (cd "$OUT" && liggghts -in "$OLDPWD/benches/liggghts/in.bed" -var dir . \
            -var settle "$SETTLE" -var steps "$STEPS" -log none) >"$log" 2>&1
    else
        (cd "$OUT" && mpirun --allow-run-as-root --oversubscribe -np "$np" liggghts \
            -in "$OLDPWD/benches/liggghts/in.bed" -var dir . -var settle "$SETTLE" \
            -var steps "$STEPS" -log none) >"$log" 2>&1
    fi
    # the last "Loop time of T on P procs for S steps with A atoms" is the timed run
    line="$(grep '^Loop time of' "$log" | tail -1)"
    [ -n "$line" ] || { echo "compare: no loop time in $log" >&2; tail -20 "$log" >&2; exit 1; }
    read -r t atoms steps <<<"$(echo "$line" | awk '{print $4, $12, $9}')"
    rate="$(awk -v a="$atoms" -v s="$steps" -v t="$t" 'BEGIN {printf "%.0f", a * s / t}')"
    cn="$(awk '/^ *Step/ {c = 0; for (i = 1; i <= NF; i++) if ($i == "c_cn_mean" || $i == "cn_mean") c = i; next}
               c && $1 ~ /^[0-9]+$/ {v = $c} END {print v}' "$log")"
    echo "code=liggghts ranks=$np particles=$atoms steps=$steps wall_s=$t particle_steps_per_s=$rate contacts_per_particle=$cn"
    best="$(awk -v a="$rate" -v b="$best" 'BEGIN {print (a > b) ? a : b}')"
done

scoop_line="$(./target/release/scoop bench --particles "$N" "${shape[@]}" --settle "$SETTLE" --steps "$STEPS" \
    --adapter software --out "$OUT/scoop.json" 2>"$OUT/scoop.log")"
echo "code=scoop $scoop_line"
rate="$(echo "$scoop_line" | tr ' ' '\n' | awk -F= '$1 == "particle_steps_per_s" {print $2}')"
awk -v s="$rate" -v l="$best" 'BEGIN {printf "ratio_scoop_to_liggghts_best=%.3f\n", s / l}'
