"""Several trainings of one model class as one batched graph: ``fit_batched``.

S models (S seeds, and possibly S different training tables, e.g. the folds of the study) train
together: their parameters are rows of one S x P tensor, the forward pass and the loss are the
model's own, vmapped over the S rows (``torch.func.functional_call`` + ``torch.vmap``), and
torch's fused AdamW updates the rows (each member's parameters are views of its row, with
their own moments and step counts). Each member is the training ``loop.fit`` does for its
seed, to float rounding (batched products may round differently; here they are bit-identical):

- its own initial weights (the models are built by the caller, ``build_model(..., seed=s)``);
- its own ``torch.Generator`` seeded with its seed, drawing what ``fit`` draws, in ``fit``'s
  order: ``randperm`` once per epoch, then per step the input noise and the input dropout;
- its own steps per epoch (a table of n rows has n // batch_size steps), learning rate on the
  cosine of its own steps, Adam step count and bias corrections: a member with fewer steps in
  an epoch sits out the last step(s) of the group (its forward is computed, its update is not);
- the BlockLinear gradient masks (off-block weights stay zero), applied to the gradients.

A model whose training draws random numbers inside its forward pass (a sampled latent,
``sample_latent: true``, Droniou's random weighting, MoPoE's subsets) cannot be batched
exactly: its draws come from the global generator, in an order that vmap cannot reproduce.
``why_not_batchable`` says so (vmap refuses random ops here) and the caller trains it alone.
"""

from __future__ import annotations

import copy
import math
from typing import Callable, Sequence

import numpy as np
import torch
from torch import nn
from torch.optim.adam import adam

from pipeline.errors import DataError
from pipeline.layout import MISSING
from pipeline.params import Train
from pipeline.training.loop import diverged, drop_inputs, lr_at, noise_per_row

BETAS = (0.9, 0.999)  # torch.optim.AdamW's defaults, as loop.fit uses them
EPS = 1e-8


class _WithLoss(nn.Module):
    """The model's forward pass and its loss as one call, so that functional_call swaps the
    parameters for both (a loss may read parameters, e.g. ffnets' data mean)."""

    def __init__(self, model: nn.Module):
        super().__init__()
        self.m = model

    def forward(self, x, y, kl_weight: float, nll_beta: float):
        return self.m.loss(self.m(x), y, kl_weight, nll_beta)


def _masks(model: nn.Module) -> dict[str, torch.Tensor] | str:
    """name -> gradient mask, of the parameters whose gradient a hook masks (BlockLinear);
    a reason string if some parameter has a hook that is not such a mask."""
    from pipeline.models.mvae import BlockLinear

    masks = {}
    for mname, module in model.named_modules():
        if isinstance(module, BlockLinear) and module.weight._backward_hooks:
            masks[f"{mname}.weight" if mname else "weight"] = module.mask
    for name, p in model.named_parameters():
        if p._backward_hooks and name not in masks:
            return f"parameter {name} has a gradient hook that is not a BlockLinear mask"
    return masks


class _Stack:
    """S models' parameters as one S x P leaf tensor, their buffers shared (identical in every
    model) or stacked, and the vmapped loss of the S models on S batches."""

    def __init__(self, models: Sequence[nn.Module]):
        first = models[0]
        self.names = [n for n, _ in first.named_parameters()]
        self.shapes = [p.shape for _, p in first.named_parameters()]
        sizes = [p.numel() for _, p in first.named_parameters()]
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).tolist()
        for m in models[1:]:
            if type(m) is not type(first) or [p.shape for p in m.parameters()] != self.shapes:
                raise ValueError("fit_batched: every model must be of one class and one config")
        self.flat = torch.stack([torch.cat([p.detach().reshape(-1) for p in m.parameters()]) for m in models])
        self.flat.requires_grad_(True)
        masks = _masks(first)
        if isinstance(masks, str):
            raise ValueError(masks)
        self.masks = masks
        buffers = [dict(m.named_buffers()) for m in models]
        self.shared = {f"m.{k}": v for k, v in buffers[0].items()
                       if all(torch.equal(v, b[k]) for b in buffers[1:])}
        self.stacked = {f"m.{k}": torch.stack([b[k] for b in buffers]) for k in buffers[0]
                        if f"m.{k}" not in self.shared}
        self.base = _WithLoss(copy.deepcopy(first).to("meta"))

    def params(self) -> dict[str, torch.Tensor]:
        """The parameters as S x shape views of the leaf (in the autograd graph)."""
        s = len(self.flat)
        return {f"m.{n}": self.flat[:, a:b].view(s, *shape)
                for n, shape, a, b in zip(self.names, self.shapes, self.offsets[:-1], self.offsets[1:])}

    def loss(self, params: dict, xb: torch.Tensor, yb: torch.Tensor, kl_weight: float, nll_beta: float):
        """(S losses, dict of S-vectors of the logged parts) of the S models on S batches."""
        shared = self.shared

        def one(p, b, x, y):
            return torch.func.functional_call(self.base, ({**p, **b, **shared},), (x, y, kl_weight, nll_beta))

        return torch.vmap(one, randomness="error")(params, self.stacked, xb, yb)

    def write_back(self, models: Sequence[nn.Module]) -> None:
        """Copy each row of the leaf into its model's parameters."""
        with torch.no_grad():
            for k, m in enumerate(models):
                for p, a, b in zip(m.parameters(), self.offsets[:-1], self.offsets[1:]):
                    p.copy_(self.flat[k, a:b].view(p.shape))


