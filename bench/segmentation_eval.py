#!/usr/bin/env python3
"""Background subtraction on test frames made from real mocap: haga segment against OpenCV's
MOG2 and KNN subtractors on the same frames (issue 8).

Usage (from the repository root):

    python3 bench/segmentation_eval.py [--noise SIGMA] [--frames N]

What it does:
1. `haga render` draws subject 35's walk 35_01 (30 Hz, side view, noise 0) with the
   independent renderer: these masks are the ground truth.
2. Composites colour frames: a real photograph shipped with scikit-image (`coffee`, cropped
   and resized to 320x240) or a synthetic texture as background; the person filled with a
   textured colour (noise plus a vertical gradient); a cast shadow (the silhouette sheared
   along the floor, darkening the background to 55 %); Gaussian camera noise; and a slow
   global illumination change (gain 1.00 -> 0.92 over the sequence). The first 30 frames show
   the background only.
3. Runs `haga segment --background-frames 30` and OpenCV's MOG2 (shadow detection on, shadow
   pixels count as background) and KNN on the same frames, in order, and prints mean IoU
   against the truth and frames per second for each, raw and after keeping the largest
   connected component (the clean-up haga applies too).

The script makes its own virtual environment (target/opencv-venv, shared with
bench/opencv_shape_context.py) and installs opencv-contrib-python-headless, numpy and
scikit-image from PyPI into it on first use.
"""
import argparse
import glob
import os
import subprocess
import sys
import time
import venv

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(ROOT, "target", "opencv-venv")
WORK = os.path.join(ROOT, "target", "segmentation-eval")
PACKAGES = ["opencv-contrib-python-headless", "numpy", "scikit-image"]
BACKGROUND_FRAMES = 30


def ensure_venv():
    py = os.path.join(VENV, "bin", "python")
    if not os.path.exists(py):
        venv.EnvBuilder(with_pip=True).create(VENV)
    check = subprocess.run([py, "-c", "import cv2, numpy, skimage"], capture_output=True)
    if check.returncode != 0:
        subprocess.run([py, "-m", "pip", "install", "-q"] + PACKAGES, check=True)
    return py


def haga(*args):
    cmd = ["cargo", "run", "--release", "-q", "-p", "haga-cli", "--"] + list(args)
    return subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout


def backgrounds(np, w, h):
    from skimage import data, transform

    photo = data.coffee().astype(np.float64)  # 400 x 600 x 3
    crop = photo[40 : 40 + 300, 100 : 100 + 400]
    photo = transform.resize(crop, (h, w), anti_aliasing=True, preserve_range=True)
    yy, xx = np.mgrid[0:h, 0:w]
    texture = np.stack(
        [
            110 + 60 * np.sin(xx / 7.0) * np.cos(yy / 11.0),
            120 + 50 * np.sin((xx + yy) / 13.0),
            100 + 40 * np.cos(xx / 5.0),
        ],
        axis=-1,
    )
    return {"photo (skimage coffee)": photo, "synthetic texture": texture}


