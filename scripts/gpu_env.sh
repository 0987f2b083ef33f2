#!/usr/bin/env bash
# Sourced by the GPU scripts (gpu_bench.sh, gpu_convergence.sh): makes the
# machine's Vulkan driver reachable and sets BIN, the scoop binary. With
# SCOOP_BIN (a binary built elsewhere, scripts/gpu_prepare.sh) it finds or
# unpacks the Vulkan loader and NVIDIA's manifest; without, it builds the
# release binary (scripts/setup.sh installs what that needs). Writes what
# the machine offers a Vulkan program into $OUT/diagnostics.txt, before and
# after the set-up. Needs OUT set, and the repository as the working folder.
# What the machine offers a Vulkan program, written first, so that a run
# that finds no GPU adapter still says why (a container without NVIDIA's
# "graphics" capability has no Vulkan driver at all, only CUDA's).
diagnose() {
    echo "== $1"
    date -u
    uname -srm
    head -n 2 /etc/os-release 2>/dev/null
    ldd --version 2>/dev/null | sed -n 1p  # sed reads all: no SIGPIPE under pipefail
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
    [ -x "$BIN" ] || { echo "gpu set-up: SCOOP_BIN=$BIN is not an executable" >&2; exit 1; }
    # (grep without -q: an early exit would fail the pipe under pipefail)
    if ! ldconfig -p 2>/dev/null | grep 'libvulkan\.so\.1' >/dev/null; then
        # the loader scripts/gpu_prepare.sh unpacked here, used in place (no
        # root, no dpkg needed on the GPU machine)
        gpu_lib=".gpu/root/usr/lib/x86_64-linux-gnu"
        if [ -e "$gpu_lib/libvulkan.so.1" ]; then
            echo "gpu set-up: no system Vulkan loader; using $gpu_lib" >&2
            export LD_LIBRARY_PATH="$(realpath "$gpu_lib")${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
        elif compgen -G ".gpu/debs/*.deb" >/dev/null && [ "$(id -u)" -eq 0 ] && command -v dpkg >/dev/null 2>&1; then
            echo "gpu set-up: no Vulkan loader; unpacking .gpu/debs" >&2
            for f in .gpu/debs/*.deb; do dpkg -x "$f" /; done
            ldconfig
        else
            echo "gpu set-up: no Vulkan loader (libvulkan.so.1), no .gpu/root and no .gpu/debs to unpack (as root)" >&2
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
                manifest="$(compgen -G "$d/nvidia*.json" | sed -n 1p)"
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
            echo "gpu set-up: no NVIDIA Vulkan manifest; wrote $manifest for $glx" >&2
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
