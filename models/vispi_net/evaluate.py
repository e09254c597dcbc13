"""The paper's Table 1 metrics on a held-out split, for trained networks and trivial predictors.

    python -m vispi_net.evaluate --data DATASET [--split test] [--model NAME=PATH ...] [--trivial]
                                 [--json OUT.json]

PATH is a training checkpoint (`.pt`) or an exported model (`.onnx`, run by ONNX Runtime). Metrics
are computed at the model's resolution over the split's rooms; images in sRGB [0, 1], depth in
metres over pixels of known depth:

- depth MAE, RMSE, delta1 (share of pixels with max(p/t, t/p) < 1.25);
- shading MSE (linear luminance);
- normal mean angular error, degrees;
- semantic mIoU and mean Dice over the classes, from counts summed over the split;
- albedo MSE and PSNR; empty RGB MSE, PSNR and SSIM (11x11 Gaussian window, sigma 1.5, on each
  channel); PSNR is averaged over rooms;
- clutter mask IoU at 0.5.

The trivial predictors: empty RGB and albedo = the input; depth = the training set's mean depth;
shading = its mean shading; normals = its per-pixel mean normal; semantics = its per-pixel most
frequent class; mask = no clutter.
"""

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from . import SEMANTIC_CLASSES
from .data import load_split, to_batch
from .export import load_checkpoint
from .losses import IGNORE


