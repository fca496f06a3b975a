#!/usr/bin/env bash
# `make train`: renders the simulator frames (common.sh) and trains the
# shipped floor segmenter into src/floornav/vision/models/ with train.py's defaults (the shipped
# configuration). Usage: run.sh BUILD_DIR
set -euo pipefail
source "$(dirname "$0")/common.sh" "${1:-build}"

"$python" "$root/train/floor_segmenter/train.py" \
  --sim "${randomized[@]}" \
  --photos "$data/vision/hospital-floor" --splits "$root/eval/splits.yaml" \
  --out "$root/src/floornav/vision/models/floor_segmenter.onnx" \
  --record "$root/src/floornav/vision/models/floor_segmenter.json"
