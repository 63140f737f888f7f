#!/usr/bin/env bash
# Sets up, builds and flies the main demo: the paper's spiral under the NMPC cascade,
# then plots it to out/demo/*.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake --preset release
cmake --build --preset release -j "$(nproc)" --target so3nmpc_cli
scenario="${1:-spiral}"
controller="${2:-nmpc}"
./build/release/bin/so3nmpc run "$scenario" --controller "$controller" --out out/demo
python3 tools/plot_log.py out/demo/log.csv --out out/demo
echo "demo: log, metrics and figures in out/demo/"
