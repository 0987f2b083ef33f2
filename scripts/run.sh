#!/usr/bin/env bash
# The scoop command: set-up (scripts/setup.sh), then
# `cargo run --release -- ARGS`, e.g.
#   bash scripts/run.sh run scenes/bed.json --out out/bed
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=scripts/setup.sh
source scripts/setup.sh
exec cargo run --release -- "$@"
