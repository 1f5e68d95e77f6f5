import json

import numpy as np
import pandas as pd
import pytest
import torch

from pipeline import layout
from pipeline.cli import main
from pipeline.dataset import tables
from pipeline.dataset.normalisation import Normalisation
from pipeline.errors import DataError
from pipeline.evaluation import predict as PR
from pipeline.models import build_model, save_checkpoint
from pipeline.models.base import ModelOutput
from pipeline.models.inference import NumpyModel
from pipeline.perception import observed as OBS
from tests.conftest import ROOT

V_T, V_PREV = layout.BLOCKS["v_t"].slice, layout.BLOCKS["v_prev"].slice
U_T, U_PREV = layout.BLOCKS["u_t"].slice, layout.BLOCKS["u_prev"].slice
VISION = layout.mask_of(["v_t", "v_prev"])
PREVIOUS = layout.mask_of([f"{m}_prev" for m in layout.MODALITIES])


class ConstantVelocity(torch.nn.Module):
    """A hand-written model with the project's face that extrapolates at constant velocity,
    keeping the velocity in its u outputs: from vision, u_t = v_t - v_prev; from the t-1
    blocks, v_t = v_prev + u_prev. Its rollout is exact on a straight, uniform trajectory."""

    def forward(self, x):
        out = torch.zeros_like(x)
        seen_now = (x[:, V_T] != layout.MISSING).all(1, keepdim=True)
        v_from_vision, u_from_vision = x[:, V_T], x[:, V_T] - x[:, V_PREV]
        v_from_prev, u_from_prev = x[:, V_PREV] + x[:, U_PREV], x[:, U_PREV]
        out[:, V_T] = torch.where(seen_now, v_from_vision, v_from_prev)
        out[:, U_T] = torch.where(seen_now, u_from_vision, u_from_prev)
        return ModelOutput(out, torch.full_like(x, np.log(0.01 ** 2)))


def straight_line(n=30, step=0.02):
    v = -0.5 + step * np.arange(n)[:, None] * np.array([1.0, 0.5, -0.5, 1.0])[None]
    rows = np.zeros((n - 1, layout.DIM), np.float32)
    rows[:, V_T], rows[:, V_PREV] = v[1:], v[:-1]
    return rows, np.arange(1, n)


def unit_norm():
    return Normalisation(-np.ones(layout.DIM), np.ones(layout.DIM), layout.UNITS)


def test_rollout_is_exact_for_a_model_that_knows_the_motion_and_hold_is_not():
    rows, samples = straight_line()
    seq = PR.own_sequence(rows, samples, VISION)
    cfg = PR.PredictConfig(horizons=(1, 5, 10))
    metrics, one, multi = PR.predict_source(NumpyModel(ConstantVelocity()), seq, cfg, PREVIOUS, unit_norm())
    for h in ("1", "5", "10"):
        assert metrics["multi_step"][h]["mse_percent"] == pytest.approx(0.0, abs=1e-9)
        # holding still is wrong by h steps of motion: mean((h d)^2) / 4 * 100
        d = 0.02 * np.array([1.0, 0.5, -0.5, 1.0])
        expected = np.mean((int(h) * d) ** 2) / 4 * 100
        assert metrics["multi_step"][h]["baselines"]["hold"]["mse_percent"] == pytest.approx(expected, rel=1e-4)
        assert metrics["multi_step"][h]["baselines"]["constant_velocity"]["mse_percent"] == pytest.approx(0, abs=1e-9)
    # the std column is the model's: 0.01 on the unit scale = 0.01 px here
    assert np.allclose(one["std.x_L"], 0.01)
    # a rollout of h steps from start k is scored where k + h is still in the run
    assert (multi.groupby("step").size().to_dict()[10]) == len(samples) - 10
    assert set(one.columns) == {"source", "sample", *(f"{k}.{n}" for k in ("true", "mean", "std") for n in layout.VISION)}


