#!/usr/bin/env python3
"""Trains floornav's learned floor segmenter and exports it to ONNX (docs/vision.md).

Data: randomized simulator frames (floornav_sim_frames, tune seeds) and the tune half of the
hospital-floor photos (eval/splits.yaml); the validation half is never read. Everything random
is seeded; torch runs on the CPU with a fixed thread count, so one command on one machine gives
the same model. Writes the ONNX file and a JSON record (data hashes, seed, steps, losses, time).
"""
import argparse
import glob
import hashlib
import json
import os
import random
import re
import sys
import time

import cv2
import numpy as np
import onnx
import torch
import torch.nn as nn
import torch.nn.functional as F
import yaml

# Network input (width, height): the frame is resized to this; 3:2 like the paper's camera.
INPUT_W, INPUT_H = 192, 128


def conv_bn(cin, cout, stride=1):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout),
                         nn.ReLU(inplace=True))


class FloorNet(nn.Module):
    """A small U-Net: four stride-2 stages down, three nearest-upsampling stages up with skip
    connections; the last decoder stage is a 1x1 convolution (it runs at half the input's
    resolution, where a 3x3 one would cost as much as the whole encoder). Input BGR in [0, 1],
    N x 3 x H x W; output floor logits N x 1 x H/2 x W/2."""

    def __init__(self, width=8):
        super().__init__()
        c1, c2, c3, c4 = width, width * 2, width * 4, width * 8
        self.e1 = conv_bn(3, c1, 2)                                               # 1/2
        self.e2 = nn.Sequential(conv_bn(c1, c2, 2), conv_bn(c2, c2))              # 1/4
        self.e3 = nn.Sequential(conv_bn(c2, c3, 2), conv_bn(c3, c3))              # 1/8
        self.e4 = nn.Sequential(conv_bn(c3, c4, 2), conv_bn(c4, c4), conv_bn(c4, c4))  # 1/16
        self.d3 = conv_bn(c4 + c3, c3)
        self.d2 = conv_bn(c3 + c2, c2)
        self.d1 = nn.Sequential(nn.Conv2d(c2 + c1, c1, 1, bias=False), nn.BatchNorm2d(c1),
                                nn.ReLU(inplace=True))
        self.head = nn.Conv2d(c1, 1, 1)

    def forward(self, x):
        s1 = self.e1(x)
        s2 = self.e2(s1)
        s3 = self.e3(s2)
        y = self.e4(s3)
        y = self.d3(torch.cat([F.interpolate(y, scale_factor=2.0, mode="nearest"), s3], 1))
        y = self.d2(torch.cat([F.interpolate(y, scale_factor=2.0, mode="nearest"), s2], 1))
        y = self.d1(torch.cat([F.interpolate(y, scale_factor=2.0, mode="nearest"), s1], 1))
        return self.head(y)


def expand_ranges(items):
    out = []
    for item in items:
        m = re.fullmatch(r"\s*(\d+)\s*-\s*(\d+)\s*", str(item))
        out += list(range(int(m.group(1)), int(m.group(2)) + 1)) if m else [int(item)]
    return out


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def combined_hash(paths):
    h = hashlib.sha256()
    for p in paths:
        h.update(os.path.basename(p).encode())
        h.update(sha256(p).encode())
    return h.hexdigest()


def load_photos(photo_dir, numbers):
    """The tune photos at their own size: list of (bgr uint8, mask float32 0/1), and paths."""
    data, paths = [], []
    for n in numbers:
        img_path = os.path.join(photo_dir, "images", "floor%d.png" % n)
        mask_path = os.path.join(photo_dir, "masks", "floor%d.png" % n)
        img = cv2.imread(img_path, cv2.IMREAD_COLOR)
        mask = cv2.imread(mask_path, cv2.IMREAD_GRAYSCALE)
        if img is None or mask is None:
            sys.exit("train.py: cannot read %s or %s" % (img_path, mask_path))
        data.append((img, (mask > 127).astype(np.float32)))
        paths += [img_path, mask_path]
    return data, paths


