"""Shapes, losses, augmentation and export parity of the panorama network."""

import math

import numpy as np
import pytest
import torch

from vispi_net import OUTPUTS, SEMANTIC_CLASSES
from vispi_net.data import augment
from vispi_net.export import TINY, export_onnx, torch_outputs_vs_onnx
from vispi_net.losses import HybridLoss, berhu, dice_loss, gradient_loss, semantic_loss, task_losses
from vispi_net.model import NetConfig, VispiNet, pad_pano, ray_frame_to_world


def directions(h, w):
    """World directions of pixel centres (pano::equirect), [3,H,W]."""
    v, u = np.meshgrid((np.arange(h) + 0.5) / h, (np.arange(w) + 0.5) / w, indexing="ij")
    lon, lat = 2 * math.pi * (u - 0.5), math.pi * (0.5 - v)
    return torch.tensor(np.stack([np.sin(lon) * np.cos(lat), np.sin(lat),
                                  -np.cos(lon) * np.cos(lat)]), dtype=torch.float32)


def test_outputs_follow_the_contract():
    torch.manual_seed(0)
    for mask in (True, False):
        net = VispiNet(NetConfig(widths=TINY.widths, attention_blocks=(1, 1), heads=2,
                                 mask_attention=mask)).eval()
        out = net.predict(torch.rand(2, 3, 32, 64))
        assert tuple(out) == (OUTPUTS if mask else OUTPUTS[:-1])
        channels = dict(depth=1, normal=3, semantic=len(SEMANTIC_CLASSES), albedo=3, shading=1,
                        empty=3, mask=1)
        for name, t in out.items():
            assert t.shape == (2, channels[name], 32, 64), name
            assert torch.isfinite(t).all(), name
        assert (out["depth"] > 0).all()
        assert torch.allclose(out["normal"].norm(dim=1), torch.ones(2, 32, 64), atol=1e-5)
        for name in ("albedo", "empty") + (("mask",) if mask else ()):
            assert ((out[name] >= 0) & (out[name] <= 1)).all(), name


def test_the_default_network_is_about_the_planned_size():
    n = sum(p.numel() for p in VispiNet().parameters())
    assert 2.0e6 < n < 3.5e6, n


def test_convolutions_wrap_around_the_seam():
    """Rolling the input in longitude rolls the output: no seam at the image's left and right
    edge (pooling by 16 makes this exact for shifts that are multiples of 16)."""
    torch.manual_seed(1)
    net = VispiNet(NetConfig(widths=TINY.widths, attention_blocks=(1, 1), heads=2)).eval()
    x = torch.rand(1, 3, 32, 64)
    with torch.no_grad():
        a = net(x)[0]
        b = net(x.roll(16, dims=-1))[0]
    assert torch.allclose(a.roll(16, dims=-1), b, atol=1e-4)
    assert torch.equal(pad_pano(torch.arange(4.0).reshape(1, 1, 1, 4), 1)[0, 0, 1],
                       torch.tensor([3.0, 0, 1, 2, 3, 0]))


def test_the_ray_frame_is_a_rotation_onto_each_pixels_ray():
    h, w = 16, 32
    d = directions(h, w)
    ray = torch.zeros(1, 3, h, w)
    ray[:, 2] = 1
    assert torch.allclose(ray_frame_to_world(ray)[0], d, atol=1e-6)
    up = torch.zeros(1, 3, h, w)
    up[:, 1] = 1
    north = ray_frame_to_world(up)[0]
    assert (north[1] > 0).all() and torch.allclose((north * d).sum(0), torch.zeros(h, w), atol=1e-6)
    v = torch.randn(2, 3, h, w)
    assert torch.allclose(ray_frame_to_world(v).norm(dim=1), v.norm(dim=1), atol=1e-5)


def test_normals_turn_with_the_room():
    """Rolling the photo by k columns turns the room about +Y by 2 pi k / W, so its world-frame
    normals must turn by that angle too (as `augment` turns the targets); a head that predicted
    world-frame vectors directly could only roll them, which is wrong on every wall."""
    torch.manual_seed(2)
    net = VispiNet(NetConfig(widths=TINY.widths, attention_blocks=(1, 1), heads=2)).eval()
    x, k = torch.rand(1, 3, 32, 64), 16
    with torch.no_grad():
        a = net(x)[1].roll(k, dims=-1)
        b = net(x.roll(k, dims=-1))[1]
    turn = {"normal": a.clone(), "rgb": torch.zeros(1, 3, 32, 64)}
    turn["normal"][0] = a[0].roll(-k, dims=-1)
    augment(turn, 0, k, False)
    assert torch.allclose(turn["normal"], b, atol=1e-4)
    assert not torch.allclose(a, b, atol=1e-2)


def test_berhu_is_l1_below_and_quadratic_above_the_threshold():
    t = torch.zeros(1, 1, 1, 5)
    p = torch.tensor([0.0, 0.1, 0.2, 0.5, 1.0]).reshape(1, 1, 1, 5)
    valid = torch.ones(1, 1, 1, 5, dtype=torch.bool)
    c = 0.2
    expect = [0.0, 0.1, 0.2, (0.25 + c * c) / (2 * c), (1 + c * c) / (2 * c)]
    assert berhu(p, t, valid).item() == pytest.approx(np.mean(expect), rel=1e-6)
    # invalid pixels count for nothing, and no valid pixel gives a zero loss, not NaN
    assert berhu(p, t + 5 * (~valid), valid).item() == pytest.approx(np.mean(expect), rel=1e-6)
    assert berhu(p, t, torch.zeros_like(valid)).item() == 0.0


