"""The multi-task panorama network.

A four-stage encoder-decoder in the spirit of MultiPanoWise, sized for two CPU cores:

- every 3x3 convolution pads the longitude circularly (an equirectangular image has no left or
  right edge) and the latitude with zeros;
- stages 3 and 4 end in panoramic axial self-attention: attention along each row (a whole circle
  of longitude) then along each column (pole to pole), with a latitude encoding added, since the
  equirectangular distortion depends on latitude only. Full 2-D attention costs (HW)^2; axial
  attention costs HW(H + W) and exports to plain MatMul/Softmax, which ONNX Runtime runs well;
- a U-Net decoder with skip connections back to the input resolution;
- the mask head reads the shared decoder features, and its clutter probability gates them through
  spatial attention (`MaskAttention`) before the task heads read them: the heads learn where
  furniture hides the room. `mask_attention=False` removes the mask head and the gate: the paper's
  baseline;
- heads for depth (metres, exp of a log-depth), normals (unit vectors, see `ray_frame_to_world`),
  semantics (logits over `SEMANTIC_CLASSES`), albedo and empty RGB (sigmoid, sRGB), shading
  (softplus, linear) and the clutter mask (sigmoid); with `composite_empty`, the empty RGB keeps the photograph where the
  mask sees no clutter.

The output order is `OUTPUTS` (without `mask` for the baseline).
"""

from dataclasses import asdict, dataclass, field
import math

import torch
import torch.nn.functional as F
from torch import nn

from . import OUTPUTS, SEMANTIC_CLASSES


@dataclass
class NetConfig:
    widths: tuple = (16, 32, 64, 128, 160)
    attention_blocks: tuple = (1, 2)  # after stages 3 and 4
    heads: int = 4
    mask_attention: bool = True
    classes: tuple = SEMANTIC_CLASSES
    depth_prior_m: float = 3.0
    # Empty RGB as mask * (the empty head) + (1 - mask) * (the input): the network's own clutter
    # mask decides where the photograph is kept as it is. Applied at inference (export and
    # evaluation); training always fits the empty head over the whole image.
    composite_empty: bool = False
    # Normals as the head's raw vectors, for export: normalising amplifies float rounding where
    # the vector is short (runtimes differ by ~1e-3 there), so the runtime normalises instead.
    raw_normals: bool = False
    extra: dict = field(default_factory=dict)

    def to_dict(self):
        d = asdict(self)
        d["widths"] = list(self.widths)
        d["attention_blocks"] = list(self.attention_blocks)
        d["classes"] = list(self.classes)
        return d

    @staticmethod
    def from_dict(d):
        d = dict(d)
        for key in ("widths", "attention_blocks", "classes"):
            d[key] = tuple(d[key])
        return NetConfig(**d)


def ray_frame_to_world(v):
    """Turns per-pixel coefficients along (east, north, outward ray) into world-frame vectors.

    The convolutions are equivariant to a roll of the longitude, so a head cannot know which way
    a pixel looks: it could never name a wall's world-frame normal, which turns with longitude.
    The normal head predicts in each pixel's own frame instead (a wall facing the camera is -ray
    wherever it stands) and this fixed, parameter-free layer rotates to the world frame of
    pano::equirect (VISPI's mapping): ray d = (sin φ cos θ, sin θ, -cos φ cos θ), east = (cos φ, 0, sin φ),
    north = (-sin φ sin θ, cos θ, cos φ sin θ), at pixel centres.
    """
    _, _, h, w = v.shape
    phi = (torch.arange(w, dtype=v.dtype, device=v.device) + 0.5) * (2 * math.pi / w) - math.pi
    theta = math.pi / 2 - (torch.arange(h, dtype=v.dtype, device=v.device) + 0.5) * (math.pi / h)
    sp, cp = torch.sin(phi)[None, :], torch.cos(phi)[None, :]
    st, ct = torch.sin(theta)[:, None], torch.cos(theta)[:, None]
    e, n, r = v[:, 0:1], v[:, 1:2], v[:, 2:3]
    x = e * cp - n * (sp * st) + r * (sp * ct)
    y = n * ct + r * st
    z = e * sp + n * (cp * st) - r * (cp * ct)
    return torch.cat([x, y, z], dim=1)


