#!/usr/bin/env python3
"""Removal on synthetic furnished/empty pairs: VISPI's fill against the network's empty head and
OpenCV's Telea and Navier-Stokes inpainting, in one run.

A reference script, not part of the product: it needs numpy, Pillow and opencv-python-headless
(pip), and a built `vispi`. For each test-split room of a `vispi synth` folder it

* with the true clutter mask: runs `vispi empty ROOM --mask mask.png --mask-mode replace` on the
  room's own (exact) depth and labels, and OpenCV's inpainting with the mask vispi used (the same
  pixels, grown the same way);
* with the network's own mask (the automatic path): runs `vispi infer rgb.png --no-align` twice,
  once with `--fill network` (the network's empty head) and once with the default fill on the
  room's planes, and OpenCV with the network's mask as vispi grew it;

and scores every result inside the true mask against the true empty room: SSIM (luminance,
Gaussian window sigma 1.5, the usual constants), PSNR (RGB), and the gradient energy (mean squared
finite difference of luminance) over the truth's; and beside the mask (within 2 % of the width),
where the removed objects' shadows darken the photo by more than 5 %, how much of that darkening
is left. Times are medians of the fills alone (vispi's
`removal-report.json`; cv2.inpaint's wall clock).

    compare.py SYNTH_DIR WORK_DIR [--vispi PATH] [--rooms N]
"""

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
from PIL import Image


def load_rgb(path):
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)


def load_mask(path, threshold=128):
    return np.asarray(Image.open(path).convert("L")) >= threshold


def luminance(rgb):
    return rgb @ np.array([0.299, 0.587, 0.114])


def ssim_map(a, b):
    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    blur = lambda x: cv2.GaussianBlur(x, (11, 11), 1.5)
    mu_a, mu_b = blur(a), blur(b)
    var_a = blur(a * a) - mu_a**2
    var_b = blur(b * b) - mu_b**2
    cov = blur(a * b) - mu_a * mu_b
    return ((2 * mu_a * mu_b + c1) * (2 * cov + c2)) / ((mu_a**2 + mu_b**2 + c1) * (var_a + var_b + c2))


def gradient_energy(y, mask):
    gx = np.zeros_like(y)
    gy = np.zeros_like(y)
    gx[:, :-1] = y[:, 1:] - y[:, :-1]
    gy[:-1, :] = y[1:, :] - y[:-1, :]
    return float(np.mean((gx**2 + gy**2)[mask]))