def why_not_batchable(model: nn.Module, inputs: np.ndarray, targets: np.ndarray, cfg: Train) -> str | None:
    """None if ``model`` trains batched exactly as alone, else why not: a gradient hook other
    than BlockLinear's mask, an operation vmap cannot batch (random draws in the forward pass,
    data-dependent control flow), buffers the forward pass changes, or batched outputs that
    differ from the model's own. Probed on a few rows, in training mode, without changing the
    model or the global random state."""
    masks = _masks(model)
    if isinstance(masks, str):
        return masks
    x = torch.as_tensor(np.asarray(inputs[:8], dtype=np.float32))
    y = torch.as_tensor(np.asarray(targets[:8], dtype=np.float32))
    kl, beta = cfg.kl.at(0), cfg.nll_beta
    was_training = model.training
    rng = torch.get_rng_state()
    try:
        model.train()
        before = {k: v.clone() for k, v in model.named_buffers()}
        with torch.no_grad():
            try:
                stack = _Stack([model])
                got, _ = stack.loss(stack.params(), x[None], y[None], kl, beta)
            except Exception as exc:  # vmap's refusal: RuntimeError, NotImplementedError, ValueError...
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                return f"vmap cannot batch its training step ({type(exc).__name__}: {first[:160]})"
            want, _ = model.loss(model(x), y, kl, beta)
        if any(not torch.equal(v, before[k]) for k, v in model.named_buffers()):
            return "its forward pass changes its buffers"
        if not torch.allclose(got[0], want, rtol=1e-4, atol=1e-5):
            return f"its batched loss {float(got[0]):.6g} differs from its own {float(want):.6g}"
        return None
    finally:
        torch.set_rng_state(rng)
        model.train(was_training)


def _per_member(value, s: int, what: str) -> list:
    if isinstance(value, (list, tuple)):
        if len(value) != s:
            raise ValueError(f"fit_batched: {len(value)} {what} for {s} models")
        return list(value)
    return [value] * s