def load_sim(dirs, limit):
    """Simulator frames resized to the input: (bgr uint8, mask float32 in [0, 1]), paths."""
    data, paths = [], []
    for d in dirs:
        for img_path in sorted(glob.glob(os.path.join(d, "[0-9]*[0-9].png"))):
            if limit and len(data) >= limit:
                break
            mask_path = img_path[:-4] + "_mask.png"
            img = cv2.imread(img_path, cv2.IMREAD_COLOR)
            mask = cv2.imread(mask_path, cv2.IMREAD_GRAYSCALE)
            if img is None or mask is None:
                sys.exit("train.py: cannot read %s or its mask" % img_path)
            img = cv2.resize(img, (INPUT_W, INPUT_H), interpolation=cv2.INTER_AREA)
            mask = cv2.resize((mask > 127).astype(np.float32), (INPUT_W, INPUT_H),
                              interpolation=cv2.INTER_AREA)
            data.append((img, mask))
            paths += [img_path, mask_path]
    return data, paths


def colour_jitter(img, rng):
    """Brightness, contrast, saturation and hue jitter, Gaussian noise; uint8 BGR in and out."""
    f = img.astype(np.float32)
    f = (f - f.mean()) * rng.uniform(0.6, 1.4) + f.mean() * rng.uniform(0.6, 1.4)
    hsv = cv2.cvtColor(np.clip(f, 0, 255).astype(np.uint8), cv2.COLOR_BGR2HSV).astype(np.float32)
    hsv[..., 0] = (hsv[..., 0] + rng.uniform(-12, 12)) % 180
    hsv[..., 1] *= rng.uniform(0.5, 1.5)
    f = cv2.cvtColor(np.clip(hsv, 0, 255).astype(np.uint8), cv2.COLOR_HSV2BGR).astype(np.float32)
    f *= rng.uniform(0.85, 1.15, size=3).astype(np.float32)  # white balance
    f += rng.normal(0, rng.uniform(0, 6), size=f.shape).astype(np.float32)
    return np.clip(f, 0, 255).astype(np.uint8)


def augment_photo(img, mask, rng):
    """Random crop (55-100 % of each side), resize to the input, flip, colour jitter."""
    h, w = mask.shape
    s = rng.uniform(0.55, 1.0)
    cw, ch = int(w * s), int(h * s * rng.uniform(0.9, 1.1))
    ch = min(ch, h)
    x0, y0 = rng.integers(0, w - cw + 1), rng.integers(0, h - ch + 1)
    img = cv2.resize(img[y0:y0 + ch, x0:x0 + cw], (INPUT_W, INPUT_H), interpolation=cv2.INTER_AREA)
    mask = cv2.resize(mask[y0:y0 + ch, x0:x0 + cw], (INPUT_W, INPUT_H),
                      interpolation=cv2.INTER_AREA)
    if rng.uniform() < 0.5:
        img, mask = img[:, ::-1], mask[:, ::-1]
    return colour_jitter(np.ascontiguousarray(img), rng), np.ascontiguousarray(mask)


def augment_sim(img, mask, rng):
    if rng.uniform() < 0.5:
        img, mask = img[:, ::-1], mask[:, ::-1]
    img = np.ascontiguousarray(img)
    if rng.uniform() < 0.5:
        img = colour_jitter(img, rng)
    return img, np.ascontiguousarray(mask)


def random_polygon(rng, cx, cy, radius):
    """A star-shaped polygon of 5-9 vertices around (cx, cy), int32 points for fillPoly."""
    k = int(rng.integers(5, 10))
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    radii = radius * rng.uniform(0.5, 1.0, k)
    return np.stack([cx + radii * np.cos(angles), cy + radii * np.sin(angles)], 1).astype(np.int32)


def paste_obstacle(img, mask, sources, rng):
    """Copy-paste augmentation: a blob of not-floor pixels cut from a source photo (resized to
    the input) is pasted where the robot's bumper is, touching the image's lower part, and
    marked not floor: the reference patch at the bottom is not always floor."""
    src_img, src_mask = sources[rng.integers(len(sources))]
    radius = rng.uniform(0.08, 0.25) * INPUT_W
    for _ in range(20):  # a source spot that is almost all not-floor
        sx, sy = rng.uniform(radius, INPUT_W - radius), rng.uniform(radius, INPUT_H - radius)
        blob = np.zeros((INPUT_H, INPUT_W), np.uint8)
        cv2.fillPoly(blob, [random_polygon(rng, sx, sy, radius)], 1)
        inside = blob.astype(bool)
        if inside.sum() > 0 and src_mask[inside].mean() < 0.1:
            break
    else:
        return img, mask
    dx = int(rng.uniform(-sx, INPUT_W - sx))
    dy = int(rng.uniform(INPUT_H * 0.65, INPUT_H * 0.95) - sy)  # centre in the bottom third
    shift = np.float32([[1, 0, dx], [0, 1, dy]])
    moved = cv2.warpAffine(blob, shift, (INPUT_W, INPUT_H), flags=cv2.INTER_NEAREST).astype(bool)
    moved_img = cv2.warpAffine(src_img, shift, (INPUT_W, INPUT_H), flags=cv2.INTER_LINEAR)
    img, mask = img.copy(), mask.copy()
    img[moved] = moved_img[moved]
    mask[moved] = 0.0
    return img, mask


