#!/usr/bin/env bash
# Debian 12 only, for machines without a GPU: fetch the newer software Vulkan
# driver (lavapipe of Mesa 25 from bookworm-backports, built on the same LLVM
# 15 as Debian 12's own Mesa 22.3) into a private folder, without touching
# the system's packages or apt sources, and print the environment that
# selects it. Scoop runs 1.3-2.4 times faster on it (docs/performance.md).
# scripts/setup.sh uses it by default where there is no GPU; by hand:
#
#   eval "$(bash scripts/mesa_backports.sh)"       # this shell
#
# The folder is $SCOOP_MESA_DIR (default ~/.cache/scoop/mesa-backports). The
# variables select this driver alone: do not use them where a GPU should be
# seen.
set -euo pipefail
dir="${SCOOP_MESA_DIR:-${HOME:-/tmp}/.cache/scoop/mesa-backports}"
icd="$dir/lvp_icd.json"
lib="$dir/root/usr/lib/x86_64-linux-gnu"
if [ ! -e "$icd" ]; then
    command -v apt-get >/dev/null 2>&1 || { echo "mesa_backports: needs apt-get (Debian 12)" >&2; exit 1; }
    grep -q 'VERSION_CODENAME=bookworm' /etc/os-release 2>/dev/null ||
        { echo "mesa_backports: for Debian 12 (bookworm) only; elsewhere install your distribution's mesa-vulkan-drivers" >&2; exit 1; }
    [ "$(dpkg --print-architecture)" = "amd64" ] || { echo "mesa_backports: amd64 only" >&2; exit 1; }
    work="$dir/apt"
    mkdir -p "$work/lists/partial" "$work/cache/archives/partial" "$work/debs" "$dir/root"
    echo "deb http://deb.debian.org/debian bookworm-backports main" >"$work/sources.list"
    opts=(-o "Dir::Etc::SourceList=$work/sources.list" -o "Dir::Etc::SourceParts=/dev/null"
        -o "Dir::State::Lists=$work/lists" -o "Dir::Cache=$work/cache" -o "Debug::NoLocking=1")
    echo "mesa_backports: fetching lavapipe from bookworm-backports into $dir" >&2
    apt-get "${opts[@]}" -q update >&2
    (cd "$work/debs" && apt-get "${opts[@]}" -q download \
        mesa-vulkan-drivers/bookworm-backports libdrm2/bookworm-backports \
        libdrm-amdgpu1/bookworm-backports >&2)
    for f in "$work/debs"/*.deb; do dpkg -x "$f" "$dir/root"; done
    [ -e "$lib/libvulkan_lvp.so" ] || { echo "mesa_backports: no libvulkan_lvp.so in the packages" >&2; exit 1; }
    # its other libraries (LLVM 15, zstd, ...) come from the system's Mesa
    missing="$(LD_LIBRARY_PATH="$lib" ldd "$lib/libvulkan_lvp.so" 2>&1 | grep 'not found' || true)"
    [ -z "$missing" ] || { echo "mesa_backports: the driver needs libraries this system lacks (install mesa-vulkan-drivers): $missing" >&2; exit 1; }
    # the package's manifest, with the library's full path
    sed "s|\"libvulkan_lvp.so\"|\"$lib/libvulkan_lvp.so\"|" \
        "$dir/root/usr/share/vulkan/icd.d/lvp_icd.json" >"$icd"
    grep -q "$lib/libvulkan_lvp.so" "$icd" || { echo "mesa_backports: unexpected lvp_icd.json" >&2; rm -f "$icd"; exit 1; }
fi
echo "export VK_DRIVER_FILES=\"$icd\" VK_ICD_FILENAMES=\"$icd\" LD_LIBRARY_PATH=\"$lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}\""
