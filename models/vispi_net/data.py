"""Signal bundles (pano::bundle's format) as training tensors.

A data set is a folder of bundles with a `split.txt` (`vispi synth` writes one; `vispi import-s3d`
output can be listed the same way: `<bundle folder> <train|val|test>` per line, `#` comments).
Each split is decoded once into `<data set>/cache-<split>-<H>x<W>.npz` (uint8 images, float16
geometry) and then served from memory, with random rotations about the vertical axis and mirror
flips, which map an equirectangular panorama to another valid one (normals rotated to match).
"""

import math
import os
from pathlib import Path

import numpy as np
import torch

from . import SEMANTIC_CLASSES
from .losses import IGNORE


def read_split(root):
    root = Path(root)
    split_file = root / "split.txt"
    if not split_file.is_file():
        raise FileNotFoundError(f"{split_file}: expected a split file (`vispi synth` writes one)")
    rooms = {}
    for line in split_file.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, split = line.split()
            rooms.setdefault(split, []).append(root / name)
    return rooms


def _png(path, mode):
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert(mode))


def _exr(path):
    import OpenEXR

    with OpenEXR.File(str(path)) as f:
        ch = f.channels()
        if "Y" in ch:
            return ch["Y"].pixels.astype(np.float32)[..., None]
        if "RGB" in ch:
            return ch["RGB"].pixels.astype(np.float32)
        return np.stack([ch[c].pixels for c in ("R", "G", "B")], -1).astype(np.float32)


def _area(a, h, w):
    """Box-filter downsampling by an integer factor (or nothing)."""
    fh, fw = a.shape[0] // h, a.shape[1] // w
    if (fh, fw) == (1, 1):
        return a
    if a.shape[0] != h * fh or a.shape[1] != w * fw:
        raise ValueError(f"cannot reduce {a.shape[:2]} to {h}x{w} by an integer factor")
    return a.reshape(h, fh, w, fw, -1).mean(axis=(1, 3))


def _nearest(a, h, w):
    fh, fw = a.shape[0] // h, a.shape[1] // w
    return a[fh // 2 :: fh, fw // 2 :: fw][:h, :w]


LUT = np.full(256, IGNORE, np.uint8)
for _i, _id in enumerate(SEMANTIC_CLASSES):
    LUT[_id] = _i


def load_bundle(folder, h, w):
    """One bundle at h x w: a dict of numpy arrays (HWC)."""
    folder = Path(folder)
    rgb = _area(_png(folder / "rgb.png", "RGB").astype(np.float32), h, w)
    empty = _area(_png(folder / "empty.png", "RGB").astype(np.float32), h, w)
    albedo = _area(_png(folder / "albedo.png", "RGB").astype(np.float32), h, w)
    depth = _exr(folder / "depth.exr")
    known = np.isfinite(depth) & (depth > 0)
    depth = np.where(known, depth, 0)
    normal = np.nan_to_num(_exr(folder / "normal.exr"))
    shading = np.nan_to_num(_exr(folder / "shading.exr"))
    shading = shading @ np.array([0.2126, 0.7152, 0.0722], np.float32) if shading.shape[-1] == 3 \
        else shading[..., 0]
    valid = _area(known.astype(np.float32), h, w)[..., 0] > 0.999
    depth = _area(depth, h, w)[..., 0]
    normal = _area(normal, h, w)
    normal /= np.maximum(np.linalg.norm(normal, axis=-1, keepdims=True), 1e-6)
    semantic = LUT[_nearest(_png(folder / "semantic.png", "L"), h, w)]
    mask = _area(_png(folder / "mask.png", "L").astype(np.float32)[..., None], h, w)[..., 0]
    return dict(
        rgb=rgb.round().astype(np.uint8), empty=empty.round().astype(np.uint8),
        albedo=albedo.round().astype(np.uint8), depth=depth.astype(np.float16),
        normal=normal.astype(np.float16), shading=_area(shading[..., None], h, w)[..., 0]
        .astype(np.float16), semantic=semantic, mask=mask.round().astype(np.uint8),
        valid=valid,
    )


def load_split(root, split, h, w):
    """Every bundle of `split`, stacked, from the cache when it is there and complete."""
    root = Path(root)
    folders = read_split(root).get(split, [])
    if not folders:
        raise ValueError(f"{root}/split.txt lists no '{split}' rooms")
    cache = root / f"cache-{split}-{h}x{w}.npz"
    if cache.is_file():
        data = dict(np.load(cache))
        if len(data["rgb"]) == len(folders):
            return data
    items = [load_bundle(f, h, w) for f in folders]
    data = {k: np.stack([it[k] for it in items]) for k in items[0]}
    tmp = cache.with_suffix(".part.npz")
    np.savez(tmp, **data)
    os.replace(tmp, cache)
    return data


def to_batch(data, idx, device="cpu", rng=None):
    """Tensors (NCHW, float) of rooms `idx`; with `rng`, each room is randomly rotated about the
    vertical axis and mirrored."""
    b = {}
    img = lambda k: torch.from_numpy(data[k][idx]).permute(0, 3, 1, 2).float() / 255  # noqa: E731
    for k in ("rgb", "empty", "albedo"):
        b[k] = img(k)
    b["normal"] = torch.from_numpy(data["normal"][idx].astype(np.float32)).permute(0, 3, 1, 2)
    for k in ("depth", "shading"):
        b[k] = torch.from_numpy(data[k][idx].astype(np.float32)).unsqueeze(1)
    b["mask"] = torch.from_numpy(data["mask"][idx]).float().unsqueeze(1) / 255
    b["valid"] = torch.from_numpy(data["valid"][idx]).unsqueeze(1)
    b["semantic"] = torch.from_numpy(data["semantic"][idx].astype(np.int64))
    if rng is not None:
        for i in range(len(idx)):
            w = b["rgb"].shape[-1]
            augment(b, i, int(rng.integers(w)), bool(rng.integers(2)))
    return {k: v.to(device) for k, v in b.items()}


def augment(b, i, shift, flip):
    """Rotates room i of batch b by `shift` columns (about +Y) and optionally mirrors it (x -> -x).

    Rolling by k columns adds 2 pi k / W to each pixel's longitude: directions, and so normals, turn
    by that angle about +Y: x' = x cos d - z sin d, z' = x sin d + z cos d. Mirroring the columns
    negates longitude, so x changes sign."""
    w = b["rgb"].shape[-1]
    for k, v in b.items():
        t = v[i]
        if flip:
            t = t.flip(-1)
        b[k][i] = t.roll(shift, dims=-1)
    n = b["normal"][i]
    if flip:
        n[0] = -n[0]
    d = 2 * math.pi * shift / w
    x, z = n[0].clone(), n[2].clone()
    n[0] = x * math.cos(d) - z * math.sin(d)
    n[2] = x * math.sin(d) + z * math.cos(d)
