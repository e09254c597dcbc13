"""The paper's losses: BerHu plus a Sobel-gradient term for dense regression, cross-entropy plus
Dice for semantics and the clutter mask, combined by the hybrid objective
`alpha * max_k(w_k L_k) + (1 - alpha) * sum_k(w_k L_k)` with `alpha = sigmoid(a)` learned."""

import torch
import torch.nn.functional as F
from torch import nn

IGNORE = 255  # semantic target for pixels of no known class


def berhu(pred, target, valid):
    """Reverse Huber: |e| below c, (e^2 + c^2) / 2c above, c = 0.2 max|e| over the batch's valid
    pixels (Laina et al. 2016). `valid` is [N,1,H,W] and broadcasts over channels."""
    valid = valid.expand_as(pred)
    e = (pred - target).abs()[valid]
    if e.numel() == 0:
        return pred.sum() * 0
    c = (0.2 * e.max()).detach().clamp_min(1e-6)
    return torch.where(e <= c, e, (e * e + c * c) / (2 * c)).mean()


_SOBEL = torch.tensor([[1.0, 0.0, -1.0], [2.0, 0.0, -2.0], [1.0, 0.0, -1.0]]) / 8.0


def sobel(x):
    """Horizontal and vertical Sobel derivatives of each channel: longitude wraps around, the
    first and last rows are repeated (no gradient across a pole)."""
    c = x.shape[1]
    k = torch.stack([_SOBEL, _SOBEL.t()]).unsqueeze(1).to(x)  # [2,1,3,3]
    k = k.repeat(c, 1, 1, 1)
    x = torch.cat([x[..., -1:], x, x[..., :1]], dim=-1)
    x = torch.cat([x[..., :1, :], x, x[..., -1:, :]], dim=-2)
    return F.conv2d(x, k, groups=c)


def gradient_loss(pred, target, valid):
    """L1 between Sobel gradients, where the whole 3x3 neighbourhood is valid."""
    inside = (-F.max_pool2d(-valid.float(), 3, stride=1, padding=1)) > 0.5
    inside = inside.repeat_interleave(2 * pred.shape[1], dim=1)
    diff = (sobel(pred) - sobel(target)).abs()
    return diff[inside].mean() if inside.any() else pred.sum() * 0


def dense_loss(pred, target, valid):
    return berhu(pred, target, valid) + gradient_loss(pred, target, valid)


def dice_loss(prob, onehot, valid):
    """1 - mean over channels of 2|P.T| / (|P| + |T|), over valid pixels."""
    prob, onehot = prob * valid, onehot * valid
    inter = (prob * onehot).sum(dim=(0, 2, 3))
    total = prob.sum(dim=(0, 2, 3)) + onehot.sum(dim=(0, 2, 3))
    return 1 - ((2 * inter + 1.0) / (total + 1.0)).mean()


def semantic_loss(logits, labels):
    """labels: [N,H,W] class indices, IGNORE where unknown."""
    valid = (labels != IGNORE).unsqueeze(1)
    ce = F.cross_entropy(logits, labels.long(), ignore_index=IGNORE)
    onehot = F.one_hot(labels.clamp_max(logits.shape[1] - 1).long(), logits.shape[1])
    onehot = onehot.permute(0, 3, 1, 2).float()
    return ce + dice_loss(torch.softmax(logits, 1), onehot, valid.float())


def mask_loss(prob, target):
    prob = prob.clamp(1e-6, 1 - 1e-6)
    bce = F.binary_cross_entropy(prob, target)
    both = lambda t: torch.cat([t, 1 - t], 1)  # noqa: E731 - the clutter and the room
    return bce + dice_loss(both(prob), both(target), torch.ones_like(target))


def task_losses(pred, batch):
    """Each task's loss, by output name, for the outputs `pred` has."""
    valid = batch["valid"]
    out = {
        "depth": dense_loss(pred["depth"], batch["depth"], valid),
        "normal": dense_loss(pred["normal"], batch["normal"], valid),
        "semantic": semantic_loss(pred["semantic"], batch["semantic"]),
        "albedo": dense_loss(pred["albedo"], batch["albedo"], valid),
        "shading": dense_loss(pred["shading"], batch["shading"], valid),
        "empty": dense_loss(pred["empty"], batch["empty"], torch.ones_like(valid)),
    }
    if "mask" in pred:
        out["mask"] = mask_loss(pred["mask"], batch["mask"])
    return out


class HybridLoss(nn.Module):
    """alpha * max_k(w_k L_k) + (1 - alpha) * sum_k(w_k L_k), alpha = sigmoid(a) learned.

    Since max <= sum for non-negative losses, d/d alpha = max - sum <= 0: gradient descent raises
    alpha, moving the objective from the plain weighted sum towards the worst task. `a` starts at 0
    (alpha = 0.5)."""

    def __init__(self, weights=None):
        super().__init__()
        self.weights = dict(weights or {})
        self.a = nn.Parameter(torch.zeros(()))

    @property
    def alpha(self):
        return torch.sigmoid(self.a)

    def forward(self, losses):
        weighted = torch.stack([self.weights.get(k, 1.0) * v for k, v in losses.items()])
        return self.alpha * weighted.max() + (1 - self.alpha) * weighted.sum()
