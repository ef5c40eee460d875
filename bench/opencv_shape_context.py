#!/usr/bin/env python3
"""Peer benchmark: OpenCV's ShapeContextDistanceExtractor on the same point sets as haga.

Usage (from the repository root):

    python3 bench/opencv_shape_context.py            # runs haga's bench, then OpenCV's
    python3 bench/opencv_shape_context.py PAIRS.json # OpenCV only, on pairs haga dumped

Without an argument it first runs `cargo run --release -p haga-cli -- bench fitness
--dump-points target/sc_pairs.json` (haga's figures are measured in that run), then times
OpenCV on the same pairs.

The script makes its own virtual environment (target/opencv-venv) and installs
opencv-contrib-python-headless from PyPI into it on first use. It times
cv2.ShapeContextDistanceExtractor (12 angular x 5 radial bins, 1 iteration) on every
(query, candidate) pair and prints the per-call time beside haga's figures from the JSON.

Read the ratio with care: OpenCV's computeDistance does more than haga's Eq. (3) cost. It
computes both shape-context sets, solves a one-to-one assignment (Hungarian), fits a
thin-plate-spline transform and adds a bending-energy and an appearance term; haga's paper
cost only takes each query point's best chi-square match (no assignment, no TPS).
"""
import json
import os
import subprocess
import sys
import time
import venv

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(ROOT, "target", "opencv-venv")
PACKAGE = "opencv-contrib-python-headless"


def ensure_venv():
    py = os.path.join(VENV, "bin", "python")
    if not os.path.exists(py):
        venv.EnvBuilder(with_pip=True).create(VENV)
    check = subprocess.run([py, "-c", "import cv2"], capture_output=True)
    if check.returncode != 0:
        subprocess.run([py, "-m", "pip", "install", "-q", PACKAGE, "numpy"], check=True)
    return py


def run(pairs_path):
    import numpy as np
    import cv2

    with open(pairs_path) as f:
        data = json.load(f)
    pairs = data["pairs"]
    sc = cv2.createShapeContextDistanceExtractor(nAngularBins=12, nRadialBins=5, iterations=1)
    sets = [
        (
            np.asarray(p["query"], dtype=np.float32).reshape(-1, 1, 2),
            np.asarray(p["candidate"], dtype=np.float32).reshape(-1, 1, 2),
        )
        for p in pairs
    ]
    for q, c in sets[:3]:  # warm up
        sc.computeDistance(q, c)
    calls = 0
    start = time.perf_counter()
    while time.perf_counter() - start < 3.0:
        for q, c in sets:
            sc.computeDistance(q, c)
            calls += 1
    per_call_us = (time.perf_counter() - start) / calls * 1e6
    haga_cost = data["haga_us_per_cost"]
    haga_both = data["haga_us_per_cost"] + data["haga_us_per_descriptor_pair"]
    print(f"pairs: {len(pairs)} (100 points each), OpenCV {cv2.__version__}, one thread")
    print(f"  OpenCV ShapeContextDistanceExtractor  {per_call_us:10.1f} us per call")
    print(f"  haga descriptors (2 sets) + Eq. (3)   {haga_both:10.1f} us")
    print(f"  haga Eq. (3) cost alone               {haga_cost:10.1f} us")
    print(f"  ratio OpenCV / haga (same inputs)     {per_call_us / haga_both:10.1f} x")
    print("  (OpenCV also solves an assignment and fits a thin-plate spline; see the docstring)")


if __name__ == "__main__":
    if len(sys.argv) > 2:
        sys.exit(__doc__)
    if len(sys.argv) == 1:
        pairs = os.path.join(ROOT, "target", "sc_pairs.json")
        subprocess.run(
            ["cargo", "run", "--release", "-q", "-p", "haga-cli", "--", "bench", "fitness",
             "--dump-points", pairs],
            cwd=ROOT,
            check=True,
        )
        sys.argv.append(pairs)
    if os.environ.get("HAGA_OPENCV_VENV") != "1":
        py = ensure_venv()
        env = dict(os.environ, HAGA_OPENCV_VENV="1", OPENCV_FOR_THREADS_NUM="1", OMP_NUM_THREADS="1")
        sys.exit(subprocess.run([py, os.path.abspath(__file__), sys.argv[1]], env=env).returncode)
    import cv2  # noqa: F401  (inside the venv)

    cv2.setNumThreads(1)
    run(sys.argv[1])
