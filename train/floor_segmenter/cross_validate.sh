#!/usr/bin/env bash
# `make train-cv`: the block cross-validation inside the tune photos that chose the shipped
# model's training data and vision.network_threshold (docs/vision.md, "Training"): 1200 steps
# with and without the plain navigator frames and the copy-paste augmentation (the shipped
# model: randomized frames with copy-paste, train.py's defaults). Each variant's score is its
# held-out photo IoU at threshold 0.5 plus the tune navigator-frame IoU of its fold models
# (floornav eval's "simulator frames" row, tune split, mean of the four folds). Fold models go
# to BUILD_DIR/train_cv/.
# Usage: cross_validate.sh BUILD_DIR
set -euo pipefail
source "$(dirname "$0")/common.sh" "${1:-build}"
cmake --build "$build" --target floornav
row="simulator frames, the split's worlds, its first seed, profile learned, all pixels"

cv_variant() {  # NAME "SIM DIRS" TRAIN_ARGS...
  local name=$1 dirs=$2
  shift 2
  # shellcheck disable=SC2086
  "$python" "$root/train/floor_segmenter/cross_validate.py" \
    --photos "$data/vision/hospital-floor" --splits "$root/eval/splits.yaml" \
    --sim $dirs --work "$build/train_cv" --name "$name" -- --steps 1200 "$@"
  for fold in "$build/train_cv/$name"/fold*; do
    "$build/bin/floornav" --set vision.model_path="$fold/floor_segmenter.onnx" eval \
      --suite full --split tune --study vision --splits "$root/eval/splits.yaml" \
      --data "$data" --out "$fold/eval" >/dev/null
    echo "$name $(basename "$fold") navigator-frame IoU (tune):" \
      "$(grep -F "| $row |" "$fold/eval/results.md" | cut -d'|' -f5)"
  done
}
cv_variant randomized "${randomized[*]}" --paste-share 0
cv_variant randomized_paste "${randomized[*]}"
cv_variant plain "${randomized[*]} ${plain[*]}" --paste-share 0
cv_variant plain_paste "${randomized[*]} ${plain[*]}"
