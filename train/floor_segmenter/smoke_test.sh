#!/usr/bin/env bash
# A few training steps on two tune photos, then the export through floornav's OpenCV DNN path.
# Usage: smoke_test.sh FLOORNAV_EXE SOURCE_DIR. Exit 77 (skipped) without PyTorch or the data.
set -euo pipefail
exe=$1
src=$2
python=${FLOORNAV_TRAIN_PYTHON:-/usr/bin/python3}
photos="$src/../shared/data/vision/hospital-floor"
if ! "$python" -c "import torch, onnx, cv2, yaml" 2>/dev/null; then
  echo "skipped: python3-torch / python3-onnx not installed (scripts/install-deps --train)"
  exit 77
fi
if [ ! -d "$photos" ]; then
  echo "skipped: shared data not found: $photos"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$python" "$src/train/floor_segmenter/train.py" --photos "$photos" --splits "$src/eval/splits.yaml" \
  --out "$tmp/model.onnx" --record "$tmp/record.json" --steps 3 --batch 2 --max-photos 2 \
  --paste-share 0.5 2>&1 |
  grep -v -i warning
"$python" -c "import json, sys; r = json.load(open(sys.argv[1])); assert r['steps'] == 3 and r['paste_share'] == 0.5 and r['photos_sha256'] and r['losses'], r" "$tmp/record.json"
"$exe" segment "$photos/images/floor1.png" --profile learned --model "$tmp/model.onnx" \
  --out-dir "$tmp/out"
test -s "$tmp/out/floor1.png"
# The cross-validation's folds (each holds out one tune block) and its table, in miniature.
"$python" "$src/train/floor_segmenter/cross_validate.py" --photos "$photos" \
  --splits "$src/eval/splits.yaml" --work "$tmp/cv" --name smoke -- --steps 2 --batch 2 2>&1 |
  grep -v -i warning
"$python" -c "import json, sys; rows = json.load(open(sys.argv[1])); assert len(rows) == 9 and all(0 <= r['bottom_precision'] <= 1 for r in rows), rows" "$tmp/cv/smoke/cv.json"
echo "smoke test passed: trained 3 steps, the export runs in OpenCV's DNN module, the cross-validation runs"
