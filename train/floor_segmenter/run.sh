#!/usr/bin/env bash
# `make train`: renders the simulator frames (tune seeds 1-3, tune worlds) and trains the
# shipped floor segmenter into src/floornav/vision/models/. Usage: run.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
root=$(cd "$(dirname "$0")/../.." && pwd)
data="$root/../shared/data"
maps="$data/maps"
frames="$build/train_data/sim"
python=${FLOORNAV_TRAIN_PYTHON:-/usr/bin/python3}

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

"$python" "$root/train/floor_segmenter/train.py" \
  --sim "$frames/seed1" "$frames/seed2" "$frames/seed3" \
  --photos "$data/vision/hospital-floor" --splits "$root/eval/splits.yaml" \
  --out "$root/src/floornav/vision/models/floor_segmenter.onnx" \
  --record "$root/src/floornav/vision/models/floor_segmenter.json" \
  --steps 800 --batch 16 --seed 31