def pad_pano(x, p):
    """Pads `p` pixels: longitude wraps around, latitude gets zeros."""
    if p == 0:
        return x
    x = torch.cat([x[..., -p:], x, x[..., :p]], dim=-1)
    return F.pad(x, (0, 0, p, p))


class PanoConv(nn.Module):
    """A convolution with panoramic padding."""

    def __init__(self, cin, cout, k=3, stride=1, bias=True):
        super().__init__()
        self.pad = k // 2
        self.conv = nn.Conv2d(cin, cout, k, stride=stride, padding=0, bias=bias)

    def forward(self, x):
        return self.conv(pad_pano(x, self.pad))


def norm(c):
    return nn.GroupNorm(min(8, c), c)


class ConvBlock(nn.Module):
    """conv-norm-act, twice, with a residual connection (a 1x1 projection when widths differ)."""

    def __init__(self, cin, cout):
        super().__init__()
        self.c1, self.n1 = PanoConv(cin, cout, bias=False), norm(cout)
        self.c2, self.n2 = PanoConv(cout, cout, bias=False), norm(cout)
        self.skip = nn.Identity() if cin == cout else nn.Conv2d(cin, cout, 1, bias=False)

    def forward(self, x):
        y = F.gelu(self.n1(self.c1(x)))
        y = self.n2(self.c2(y))
        return F.gelu(y + self.skip(x))


class Down(nn.Module):
    """Halves the resolution (strided panoramic conv) and changes the width."""

    def __init__(self, cin, cout):
        super().__init__()
        self.conv, self.n = PanoConv(cin, cout, stride=2, bias=False), norm(cout)

    def forward(self, x):
        return F.gelu(self.n(self.conv(x)))


def latitude_features(x):
    """[1, 2, H, 1]: sin and cos of each row's latitude (pixel centres, as pano::equirect maps them)."""
    h = x.shape[-2]
    v = (torch.arange(h, dtype=x.dtype, device=x.device) + 0.5) / h
    lat = math.pi * (0.5 - v)
    return torch.stack([torch.sin(lat), torch.cos(lat)]).reshape(1, 2, h, 1)


class AxialAttention(nn.Module):
    """Multi-head self-attention along one axis: each row (`axis=-1`) or column (`axis=-2`)."""

    def __init__(self, c, heads, axis):
        super().__init__()
        assert c % heads == 0
        self.heads, self.axis = heads, axis
        self.qkv = nn.Conv2d(c, 3 * c, 1)
        self.proj = nn.Conv2d(c, c, 1)

    def forward(self, x):
        b, c, h, w = x.shape
        d = c // self.heads
        q, k, v = self.qkv(x).chunk(3, dim=1)
        if self.axis == -1:
            # sequences are rows: [B, heads, H, W, d]
            def seq(t):
                return t.reshape(b, self.heads, d, h, w).permute(0, 1, 3, 4, 2)
        else:
            # sequences are columns: [B, heads, W, H, d]
            def seq(t):
                return t.reshape(b, self.heads, d, h, w).permute(0, 1, 4, 3, 2)
        q, k, v = seq(q), seq(k), seq(v)
        attn = torch.softmax(q @ k.transpose(-1, -2) * (d ** -0.5), dim=-1)
        y = attn @ v
        if self.axis == -1:
            y = y.permute(0, 1, 4, 2, 3)
        else:
            y = y.permute(0, 1, 4, 3, 2)
        return self.proj(y.reshape(b, c, h, w))


class PanoAttentionBlock(nn.Module):
    """Latitude encoding, row attention, column attention and an MLP, each residual."""

    def __init__(self, c, heads):
        super().__init__()
        self.lat = nn.Conv2d(2, c, 1)
        self.n_row, self.row = norm(c), AxialAttention(c, heads, -1)
        self.n_col, self.col = norm(c), AxialAttention(c, heads, -2)
        self.n_mlp = norm(c)
        self.mlp = nn.Sequential(nn.Conv2d(c, 2 * c, 1), nn.GELU(), nn.Conv2d(2 * c, c, 1))

    def forward(self, x):
        x = x + self.lat(latitude_features(x))
        x = x + self.row(self.n_row(x))
        x = x + self.col(self.n_col(x))
        return x + self.mlp(self.n_mlp(x))


