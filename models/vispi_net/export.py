"""Exports a trained network to ONNX (opset 18) under the model contract, and writes the test
fixtures of the Rust runtime.

    python -m vispi_net.export --checkpoint RUN/checkpoint.pt --out models/vispi-net.onnx
    python -m vispi_net.export --fixtures plugins/inference/tests/fixtures

The exported file carries the contract's metadata: `vispi.semantic_classes` (the NYU40 id of each
semantic channel, comma-separated) and `vispi.resolution` (`HxW`, the training resolution), plus a
description. Next to it goes `<name>.parity.bin`: PyTorch's outputs for `parity_input(H, W)`
(every `stride`-th value), which the Rust runtime's parity test compares ONNX Runtime against.

Parity file (little-endian): b"VPAR", u32 version 1, u32 H, u32 W, u32 stride, u32 outputs; then
per output: u8 name length, name (ASCII), u32 channels, u32 values, f32 values.
"""

import argparse
import math
import struct
import warnings
from pathlib import Path

import numpy as np
import torch

from .model import NetConfig, VispiNet

OPSET = 18


def parity_input(h, w):
    """A deterministic input both languages compute: 0.5 + 0.45 sin(0.37 x + 0.23 y + 1.7 c), in
    float64, rounded to float32."""
    c, y, x = np.meshgrid(np.arange(3), np.arange(h), np.arange(w), indexing="ij")
    v = 0.5 + 0.45 * np.sin(0.37 * x + 0.23 * y + 1.7 * c)
    return torch.from_numpy(v.astype(np.float32)).unsqueeze(0)


def export_onnx(model, path, h, w, description, metadata=None):
    """Exports `model` for a [1,3,h,w] input, names its outputs, adds the metadata. Normals are
    exported unnormalised (`raw_normals`); the runtime normalises them."""
    import onnx

    model.eval()
    if isinstance(model, VispiNet):
        model.config.raw_normals = True
    path = Path(path)
    tmp = path.with_suffix(".part.onnx")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        program = torch.onnx.export(
            model, (torch.zeros(1, 3, h, w),), input_names=["rgb"],
            output_names=list(model.outputs), opset_version=OPSET, dynamo=True, verbose=False,
        )
    program.save(str(tmp))
    proto = onnx.load(str(tmp))
    props = {
        "vispi.semantic_classes": ",".join(str(c) for c in model.config.classes),
        "vispi.resolution": f"{h}x{w}",
        "vispi.description": description,
        "vispi.parameters": str(sum(p.numel() for p in model.parameters())),
    }
    props.update(metadata or {})
    for node in proto.graph.node:  # the exporter's provenance notes: most of a small file
        del node.metadata_props[:]
    del proto.metadata_props[:]
    for k, v in props.items():
        proto.metadata_props.add(key=k, value=v)
    onnx.checker.check_model(proto)
    onnx.save(proto, str(tmp))
    tmp.replace(path)
    for extra in tmp.parent.glob(tmp.name + "*.data"):
        extra.unlink()
    return path


def write_parity(model, path, h, w, stride):
    model.eval()
    with torch.no_grad():
        outs = model.predict(parity_input(h, w))
    with open(path, "wb") as f:
        f.write(b"VPAR" + struct.pack("<5I", 1, h, w, stride, len(outs)))
        for name, t in outs.items():
            values = t.numpy().reshape(-1)[::stride].astype("<f4")
            f.write(struct.pack("<B", len(name)) + name.encode())
            f.write(struct.pack("<2I", t.shape[1], len(values)))
            f.write(values.tobytes())


def torch_outputs_vs_onnx(model, onnx_path, h, w):
    """Largest |PyTorch - ONNX Runtime (Python)| per output on the parity input."""
    import onnxruntime as ort

    x = parity_input(h, w)
    with torch.no_grad():
        ref = model.predict(x)
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    got = dict(zip([o.name for o in sess.get_outputs()], sess.run(None, {"rgb": x.numpy()})))
    return {k: float(np.abs(got[k] - v.numpy()).max()) for k, v in ref.items()}


def load_checkpoint(path, composite_empty=False):
    ckpt = torch.load(path, map_location="cpu", weights_only=False)
    config = NetConfig.from_dict(ckpt["config"])
    config.composite_empty = composite_empty and config.mask_attention
    model = VispiNet(config)
    model.load_state_dict(ckpt["model"])
    return model.eval(), ckpt