def test_rollout_feeds_back_only_the_shift_case_blocks_and_clips_them():
    seen = []

    class Spy(ConstantVelocity):
        def forward(self, x):
            seen.append(x.clone())
            out = super().forward(x)
            return ModelOutput(out.mean * 10, out.log_var)  # far outside [-1, 1]

    rows, samples = straight_line(6)
    PR.rollout(NumpyModel(Spy()), layout.apply_mask(rows, VISION), 3, PREVIOUS)
    assert np.array_equal(seen[0].numpy() != layout.MISSING, np.broadcast_to(VISION, seen[0].shape))
    for x in seen[1:]:
        x = x.numpy()
        assert (x[:, ~PREVIOUS] == layout.MISSING).all()
        assert (np.abs(x[:, PREVIOUS]) <= 1).all()  # clipped: never read as the -2 flag


def observed_frame(n=10, lost=(4,)):
    """An observed table (pipeline.perception.observed) of a hand moving at constant speed."""
    v = np.stack([100 + 3.0 * np.arange(n), 80 + np.arange(n), 90 + 3.0 * np.arange(n), 80 + np.arange(n)], 1)
    v[list(lost)] = np.nan
    gone = np.zeros((n, 2), bool)
    gone[list(lost)] = True
    return OBS.to_frame({"sample": np.arange(n), "time": np.arange(n) / 4.0, "v": v, "v_true": v, "v_features": v,
                         "lost": gone, "edge": np.zeros((n, 2), bool), "in_view": ~gone,
                         "hand_pixels": np.where(gone, 0, 200), "s": np.full(n, -1)})


def write_observed(path, df):
    tables.write_table(path, df, {"kind": "observed", "agent": path.stem, "fps": 4.0, "notes": []})


def test_others_are_seen_through_vision_only_and_pairs_skip_lost_frames():
    norm = Normalisation(np.zeros(layout.DIM), np.full(layout.DIM, 320.0), layout.UNITS)
    seq = PR.observed_sequence("other", observed_frame(), norm, VISION)
    assert seq.starts.tolist() == [1, 2, 3, 6, 7, 8, 9]  # pairs (3, 4) and (4, 5) need the lost sample 4
    present = seq.inputs != layout.MISSING
    assert present[:, VISION].all() and not present[:, ~VISION].any()
    assert seq.inputs[0, V_T][0] == pytest.approx(2 * 103 / 320 - 1)


def test_the_stage_writes_metrics_and_tables_and_rejects_bad_input(tmp_path, rows, capsys):
    ckpt = tmp_path / "m.pt"
    save_checkpoint(ckpt, build_model({"name": "mvae", "activation": "elu"}, seed=0), {"seed": 0})
    runs = np.r_[np.arange(100, 160), np.arange(300, 340)]
    tables.write_complete(tmp_path / "test.parquet", rows[:100], row_numbers=runs, sequential=True)
    norm = Normalisation(np.zeros(layout.DIM), np.full(layout.DIM, 320.0), layout.UNITS)
    norm.save(tmp_path / "norm.json")
    write_observed(tmp_path / "piano_human.parquet", observed_frame(40, lost=(7, 20)))
    write_training(tmp_path / "train.parquet", straight_line(40)[0])
    args = ["predict", "--params", str(ROOT / "params.yaml"), "--model", str(ckpt), "--test", str(tmp_path / "test.parquet"),
            "--normalisation", str(tmp_path / "norm.json"), "--others", str(tmp_path / "piano_human.parquet"),
            "--train", str(tmp_path / "train.parquet"), "--frames", "",
            "--metrics", str(tmp_path / "prediction.json"), "--out-dir", str(tmp_path / "pred")]
    no_train = [a if a != str(tmp_path / "train.parquet") else "" for a in args]
    assert main(no_train) == 2 and "predict.calibrate" in capsys.readouterr().err
    assert main(args) == 0
    res = json.loads((tmp_path / "prediction.json").read_text())
    calib = res["per_seed"]["0"]["calibration"]
    assert calib["rows"] == 38 and set(calib["std_scale"]) == set(layout.VISION)
    assert res["seeds"] == ["0"]
    assert set(res["self"]["multi_step"]) == {"1", "5", "10", "20", "50"}
    assert res["self"]["one_step"]["rows"] == 59 + 39  # every start whose next sample is in its run
    assert res["self"]["multi_step"]["50"]["rows"] == 10  # only the first run is long enough
    assert res["others"]["piano_human"]["one_step"]["rows"] > 0
    out = res["others"]["piano_human"]["outside_babbled_range"]
    assert out["samples"] > 0 and 0.0 <= out["share"] <= 1.0
    one = pd.read_parquet(tmp_path / "pred" / "one_step.parquet")
    assert set(one["source"]) == {"self", "piano_human"}

    # a table that is not sequential cannot be rolled out
    tables.write_complete(tmp_path / "shuffled.parquet", rows[:100], sequential=False)
    bad = list(args)
    bad[bad.index(str(tmp_path / "test.parquet"))] = str(tmp_path / "shuffled.parquet")
    assert main(bad) == 2
    assert "not sequential" in capsys.readouterr().err
    # a frames table is not an observed table
    tables.write_table(tmp_path / "frames.parquet", observed_frame(), {"kind": "frames"})
    bad = list(args)
    bad[bad.index(str(tmp_path / "piano_human.parquet"))] = str(tmp_path / "frames.parquet")
    assert main(bad) == 2
    assert "not an observed table" in capsys.readouterr().err


