"""The one way from a model to numbers: ``NumpyModel``, masked rows (numpy, N x 28) in, the
output's mean and log-variance (numpy, float32) out, from the latent's mean (no sampling, no
gradient). Evaluation, prediction, reconstruction, the figures and the control loop all call it.

``frozen=True`` runs the model traced and frozen with TorchScript, for control loops: eager
PyTorch spends ~100 us per call of this small model on dispatch overhead; the frozen graph does
the same arithmetic in ~30 us here, within a 1 kHz control loop's budget. Its float results are
not bit-identical to eager ones for every batch size (a single row differs in the last bits),
so each caller keeps the path it has always used: the control loop and its diagnosis frozen,
everything else eager. TorchScript is deprecated from torch 2.10 on but still works in the
pinned 2.13; its warnings are silenced here, and tests check its output. Nothing writes the
scripted graph to a file: it is built in memory from the checkpoint's model."""

from __future__ import annotations

import warnings

import numpy as np
import torch

from pipeline.layout import DIM


class _MeanLogVar(torch.nn.Module):
    def __init__(self, inner):
        super().__init__()
        self.inner = inner

    def forward(self, x):
        out = self.inner(x)
        return out.mean, out.log_var


def _freeze(model: torch.nn.Module):
    """The model (put in eval mode) traced and frozen: N x 28 tensor -> (mean, log_var)."""
    model = model.eval()
    with torch.inference_mode(False), torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        traced = torch.jit.trace(_MeanLogVar(model), torch.zeros(1, DIM), check_trace=False)
        return torch.jit.optimize_for_inference(torch.jit.freeze(traced.eval()))


class NumpyModel:
    """A model as a numpy function: ``fn(rows) -> (mean, log_var)``, N x 28 float32 arrays.

    Eager (the default): the model runs in eval mode for the call and gets back the mode it
    had (a model being trained can be scored between epochs). Frozen: ``graph`` is the
    TorchScript graph of the model in eval mode (the model is left in eval mode)."""

    def __init__(self, model: torch.nn.Module, frozen: bool = False):
        self.model = model
        self.graph = _freeze(model) if frozen else None

    def __call__(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.graph is not None:
            x = torch.from_numpy(np.ascontiguousarray(rows, dtype=np.float32))
            with torch.no_grad():
                mean, log_var = self.graph(x)
            return mean.numpy(), log_var.numpy()
        x = torch.as_tensor(np.asarray(rows, dtype=np.float32))
        was = self.model.training
        self.model.eval()
        try:
            with torch.no_grad():
                out = self.model(x)
        finally:
            self.model.train(was)
        return out.mean.numpy(), out.log_var.numpy()

    def mean(self, rows: np.ndarray) -> np.ndarray:
        """The output's mean only (what the scores need)."""
        return self(rows)[0]