def test_gradient_loss_sees_edges_not_offsets():
    ramp = torch.linspace(0, 1, 16).repeat(1, 1, 8, 1)
    valid = torch.ones(1, 1, 8, 16, dtype=torch.bool)
    assert gradient_loss(ramp + 3, ramp, valid).item() == pytest.approx(0.0, abs=1e-6)
    assert gradient_loss(ramp * 2, ramp, valid).item() > 0.01


def test_dice_and_cross_entropy():
    labels = torch.tensor([[[0, 1], [1, 0]]])
    perfect = torch.nn.functional.one_hot(labels, 2).permute(0, 3, 1, 2).float() * 40 - 20
    assert semantic_loss(perfect, labels).item() < 1e-6
    assert semantic_loss(-perfect, labels).item() > 10
    onehot = torch.nn.functional.one_hot(labels, 2).permute(0, 3, 1, 2).float()
    assert dice_loss(onehot, onehot, torch.ones(1, 1, 2, 2)).item() == pytest.approx(0, abs=1e-6)
    # ignored pixels (255) do not count
    ignored = labels.clone()
    ignored[0, 0, 0] = 255
    assert semantic_loss(perfect, ignored).item() < 1e-6


def test_hybrid_objective_and_alpha():
    objective = HybridLoss({"a": 2.0})
    losses = {"a": torch.tensor(1.0), "b": torch.tensor(3.0)}
    # alpha = 0.5: 0.5 * max(2, 3) + 0.5 * (2 + 3)
    assert objective(losses).item() == pytest.approx(4.0)
    objective(losses).backward()
    assert objective.a.grad.item() < 0  # max <= sum, so descent raises alpha


def test_task_losses_are_finite_on_a_batch():
    torch.manual_seed(2)
    net = VispiNet(NetConfig(widths=TINY.widths, attention_blocks=(1, 1), heads=2))
    b, h, w = 2, 32, 64
    batch = dict(
        rgb=torch.rand(b, 3, h, w), empty=torch.rand(b, 3, h, w), albedo=torch.rand(b, 3, h, w),
        depth=torch.rand(b, 1, h, w) * 5 + 1, shading=torch.rand(b, 1, h, w),
        normal=torch.nn.functional.normalize(torch.randn(b, 3, h, w), dim=1),
        semantic=torch.randint(0, 6, (b, h, w)), mask=(torch.rand(b, 1, h, w) > 0.5).float(),
        valid=torch.rand(b, 1, h, w) > 0.1,
    )
    losses = task_losses(net.predict(batch["rgb"]), batch)
    assert set(losses) == set(OUTPUTS)
    total = HybridLoss()(losses)
    total.backward()
    assert torch.isfinite(total)
    assert all(torch.isfinite(p.grad).all() for p in net.parameters() if p.grad is not None)


@pytest.mark.parametrize("shift,flip", [(0, True), (16, False), (5, True), (63, False)])
def test_augmentation_keeps_normals_facing_the_camera(shift, flip):
    """A synthetic room's normals face the camera: n . d < 0 at every pixel. A rotation or mirror
    that turned the normals the wrong way would break that."""
    h, w = 32, 64
    d = directions(h, w)
    # a box room 4 x 3 x 5 m around the camera: the normal of the face each ray meets
    half = torch.tensor([2.0, 1.5, 2.5]).reshape(3, 1, 1)
    t = half / d.abs().clamp_min(1e-9)
    axis = t.argmin(dim=0)
    n = -torch.nn.functional.one_hot(axis, 3).permute(2, 0, 1).float() * d.sign()
    assert ((n * d).sum(0) < 0).all()
    b = {k: v.unsqueeze(0).clone() for k, v in dict(normal=n, rgb=torch.rand(3, h, w)).items()}
    rgb = b["rgb"].clone()
    augment(b, 0, shift, flip)
    assert ((b["normal"][0] * d).sum(0) < -0.5).all()
    expect = rgb[0].flip(-1) if flip else rgb[0]
    assert torch.equal(b["rgb"][0], expect.roll(shift, dims=-1))


def test_export_meets_the_contract_and_matches_torch(tmp_path):
    import onnx

    torch.manual_seed(3)
    net = VispiNet(TINY).eval()
    path = export_onnx(net, tmp_path / "t.onnx", 32, 64, "test")
    m = onnx.load(str(path))
    assert max(op.version for op in m.opset_import if op.domain in ("", "ai.onnx")) >= 18
    assert [i.name for i in m.graph.input] == ["rgb"]
    assert [o.name for o in m.graph.output] == list(OUTPUTS)
    meta = {p.key: p.value for p in m.metadata_props}
    assert meta["vispi.semantic_classes"] == "1,2,8,9,22,35"
    assert meta["vispi.resolution"] == "32x64"
    diff = torch_outputs_vs_onnx(net, path, 32, 64)
    assert max(diff.values()) < 1e-4, diff


def test_composited_empty_keeps_the_photo_where_the_mask_sees_no_clutter():
    torch.manual_seed(4)
    config = NetConfig(widths=TINY.widths, attention_blocks=(1, 1), heads=2, composite_empty=True)
    net = VispiNet(config).eval()
    with torch.no_grad():
        net.mask_head.out.bias.fill_(-30.0)  # no clutter anywhere
        net.mask_head.out.weight.zero_()
        x = torch.rand(1, 3, 32, 64)
        out = net.predict(x)
        assert torch.allclose(out["empty"], x, atol=1e-6)
        net.mask_head.out.bias.fill_(30.0)  # clutter everywhere: the empty head alone
        config.composite_empty = False
        alone = net.predict(x)["empty"]
        config.composite_empty = True
        assert torch.allclose(net.predict(x)["empty"], alone, atol=1e-6)