class Up(nn.Module):
    """Doubles the resolution and fuses the encoder's skip features."""

    def __init__(self, cin, cskip, cout):
        super().__init__()
        self.block = ConvBlock(cin + cskip, cout)

    def forward(self, x, skip):
        return self.block(torch.cat([upsample2(x), skip], dim=1))


def upsample2(x):
    """Bilinear 2x upsampling that interpolates across the seam: one column of wrap-around on each
    side, upsample, crop the two extra columns on each side."""
    x = torch.cat([x[..., -1:], x, x[..., :1]], dim=-1)
    x = F.interpolate(x, scale_factor=2.0, mode="bilinear", align_corners=False)
    return x[..., 2:-2]


class MaskAttention(nn.Module):
    """Spatial attention guided by the clutter probability: a map computed from the features'
    channel mean and max and the mask, which scales the features (residually)."""

    def __init__(self):
        super().__init__()
        self.conv = PanoConv(3, 1, k=7)

    def forward(self, f, mask_prob):
        stats = torch.cat([f.mean(dim=1, keepdim=True), f.amax(dim=1, keepdim=True), mask_prob], 1)
        return f * (1 + torch.sigmoid(self.conv(stats)))


class Head(nn.Module):
    def __init__(self, c, cout, hidden=16):
        super().__init__()
        self.conv = PanoConv(c, hidden)
        self.out = nn.Conv2d(hidden, cout, 1)

    def forward(self, x):
        return self.out(F.gelu(self.conv(x)))


class VispiNet(nn.Module):
    def __init__(self, config: NetConfig = NetConfig()):
        super().__init__()
        self.config = config
        w = config.widths
        self.stem = ConvBlock(3, w[0])
        self.downs = nn.ModuleList(Down(w[i], w[i + 1]) for i in range(4))
        self.blocks = nn.ModuleList(ConvBlock(w[i + 1], w[i + 1]) for i in range(4))
        att = {2: config.attention_blocks[0], 3: config.attention_blocks[1]}
        self.attention = nn.ModuleList(
            nn.Sequential(*(PanoAttentionBlock(w[i + 1], config.heads) for _ in range(att.get(i, 0))))
            for i in range(4)
        )
        self.ups = nn.ModuleList(Up(w[i + 1], w[i], w[i]) for i in reversed(range(4)))
        c = w[0]
        n = len(config.classes)
        self.heads = nn.ModuleDict(dict(
            depth=Head(c, 1), normal=Head(c, 3), semantic=Head(c, n),
            albedo=Head(c, 3), shading=Head(c, 1), empty=Head(c, 3),
        ))
        if config.mask_attention:
            self.mask_head = Head(c, 1)
            self.gate = MaskAttention()
        with torch.no_grad():
            self.heads["depth"].out.bias.fill_(math.log(config.depth_prior_m))

    @property
    def outputs(self):
        return OUTPUTS if self.config.mask_attention else OUTPUTS[:-1]

    def forward(self, rgb):
        x = self.stem(rgb * 2 - 1)
        skips = [x]
        for down, block, att in zip(self.downs, self.blocks, self.attention):
            x = att(block(down(x)))
            skips.append(x)
        skips.pop()
        for up in self.ups:
            x = up(x, skips.pop())
        mask = None
        if self.config.mask_attention:
            mask = torch.sigmoid(self.mask_head(x))
            x = self.gate(x, mask)
        h = self.heads
        depth = torch.exp(torch.clamp(h["depth"](x), -4.0, 4.0))
        normal = ray_frame_to_world(h["normal"](x))
        if not self.config.raw_normals:
            normal = F.normalize(normal, dim=1, eps=1e-6)
        empty = torch.sigmoid(h["empty"](x))
        if mask is not None and self.config.composite_empty and not self.training:
            empty = mask * empty + (1 - mask) * rgb
        out = (
            depth, normal, h["semantic"](x), torch.sigmoid(h["albedo"](x)),
            F.softplus(h["shading"](x)), empty,
        )
        return out + (mask,) if mask is not None else out

    def predict(self, rgb):
        """The outputs as a dict by contract name."""
        return dict(zip(self.outputs, self.forward(rgb)))


def parameter_count(model):
    return sum(p.numel() for p in model.parameters())
