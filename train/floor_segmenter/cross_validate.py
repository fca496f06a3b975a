#!/usr/bin/env python3
"""Block cross-validation of the learned floor segmenter inside the tune photos (docs/vision.md).

The shipped model trains on every tune photo, so its tune figures are training figures: they
cannot choose the training length or the threshold. Here each fold trains on three of the four
tune blocks of eval/splits.yaml (plus the simulator frames) and scores the fourth at several
thresholds, as floornav's vision study scores: per-image means over all pixels and over the
bottom third. The validation photos are never read. Prints one line per threshold and writes
WORK/NAME/cv.json. Usage:

  cross_validate.py --photos DIR --splits eval/splits.yaml --sim DIR... --work DIR --name NAME
                    -- [train.py options, e.g. --steps 1200]
"""
import argparse
import json
import os
import subprocess
import sys

import cv2
import numpy as np
import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import train  # noqa: E402  (the network input size and the split's ranges, as training reads them)

THRESHOLDS = [round(0.5 + 0.05 * i, 2) for i in range(9)]


def score(pred, truth):
    """Floor IoU, precision and recall as vision::ScoreMask (1 when a denominator is 0)."""
    tp = np.logical_and(pred, truth).sum()
    fp = np.logical_and(pred, ~truth).sum()
    fn = np.logical_and(~pred, truth).sum()
    ratio = lambda a, b: 1.0 if b == 0 else a / b
    return ratio(tp, tp + fp + fn), ratio(tp, tp + fp), ratio(tp, tp + fn)


def score_fold(onnx, photos, numbers, scores):
    """Adds each photo's scores at every threshold; the network runs as LearnedSegmenter does."""
    net = cv2.dnn.readNetFromONNX(onnx)
    for n in numbers:
        img = cv2.imread(os.path.join(photos, "images", "floor%d.png" % n), cv2.IMREAD_COLOR)
        mask = cv2.imread(os.path.join(photos, "masks", "floor%d.png" % n), cv2.IMREAD_GRAYSCALE)
        if img is None or mask is None:
            sys.exit("cross_validate.py: cannot read photo or mask %d in %s" % (n, photos))
        truth = mask > 127
        x = cv2.resize(img, (train.INPUT_W, train.INPUT_H), interpolation=cv2.INTER_AREA)
        net.setInput(cv2.dnn.blobFromImage(x, 1.0 / 255.0))
        logit = cv2.resize(net.forward()[0, 0], (img.shape[1], img.shape[0]),
                           interpolation=cv2.INTER_LINEAR)
        bottom = 2 * img.shape[0] // 3
        for t in THRESHOLDS:
            pred = logit > np.log(t / (1.0 - t))
            scores[t]["all"].append(score(pred, truth))
            scores[t]["bottom"].append(score(pred[bottom:], truth[bottom:]))


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--photos", required=True, help="hospital-floor folder (images/, masks/)")
    ap.add_argument("--splits", required=True, help="eval/splits.yaml")
    ap.add_argument("--sim", nargs="*", default=[], help="folders of floornav_sim_frames output")
    ap.add_argument("--work", required=True, help="folder for the fold models")
    ap.add_argument("--name", required=True, help="this configuration's name")
    ap.add_argument("train_args", nargs=argparse.REMAINDER, help="-- then train.py options")
    args = ap.parse_args()
    train_args = args.train_args[1:] if args.train_args[:1] == ["--"] else args.train_args
    with open(args.splits) as f:
        entries = yaml.safe_load(f)["hospital_floor"]["tune"]
    blocks = [train.expand_ranges([e]) for e in entries]  # "1-10" -> [1..10]
    train_py = os.path.abspath(train.__file__)
    scores = {t: {"all": [], "bottom": []} for t in THRESHOLDS}
    for k, held in enumerate(blocks):
        fold = os.path.join(args.work, args.name, "fold%d" % (k + 1))
        os.makedirs(fold, exist_ok=True)
        fold_splits = os.path.join(fold, "splits.yaml")
        with open(fold_splits, "w") as f:
            yaml.safe_dump({"hospital_floor": {"tune": [e for i, e in enumerate(entries)
                                                        if i != k]}}, f)
        onnx = os.path.join(fold, "floor_segmenter.onnx")
        print("fold %d of %d: holds out photos %d-%d" % (k + 1, len(blocks), held[0], held[-1]),
              flush=True)
        subprocess.run([sys.executable, train_py, "--sim", *args.sim, "--photos", args.photos,
                        "--splits", fold_splits, "--out", onnx,
                        "--record", os.path.join(fold, "floor_segmenter.json"), *train_args],
                       check=True, stdout=subprocess.DEVNULL)
        score_fold(onnx, args.photos, held, scores)
    rows = []
    for t in THRESHOLDS:
        a = np.mean(scores[t]["all"], axis=0)
        b = np.mean(scores[t]["bottom"], axis=0)
        rows.append({"threshold": t, "iou": a[0], "precision": a[1], "recall": a[2],
                     "bottom_iou": b[0], "bottom_precision": b[1], "bottom_recall": b[2]})
        print("%s threshold %.2f: IoU %.4f precision %.4f recall %.4f | bottom third: IoU %.4f "
              "precision %.4f recall %.4f" % (args.name, t, *a, *b), flush=True)
    with open(os.path.join(args.work, args.name, "cv.json"), "w") as f:
        json.dump(rows, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