class _Broken(torch.nn.Module):
    """Breaks the contract on purpose: `normal` has two channels."""

    def __init__(self):
        super().__init__()
        self.conv = torch.nn.Conv2d(3, 3, 1)
        self.config = NetConfig()
        self.outputs = ("depth", "normal")

    def forward(self, rgb):
        y = self.conv(rgb)
        return y[:, :1].exp(), y[:, 1:]

    def predict(self, rgb):
        return dict(zip(self.outputs, self.forward(rgb)))


TINY = NetConfig(widths=(4, 8, 8, 8, 8), attention_blocks=(1, 1), heads=2)


def write_fixtures(out):
    """The tiny models the Rust tests use (seeded, untrained): one that meets the contract, with
    its parity file, and variants that break it or carry a subset of outputs."""
    import onnx

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(0)
    h, w = 32, 64
    tiny = VispiNet(TINY).eval()
    path = export_onnx(tiny, out / "tiny.onnx", h, w, "untrained test fixture")
    write_parity(tiny, out / "tiny.parity.bin", h, w, stride=1)
    diff = torch_outputs_vs_onnx(tiny, path, h, w)
    assert max(diff.values()) < 1e-4, diff

    base = onnx.load(str(path))

    def variant(name, edit):
        m = onnx.ModelProto()
        m.CopyFrom(base)
        edit(m)
        onnx.save(m, str(out / name))

    def rename_input(m):
        m.graph.input[0].name = "image"
        for node in m.graph.node:
            node.input[:] = ["image" if i == "rgb" else i for i in node.input]

    def keep_outputs(names):
        def edit(m):
            kept = [o for o in m.graph.output if o.name in names]
            del m.graph.output[:]
            m.graph.output.extend(kept)
        return edit

    def set_meta(key, value):
        def edit(m):
            props = {p.key: p.value for p in m.metadata_props if p.key != key}
            if value is not None:
                props[key] = value
            del m.metadata_props[:]
            for k, v in props.items():
                m.metadata_props.add(key=k, value=v)
        return edit

    def rename_output(old, new):
        def edit(m):
            for o in m.graph.output:
                if o.name == old:
                    o.name = new
            for node in m.graph.node:
                node.output[:] = [new if o == old else o for o in node.output]
        return edit

    variant("input-named-image.onnx", rename_input)
    variant("depth-and-semantic.onnx", keep_outputs({"depth", "semantic"}))
    variant("no-resolution.onnx", set_meta("vispi.resolution", None))
    variant("five-classes.onnx", set_meta("vispi.semantic_classes", "1,2,8,9,22"))
    variant("unknown-output.onnx", rename_output("shading", "features"))
    export_onnx(_Broken(), out / "normal-two-channels.onnx", h, w, "breaks the contract")
    return diff


def main(argv=None):
    p = argparse.ArgumentParser(description="Export the network to ONNX under the contract")
    p.add_argument("--checkpoint", type=Path)
    p.add_argument("--out", type=Path)
    p.add_argument("--fixtures", type=Path, help="write the Rust runtime's test fixtures here")
    p.add_argument("--stride", type=int, default=97, help="parity file: every N-th value")
    p.add_argument("--composite-empty", action="store_true",
                   help="empty RGB keeps the photograph where the mask sees no clutter")
    args = p.parse_args(argv)
    if args.fixtures:
        print("fixtures: max |torch - onnxruntime|", write_fixtures(args.fixtures))
    if args.checkpoint:
        model, ckpt = load_checkpoint(args.checkpoint, args.composite_empty)
        h, w = ckpt["size"]
        kind = "mask-attention" if model.config.mask_attention else "baseline (no mask attention)"
        if model.config.composite_empty:
            kind += ", empty RGB composited by the mask"
        steps = ckpt["step"] + ckpt.get("prior_steps", 0)
        desc = (f"VISPI multi-task panorama network, {kind}, normals in each pixel's ray frame, "
                f"trained {steps} steps at {h}x{w} on vispi synth rooms")
        path = export_onnx(model, args.out, h, w, desc, {"vispi.steps": str(steps)})
        write_parity(model, path.with_suffix(".parity.bin"), h, w, args.stride)
        diff = torch_outputs_vs_onnx(model, path, h, w)
        print(f"{path}: {path.stat().st_size / 1e6:.1f} MB; max |torch - onnxruntime|", diff)


if __name__ == "__main__":
    main()