def shadow_band(photo, truth, mask):
    """Pixels beside the true mask (within 2 % of the width) that the removed objects darken
    by more than 5 %: their shadows, which no mask covers."""
    radius = max(1, photo.shape[1] // 50)
    near = cv2.dilate(mask.astype(np.uint8), np.ones((2 * radius + 1,) * 2, np.uint8)) > 0
    return near & ~mask & (luminance(photo) < 0.95 * luminance(truth))


def score(result, truth, mask, band, photo):
    ya, yb = luminance(result), luminance(truth)
    ssim = float(np.mean(ssim_map(ya, yb)[mask]))
    mse = float(np.mean(((result - truth) ** 2)[mask]))
    psnr = 10 * np.log10(255.0**2 / max(mse, 1e-12))
    energy = gradient_energy(ya, mask) / max(gradient_energy(yb, mask), 1e-12)
    # Share of the shadows' darkening left beside the mask.
    was = np.abs(truth - photo)[band].sum()
    left = float(np.abs(truth - result)[band].sum() / was) if was > 0 else float("nan")
    return ssim, psnr, energy, left


def opencv(photo_path, mask, method):
    bgr = cv2.imread(str(photo_path), cv2.IMREAD_COLOR)
    m = mask.astype(np.uint8) * 255
    started = time.perf_counter()
    out = cv2.inpaint(bgr, m, 3, method)
    seconds = time.perf_counter() - started
    return out[:, :, ::-1].astype(np.float64), seconds


def run(cmd):
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed:\n{done.stdout}\n{done.stderr}")


def fill_seconds(bundle):
    return json.loads((bundle / "removal-report.json").read_text())["seconds"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("synth", type=Path)
    ap.add_argument("work", type=Path)
    ap.add_argument("--vispi", default="vispi")
    ap.add_argument("--rooms", type=int, default=10)
    args = ap.parse_args()
    split = (args.synth / "split.txt").read_text().split("\n")
    rooms = [line.split()[0] for line in split if line.endswith(" test")][: args.rooms]
    rows = {}  # (table, method) -> list of (ssim, psnr, energy, shadow left, seconds)

    def add(table, method, result, truth, mask, seconds):
        band = shadow_band(photo, truth, mask)
        rows.setdefault((table, method), []).append((*score(result, truth, mask, band, photo), seconds))

    for name in rooms:
        room = args.synth / name
        truth = load_rgb(room / "empty.png")
        photo = load_rgb(room / "rgb.png")
        true_mask = load_mask(room / "mask.png")
        work = args.work / name
        # With the true mask, on the room's exact depth and labels.
        exact = work / "true-mask"
        run([args.vispi, "empty", room, "--mask", room / "mask.png", "--mask-mode", "replace", "-o", exact])
        used = load_mask(exact / "mask.png")
        add("true mask", "VISPI (planes)", load_rgb(exact / "empty.png"), truth, true_mask, fill_seconds(exact))
        for label, method in [("OpenCV Telea", cv2.INPAINT_TELEA), ("OpenCV Navier-Stokes", cv2.INPAINT_NS)]:
            out, seconds = opencv(room / "rgb.png", used, method)
            add("true mask", label, out, truth, true_mask, seconds)
        # The automatic path: the network's bundle and its own mask.
        net = work / "network"
        run([args.vispi, "infer", room / "rgb.png", "--no-align", "--fill", "network", "-o", net])
        auto = work / "automatic"
        run([args.vispi, "infer", room / "rgb.png", "--no-align", "-o", auto])
        used = load_mask(auto / "mask.png")
        add("network mask", "network empty head", load_rgb(net / "empty.png"), truth, true_mask, float("nan"))
        add("network mask", "VISPI (planes)", load_rgb(auto / "empty.png"), truth, true_mask, fill_seconds(auto))
        for label, method in [("OpenCV Telea", cv2.INPAINT_TELEA), ("OpenCV Navier-Stokes", cv2.INPAINT_NS)]:
            out, seconds = opencv(room / "rgb.png", used, method)
            add("network mask", label, out, truth, true_mask, seconds)
        # The network's empty head inside the true mask, for the first table too.
        add("true mask", "network empty head", load_rgb(net / "empty.png"), truth, true_mask, float("nan"))
        print(f"{name}: done", file=sys.stderr)

    print(f"{len(rooms)} test rooms of {args.synth} ({truth.shape[1]}x{truth.shape[0]}), scored inside the true clutter mask\n")
    for table in ["true mask", "network mask"]:
        print(f"mask: {table}\n")
        print("| method | SSIM | PSNR dB | gradient energy / truth | shadow left beside the mask | fill time, median |")
        print("|---|---|---|---|---|---|")
        for (t, method), values in rows.items():
            if t != table:
                continue
            col = list(zip(*values))
            secs = [s for s in col[4] if s == s]
            shadows = [v for v in col[3] if v == v]
            time_s = f"{statistics.median(secs) * 1e3:.0f} ms" if secs else "(in the network)"
            print(
                f"| {method} | {statistics.mean(col[0]):.3f} | {statistics.mean(col[1]):.2f} | "
                f"{statistics.mean(col[2]):.2f} | {100 * statistics.mean(shadows):.0f} % | {time_s} |"
            )
        print()


if __name__ == "__main__":
    main()