def make_batch(photos, sims, batch, photo_share, paste_share, sources, rng):
    xs, ys = [], []
    for _ in range(batch):
        if sims and (not photos or rng.uniform() >= photo_share):
            img, mask = augment_sim(*sims[rng.integers(len(sims))], rng)
        else:
            img, mask = augment_photo(*photos[rng.integers(len(photos))], rng)
            if sources and rng.uniform() < paste_share:
                img, mask = paste_obstacle(img, mask, sources, rng)
        xs.append(img.transpose(2, 0, 1).astype(np.float32) / 255.0)
        ys.append(cv2.resize(mask, (INPUT_W // 2, INPUT_H // 2), interpolation=cv2.INTER_AREA))
    return torch.from_numpy(np.stack(xs)), torch.from_numpy(np.stack(ys)[:, None])


class Batches(torch.utils.data.IterableDataset):
    """`steps` augmented batches from one seeded generator. Made in one worker process, so the
    batches (and the model) do not depend on how the two processes are scheduled."""

    def __init__(self, photos, sims, batch, photo_share, steps, seed, paste_share=0.0):
        super().__init__()
        # Paste sources: the photos at the input size (their not-floor pixels are cut out).
        sources = [(cv2.resize(img, (INPUT_W, INPUT_H), interpolation=cv2.INTER_AREA),
                    cv2.resize(mask, (INPUT_W, INPUT_H), interpolation=cv2.INTER_AREA))
                   for img, mask in photos] if paste_share > 0 else []
        self.args = (photos, sims, batch, photo_share, paste_share, sources)
        self.steps, self.seed = steps, seed

    def __iter__(self):
        cv2.setNumThreads(1)
        rng = np.random.default_rng(self.seed)
        for _ in range(self.steps):
            yield make_batch(*self.args, rng)


def loss_fn(logits, target):
    """Binary cross-entropy plus soft-IoU (1 - soft Jaccard) of the floor class."""
    bce = F.binary_cross_entropy_with_logits(logits, target)
    p = torch.sigmoid(logits)
    inter = (p * target).sum((1, 2, 3))
    union = (p + target - p * target).sum((1, 2, 3))
    return bce + (1.0 - (inter + 1.0) / (union + 1.0)).mean()


def tune_iou(model, photos):
    """Mean floor IoU on the tune photos at their own size (no augmentation), threshold 0.5."""
    model.eval()
    ious = []
    with torch.no_grad():
        for img, mask in photos:
            x = cv2.resize(img, (INPUT_W, INPUT_H), interpolation=cv2.INTER_AREA)
            x = torch.from_numpy(x.transpose(2, 0, 1)[None].astype(np.float32) / 255.0)
            p = torch.sigmoid(model(x))[0, 0].numpy()
            p = cv2.resize(p, (mask.shape[1], mask.shape[0]), interpolation=cv2.INTER_LINEAR)
            pred, truth = p > 0.5, mask > 0.5
            union = np.logical_or(pred, truth).sum()
            ious.append(1.0 if union == 0 else np.logical_and(pred, truth).sum() / union)
    model.train()
    return float(np.mean(ious))


def export_onnx(model, path):
    """ONNX opset 11 as OpenCV's DNN module reads it. torch shares equal constant tensors (two
    batch-norm layers with the same statistics, as after few steps) through Identity nodes,
    which OpenCV 4.6 refuses; those become plain copies of the constant."""
    model.eval()
    dummy = torch.zeros(1, 3, INPUT_H, INPUT_W)
    torch.onnx.export(model, dummy, path, input_names=["bgr"], output_names=["floor_logit"],
                      opset_version=11, do_constant_folding=True)
    proto = onnx.load(path)
    graph = proto.graph
    consts = {t.name: t for t in graph.initializer}
    for node in [n for n in graph.node if n.op_type == "Identity" and n.input[0] in consts]:
        copy = onnx.TensorProto()
        copy.CopyFrom(consts[node.input[0]])
        copy.name = node.output[0]
        graph.initializer.append(copy)
        graph.node.remove(node)
    onnx.checker.check_model(proto)
    onnx.save(proto, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sim", nargs="*", default=[], help="folders of floornav_sim_frames output")
    ap.add_argument("--photos", required=True, help="hospital-floor folder (images/, masks/)")
    ap.add_argument("--splits", required=True, help="eval/splits.yaml")
    ap.add_argument("--out", required=True, help="ONNX file to write")
    ap.add_argument("--record", required=True, help="JSON training record to write")
    ap.add_argument("--steps", type=int, default=1200)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--lr", type=float, default=3e-3)
    ap.add_argument("--width", type=int, default=8, help="channels of the first stage")
    ap.add_argument("--photo-share", type=float, default=0.5, help="share of photos per batch")
    ap.add_argument("--paste-share", type=float, default=0.3,
                    help="share of photos that get a pasted not-floor blob near the bottom")
    ap.add_argument("--seed", type=int, default=31)
    ap.add_argument("--threads", type=int, default=1, help="torch threads (data: one process)")
    ap.add_argument("--max-photos", type=int, default=0, help="0 = every tune photo")
    ap.add_argument("--max-sim", type=int, default=0, help="0 = every simulator frame")
    args = ap.parse_args()

    start = time.time()
    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    cv2.setNumThreads(1)
    cv2.setRNGSeed(args.seed)

    with open(args.splits) as f:
        tune = expand_ranges(yaml.safe_load(f)["hospital_floor"]["tune"])
    if args.max_photos:
        tune = tune[:args.max_photos]
    photos, photo_paths = load_photos(args.photos, tune)
    sims, sim_paths = load_sim(args.sim, args.max_sim)
    print("train.py: %d tune photos, %d simulator frames" % (len(photos), len(sims)), flush=True)

    model = FloorNet(args.width)
    params = sum(p.numel() for p in model.parameters())
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=args.steps,
                                                pct_start=0.1)
    losses = []
    window = []
    batches = torch.utils.data.DataLoader(
        Batches(photos, sims, args.batch, args.photo_share, args.steps, args.seed,
                args.paste_share),
        batch_size=None, num_workers=1, prefetch_factor=4)
    for step, (x, y) in enumerate(batches, start=1):
        loss = loss_fn(model(x), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        window.append(loss.item())
        if step % 50 == 0 or step == args.steps:
            losses.append({"step": step, "mean_loss": float(np.mean(window)),
                           "elapsed_s": round(time.time() - start, 1)})
            window = []
            print("step %d loss %.4f %.0fs" % (step, losses[-1]["mean_loss"],
                                              time.time() - start), flush=True)

    export_onnx(model, args.out)
    record = {
        "model": os.path.basename(args.out),
        "onnx_sha256": sha256(args.out),
        "input_wh": [INPUT_W, INPUT_H],
        "output": "floor logit at half the input resolution (floor where sigmoid > vision.network_threshold)",
        "parameters": params,
        "width": args.width,
        "seed": args.seed,
        "steps": args.steps,
        "batch": args.batch,
        "lr": args.lr,
        "photo_share": args.photo_share,
        "paste_share": args.paste_share,
        "threads": args.threads,
        "epochs_equivalent": round(args.steps * args.batch / max(1, len(photos) + len(sims)), 2),
        "tune_photos": tune,
        "photos_sha256": combined_hash(photo_paths),
        "sim_frames": len(sims),
        "sim_dirs": [os.path.basename(os.path.normpath(d)) for d in args.sim],
        "sim_sha256": combined_hash(sim_paths),
        "losses": losses,
        "tune_photo_iou": round(tune_iou(model, photos), 4),
        "torch": torch.__version__,
        "train_time_s": round(time.time() - start, 1),
    }
    with open(args.record, "w") as f:
        json.dump(record, f, indent=1)
        f.write("\n")
    print("train.py: wrote %s (%d parameters, %.0f s)" % (args.out, params, record["train_time_s"]))


if __name__ == "__main__":
    main()