def gaussian_window(size=11, sigma=1.5):
    g = torch.exp(-((torch.arange(size) - size // 2) ** 2) / (2 * sigma * sigma))
    g = g / g.sum()
    return (g[:, None] * g[None, :]).reshape(1, 1, size, size)


def ssim(a, b):
    """Mean SSIM of [N,C,H,W] images in [0, 1] (Wang et al. 2004 constants)."""
    c = a.shape[1]
    k = gaussian_window().to(a).repeat(c, 1, 1, 1)
    f = lambda t: F.conv2d(t, k, groups=c)  # noqa: E731
    mu_a, mu_b = f(a), f(b)
    va, vb = f(a * a) - mu_a ** 2, f(b * b) - mu_b ** 2
    cov = f(a * b) - mu_a * mu_b
    c1, c2 = 0.01 ** 2, 0.03 ** 2
    s = ((2 * mu_a * mu_b + c1) * (2 * cov + c2)) / ((mu_a ** 2 + mu_b ** 2 + c1) * (va + vb + c2))
    return s.mean(dim=(1, 2, 3))


class Accumulator:
    def __init__(self, classes):
        self.sums, self.counts = {}, {}
        self.n = len(classes)
        self.inter = np.zeros(self.n)
        self.union = np.zeros(self.n)
        self.pred_area = np.zeros(self.n)
        self.true_area = np.zeros(self.n)
        self.mask_inter = self.mask_union = 0.0

    def add(self, key, values):
        values = values.detach().double().reshape(-1)
        self.sums[key] = self.sums.get(key, 0.0) + values.sum().item()
        self.counts[key] = self.counts.get(key, 0) + values.numel()

    def mean(self, key):
        return self.sums[key] / self.counts[key] if self.counts.get(key) else float("nan")

    def update(self, pred, batch):
        valid = batch["valid"]
        if "depth" in pred:
            p, t = pred["depth"][valid], batch["depth"][valid]
            self.add("depth_abs", (p - t).abs())
            self.add("depth_sq", (p - t) ** 2)
            self.add("delta1", (torch.maximum(p / t, t / p) < 1.25).float())
        if "shading" in pred:
            self.add("shading_mse", ((pred["shading"] - batch["shading"]) ** 2)[valid])
        if "normal" in pred:
            cos = (pred["normal"] * batch["normal"]).sum(1, keepdim=True).clamp(-1, 1)
            self.add("normal_deg", torch.rad2deg(torch.acos(cos))[valid])
        if "semantic" in pred:
            label = pred["semantic"].argmax(1)
            truth = batch["semantic"]
            known = truth != IGNORE
            for c in range(self.n):
                p, t = (label == c) & known, truth == c
                self.inter[c] += (p & t).sum().item()
                self.union[c] += (p | t).sum().item()
                self.pred_area[c] += p.sum().item()
                self.true_area[c] += t.sum().item()
        for name in ("albedo", "empty"):
            if name in pred:
                mse = ((pred[name] - batch[name]) ** 2).mean(dim=(1, 2, 3))
                self.add(f"{name}_mse", mse)
                self.add(f"{name}_psnr", 10 * torch.log10(1 / mse.clamp_min(1e-10)))
        if "empty" in pred:
            self.add("empty_ssim", ssim(pred["empty"], batch["empty"]))
        if "mask" in pred:
            p, t = pred["mask"] > 0.5, batch["mask"] > 0.5
            self.mask_inter += (p & t).sum().item()
            self.mask_union += (p | t).sum().item()

    def result(self):
        seen = self.union > 0
        r = dict(
            depth_mae=self.mean("depth_abs"), depth_rmse=math.sqrt(self.mean("depth_sq")),
            depth_delta1=self.mean("delta1"), shading_mse=self.mean("shading_mse"),
            normal_mean_deg=self.mean("normal_deg"),
            albedo_mse=self.mean("albedo_mse"), albedo_psnr=self.mean("albedo_psnr"),
            empty_mse=self.mean("empty_mse"), empty_psnr=self.mean("empty_psnr"),
            empty_ssim=self.mean("empty_ssim"),
        )
        if seen.any():
            r["semantic_miou"] = float((self.inter[seen] / self.union[seen]).mean())
            dice = 2 * self.inter / np.maximum(self.pred_area + self.true_area, 1)
            r["semantic_dice"] = float(dice[seen].mean())
        else:
            r["semantic_miou"] = r["semantic_dice"] = float("nan")
        r["mask_iou"] = self.mask_inter / self.mask_union if self.mask_union else float("nan")
        return r


def torch_predictor(path, composite_empty=False):
    model, _ = load_checkpoint(path, composite_empty)

    def predict(rgb):
        with torch.no_grad():
            return model.predict(rgb)
    return predict


def onnx_predictor(path, threads=0):
    import onnxruntime as ort

    opts = ort.SessionOptions()
    if threads:
        opts.intra_op_num_threads = threads
    sess = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
    names = [o.name for o in sess.get_outputs()]

    def predict(rgb):
        outs = [sess.run(None, {"rgb": rgb[i : i + 1].numpy()}) for i in range(len(rgb))]
        out = {n: torch.from_numpy(np.concatenate([o[j] for o in outs])) for j, n in enumerate(names)}
        if "normal" in out:  # exported unnormalised: the runtime normalises
            out["normal"] = F.normalize(out["normal"], dim=1, eps=1e-6)
        return out
    return predict


def trivial_predictor(train):
    """Predictors that know the training set's statistics and nothing of the input."""
    valid = train["valid"]
    depth = float(train["depth"].astype(np.float64)[valid].mean())
    shading = float(train["shading"].astype(np.float64)[valid].mean())
    normal = torch.from_numpy(train["normal"].astype(np.float32).mean(0)).permute(2, 0, 1)
    normal = F.normalize(normal, dim=0)
    counts = np.stack([(train["semantic"] == c).sum(0) for c in range(len(SEMANTIC_CLASSES))])
    semantic = F.one_hot(torch.from_numpy(counts.argmax(0)), len(SEMANTIC_CLASSES))
    semantic = semantic.permute(2, 0, 1).float()

    def predict(rgb):
        n, _, h, w = rgb.shape
        return dict(
            depth=torch.full((n, 1, h, w), depth), shading=torch.full((n, 1, h, w), shading),
            normal=normal.expand(n, -1, -1, -1), semantic=semantic.expand(n, -1, -1, -1),
            albedo=rgb, empty=rgb, mask=torch.zeros(n, 1, h, w),
        )
    return predict


def evaluate(predict, data, batch=8):
    acc = Accumulator(SEMANTIC_CLASSES)
    t0 = time.perf_counter()
    n = len(data["rgb"])
    for i in range(0, n, batch):
        b = to_batch(data, np.arange(i, min(n, i + batch)))
        acc.update(predict(b["rgb"]), b)
    r = acc.result()
    r["seconds_per_room"] = (time.perf_counter() - t0) / n
    r["rooms"] = n
    return r


def main(argv=None):
    p = argparse.ArgumentParser(description="Table 1 metrics on a held-out split")
    p.add_argument("--data", required=True, type=Path)
    p.add_argument("--split", default="test")
    p.add_argument("--size", default="128x256")
    p.add_argument("--model", action="append", default=[],
                   help="NAME=PATH (.pt or .onnx); PATH+composite: a checkpoint with composite_empty")
    p.add_argument("--trivial", action="store_true")
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--json", type=Path)
    args = p.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    h, w = (int(v) for v in args.size.split("x"))
    data = load_split(args.data, args.split, h, w)
    results = {}
    for spec in args.model:
        name, path = spec.split("=", 1)
        composite = path.endswith("+composite")
        path = path.removesuffix("+composite")
        pred = onnx_predictor(path, args.threads) if path.endswith(".onnx") \
            else torch_predictor(path, composite)
        results[name] = evaluate(pred, data)
        print(name, json.dumps(results[name]), flush=True)
    if args.trivial:
        results["trivial"] = evaluate(trivial_predictor(load_split(args.data, "train", h, w)), data)
        print("trivial", json.dumps(results["trivial"]), flush=True)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
