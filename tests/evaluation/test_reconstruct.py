import numpy as np
import pandas as pd
import pytest

from pipeline import layout
from pipeline.cli import main
from pipeline.evaluation.reconstruct import load_rows
from pipeline.errors import DataError
from pipeline.models import build_model, save_checkpoint
from tests.conftest import write_mat


@pytest.fixture
def checkpoint(tmp_path):
    path = tmp_path / "m.pt"
    save_checkpoint(path, build_model({"name": "mvae", "activation": "elu"}), {"seed": 0})
    return path


@pytest.fixture
def masked(rows):
    return layout.apply_mask(rows[:20], layout.mask_of(["v_t", "v_prev"]))


def _write(kind, path, x):
    if kind == "npy":
        np.save(path, x)
    elif kind == "csv":
        pd.DataFrame(x, columns=list(layout.CHANNELS)).to_csv(path, index=False)
    elif kind == "csv-noheader":
        np.savetxt(path, x, delimiter=",")
    elif kind == "parquet":
        pd.DataFrame(x, columns=list(layout.CHANNELS)).to_parquet(path)
    elif kind == "mat":
        write_mat(path, x, "rows")


@pytest.mark.parametrize("kind", ["npy", "csv", "csv-noheader", "parquet", "mat"])
def test_round_trip_of_each_format(tmp_path, checkpoint, masked, kind):
    ext = kind.split("-")[0]
    src = tmp_path / f"in.{ext}"
    _write(kind, src, masked)
    assert np.allclose(load_rows(src), masked, atol=1e-6)
    out = tmp_path / "out.npz"
    assert main(["reconstruct", "--checkpoint", str(checkpoint), "--input", str(src), "--output", str(out)]) == 0
    got = np.load(out)
    assert got["mean"].shape == (20, 28) and got["log_var"].shape == (20, 28)
    assert got["mean"].dtype == np.float32 and np.isfinite(got["mean"]).all()
    # the same rows give the same output, whatever the format
    ref = tmp_path / "ref.npz"
    np.save(tmp_path / "ref.npy", masked)
    main(["reconstruct", "--checkpoint", str(checkpoint), "--input", str(tmp_path / "ref.npy"), "--output", str(ref)])
    assert np.allclose(np.load(ref)["mean"], got["mean"], atol=1e-5)


def test_bad_inputs_get_clear_errors(tmp_path, checkpoint, masked, capsys):
    np.save(tmp_path / "short.npy", masked[:, :20])
    x = masked.copy()
    x[2, 3] = 7.0
    np.save(tmp_path / "range.npy", x)
    (tmp_path / "x.txt").write_text("1,2,3")
    cases = {"short.npy": "shape", "range.npy": "row 2, column 3", "x.txt": "unsupported extension",
             "nope.npy": "no such file"}
    for name, message in cases.items():
        code = main(["reconstruct", "--checkpoint", str(checkpoint), "--input", str(tmp_path / name),
                     "--output", str(tmp_path / "o.npz")])
        err = capsys.readouterr().err
        assert code == 2 and name in err and message in err and "Traceback" not in err
    assert not (tmp_path / "o.npz").exists()


def test_parquet_without_the_layouts_columns(tmp_path):
    pd.DataFrame(np.zeros((3, 28))).rename(columns=str).to_parquet(tmp_path / "p.parquet")
    with pytest.raises(DataError, match="missing column 'q_t.shoulder_pitch'"):
        load_rows(tmp_path / "p.parquet")


def test_a_bad_checkpoint(tmp_path, masked, capsys):
    np.save(tmp_path / "in.npy", masked)
    (tmp_path / "bad.pt").write_bytes(b"junk")
    code = main(["reconstruct", "--checkpoint", str(tmp_path / "bad.pt"), "--input", str(tmp_path / "in.npy"),
                 "--output", str(tmp_path / "o.npz")])
    assert code == 2 and "bad.pt" in capsys.readouterr().err


def test_physical_units_in_and_out_through_the_normalisation(tmp_path, checkpoint, masked, capsys):
    from pipeline.dataset.normalisation import Normalisation

    lo, hi = np.full(layout.DIM, -10.0), np.full(layout.DIM, 30.0)
    norm = Normalisation(lo, hi, layout.UNITS)
    norm.save(tmp_path / "norm.json")
    physical = np.where(masked == layout.MISSING, np.nan, norm.denormalise(masked.astype(np.float64)))
    np.save(tmp_path / "phys.npy", physical)
    np.save(tmp_path / "scaled.npy", masked)
    args = ["reconstruct", "--checkpoint", str(checkpoint), "--output"]
    assert main([*args, str(tmp_path / "a.npz"), "--input", str(tmp_path / "scaled.npy")]) == 0
    assert main([*args, str(tmp_path / "b.npz"), "--input", str(tmp_path / "phys.npy"), "--units", "physical",
                 "--normalisation", str(tmp_path / "norm.json")]) == 0
    a, b = np.load(tmp_path / "a.npz"), np.load(tmp_path / "b.npz")
    np.testing.assert_allclose(a["mean"], b["mean"], atol=1e-5)  # the same model input
    np.testing.assert_allclose(b["mean_physical"], norm.denormalise(b["mean"].astype(np.float64)), rtol=1e-6)
    np.testing.assert_allclose(b["std_physical"], np.exp(0.5 * b["log_var"]) * 20.0, rtol=1e-5)
    assert main([*args, str(tmp_path / "c.npz"), "--input", str(tmp_path / "phys.npy"), "--units", "physical"]) == 2
    assert "--normalisation" in capsys.readouterr().err and not (tmp_path / "c.npz").exists()
