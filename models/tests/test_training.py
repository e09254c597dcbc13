"""Training end to end on a tiny data set of bundles written here: reading bundles, a few steps,
resuming from the checkpoint, data-parallel training through torchrun (gloo on the CPU), export
and evaluation."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from vispi_net import SEMANTIC_CLASSES
from vispi_net.data import load_split
from vispi_net.evaluate import evaluate, trivial_predictor, torch_predictor

H, W = 32, 64
MODELS = Path(__file__).resolve().parents[1]


def write_bundle(folder, rng):
    import OpenEXR
    from PIL import Image

    folder.mkdir(parents=True)
    for name in ("rgb", "empty", "albedo"):
        Image.fromarray(rng.integers(0, 256, (H, W, 3), dtype=np.uint8)).save(folder / f"{name}.png")
    labels = np.array(SEMANTIC_CLASSES, np.uint8)[rng.integers(0, len(SEMANTIC_CLASSES), (H, W))]
    Image.fromarray(labels).save(folder / "semantic.png")
    Image.fromarray((rng.random((H, W)) > 0.8).astype(np.uint8) * 255).save(folder / "mask.png")
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    depth = (1 + 4 * rng.random((H, W))).astype(np.float32)
    depth[0, :3] = 0  # unknown depth
    OpenEXR.File(header, {"Y": depth}).write(str(folder / "depth.exr"))
    n = rng.normal(size=(H, W, 3)).astype(np.float32)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    OpenEXR.File(header, {"RGB": n}).write(str(folder / "normal.exr"))
    OpenEXR.File(header, {"RGB": rng.random((H, W, 3)).astype(np.float32)}).write(
        str(folder / "shading.exr"))


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("data")
    rng = np.random.default_rng(0)
    splits = ["train"] * 4 + ["test"] * 2
    lines = []
    for i, split in enumerate(splits):
        write_bundle(root / f"room_{i}", rng)
        lines.append(f"room_{i} {split}")
    (root / "split.txt").write_text("# test data\n" + "\n".join(lines) + "\n")
    return root


def test_bundles_load_with_the_right_shapes_and_labels(dataset):
    data = load_split(dataset, "train", H, W)
    shapes = {k: v.shape for k, v in data.items()}
    assert shapes["rgb"] == (4, H, W, 3) and shapes["normal"] == (4, H, W, 3)
    for k in ("depth", "shading", "semantic", "mask", "valid"):
        assert shapes[k] == (4, H, W), k
    assert data["semantic"].max() < len(SEMANTIC_CLASSES)
    assert not data["valid"][:, 0, :3].any() and data["valid"][:, 1:].all()
    # the cache is reused
    assert (dataset / f"cache-train-{H}x{W}.npz").is_file()
    again = load_split(dataset, "train", H, W)
    assert all(np.array_equal(again[k], data[k]) for k in data)


def train(args, env=None):
    cmd = [sys.executable, "-m", "vispi_net.train", "--size", f"{H}x{W}", "--batch", "2",
           "--log-every", "1", "--save-every", "1", "--threads", "1"] + args
    run = subprocess.run(cmd, cwd=MODELS, capture_output=True, text=True, env=env, timeout=600)
    assert run.returncode == 0, run.stderr
    return run


def test_training_runs_resumes_exports_and_evaluates(dataset, tmp_path):
    out = tmp_path / "run"
    train(["--data", str(dataset), "--out", str(out), "--steps", "2"])
    log = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in log] == [1, 2]
    assert all(np.isfinite(r["loss"]) for r in log)
    resumed = train(["--data", str(dataset), "--out", str(out), "--steps", "3"])
    assert "from step 2 to 3" in resumed.stdout
    ckpt = torch.load(out / "checkpoint.pt", weights_only=False)
    assert ckpt["step"] == 3
    # A fine-tune from those weights counts its own steps and remembers the run before it.
    tuned = tmp_path / "tuned"
    train(["--data", str(dataset), "--out", str(tuned), "--steps", "1",
           "--init", str(out / "checkpoint.pt")])
    ckpt = torch.load(tuned / "checkpoint.pt", weights_only=False)
    assert (ckpt["step"], ckpt["prior_steps"]) == (1, 3)

    from vispi_net.export import main as export

    export(["--checkpoint", str(tuned / "checkpoint.pt"), "--out", str(tmp_path / "m.onnx")])
    assert (tmp_path / "m.parity.bin").is_file()
    import onnx

    meta = {p.key: p.value for p in onnx.load(tmp_path / "m.onnx").metadata_props}
    assert meta["vispi.steps"] == "4" and "trained 4 steps" in meta["vispi.description"]
    test = load_split(dataset, "test", H, W)
    metrics = evaluate(torch_predictor(out / "checkpoint.pt"), test)
    for key in ("depth_mae", "normal_mean_deg", "semantic_miou", "empty_ssim", "mask_iou"):
        assert np.isfinite(metrics[key]), key
    trivial = evaluate(trivial_predictor(load_split(dataset, "train", H, W)), test)
    assert trivial["empty_psnr"] > 0 and 0 <= trivial["depth_delta1"] <= 1


def test_data_parallel_training_through_torchrun(dataset, tmp_path):
    out = tmp_path / "ddp"
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc-per-node", "2",
           "--master-port", "29517", "-m", "vispi_net.train", "--data", str(dataset), "--out",
           str(out), "--steps", "2", "--size", f"{H}x{W}", "--batch", "1", "--log-every", "1",
           "--threads", "1"]
    run = subprocess.run(cmd, cwd=MODELS, capture_output=True, text=True, env=env, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    assert torch.load(out / "checkpoint.pt", weights_only=False)["step"] == 2
    assert len((out / "log.jsonl").read_text().splitlines()) == 2  # rank 0 logs alone
