#!/usr/bin/env bash
# `make train-cv`: the block cross-validation inside the tune photos that chose the shipped
# model's training length and vision.network_threshold (docs/vision.md, "Training"), for
# 400, 800, 1200 and 2400 steps (train.py's other defaults). Fold models go to
# BUILD_DIR/train_cv/. Usage: cross_validate.sh BUILD_DIR
set -euo pipefail
source "$(dirname "$0")/common.sh" "${1:-build}"

for steps in 400 800 1200 2400; do
  "$python" "$root/train/floor_segmenter/cross_validate.py" \
    --photos "$data/vision/hospital-floor" --splits "$root/eval/splits.yaml" \
    --sim "$frames/seed1" "$frames/seed2" "$frames/seed3" \
    --work "$build/train_cv" --name "steps$steps" -- --steps "$steps"
done
