#!/usr/bin/env bash
# Set-up for a fresh Debian 12 machine, safe to run again: a Vulkan driver
# (Mesa's software driver lavapipe where no GPU driver is installed), Rust's
# cargo, and a private XDG_RUNTIME_DIR. Run it, or source it from another
# script (scripts/test.sh and scripts/run.sh do) to keep the exported
# variables.

_scoop_die() {
    echo "setup: $*" >&2
    exit 1
}

_scoop_have_vulkan() {
    # A Vulkan driver manifest (lavapipe's lvp_icd.*.json, or a GPU vendor's)
    # and the Vulkan loader, libvulkan.so.1.
    local f icd="" loader=""
    for f in /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json; do
        [ -e "$f" ] && icd="$f"
    done
    for f in /usr/lib/*/libvulkan.so.1 /usr/lib64/libvulkan.so.1 /usr/lib/libvulkan.so.1 \
        /usr/local/lib/libvulkan.so.1; do
        [ -e "$f" ] && loader="$f"
    done
    [ -n "$icd" ] && [ -n "$loader" ]
}

_scoop_setup() {
    local packages="mesa-vulkan-drivers libvulkan1 libegl1 libegl-mesa0 libgl1-mesa-dri"
    if _scoop_have_vulkan; then
        echo "setup: a Vulkan driver is installed" >&2
    else
        echo "setup: no Vulkan driver found; installing Mesa's software driver ($packages)" >&2
        local sudo=""
        if [ "$(id -u)" -ne 0 ]; then
            command -v sudo >/dev/null 2>&1 ||
                _scoop_die "not root and no sudo: as root run 'apt-get update && apt-get install -y $packages'"
            sudo="sudo"
        fi
        command -v apt-get >/dev/null 2>&1 ||
            _scoop_die "no apt-get: install a Vulkan driver (Mesa's lavapipe, or your GPU's) and libvulkan1 by hand"
        # shellcheck disable=SC2086
        $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -q &&
            $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -q $packages ||
            _scoop_die "installing $packages failed"
        _scoop_have_vulkan || _scoop_die "still no Vulkan driver after installing $packages"
    fi

    if ! command -v cargo >/dev/null 2>&1 && [ -x "${HOME:-}/.cargo/bin/cargo" ]; then
        export PATH="$HOME/.cargo/bin:$PATH"
    fi
    command -v cargo >/dev/null 2>&1 ||
        _scoop_die "no cargo: install Rust 1.88 or newer with rustup (https://rustup.rs: curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh), then open a new shell; Debian's own rustc is too old for this crate"
    local version
    version="$(cargo --version | awk '{print $2}')"
    local minor="${version#1.}"
    minor="${minor%%.*}"
    if [ "${version%%.*}" = "1" ] && [ "$minor" -lt 88 ] 2>/dev/null; then
        _scoop_die "cargo $version is too old (1.88 or newer needed): run 'rustup update stable'"
    fi

    if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
        export XDG_RUNTIME_DIR="/tmp/xdg-runtime-$(id -u)"
    fi
    if [ ! -d "$XDG_RUNTIME_DIR" ]; then
        mkdir -p -m 0700 "$XDG_RUNTIME_DIR"
    fi

    _scoop_choose_mesa
}

_scoop_gpu_present() {
    # A GPU the kernel exposes: NVIDIA's device node or a DRM render node.
    local f
    for f in /dev/nvidia0 /dev/dri/renderD*; do
        [ -e "$f" ] && return 0
    done
    return 1
}

_scoop_choose_mesa() {
    # Without a GPU the software driver runs everything: by default the newer
    # lavapipe of bookworm-backports (Mesa 25), fetched once into a private
    # folder by scripts/mesa_backports.sh (nothing installed system-wide),
    # 1.3-2.4 times faster than Debian 12's Mesa 22.3 on the same cores
    # (docs/performance.md). SCOOP_MESA=system keeps the system's driver;
    # SCOOP_MESA=backports insists on the newer one, GPU or not.
    local choice="${SCOOP_MESA:-auto}" env_lines
    case "$choice" in
        auto | backports | system) ;;
        *) _scoop_die "SCOOP_MESA=$choice: the choices are 'backports' (the default without a GPU) and 'system' (the system's Vulkan driver); or leave it unset" ;;
    esac
    if [ "$choice" = "system" ]; then
        echo "setup: SCOOP_MESA=system: using the system's Vulkan driver" >&2
        return 0
    fi
    if [ "$choice" = "auto" ]; then
        if [ -n "${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-}" ]; then
            echo "setup: VK_DRIVER_FILES or VK_ICD_FILENAMES is set: using the Vulkan driver it names" >&2
            return 0
        fi
        if _scoop_gpu_present; then
            echo "setup: a GPU is present: using the system's Vulkan drivers" >&2
            return 0
        fi
    fi
    if env_lines="$(bash "$(dirname "${BASH_SOURCE[0]}")/mesa_backports.sh")"; then
        eval "$env_lines"
        echo "setup: no GPU: using the backports lavapipe, Mesa 25 ($VK_DRIVER_FILES; SCOOP_MESA=system for the system's driver)" >&2
    elif [ "$choice" = "backports" ]; then
        _scoop_die "SCOOP_MESA=backports: fetching the backports lavapipe failed (see above); unset SCOOP_MESA to fall back to the system's driver"
    else
        echo "setup: the backports lavapipe could not be had (see above): falling back to the system's software driver (Mesa 22.3, about half as fast)" >&2
    fi
}

_scoop_setup