def test_every_seed_of_a_folder_is_scored_and_the_figures_are_their_medians(tmp_path, rows):
    models = tmp_path / "models"
    for seed in (0, 1, 2):
        save_checkpoint(models / f"seed_{seed}.pt", build_model({"name": "mvae", "activation": "elu"}, seed=seed),
                        {"seed": seed})
    runs = np.arange(100, 160)
    tables.write_complete(tmp_path / "test.parquet", rows[:60], row_numbers=runs, sequential=True)
    Normalisation(np.zeros(layout.DIM), np.full(layout.DIM, 320.0), layout.UNITS).save(tmp_path / "norm.json")
    write_training(tmp_path / "train.parquet", straight_line(40)[0])
    args = ["predict", "--params", str(ROOT / "params.yaml"), "--model", str(models), "--test", str(tmp_path / "test.parquet"),
            "--normalisation", str(tmp_path / "norm.json"), "--train", str(tmp_path / "train.parquet"),
            "--frames", "", "--others",
            "--metrics", str(tmp_path / "prediction.json"), "--out-dir", str(tmp_path / "pred")]
    assert main(args) == 0
    res = json.loads((tmp_path / "prediction.json").read_text())
    assert res["seeds"] == ["0", "1", "2"]
    each = [res["per_seed"][s]["self"]["one_step"]["mse_percent"] for s in res["seeds"]]
    assert len(set(each)) == 3  # three different models
    assert res["self"]["one_step"]["mse_percent"] == pytest.approx(float(np.median(each)))
    spread = res["spread"]["self"]["one_step"]["mse_percent"]
    assert spread["min"] == min(each) and spread["max"] == max(each) and spread["n"] == 3
    # the baselines use no model: no spread
    assert res["spread"]["self"]["one_step"]["baselines"]["hold"]["mse_percent"]["min"] == \
        res["spread"]["self"]["one_step"]["baselines"]["hold"]["mse_percent"]["max"]
    # an empty folder is named
    (tmp_path / "empty").mkdir()
    bad = list(args)
    bad[bad.index(str(models))] = str(tmp_path / "empty")
    assert main(bad) == 2


def test_params_are_checked(tmp_path):
    import yaml
    from pipeline import params as P
    from pipeline.errors import ParamError

    d = yaml.safe_load((ROOT / "params.yaml").read_text())
    for bad, key in (({"horizons": [10, 1]}, "predict.horizons"), ({"input_case": "previous_only"}, "predict.input_case"),
                     ({"shift_case": "nope"}, "predict.shift_case"), ({"steps": 3}, "predict.steps"),
                     ({"variants": ["kalman"]}, "predict.variants"), ({"variants": ["blend_cv", "blend_cv"]}, "predict.variants")):
        d["predict"] = bad
        (tmp_path / "p.yaml").write_text(yaml.safe_dump(d))
        with pytest.raises(ParamError, match=key.replace(".", r"\.")):
            PR.config_from(P.load(tmp_path / "p.yaml"))


