#!/usr/bin/env bash
# `make train`: renders the simulator frames (tune seeds 1-3, tune worlds) and trains the
# shipped floor segmenter into src/floornav/vision/models/. Usage: run.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
root=$(cd "$(dirname "$0")/../.." && pwd)
data="$root/../shared/data"
frames="$build/train_data/sim"
python=${FLOORNAV_TRAIN_PYTHON:-/usr/bin/python3}

bash "$root/train/floor_segmenter/sim_frames.sh" "$build"
"$python" "$root/train/floor_segmenter/train.py" \
  --sim "$frames/seed1" "$frames/seed2" "$frames/seed3" \
  --photos "$data/vision/hospital-floor" --splits "$root/eval/splits.yaml" \
  --out "$root/src/floornav/vision/models/floor_segmenter.onnx" \
  --record "$root/src/floornav/vision/models/floor_segmenter.json" \
  --steps 1200 --batch 16 --seed 31
