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
# What the machine offers a Vulkan program, written first, so that a run
# that finds no GPU adapter still says why (a container without NVIDIA's
# "graphics" capability has no Vulkan driver at all, only CUDA's).
diagnose() {
    echo "== $1"
    date -u
    uname -srm
    head -n 2 /etc/os-release 2>/dev/null
    ldd --version 2>/dev/null | head -n 1
    if command -v nvidia-smi >/dev/null 2>&1; then
        nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>&1
    else
        echo "no nvidia-smi"
    fi
    echo "NVIDIA_DRIVER_CAPABILITIES=${NVIDIA_DRIVER_CAPABILITIES:-(unset)}"
    echo "VK_DRIVER_FILES=${VK_DRIVER_FILES:-(unset)} VK_ICD_FILENAMES=${VK_ICD_FILENAMES:-(unset)}"
    echo "LD_LIBRARY_PATH=${LD_LIBRARY_PATH:-(unset)}"
    for d in "${icd_dirs[@]}"; do
        if [ -d "$d" ]; then echo "$d:"; ls -l "$d"; fi
    done
    ldconfig -p 2>/dev/null | grep -E 'libvulkan|libGLX_nvidia|libEGL_nvidia|libnvidia-glcore|libcuda\.' || echo "ldconfig: no Vulkan loader or NVIDIA graphics libraries listed"
    true
}
icd_dirs=(/etc/vulkan/icd.d /usr/share/vulkan/icd.d /usr/local/share/vulkan/icd.d /usr/local/nvidia/share/vulkan/icd.d)
# NVIDIA's Vulkan driver lives in libGLX_nvidia.so.0; its manifest is what
# containers sometimes leave out
find_nvidia_glx() {
    local lib
    lib="$(ldconfig -p 2>/dev/null | awk '/libGLX_nvidia\.so\.0 .*x86-64/ {print $NF; exit}')"
    if [ -z "$lib" ]; then
        for d in /usr/lib/x86_64-linux-gnu /usr/lib64 /usr/local/nvidia/lib64 /usr/local/nvidia/lib; do
            [ -e "$d/libGLX_nvidia.so.0" ] && { lib="$d/libGLX_nvidia.so.0"; break; }
        done
    fi
    echo "$lib"
}
diagnose "before set-up" >"$OUT/diagnostics.txt" 2>&1
if [ -n "${SCOOP_BIN:-}" ]; then
    BIN="$SCOOP_BIN"
    [ -x "$BIN" ] || { echo "gpu_bench: SCOOP_BIN=$BIN is not an executable" >&2; exit 1; }
    # (grep without -q: an early exit would fail the pipe under pipefail)
    if ! ldconfig -p 2>/dev/null | grep 'libvulkan\.so\.1' >/dev/null; then
        # the loader scripts/gpu_prepare.sh unpacked here, used in place (no
        # root, no dpkg needed on the GPU machine)
        gpu_lib=".gpu/root/usr/lib/x86_64-linux-gnu"
        if [ -e "$gpu_lib/libvulkan.so.1" ]; then
            echo "gpu_bench: no system Vulkan loader; using $gpu_lib" >&2
            export LD_LIBRARY_PATH="$(realpath "$gpu_lib")${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
        elif compgen -G ".gpu/debs/*.deb" >/dev/null && [ "$(id -u)" -eq 0 ] && command -v dpkg >/dev/null 2>&1; then
            echo "gpu_bench: no Vulkan loader; unpacking .gpu/debs" >&2
            for f in .gpu/debs/*.deb; do dpkg -x "$f" /; done
            ldconfig
        else
            echo "gpu_bench: no Vulkan loader (libvulkan.so.1), no .gpu/root and no .gpu/debs to unpack (as root)" >&2
        fi
    fi
    export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/xdg-runtime-$(id -u)}"
    mkdir -p -m 0700 "$XDG_RUNTIME_DIR"
    # NVIDIA's driver manifest: where containers mount it, if the loader
    # misses it, or written here when only the driver's library is there
    if [ -z "${VK_DRIVER_FILES:-}" ] && [ -z "${VK_ICD_FILENAMES:-}" ]; then
        manifest=""
        for d in "${icd_dirs[@]}"; do
            if compgen -G "$d/nvidia*.json" >/dev/null; then
                manifest="$(compgen -G "$d/nvidia*.json" | head -n 1)"
                break
            fi
        done
        glx="$(find_nvidia_glx)"
        if [ -n "$manifest" ] && [ "${manifest#/usr/local/nvidia}" != "$manifest" ]; then
            export VK_DRIVER_FILES="$manifest"
        elif [ -z "$manifest" ] && [ -n "$glx" ]; then
            manifest="$XDG_RUNTIME_DIR/nvidia_icd.json"
            printf '{"file_format_version": "1.0.0", "ICD": {"library_path": "%s", "api_version": "1.3.0"}}\n' \
                "$glx" >"$manifest"
            echo "gpu_bench: no NVIDIA Vulkan manifest; wrote $manifest for $glx" >&2
            export VK_DRIVER_FILES="$manifest" VK_ICD_FILENAMES="$manifest"
        fi
    fi
else
    # shellcheck source=scripts/setup.sh
    source scripts/setup.sh
    cargo build --release --quiet
    BIN=./target/release/scoop
fi
diagnose "after set-up" >>"$OUT/diagnostics.txt" 2>&1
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