def composite(np, rng, bg, mask, k, n, sigma):
    h, w = mask.shape
    gain = 1.0 - 0.08 * k / max(n - 1, 1)
    img = bg.copy()
    if mask is not None and mask.any():
        ys, xs = np.nonzero(mask)
        # Cast shadow: silhouette points mapped along the floor (sheared, flattened).
        foot = ys.max()
        sy = np.clip(foot + (foot - ys) * 0.15, 0, h - 1).astype(int)
        sx = np.clip(xs + (foot - ys) * 0.9, 0, w - 1).astype(int)
        shadow = np.zeros_like(mask)
        shadow[sy, sx] = True
        shadow &= ~mask
        img[shadow] *= 0.55
        yy = np.arange(h)[:, None].repeat(w, axis=1)
        person = np.stack(
            [
                170 + 60 * yy / h,
                60 + 30 * np.sin(yy / 6.0),
                80 + 100 * (yy > foot - (foot - ys.min()) * 0.5),
            ],
            axis=-1,
        ) + rng.normal(0, 12, (h, w, 3))
        img[mask] = person[mask]
    img = img * gain + rng.normal(0, sigma, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


def largest(np, cv2, m):
    n, labels, stats, _ = cv2.connectedComponentsWithStats(m.astype(np.uint8), connectivity=8)
    if n <= 1:
        return m
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return labels == best


def iou(np, a, b):
    u = np.logical_or(a, b).sum()
    return 1.0 if u == 0 else np.logical_and(a, b).sum() / u


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--noise", type=float, default=4.0, help="camera noise sigma (grey levels)")
    ap.add_argument("--frames", type=int, default=60, help="test frames (after the background)")
    args = ap.parse_args()
    if os.environ.get("HAGA_SEG_VENV") != "1":
        py = ensure_venv()
        env = dict(os.environ, HAGA_SEG_VENV="1")
        sys.exit(subprocess.call([py, os.path.abspath(__file__)] + sys.argv[1:], env=env))

    import numpy as np
    import cv2

    from skimage import io

    masks_dir = os.path.join(WORK, "truth")
    haga("render", "--asf", "35.asf", "--amc", "35_01.amc", "--every", "4", "--noise", "0",
         "--out", masks_dir)
    truth_files = sorted(glob.glob(os.path.join(masks_dir, "frame_*.png")))[: args.frames]
    truths = [io.imread(f) > 127 for f in truth_files]
    h, w = truths[0].shape
    rng = np.random.default_rng(1)
    print(f"{len(truths)} test frames after {BACKGROUND_FRAMES} background frames, "
          f"{w}x{h}, camera noise sigma {args.noise}, illumination 1.00 -> 0.92\n")
    print("| background | method | mean IoU | min IoU | frames/s |")
    print("|---|---|---|---|---|")
    for name, bg in backgrounds(np, w, h).items():
        n = BACKGROUND_FRAMES + len(truths)
        frames_dir = os.path.join(WORK, "frames-" + name.split()[0])
        os.makedirs(frames_dir, exist_ok=True)
        frames = []
        empty = np.zeros((h, w), dtype=bool)
        for k in range(n):
            m = truths[k - BACKGROUND_FRAMES] if k >= BACKGROUND_FRAMES else empty
            img = composite(np, rng, bg, m, k, n, args.noise)
            frames.append(img)
            cv2.imwrite(os.path.join(frames_dir, f"frame_{k + 1:05d}.png"), img[:, :, ::-1])
        out = os.path.join(WORK, "haga-" + name.split()[0])
        t = time.perf_counter()
        haga("segment", "--frames", frames_dir, "--background-frames", str(BACKGROUND_FRAMES),
             "--out", out)
        wall = time.perf_counter() - t
        import json

        with open(os.path.join(out, "segment.json")) as f:
            fps = json.load(f)["frames_per_second"]
        ours = [io.imread(os.path.join(out, f"frame_{k + 1:05d}.png")) > 127
                for k in range(BACKGROUND_FRAMES, n)]
        scores = [iou(np, a, b) for a, b in zip(ours, truths)]
        print(f"| {name} | haga segment | {np.mean(scores):.3f} | {np.min(scores):.3f} | "
              f"{fps:.0f} (wall {len(truths) / wall:.0f} incl. start-up and PNG I/O) |")
        for label, make in [
            ("OpenCV MOG2", lambda: cv2.createBackgroundSubtractorMOG2(detectShadows=True)),
            ("OpenCV KNN", lambda: cv2.createBackgroundSubtractorKNN(detectShadows=True)),
        ]:
            sub = make()
            raw, clean = [], []
            t = time.perf_counter()
            for k, img in enumerate(frames):
                fg = sub.apply(img) > 200  # 127 marks shadow
                if k >= BACKGROUND_FRAMES:
                    raw.append(fg)
            secs = time.perf_counter() - t
            clean = [largest(np, cv2, m) for m in raw]
            s_raw = [iou(np, a, b) for a, b in zip(raw, truths)]
            s_clean = [iou(np, a, b) for a, b in zip(clean, truths)]
            print(f"| {name} | {label} | {np.mean(s_raw):.3f} | {np.min(s_raw):.3f} | "
                  f"{n / secs:.0f} |")
            print(f"| {name} | {label} + largest component | {np.mean(s_clean):.3f} | "
                  f"{np.min(s_clean):.3f} | — |")


if __name__ == "__main__":
    main()
