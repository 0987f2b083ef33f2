#!/usr/bin/env bash
# The tests: set-up (scripts/setup.sh, and Chromium for the result pages'
# test, tests/report_page.rs), then `cargo test --release` with any
# arguments passed through (e.g. `bash scripts/test.sh --test walls`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=scripts/setup.sh
source scripts/setup.sh
if ! command -v chromium >/dev/null 2>&1; then
    echo "setup: installing Debian's chromium (headless, for the result pages' test)" >&2
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then
        sudo="sudo"
    fi
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -q &&
        $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium ||
        echo "setup: installing chromium failed; tests/report_page.rs will fail until 'apt-get install chromium'" >&2
fi
exec cargo test --release "$@"