def test_within_swing_keeps_only_rollouts_that_stay_in_the_starting_cycle():
    rows, samples = straight_line(30)
    seq = PR.own_sequence(rows, samples, VISION)
    _, _, multi = PR.predict_source(NumpyModel(ConstantVelocity()), seq, PR.PredictConfig(horizons=(1, 5)),
                                    PREVIOUS, unit_norm())
    cycle = pd.Series(np.arange(40) // 4, index=np.arange(40))  # swings of 4 samples
    w = PR.within_swing(multi, cycle, unit_norm())
    assert set(w) == {"1", "2", "3"}  # 4 steps ahead always lands in the next swing
    starts = samples[samples + 3 < 30]
    assert w["3"]["rows"] == int(np.sum(starts % 4 == 0))
    assert w["1"]["mse_percent"] == pytest.approx(0, abs=1e-9)
    assert "baselines" not in w["1"]  # without the sequence: no baseline to score
    # with it, holding still and constant velocity on the same rollouts (a straight line: constant
    # velocity is exact, holding still is off by n steps of the line's motion)
    w = PR.within_swing(multi, cycle, unit_norm(), seq)
    for n in ("1", "2", "3"):
        b = w[n]["baselines"]
        assert set(b) == {"hold", "constant_velocity"} and set(b["hold"]) == set(PR.BASELINE_KEYS)
        assert b["constant_velocity"]["mse_percent"] == pytest.approx(0, abs=1e-9)
        assert b["hold"]["px_rmse"] > 0
    assert w["3"]["baselines"]["hold"]["mse_percent"] == pytest.approx(9 * w["1"]["baselines"]["hold"]["mse_percent"])


def write_training(path, rows, seed=0):
    """An augmented training table of ``rows`` (complete pairs), shuffled as the dataset's are."""
    from pipeline.dataset.prepare import augment

    order = np.random.default_rng(seed).permutation(len(rows))
    inputs, targets, names = augment(rows[order], {"complete": np.ones(layout.DIM, bool), "vision_only": VISION})
    tables.write_augmented(path, inputs, targets, names)


def noisy_line(n, sigma, seed):
    """Pairs of a straight line seen with white noise of std ``sigma`` on every v channel."""
    v = -0.5 + 0.0003 * np.arange(n)[:, None] + np.random.default_rng(seed).normal(0, sigma, (n, 4))
    rows = np.zeros((n - 1, layout.DIM), np.float32)
    rows[:, V_T], rows[:, V_PREV] = v[1:], v[:-1]
    return rows, np.arange(1, n)


def test_the_std_scale_fitted_on_training_pairs_gives_68_percent_on_new_ones(tmp_path):
    # constant velocity on a noisy line errs by n_{k+1} - 2 n_k + n_{k-1}: std sqrt(6) sigma,
    # where the model says 0.01; sigma = 0.01 -> the scale is sqrt(6)
    fn = NumpyModel(ConstantVelocity())
    write_training(tmp_path / "train.parquet", noisy_line(3000, 0.01, seed=1)[0])
    seq = PR.training_sequence(tmp_path / "train.parquet", VISION)
    assert len(seq.starts) == 2999 and np.all(np.diff(seq.samples) > 0)  # re-chained into one run
    cal = PR.std_scale(fn, seq, PREVIOUS)
    assert cal["rows"] == 2998
    assert all(x == pytest.approx(np.sqrt(6), rel=0.06) for x in cal["std_scale"].values())
    assert all(x == pytest.approx(0.317, abs=0.04) for x in cal["within_1std_before"].values())
    rows, samples = noisy_line(3000, 0.01, seed=2)
    scale = list(cal["std_scale"].values())
    metrics, one, _ = PR.predict_source(fn, PR.own_sequence(rows, samples, VISION), PR.PredictConfig(horizons=(1,)),
                                        PREVIOUS, unit_norm(), scale)
    assert all(x == pytest.approx(0.6827, abs=0.03) for x in metrics["one_step"]["within_1std"].values())
    assert all(x == pytest.approx(0.317, abs=0.04) for x in metrics["one_step"]["within_1std_uncalibrated"].values())
    assert np.allclose(one["std.x_L"], 0.01 * scale[0])  # the tables carry the scaled std


def test_calibration_is_the_share_of_true_values_inside_one_predicted_std():
    from pipeline.evaluation.predict import scores

    truth = np.zeros((4, 4))
    pred = np.array([[0.5, 2.0, 0.0, 0.1]] * 2 + [[1.5, 0.5, 0.0, 3.0]] * 2)
    out = scores(pred, np.ones((4, 4)), truth, np.full(4, 100.0))
    assert out["within_1std"] == {"x_L": 0.5, "y_L": 0.5, "x_R": 1.0, "y_R": 0.5}


# --- predict.variants (pipeline/evaluation/others_estimator.py) -----------------------------------------------

from pipeline.evaluation import others_estimator as OE


class Spread(ConstantVelocity):
    """The constant-velocity model, off by a fixed displacement, with a chosen predicted std:
    its mean and std are known, so the variants' limits can be checked."""

    def __init__(self, std, offset=0.05):
        super().__init__()
        self.std, self.offset = std, offset

    def forward(self, x):
        out = super().forward(x)
        mean = out.mean.clone()
        mean[:, V_T] = mean[:, V_T] + self.offset
        return ModelOutput(mean, torch.full_like(x, 2 * np.log(self.std)))


def variant_scores(std, tmp_path):
    """Variants fitted on a noisy line, scored on a curved path that the fit never saw."""
    write_training(tmp_path / "train.parquet", noisy_line(600, 0.01, seed=1)[0])
    fitted = OE.fit(PR.training_sequence(tmp_path / "train.parquet", VISION), 5)
    t = np.arange(40)
    v = np.stack([0.3 * np.sin(t / 6), 0.2 * np.cos(t / 5), -0.3 * np.sin(t / 7), 0.1 * t / 40], 1)
    rows = np.zeros((39, layout.DIM), np.float32)
    rows[:, V_T], rows[:, V_PREV] = v[1:], v[:-1]
    seq = PR.own_sequence(rows, np.arange(1, 40), VISION)
    cfg = PR.PredictConfig(horizons=(1, 5), variants=OE.VARIANTS)
    metrics, _, _ = PR.predict_source(NumpyModel(Spread(std)), seq, cfg, PREVIOUS, unit_norm(), None, fitted)
    model_only, _, _ = PR.predict_source(NumpyModel(Spread(std)), seq, PR.PredictConfig(horizons=(1, 5)), PREVIOUS,
                                         unit_norm())
    return metrics, model_only, fitted


@pytest.mark.parametrize("h", ["1", "5"])
def test_a_certain_model_is_kept_and_an_uncertain_one_gives_way_to_the_reference(tmp_path, h):
    certain, model_only, _ = variant_scores(1e-6, tmp_path)
    for name in ("blend_cv", "shrink_hold"):  # s -> 0: the model's own prediction
        assert certain["variants"][name]["multi_step"][h]["mse_percent"] == pytest.approx(
            certain["multi_step"][h]["mse_percent"], rel=1e-6)
    # the model's own scores are the same with the variants scored beside as without
    assert certain["multi_step"] == model_only["multi_step"] and certain["one_step"] == model_only["one_step"]
    uncertain, _, _ = variant_scores(1e3, tmp_path)
    refs = uncertain["multi_step"][h]["baselines"]
    # s -> inf: the blend is constant velocity, the shrunk displacement holds still
    assert uncertain["variants"]["blend_cv"]["multi_step"][h]["mse_percent"] == pytest.approx(
        refs["constant_velocity"]["mse_percent"], rel=1e-4)
    assert uncertain["variants"]["shrink_hold"]["multi_step"][h]["mse_percent"] == pytest.approx(
        refs["hold"]["mse_percent"], rel=1e-4)
    # the model-free reference does not depend on the model
    assert uncertain["variants"]["damped_cv"]["multi_step"][h] == {**certain["variants"]["damped_cv"]["multi_step"][h]}
    # the references beside a variant's scores are the model's
    assert uncertain["variants"]["blend_cv"]["multi_step"][h]["baselines"] == refs


def test_the_inverse_variance_weights_and_the_gain_are_the_training_pairs():
    now, before = np.zeros((1, 4)), -np.full((1, 4), 0.1)  # moving at 0.1 per step
    mean = np.full((1, 4), 0.3)
    fitted = OE.Fitted(hold_mse=np.full((2, 4), 0.04), cv_mse=np.full((2, 4), 0.01), gain=np.full((2, 4), 0.25),
                       damped_mse=np.full((2, 4), 0.02), rows=(10, 9))
    # s^2 = c^2 = 0.01: half way between the model (0.3) and constant velocity (0.1), variance halved
    pred, sd = OE.estimate("blend_cv", fitted, 1, now, before, mean, np.full((1, 4), 0.1))
    assert np.allclose(pred, 0.2) and np.allclose(sd ** 2, 0.005)
    # t^2 = 0.04, s^2 = 0.01: 0.8 of the model's displacement
    pred, sd = OE.estimate("shrink_hold", fitted, 1, now, before, mean, np.full((1, 4), 0.1))
    assert np.allclose(pred, 0.24) and np.allclose(sd ** 2, 0.008)
    pred, sd = OE.estimate("damped_cv", fitted, 2, now, before, mean, np.full((1, 4), 0.1))
    assert np.allclose(pred, 0.25 * 2 * 0.1) and np.allclose(sd ** 2, 0.02)
    with pytest.raises(ValueError, match="unknown variant"):
        OE.estimate("kalman", fitted, 1, now, before, mean, mean)


def test_the_fit_is_hold_and_constant_velocitys_errors_on_the_training_pairs(tmp_path):
    # white noise of std sigma on a nearly still line: hold errs by n_{k+1} - n_k (2 sigma^2),
    # constant velocity by n_{k+1} - 2 n_k + n_{k-1} (6 sigma^2); the least-squares gain on a
    # velocity that is all noise is -1/2 at one step (cov(n_{k+1} - n_k, n_k - n_{k-1}) = -sigma^2)
    sigma = 0.01
    write_training(tmp_path / "train.parquet", noisy_line(4000, sigma, seed=3)[0])
    fitted = OE.fit(PR.training_sequence(tmp_path / "train.parquet", VISION), 3)
    assert fitted.rows == (3998, 3997, 3996)
    assert np.allclose(fitted.hold_mse[0], 2 * sigma ** 2, rtol=0.08)
    assert np.allclose(fitted.cv_mse[0], 6 * sigma ** 2, rtol=0.08)
    assert np.allclose(fitted.gain[0], -0.5, atol=0.04)
    assert np.allclose(fitted.damped_mse[0], 1.5 * sigma ** 2, rtol=0.08)  # 2 - 1/2 of sigma^2
    # too few pairs for a horizon: not fitted there (NaN), and not scored
    write_training(tmp_path / "short.parquet", noisy_line(5, sigma, seed=3)[0])
    short = OE.fit(PR.training_sequence(tmp_path / "short.parquet", VISION), 3, tmp_path / "short.parquet")
    assert short.rows == (3, 2, 1) and np.isnan(short.cv_mse[2]).all() and np.isfinite(short.cv_mse[:2]).all()
    assert short.to_dict([3])["3"]["gain"] == dict.fromkeys(layout.VISION)
    # none at one step: an error naming the table
    write_training(tmp_path / "none.parquet", noisy_line(3, sigma, seed=3)[0])
    with pytest.raises(DataError, match="predict.variants"):
        OE.fit(PR.training_sequence(tmp_path / "none.parquet", VISION), 3, tmp_path / "none.parquet")


def test_the_stage_fits_the_variants_on_the_training_pairs_only(tmp_path):
    """The variants' parameters in prediction.json change with the training table and not with
    the sources scored (the other agents are the test)."""
    import yaml

    ckpt = tmp_path / "m.pt"
    save_checkpoint(ckpt, build_model({"name": "mvae", "activation": "elu"}, seed=0), {"seed": 0})
    rows, samples = straight_line(40)
    tables.write_complete(tmp_path / "test.parquet", rows, row_numbers=samples, sequential=True)
    Normalisation(np.zeros(layout.DIM), np.full(layout.DIM, 320.0), layout.UNITS).save(tmp_path / "norm.json")
    write_observed(tmp_path / "a.parquet", observed_frame(40, lost=(7,)))
    fast = observed_frame(40, lost=(3,))
    fast[[f"v.{c}" for c in layout.VISION]] *= 1.5
    write_observed(tmp_path / "b.parquet", fast)
    write_training(tmp_path / "t1.parquet", noisy_line(300, 0.01, seed=1)[0])
    write_training(tmp_path / "t2.parquet", noisy_line(300, 0.03, seed=2)[0])
    d = yaml.safe_load((ROOT / "params.yaml").read_text())
    d["predict"].update(horizons=[1, 5], variants=["blend_cv", "damped_cv"])
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(d))

    def run(train, other):
        out = tmp_path / f"{train}_{other}.json"
        assert main(["predict", "--params", str(tmp_path / "p.yaml"), "--model", str(ckpt), "--test",
                     str(tmp_path / "test.parquet"), "--normalisation", str(tmp_path / "norm.json"),
                     "--train", str(tmp_path / f"{train}.parquet"), "--others", str(tmp_path / f"{other}.parquet"),
                     "--frames", "", "--metrics", str(out), "--out-dir", str(tmp_path / "pred")]) == 0
        return json.loads(out.read_text())

    r1a, r1b, r2a = run("t1", "a"), run("t1", "b"), run("t2", "a")
    assert r1a["variants"]["fitted"] == r1b["variants"]["fitted"] != r2a["variants"]["fitted"]
    assert set(r1a["variants"]["fitted"]) == {"1", "5"} and r1a["variants"]["names"] == ["blend_cv", "damped_cv"]
    for res in (r1a, r1b):
        for src in (res["self"], res["others"][next(iter(res["others"]))]):
            assert set(src["variants"]) == {"blend_cv", "damped_cv"}
            v = src["variants"]["blend_cv"]
            assert set(v["multi_step"]) == {"1", "5"} and v["one_step"]["rows"] == src["one_step"]["rows"]
            assert v["one_step"]["baselines"] == src["one_step"]["baselines"]


