"""Contact sheets of signal bundles: every signal of each bundle as a labelled tile.

    python -m vispi_net.sheet OUT.png BUNDLE [BUNDLE ...] [--tile 256]

Depth is drawn with a perceptual ramp from near (dark) to far (bright) over the bundle's 2nd to
98th percentile, normals as (n + 1) / 2 in VISPI's frame, semantics with a fixed palette, shading
divided by its 98th percentile.
"""

import argparse
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from .data import _exr, _png

PALETTE = {0: (0, 0, 0), 1: (174, 199, 232), 2: (152, 223, 138), 8: (214, 39, 40),
           9: (31, 119, 180), 22: (255, 187, 120), 35: (255, 255, 0)}


def ramp(t):
    """A dark-blue to yellow ramp (viridis-like anchors), t in [0, 1]."""
    anchors = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]],
                       np.float32)
    x = np.clip(t, 0, 1) * (len(anchors) - 1)
    i = np.minimum(x.astype(int), len(anchors) - 2)
    f = (x - i)[..., None]
    return (anchors[i] * (1 - f) + anchors[i + 1] * f).astype(np.uint8)


def tiles(folder):
    folder = Path(folder)
    out = []
    for name, label in (("rgb.png", "input"), ("empty.png", "empty"), ("albedo.png", "albedo")):
        if (folder / name).is_file():
            out.append((label, _png(folder / name, "RGB")))
    if (folder / "mask.png").is_file():
        out.append(("clutter mask", np.repeat(_png(folder / "mask.png", "L")[..., None], 3, -1)))
    if (folder / "depth.exr").is_file():
        d = _exr(folder / "depth.exr")[..., 0]
        ok = np.isfinite(d) & (d > 0)
        lo, hi = np.percentile(d[ok], [2, 98]) if ok.any() else (0, 1)
        img = ramp((d - lo) / max(hi - lo, 1e-6))
        img[~ok] = 0
        out.append((f"depth {lo:.1f}-{hi:.1f} m", img))
    if (folder / "normal.exr").is_file():
        n = np.nan_to_num(_exr(folder / "normal.exr"))
        out.append(("normals", ((n + 1) * 127.5).clip(0, 255).astype(np.uint8)))
    if (folder / "semantic.png").is_file():
        s = _png(folder / "semantic.png", "L")
        img = np.zeros(s.shape + (3,), np.uint8)
        for k, c in PALETTE.items():
            img[s == k] = c
        out.append(("semantics", img))
    if (folder / "shading.exr").is_file():
        s = np.nan_to_num(_exr(folder / "shading.exr")).mean(-1)
        top = max(np.percentile(s, 98), 1e-6)
        out.append(("shading", np.repeat((s / top * 255).clip(0, 255).astype(np.uint8)[..., None], 3, -1)))
    return out


def sheet(bundles, tile=256, columns=4, titles=None):
    rows = []
    for i, folder in enumerate(bundles):
        ts = tiles(folder)
        th = tile // 2
        n_rows = (len(ts) + columns - 1) // columns
        title_h = 18
        img = Image.new("RGB", (columns * tile, title_h + n_rows * (th + 16)), (255, 255, 255))
        draw = ImageDraw.Draw(img)
        draw.text((4, 3), titles[i] if titles else str(folder), fill=(0, 0, 0))
        for k, (label, arr) in enumerate(ts):
            x, y = (k % columns) * tile, title_h + (k // columns) * (th + 16)
            img.paste(Image.fromarray(arr).resize((tile - 4, th), Image.BILINEAR), (x + 2, y + 14))
            draw.text((x + 4, y + 1), label, fill=(0, 0, 0))
        rows.append(img)
    out = Image.new("RGB", (rows[0].width, sum(r.height for r in rows)), (255, 255, 255))
    y = 0
    for r in rows:
        out.paste(r, (0, y))
        y += r.height
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description="Contact sheet of signal bundles")
    p.add_argument("out", type=Path)
    p.add_argument("bundles", nargs="+", type=Path)
    p.add_argument("--tile", type=int, default=256)
    p.add_argument("--title", action="append", help="one per bundle")
    args = p.parse_args(argv)
    sheet(args.bundles, args.tile, titles=args.title).save(args.out, optimize=True)


if __name__ == "__main__":
    main()
