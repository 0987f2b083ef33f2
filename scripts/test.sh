#!/usr/bin/env bash
# The tests: set-up (scripts/setup.sh), then `cargo test --release` with any
# arguments passed through (e.g. `bash scripts/test.sh --test walls`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=scripts/setup.sh
source scripts/setup.sh
exec cargo test --release "$@"
