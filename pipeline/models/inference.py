"""Low-latency inference for control loops: the model traced and frozen with TorchScript.

Eager PyTorch spends ~100 us per call of this small model on dispatch overhead; the frozen
graph does the same arithmetic in ~30 us here, within a 1 kHz control loop's budget. TorchScript is deprecated from torch 2.10 on but still
works in the pinned 2.13; its warnings are silenced here, and tests check its output."""

from __future__ import annotations

import warnings

import torch

from pipeline.layout import DIM


def frozen(model: torch.nn.Module):
    """A callable: N x 28 tensor -> (mean, log_var), from the latent's mean."""
    model = model.eval()

    class _MeanLogVar(torch.nn.Module):
        def __init__(self, inner):
            super().__init__()
            self.inner = inner

        def forward(self, x):
            out = self.inner(x)
            return out.mean, out.log_var

    with torch.inference_mode(False), torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        traced = torch.jit.trace(_MeanLogVar(model), torch.zeros(1, DIM), check_trace=False)
        return torch.jit.optimize_for_inference(torch.jit.freeze(traced.eval()))
