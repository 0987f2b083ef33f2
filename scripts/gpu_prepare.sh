#!/usr/bin/env bash
# For a GPU machine that can neither build nor fetch (no Rust there, no
# network: the device machines this project is sometimes lent): build the
# release binary here, put it in .gpu/ with the Vulkan loader packages
# (libvulkan1 and the EGL/GL dispatch libraries, Debian's: .gpu/debs, and
# unpacked in .gpu/root), keep .gpu/ out of git, and print the command that
# runs the GPU benchmark there.
#
#   bash scripts/gpu_prepare.sh
#   (on the GPU machine, in a copy of this tree with .gpu/ carried along)
#   SCOOP_BIN=.gpu/scoop bash scripts/gpu_bench.sh
#
# The binary needs glibc 2.35 or newer there (built on Debian 12 here).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=scripts/setup.sh
source scripts/setup.sh
cargo build --release --quiet
mkdir -p .gpu/debs
cp target/release/scoop .gpu/scoop
mkdir -p .git/info
grep -qxF '/.gpu/' .git/info/exclude 2>/dev/null || echo '/.gpu/' >>.git/info/exclude
packages="libvulkan1 libegl1 libglvnd0 libopengl0 libgl1 libglx0 libgles2"
if command -v apt-get >/dev/null 2>&1; then
    # shellcheck disable=SC2086
    if (cd .gpu/debs && rm -f ./*.deb && apt-get download $packages); then
        # unpacked here too, so that gpu_bench.sh can use the loader in place
        # on a machine where it cannot install (no root, no dpkg)
        rm -rf .gpu/root
        for f in .gpu/debs/*.deb; do dpkg -x "$f" .gpu/root; done
    else
        echo "gpu_prepare: could not download $packages; the GPU machine must have libvulkan.so.1 itself" >&2
    fi
else
    echo "gpu_prepare: no apt-get here; the GPU machine must have libvulkan.so.1 itself" >&2
fi
du -sh .gpu >&2
echo "on the GPU machine, with .gpu/ carried along:" >&2
echo "SCOOP_BIN=.gpu/scoop RUNS=/tmp/scoop_runs bash scripts/gpu_bench.sh"
