#!/usr/bin/env bash
# Regenerates every figure in docs/figures/: the paper's scenarios (Figs. 5-8 of Kamel et al.
# 2015) flown by the CLI with each controller, then plotted.
#
#   tools/make_figures.sh                      # nmpc and geometric, 1000-case sweep
#   CONTROLLERS=nmpc SWEEP_COUNT=100 tools/make_figures.sh
#
# Environment: SO3NMPC (the CLI, default build/release/bin/so3nmpc), CONTROLLERS (default
# "nmpc geometric"), SWEEP_COUNT (random sweep cases, default 1000; 0 skips the sweep), PYTHON
# (an interpreter with matplotlib; default: python3 if it has it, else /usr/bin/python3),
# WORK (where the runs' logs go, default out/figures). Figures (tools/plot_log.py, plot_sweep.py):
# docs/figures/SCENARIO_CONTROLLER_{position,attitude,rates,thrusts,compute_time,path3d}.png
# and attitude_sweep_CONTROLLER_recovery.png.
set -euo pipefail
cd "$(dirname "$0")/.."

cli="${SO3NMPC:-build/release/bin/so3nmpc}"
if [ ! -x "$cli" ]; then
  echo "make_figures: no CLI at '$cli'; build it (cmake --preset release &&" \
       "cmake --build --preset release --target so3nmpc_cli) or set SO3NMPC" >&2
  exit 1
fi
py="${PYTHON:-}"
if [ -z "$py" ]; then
  for candidate in python3 /usr/bin/python3; do
    if command -v "$candidate" >/dev/null && "$candidate" -c "import matplotlib" 2>/dev/null; then
      py="$candidate"
      break
    fi
  done
fi
if [ -z "$py" ]; then
  echo "make_figures: no python3 with matplotlib (Debian: apt-get install python3-matplotlib)" >&2
  exit 1
fi
controllers="${CONTROLLERS:-nmpc geometric}"
sweep_count="${SWEEP_COUNT:-1000}"
work="${WORK:-out/figures}"
figures=docs/figures
mkdir -p "$figures" "$work"

for scenario in flip_recovery spiral square square_rotor_failure; do
  for controller in $controllers; do
    dir="$work/${scenario}_${controller}"
    "$cli" run "$scenario" --controller "$controller" --out "$dir"
    "$py" tools/plot_log.py "$dir/log.csv" --out "$figures" --prefix "${scenario}_${controller}_"
  done
done

if [ "$sweep_count" -gt 0 ]; then
  for controller in $controllers; do
    dir="$work/attitude_sweep_${controller}"
    "$cli" sweep --controller "$controller" --count "$sweep_count" --out "$dir"
    "$py" tools/plot_sweep.py "$dir/sweep.csv" --out "$figures" \
      --prefix "attitude_sweep_${controller}" --title "attitude sweep / ${controller}"
  done
fi
echo "make_figures: figures in $figures/, logs in $work/"
