#!/usr/bin/env bash
# The README's test command, plus the main job on the default scenario.
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== cargo test --release --workspace --features rerun"
cargo test --release --workspace --features rerun
echo "== cargo run --release (default scenario)"
cargo run --release
