#!/usr/bin/env bash
# Scoop against LIGGGHTS 3.8 on one insertion from the same bed (the Rolling
# friction issue's comparison): Scoop settles a bed of ore spheres in a
# channel of planes, both codes start from its positions at rest with no
# contact history, and a steel plate (the same two triangles, plate.stl) is
# pushed 90 mm into it at 0.15 m/s, under each rolling model
# (benches/liggghts/insertion.py lists the cases). Prints the plate's work
# and mean force by thirds in both codes, and writes them to
# OUT/insertion.md and OUT/insertion.json.
#
# Installs Debian's `liggghts` and python3 if missing. Environment: OUT
# (folder, default out/liggghts_insertion), CASES (a subset of the case
# names, default all; each runs its three replicas, the plate moved across
# the channel by half a diameter between them). Reruns keep the settled bed (OUT/bed/) and every
# finished case; delete OUT to start again.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
OUT="${OUT:-out/liggghts_insertion}"
here=benches/liggghts
# shellcheck source=scripts/setup.sh
source scripts/setup.sh

# shellcheck source=benches/liggghts/packages.sh
source benches/liggghts/packages.sh
need liggghts:liggghts python3:python3

cargo build --release --quiet
scoop=./target/release/scoop
mkdir -p "$OUT"
python3 "$here/insertion.py" prepare "$OUT"
if [ ! -f "$OUT/bed/vtk/done" ]; then
    rm -rf "$OUT/bed"
    "$scoop" run "$OUT/bed.json" --out "$OUT/bed" --vtk --adapter software
    touch "$OUT/bed/vtk/done"
fi
last="$(ls "$OUT"/bed/vtk/step_*_particles.vtk | sort | tail -1)"
python3 "$here/insertion.py" convert "$OUT" "$last"

all="$(python3 "$here/insertion.py" cases)"
selected="${CASES:-$(echo "$all" | awk '{print $2}' | sort -u | tr '\n' ' ')}"
while read -r run name rolling mu_oo mu_os plate; do
    case " $selected " in *" $name "*) ;; *) continue ;; esac
    if [ ! -f "$OUT/force_$run.txt.done" ]; then
        echo "insertion: LIGGGHTS, $run" >&2
        (cd "$OUT" && liggghts -in "$OLDPWD/$here/in.insertion" -var dir . -var case "$run" \
            -var rolling "$rolling" -var mu_oo "$mu_oo" -var mu_os "$mu_os" -var plate "$plate" -log none) \
            >"$OUT/liggghts_$run.log" 2>&1 || { tail -20 "$OUT/liggghts_$run.log" >&2; exit 1; }
        touch "$OUT/force_$run.txt.done"
    fi
    if [ ! -f "$OUT/scoop_$run/summary.json" ]; then
        echo "insertion: Scoop, $run" >&2
        "$scoop" run "$OUT/scoop_$run.json" --out "$OUT/scoop_$run" --adapter software
    fi
done <<<"$all"
python3 "$here/insertion.py" compare "$OUT"
