#!/usr/bin/env bash
# Renders the training frames (tune seeds 1-3 in the tune worlds, 500 each) into
# BUILD_DIR/train_data/sim/seedN, once: a folder with its `done` marker is kept.
# Usage: sim_frames.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
root=$(cd "$(dirname "$0")/../.." && pwd)
maps="$root/../shared/data/maps"
frames="$build/train_data/sim"

cmake --build "$build" --target floornav_sim_frames
for seed in 1 2 3; do
  out="$frames/seed$seed"
  if [ ! -f "$out/done" ]; then
    rm -rf "$out"
    "$build/bin/floornav_sim_frames" --seed "$seed" --frames 500 --out "$out" \
      --world office --world "$maps/willow_garage/willow-full-0.05.yaml" \
      --world "$maps/derived_intel/intel.yaml" --world "$maps/derived_aces/aces.yaml"
    touch "$out/done"
  fi
done