def test_the_one_step_scores_per_kind_of_motion_split_still_from_moving_and_fast():
    # the true hand holds still for 10 samples, then moves at 2 px per step, then at 12
    n = 40
    x = np.r_[np.full(10, 100.0), 100 + 2.0 * np.arange(1, 16), 130 + 12.0 * np.arange(1, 16)]
    px = np.stack([x, np.full(n, 80.0), x, np.full(n, 80.0)], 1)
    v_true = pd.DataFrame(px, columns=[f"v_true.{c}" for c in layout.VISION], index=np.arange(n))
    norm = Normalisation(np.zeros(layout.DIM), np.full(layout.DIM, 640.0), layout.UNITS)
    v = px / 320.0 - 1.0
    rows = np.zeros((n - 1, layout.DIM), np.float32)
    rows[:, V_T], rows[:, V_PREV] = v[1:], v[:-1]
    seq = PR.own_sequence(rows, np.arange(1, n), VISION)
    metrics, one, _ = PR.predict_source(NumpyModel(ConstantVelocity()), seq, PR.PredictConfig(horizons=(1,)), PREVIOUS, norm)
    lo, half = norm.lo[V_T], norm.half_range[V_T]
    got = OE.by_motion(one, v_true, seq, lo, half)
    # starts k = 1..38: still to k = 8, k = 9 starts (still before, moving after), 10..23 move at
    # 2 px, 24..38 go on at 12 px (k = 24: 2 px before, 12 after: fast by the next step)
    assert got["still"]["rows"] == 8 and got["start_stop"]["rows"] == 1
    assert got["moving"]["rows"] == 14 and got["fast"]["rows"] == 15
    assert sum(g["share"] for g in got.values()) == pytest.approx(1.0)
    # the constant-velocity model is exact where the speed holds, and is the constant-velocity reference
    for kind in ("still", "moving"):
        assert got[kind]["mse_percent"]["model"] == pytest.approx(0.0, abs=1e-9)
        assert got[kind]["mse_percent"]["constant_velocity"] == pytest.approx(0.0, abs=1e-9)
    assert got["moving"]["true_px"] == pytest.approx(2.0)  # per eye: 2 px along x
    assert got["moving"]["cosine_median"] == pytest.approx(1.0)
    assert got["fast"]["mse_percent"]["hold"] > got["moving"]["mse_percent"]["hold"] > 0
    total = sum(g["mse_percent"]["model"] * g["rows"] for g in got.values()) / 38
    assert total == pytest.approx(metrics["one_step"]["mse_percent"], rel=1e-6)