def fit_batched(models: Sequence[nn.Module], inputs, targets, cfg: Train, seeds: Sequence[int],
                on_epoch: Callable[[int, list[dict]], bool | None] | None = None, source: str = "params.yaml",
                cases=None) -> list[dict]:
    """Train ``models`` (one class and config, built with their own seeds) in place, as one
    batched graph; member k is ``fit(models[k], inputs[k], targets[k], cfg, seeds[k], cases=cases[k])``
    to float rounding. ``inputs``, ``targets``, ``cases``: one table for every member, or a list
    of one per member (tables of different lengths train together; their batch size,
    min(batch_size, rows), must be the same). ``on_epoch(epoch, [logs per member])`` runs after
    every epoch, the models' parameters then updated; returning True stops every member.
    Returns each member's last logs (the keys ``fit`` returns). A member whose loss stops being
    finite is a DivergedError naming its seed. Raises ValueError for models that cannot be
    batched (``why_not_batchable``)."""
    s = len(models)
    if s == 0 or len(seeds) != s:
        raise ValueError(f"fit_batched: {s} models and {len(seeds)} seeds")
    xs = [torch.tensor(np.asarray(v, dtype=np.float32)) for v in _per_member(inputs, s, "input tables")]
    ys = [torch.tensor(np.asarray(v, dtype=np.float32)) for v in _per_member(targets, s, "target tables")]
    cs = _per_member(cases, s, "case lists")
    for x in xs:
        if len(x) == 0:
            raise DataError("(training table)", "no rows to train on")
    ns = [len(x) for x in xs]
    sizes = {min(cfg.batch_size, n) for n in ns}
    if len(sizes) != 1:
        raise ValueError(f"fit_batched: the tables' batch sizes differ ({sorted(sizes)}): rows {ns}")
    bs = sizes.pop()
    steps = [max(n // bs, 1) for n in ns]
    torch.set_num_threads(cfg.threads)
    reason = why_not_batchable(models[0], xs[0].numpy(), ys[0].numpy(), cfg)
    if reason is not None:
        raise ValueError(f"fit_batched: model {getattr(models[0], 'name', type(models[0]).__name__)} "
                         f"cannot train batched: {reason}")
    gens = [torch.Generator().manual_seed(int(seed)) for seed in seeds]  # as seed_everything's
    noises = [noise_per_row(cfg, c, n) for c, n in zip(cs, ns)]
    noisy = [bool((v > 0).any()) for v in noises]
    for m in models:
        m.train()
    stack = _Stack(models)
    stack.base.train()
    flat = stack.flat
    opt = _AdamW(stack, cfg.weight_decay)
    logs: list[dict] = [{} for _ in range(s)]
    for epoch in range(cfg.epochs):
        kl_weight = cfg.kl.at(epoch)
        perms = [torch.randperm(n, generator=g) for n, g in zip(ns, gens)]
        totals = [0.0] * s
        last_parts: list[dict] = [{} for _ in range(s)]
        lrs = [cfg.lr] * s
        for i in range(max(steps)):
            active = [i < st for st in steps]
            batches, targets_b = [], []
            for k in range(s):
                if not active[k]:  # computed, never applied: any rows will do, and no draw
                    batches.append(xs[k][:bs])
                    targets_b.append(ys[k][:bs])
                    continue
                lrs[k] = lr = lr_at(cfg, epoch + i / steps[k])
                idx = perms[k][i * bs:(i + 1) * bs]
                xb = xs[k][idx]
                if noisy[k]:  # as fit: jitter the observed values only
                    scale = lr / cfg.lr if cfg.input_noise_schedule == "lr" else 1.0
                    sigma = (noises[k][idx] if cfg.input_noise_cases else cfg.input_noise) * scale
                    xb = xb + sigma * torch.randn(xb.shape, generator=gens[k]) * (xb != MISSING)
                if cfg.input_dropout:
                    xb = drop_inputs(xb, cfg.input_dropout, gens[k])
                batches.append(xb)
                targets_b.append(ys[k][idx])
            try:
                params = stack.params()
                loss, parts = stack.loss(params, torch.stack(batches), torch.stack(targets_b), kl_weight, cfg.nll_beta)
            except (ValueError, FloatingPointError, RuntimeError) as exc:
                bad = [k for k in range(s) if active[k] and not torch.isfinite(flat[k]).all()]
                if not bad:
                    raise
                raise diverged(cfg, epoch, i, float("nan"), int(seeds[bad[0]]), source) from exc
            values = loss.tolist()
            for k in range(s):
                if active[k]:
                    if not math.isfinite(values[k]):
                        raise diverged(cfg, epoch, i, values[k], int(seeds[k]), source)
                    totals[k] += values[k]
            total = loss.sum() if all(active) else torch.where(torch.tensor(active), loss, 0.0).sum()
            grads = torch.autograd.grad(total, list(params.values()), allow_unused=True)
            opt.step(list(grads), active, lrs)
            for k in range(s):
                if active[k]:
                    last_parts[k] = parts  # each member's parts of its last step, read at the epoch's end
        stack.write_back(models)
        for k in range(s):
            logs[k] = {"loss": totals[k] / steps[k], "kl_weight": kl_weight, "lr": lrs[k],
                       **{name: float(v[k]) for name, v in last_parts[k].items()}}
        if on_epoch is not None and on_epoch(epoch, logs):
            break
    stack.write_back(models)
    for m in models:
        m.eval()
    return logs


class _AdamW:
    """torch.optim.AdamW as loop.fit builds it (fused), on the S x P parameters: member k's
    parameters are views of row k, with their own moments and step counts, so that each
    member's update is the one its own optimizer would make; the members whose learning rate
    is the same at a step share one fused call. A parameter without a gradient at a step (not
    in that step's loss, e.g. the latent's variance when the KL weight is 0 and z is its mean)
    is skipped as torch skips it (no weight decay, no step counted); inactive members too."""

    def __init__(self, stack: _Stack, weight_decay: float):
        self.stack, self.weight_decay = stack, weight_decay
        self.m, self.v = torch.zeros_like(stack.flat), torch.zeros_like(stack.flat)
        spans = list(zip(stack.offsets[:-1], stack.offsets[1:]))
        rows = range(len(stack.flat))
        data = stack.flat.detach()
        self.p = [[data[k, a:b] for a, b in spans] for k in rows]
        self.exp_avg = [[self.m[k, a:b] for a, b in spans] for k in rows]
        self.exp_avg_sq = [[self.v[k, a:b] for a, b in spans] for k in rows]
        self.steps = [[torch.zeros((), dtype=torch.float32) for _ in spans] for _ in rows]
        masks = stack.masks
        self.masks = [masks.get(n) for n in stack.names]

    @torch.no_grad()
    def step(self, grads: list, active: list[bool], lrs: list[float]) -> None:
        used = [j for j, g in enumerate(grads) if g is not None]
        flat_grads = []
        for j in used:
            g = grads[j] if self.masks[j] is None else grads[j] * self.masks[j]
            flat_grads.append(g.reshape(len(g), -1))
        by_lr: dict[float, list[int]] = {}
        for k, a in enumerate(active):
            if a:
                by_lr.setdefault(lrs[k], []).append(k)
        for lr, members in by_lr.items():
            pick = [(k, i, j) for k in members for i, j in enumerate(used)]
            adam(
                [self.p[k][j] for k, i, j in pick], [flat_grads[i][k] for k, i, j in pick],
                [self.exp_avg[k][j] for k, i, j in pick], [self.exp_avg_sq[k][j] for k, i, j in pick], [],
                [self.steps[k][j] for k, i, j in pick], fused=True, decoupled_weight_decay=True,
                amsgrad=False, beta1=BETAS[0], beta2=BETAS[1], lr=lr, weight_decay=self.weight_decay, eps=EPS,
                maximize=False)
