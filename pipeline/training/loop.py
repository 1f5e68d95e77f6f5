"""The plain training loop: Adam(W) on shuffled mini-batches of the augmented set, for a fixed
number of epochs (deterministic for a seed), the learning rate decayed on a cosine."""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import torch

from pipeline.errors import DataError, DivergedError
from pipeline.layout import MISSING
from pipeline.params import Train


def seed_everything(seed: int) -> torch.Generator:
    torch.manual_seed(seed)
    np.random.seed(seed % 2**32)
    return torch.Generator().manual_seed(seed)


def lr_at(cfg: Train, epoch: float) -> float:
    if cfg.lr_schedule == "constant":
        return cfg.lr
    return cfg.lr * 0.5 * (1 + math.cos(math.pi * min(epoch / cfg.epochs, 1.0)))


def drop_inputs(xb: torch.Tensor, p: float, gen: torch.Generator) -> torch.Tensor:
    """Each present value set to 0 with probability p; the -2 flags stay as they are."""
    drop = (torch.rand(xb.shape, generator=gen) < p) & (xb != MISSING)
    return torch.where(drop, torch.zeros_like(xb), xb)


def noise_per_row(cfg: Train, cases: np.ndarray | None, n: int) -> torch.Tensor:
    """The input noise's std for each training row (N x 1): ``input_noise``, or the row's
    case's entry of ``input_noise_cases``."""
    std = np.full(n, cfg.input_noise, dtype=np.float32)
    if cases is not None:
        for name, value in cfg.input_noise_cases.items():
            std[np.asarray(cases) == name] = value
    return torch.from_numpy(std)[:, None]


def diverged(cfg: Train, epoch: int, step: int, loss: float, seed: int, source: str) -> DivergedError:
    """The error of a loss that stopped being finite: the epoch and the params that set the
    step size (train.lr first, the usual cause)."""
    others = f"batch_size {cfg.batch_size}, lr_schedule {cfg.lr_schedule}, weight_decay {cfg.weight_decay}"
    if cfg.input_noise:
        others += f", input_noise {cfg.input_noise}"
    return DivergedError("train.lr", f"training diverged at epoch {epoch} (step {step}, seed {seed}): the loss is "
                                     f"{loss} with train.lr {cfg.lr:g} ({others}); try a smaller train.lr",
                         source, epoch=epoch)


def fit(model: torch.nn.Module, inputs: np.ndarray, targets: np.ndarray, cfg: Train, seed: int,
        on_epoch: Callable[[int, dict], bool | None] | None = None, source: str = "params.yaml",
        cases: np.ndarray | None = None) -> dict:
    """Train ``model`` in place. ``on_epoch(epoch, logs)`` runs after every epoch; returning
    True stops early. ``cases``: each row's case name (for ``train.input_noise_cases``).
    Returns the last epoch's logs. A loss that stops being finite is a DivergedError naming
    the epoch and ``train.lr`` of ``source`` (the caller then writes no checkpoint)."""
    if len(inputs) == 0:
        raise DataError("(training table)", "no rows to train on")
    gen = seed_everything(seed)
    torch.set_num_threads(cfg.threads)
    x = torch.tensor(np.asarray(inputs, dtype=np.float32))
    y = torch.tensor(np.asarray(targets, dtype=np.float32))
    n, bs = len(x), min(cfg.batch_size, len(x))
    steps = max(n // bs, 1)
    noise = noise_per_row(cfg, cases, n)
    noisy = bool((noise > 0).any())
    # AdamW with weight_decay 0 is Adam; fused: one kernel for all parameters (3x faster here)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, fused=True)
    model.train()
    logs: dict = {}
    for epoch in range(cfg.epochs):
        kl_weight = cfg.kl.at(epoch)
        perm = torch.randperm(n, generator=gen)
        total = 0.0
        for i in range(steps):
            lr = lr_at(cfg, epoch + i / steps)
            for g in opt.param_groups:
                g["lr"] = lr
            idx = perm[i * bs:(i + 1) * bs]
            xb = x[idx]
            if noisy:
                # jitter the observed values only; a missing flag stays exactly -2
                scale = lr / cfg.lr if cfg.input_noise_schedule == "lr" else 1.0
                sigma = (noise[idx] if cfg.input_noise_cases else cfg.input_noise) * scale
                xb = xb + sigma * torch.randn(xb.shape, generator=gen) * (xb != MISSING)
            if cfg.input_dropout:
                xb = drop_inputs(xb, cfg.input_dropout, gen)
            try:
                loss, parts = model.loss(model(xb), y[idx], kl_weight, cfg.nll_beta)
            except (ValueError, FloatingPointError, RuntimeError) as exc:
                if all(torch.isfinite(p).all() for p in model.parameters()):
                    raise
                raise diverged(cfg, epoch, i, float("nan"), seed, source) from exc  # weights already NaN
            value = loss.item()
            if not math.isfinite(value):
                raise diverged(cfg, epoch, i, value, seed, source)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            total += value
        logs = {"loss": total / steps, "kl_weight": kl_weight, "lr": opt.param_groups[0]["lr"],
                **{k: float(v) for k, v in parts.items()}}
        if not math.isfinite(logs["loss"]):
            raise diverged(cfg, epoch, steps, logs["loss"], seed, source)
        if on_epoch is not None and on_epoch(epoch, logs):
            break
    model.eval()
    return logs
