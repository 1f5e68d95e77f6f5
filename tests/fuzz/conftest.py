"""The fuzz suite's options and its valid seed files (small: a 12-sample capture, tables of a
few dozen rows, a checkpoint of the default model).

    FUZZ_COUNT=N python -m pytest tests/fuzz     # N mutated files per reader (default 50)
    python -m pytest tests/fuzz --fuzz-count N   # the same
    FUZZ_SEED=S                                  # another fixed seed (default 25)

The seed is fixed, so a run is repeatable: a failing case is named by its reader and number.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.fuzz import harness

DEFAULT_COUNT = 50


def pytest_addoption(parser):
    parser.addoption("--fuzz-count", type=int, default=None,
                     help=f"mutated files per reader (default: $FUZZ_COUNT or {DEFAULT_COUNT})")


def pytest_terminal_summary(terminalreporter):
    if harness.RESULTS:
        terminalreporter.section("fuzz: cases per reader")
        for line in harness.summary_lines():
            terminalreporter.write_line(line)


@pytest.fixture(scope="session")
def fuzz_count(request) -> int:
    opt = request.config.getoption("--fuzz-count", default=None)
    return int(opt if opt is not None else os.environ.get("FUZZ_COUNT", DEFAULT_COUNT))


@pytest.fixture(scope="session")
def fuzz_seed() -> int:
    return int(os.environ.get("FUZZ_SEED", 25))


@pytest.fixture(scope="session")
def seeds(tmp_path_factory) -> dict:
    """Valid files, one per kind of input, and what the readers need beside them."""
    from pipeline import layout
    from pipeline.capture.config import from_dict
    from pipeline.capture.record import capture_to
    from pipeline.cli import main
    from pipeline.dataset import tables
    from pipeline.dataset.normalisation import Normalisation
    from pipeline.dataset.prepare import augment
    from pipeline.models import build_model, save_checkpoint
    from pipeline.perception import observed
    from tests.conftest import paper_cases, small_params, synthetic_rows, write_mat
    from tests.fuzz.mutate import rewrite_mcap

    d = tmp_path_factory.mktemp("fuzz_seeds")
    s: dict = {"dir": d}
    # a 12-sample capture, rewritten in chunks of 40 kB (several chunks, as a long capture has)
    raw = d / "raw.mcap"
    capture_to(from_dict({"samples": 12, "seed": 7}), raw)
    s["mcap"] = d / "babbling.mcap"
    s["mcap"].write_bytes(rewrite_mcap(raw.read_bytes(), None, chunk_size=40_000, order="keep"))
    s["track_params"] = d / "track.yaml"
    s["track_params"].write_text("track:\n  workers: 1\n")
    out = d / "tracked"
    assert main(["track", "--params", str(s["track_params"]), "--input", str(s["mcap"]), "--frames",
                 str(out / "frames.parquet"), "--meta-dir", str(out / "meta"), "--metrics", str(out / "t.json")]) == 0
    s["frames"] = out / "frames.parquet"
    df, meta = tables.read_table(s["frames"], observed.COLUMNS, "frames")
    s["observed"] = d / "observed.parquet"
    tables.write_table(s["observed"], observed.to_frame({f: df[__import__("pipeline.dataset.frames", fromlist=["x"]).columns(f)].to_numpy()
                                                         for f in observed.OBSERVED_FEATURES}),
                       {"kind": "observed", "agent": "piano_human", "fps": 4.0, "notes": [60, 62]})
    # the tables, the authors' .mat, params, a checkpoint, rows to reconstruct
    rows = synthetic_rows(60)
    masks = {k: layout.mask_of(v["present"]) for k, v in paper_cases().items()}
    inputs, targets, names = augment(rows, masks)
    s["augmented"], s["complete"] = d / "train.parquet", d / "test.parquet"
    tables.write_augmented(s["augmented"], inputs, targets, names)
    tables.write_complete(s["complete"], rows)
    s["mat"] = write_mat(d / "train.mat", synthetic_rows(120))
    s["study_params"] = small_params(d, s["mat"], folds=3)
    s["checkpoint"] = d / "mvae.pt"
    save_checkpoint(s["checkpoint"], build_model({"name": "mvae"}, seed=0), {"train_seconds": 1.0})
    s["npy"] = d / "rows.npy"
    np.save(s["npy"], rows[:20])
    s["csv"] = d / "rows.csv"
    s["csv"].write_text(",".join(layout.CHANNELS) + "\n"
                        + "\n".join(",".join(f"{v:.6f}" for v in r) for r in rows[:20]) + "\n")
    s["normalisation"] = d / "normalisation.json"
    Normalisation(-np.ones(28), np.ones(28), layout.UNITS).save(s["normalisation"])
    per_seed = {c: [1.0, 2.0, 3.0] for c in ("forward_model", "inverse_model", "imitation")}
    s["metrics"] = d / "metrics.json"
    s["metrics"].write_text(json.dumps({"seeds": [0, 1, 2], "checkpoints": [],
                                        "scores": {"all": {"rows": 60, "per_seed": per_seed, "summary": {}}}}))
    s["dataset_params"] = d / "main_params.yaml"
    s["dataset_params"].write_text(Path(__file__).resolve().parents[2].joinpath("params.yaml").read_text())
    assert yaml.safe_load(s["study_params"].read_text())
    return s
