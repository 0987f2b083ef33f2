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

    # Opt-in, no GPU: the newer lavapipe of bookworm-backports, fetched into a
    # private folder (scripts/mesa_backports.sh), 1.3-1.9 times faster.
    if [ "${SCOOP_MESA:-}" = "backports" ]; then
        local env_lines
        env_lines="$(bash "$(dirname "${BASH_SOURCE[0]}")/mesa_backports.sh")" ||
            _scoop_die "SCOOP_MESA=backports: fetching the backports lavapipe failed (see above); unset SCOOP_MESA to use the system's driver"
        eval "$env_lines"
        echo "setup: using the backports lavapipe ($VK_DRIVER_FILES)" >&2
    elif [ -n "${SCOOP_MESA:-}" ]; then
        _scoop_die "SCOOP_MESA=$SCOOP_MESA: the only choice is 'backports' (or leave it unset for the system's driver)"
    fi
}

_scoop_setup
