"""Trains the network on signal bundles.

    python -m vispi_net.train --data DATASET --out RUN [--steps N] [--batch 4] [--size 128x256]
                              [--seed 0] [--baseline] [--threads N] [--init CHECKPOINT]

Resumable: RUN/checkpoint.pt is written atomically every --save-every steps and at the end, and a
second call with the same RUN continues from it (same data order: the sampler is seeded by step).
Multi-GPU: `torchrun --nproc-per-node G -m vispi_net.train ...` runs data-parallel (DDP), each
rank drawing its own seeded batches; --batch is per rank. --init starts a new run from another
run's weights (fine-tuning: its own step count, schedule and optimizer). RUN/log.jsonl gets one
line per --log-every steps: the losses, alpha, the learning rate, seconds per step.
"""

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist

from .data import load_split, to_batch
from .losses import HybridLoss, task_losses
from .model import NetConfig, VispiNet, parameter_count


def parse_size(text):
    h, w = (int(v) for v in text.lower().split("x"))
    if w != 2 * h or h % 16:
        raise argparse.ArgumentTypeError(f"--size {text}: expected HxW with W = 2H, H a multiple of 16")
    return h, w


def arguments(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", required=True, type=Path)
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--batch", type=int, default=4)
    p.add_argument("--size", type=parse_size, default=(128, 256))
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--warmup", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--baseline", action="store_true", help="no mask head, no mask attention")
    p.add_argument("--threads", type=int, default=0, help="CPU threads (0: PyTorch's default)")
    p.add_argument("--save-every", type=int, default=250)
    p.add_argument("--log-every", type=int, default=25)
    p.add_argument("--init", type=Path, help="start from this checkpoint's weights")
    return p.parse_args(argv)


def learning_rate(args, step):
    if step < args.warmup:
        return args.lr * (step + 1) / args.warmup
    t = (step - args.warmup) / max(1, args.steps - args.warmup)
    return args.lr * 0.5 * (1 + np.cos(np.pi * min(1.0, t)))


def save_atomic(obj, path):
    tmp = path.with_suffix(".part")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def main(argv=None):
    args = arguments(argv)
    distributed = "WORLD_SIZE" in os.environ and int(os.environ["WORLD_SIZE"]) > 1
    rank, world = 0, 1
    if torch.cuda.is_available():
        local = int(os.environ.get("LOCAL_RANK", 0))
        torch.cuda.set_device(local)
        device = torch.device("cuda", local)
    else:
        device = torch.device("cpu")
    if distributed:
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
        rank, world = dist.get_rank(), dist.get_world_size()
    if args.threads:
        torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)

    h, w = args.size
    train = load_split(args.data, "train", h, w)
    config = NetConfig(mask_attention=not args.baseline)
    model = VispiNet(config).to(device)
    objective = HybridLoss().to(device)
    params = list(model.parameters()) + list(objective.parameters())
    opt = torch.optim.AdamW(params, lr=args.lr, weight_decay=1e-4)
    step = 0
    prior_steps = 0  # steps of the runs this one was started from (--init)
    args.out.mkdir(parents=True, exist_ok=True)
    ckpt_path = args.out / "checkpoint.pt"
    if ckpt_path.is_file():
        ckpt = torch.load(ckpt_path, map_location=device, weights_only=False)
        model.load_state_dict(ckpt["model"])
        objective.load_state_dict(ckpt["objective"])
        opt.load_state_dict(ckpt["optimizer"])
        step = ckpt["step"]
        prior_steps = ckpt.get("prior_steps", 0)
    elif args.init:
        ckpt = torch.load(args.init, map_location=device, weights_only=False)
        model.load_state_dict(ckpt["model"])
        objective.load_state_dict(ckpt["objective"])
        prior_steps = ckpt["step"] + ckpt.get("prior_steps", 0)
    net = torch.nn.parallel.DistributedDataParallel(model) if distributed else model
    if rank == 0:
        print(f"{parameter_count(model)} parameters, {len(train['rgb'])} training rooms, "
              f"from step {step} to {args.steps}", flush=True)

    def checkpoint():
        if rank == 0:
            save_atomic(dict(model=model.state_dict(), objective=objective.state_dict(),
                             optimizer=opt.state_dict(), step=step, prior_steps=prior_steps,
                             config=config.to_dict(), size=[h, w],
                             args={k: str(v) for k, v in vars(args).items()}),
                        ckpt_path)

    log = open(args.out / "log.jsonl", "a") if rank == 0 else None
    t0, n_rooms = time.perf_counter(), len(train["rgb"])
    while step < args.steps:
        rng = np.random.default_rng([args.seed, step, rank])
        idx = np.sort(rng.choice(n_rooms, size=args.batch, replace=False))
        batch = to_batch(train, idx, device, rng)
        for g in opt.param_groups:
            g["lr"] = learning_rate(args, step)
        pred = dict(zip(model.outputs, net(batch["rgb"])))
        losses = task_losses(pred, batch)
        loss = objective(losses)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, 1.0)
        opt.step()
        step += 1
        if log and step % args.log_every == 0:
            dt = (time.perf_counter() - t0) / args.log_every
            t0 = time.perf_counter()
            rec = dict(step=step, loss=loss.item(), alpha=objective.alpha.item(),
                       lr=learning_rate(args, step), s_per_step=round(dt, 3),
                       **{k: round(v.item(), 5) for k, v in losses.items()})
            log.write(json.dumps(rec) + "\n")
            log.flush()
        if step % args.save_every == 0:
            checkpoint()
    checkpoint()
    if distributed:
        dist.destroy_process_group()


if __name__ == "__main__":
    main()
