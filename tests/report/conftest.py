"""Small inputs for the report package: a tiny untrained model on a few synthetic rows, the
prediction and imitation tables in their contracts' columns, and a short real capture."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from pipeline import layout
from pipeline.dataset import tables
from pipeline.dataset.normalisation import Normalisation
from pipeline.models import build_model, save_checkpoint
from pipeline.report import inputs as I
from tests.conftest import ROOT, synthetic_rows

TINY = {"name": "mvae", "encoder_hidden": {m: [6] for m in layout.MODALITIES}, "shared_encoder": [8], "latent": 4,
        "shared_decoder": [8, 10], "decoder_slices": {m: 2 for m in layout.MODALITIES},
        "decoder_hidden": {m: [4] for m in layout.MODALITIES}}
N_ROWS = 12


def physical_norm() -> Normalisation:
    """A normalisation with physical ranges (deg, px, deg/s) like the real one."""
    lo, hi = np.full(layout.DIM, -1.0), np.full(layout.DIM, 1.0)
    for sig, (a, b) in {"q": (-60.0, 85.0), "v": (0.0, 320.0), "u": (-20.0, 20.0)}.items():
        s = layout.MODALITY_SLICES[sig]
        lo[s], hi[s] = a, b
    return Normalisation(lo, hi, layout.UNITS)


@pytest.fixture(scope="session")
def small(tmp_path_factory):
    """Paths of a tiny model, test table and normalisation."""
    d = tmp_path_factory.mktemp("report_small")
    rows = synthetic_rows(N_ROWS, seed=3)
    tables.write_complete(d / "test.parquet", rows, row_numbers=np.arange(100, 100 + N_ROWS), sequential=True)
    physical_norm().save(d / "normalisation.json")
    model = build_model(TINY, seed=0)
    save_checkpoint(d / "model.pt", model, {"seed": 0})
    return {"dir": d, "rows": rows, "test": d / "test.parquet", "norm": d / "normalisation.json", "model": d / "model.pt",
            "params": ROOT / "params.yaml"}


def prediction_tables(sources=("self", "piano_human"), n=6, starts=3, horizon=4):
    rng = np.random.default_rng(0)
    one, multi = [], []
    for src in sources:
        d = {"source": [src] * n, "sample": np.arange(10, 10 + n, dtype=np.int64)}
        for v in I.V:
            t = rng.uniform(50, 200, n)
            d[f"true.{v}"], d[f"mean.{v}"], d[f"std.{v}"] = t, t + rng.normal(0, 2, n), np.full(n, 1.5)
        one.append(pd.DataFrame(d))
        for s in range(starts):
            m = {"source": [src] * horizon, "start": np.full(horizon, 10 + s, dtype=np.int64),
                 "step": np.arange(1, horizon + 1, dtype=np.int64), "sample": 10 + s + np.arange(1, horizon + 1)}
            for v in I.V:
                t = rng.uniform(50, 200, horizon)
                m[f"true.{v}"], m[f"mean.{v}"], m[f"std.{v}"] = t, t + 3.0, np.linspace(1, 4, horizon)
            multi.append(pd.DataFrame(m))
    return pd.concat(one, ignore_index=True), pd.concat(multi, ignore_index=True)


def imitation_tables(targets=("babbling_0", "piano_human"), steps=4):
    rng = np.random.default_rng(1)
    rows = []
    for target in targets:
        tgt = rng.uniform(60, 220, (steps, 4))
        for ctrl in ("model", "cartesian"):
            for k in range(steps):
                r = {"target": target, "controller": ctrl, "step": k + 1, "time": 0.25 * (k + 1)}
                for i, v in enumerate(I.V):
                    r[f"target.v.{v}"] = tgt[k, i]
                    r[f"v.{v}"] = tgt[k, i] + rng.normal(0, 3)
                    r[f"v_true.{v}"] = r[f"v.{v}"] + 0.1
                q = {"shoulder_pitch": -35 + 5 * k, "shoulder_roll": 35.0, "shoulder_yaw": 0.0, "elbow": 50 + 8 * k}
                for j in layout.JOINTS:
                    r[f"q.{j}"], r[f"u.{j}"] = float(q[j]), 0.0
                r["status"] = "ok"
                rows.append(r)
    traj = pd.DataFrame(rows)
    notes = pd.DataFrame({"target": [targets[0], targets[-1]], "controller": ["model", "cartesian"],
                          "time": [0.3, 0.9], "note": [60, 64], "velocity": [90, 40]})
    return traj, notes


def write(path, df) -> str:
    tables.write_table(path, df, {"kind": "fixture"})
    return str(path)


@pytest.fixture(scope="session")
def short_capture(tmp_path_factory):
    """A real babbling capture of a few samples and a frames table built from its own ground
    truth (tracked = truth + 1 px, NaN where the hand is out of view)."""
    from pipeline.capture.config import from_dict
    from pipeline.capture.record import capture_to
    from pipeline.perception import recording as R

    d = tmp_path_factory.mktemp("report_capture")
    path = d / "babbling.mcap"
    capture_to(from_dict({"samples": 8, "seed": 0}), path)
    sig = R.read_signals(path)
    fps = float(R.babble_info(R.check(path)["metadata"])["sample_rate"])
    df = {"sample": np.rint(sig.time_ns * fps / 1e9).astype(np.int64)}
    for eye in R.EYES:
        x, y = I.EYES[R.SIDE[eye]]
        g = sig.truth[eye]
        df[f"v_true.{x}"], df[f"v_true.{y}"] = g["u"], g["v"]
        df[f"v.{x}"] = np.where(g["in_view"], g["u"] + 1.0, np.nan)
        df[f"v.{y}"] = np.where(g["in_view"], g["v"], np.nan)
    frames = d / "frames.parquet"
    write(frames, pd.DataFrame(df))
    return {"mcap": path, "frames": frames, "samples": len(sig.time_ns)}
