"""The headline metrics: copied cells of the stages' metrics files, small, for `dvc exp show`."""

import json
import re
import subprocess
from pathlib import Path

import pytest
import yaml

from pipeline import headline as H
from pipeline.cli import main
from pipeline.errors import DataError

ROOT = Path(__file__).resolve().parents[1]


def reconstruction():
    summ = {f"reconstruction_{c}.{m}": {"median": v + i / 100, "q1": 0, "q3": 1, "n": 3}
            for c, v in (("complete", 0.1), ("partial", 2.0)) for i, m in enumerate("qvpsu")}
    summ.update({"forward_model": {"median": 1.5}, "inverse_model": {"median": 2.5}, "imitation": {"median": 3.5}})
    return {"scores": {"all": {"rows": 800, "summary": summ}}}


def prediction():
    step = lambda x: {"mse_percent": x, "px_mean": 10 * x, "mean_to": {"mse_percent": x / 2}}
    base = {"hold": {"mse_percent": 0.4, "px_mean": 9.0}, "constant_velocity": {"mse_percent": 0.08, "px_mean": 3.0}}
    return {"self": {"one_step": {"mse_percent": 0.05, "px_mean": 6.0, "px_rmse": 4.0, "baselines": base},
                     "multi_step": {"1": step(0.05), "50": step(3.0), "100": {"rows": 0, "mse_percent": None}}},
            "others": {"piano_human": {"one_step": {"mse_percent": 0.7}}, "free_motion": {"one_step": {"mse_percent": 0.9}}}}


def imitation():
    return {"targets": {"babbling": {"model": {"mse_percent": 0.3}, "cartesian": {"mse_percent": 0.9},
                                     "memory": {"mse_percent": 0.25}},
                        "piano_human": {"model": {"mse_percent": 0.2, "notes": {"recall": 2 / 3, "precision": 0.8}},
                                        "memory": {"mse_percent": 0.1, "notes": {"recall": 1.0, "precision": 1.0}}}}}


def tracking():
    return {"overall": {"lost_in_view": 0.001, "visible": {"median_px": 0.8, "p95_px": 2.1}}}


def leaves(d, prefix=""):
    out = {}
    for k, v in d.items():
        out.update(leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


def test_headline_copies_the_cells():
    got = leaves(H.headline(reconstruction(), prediction(), imitation(), tracking()))
    assert got["cells.reconstruction_complete.q"] == 0.1 and got["cells.reconstruction_partial.u"] == 2.04
    assert (got["cells.forward_model"], got["cells.inverse_model"], got["cells.imitation"]) == (1.5, 2.5, 3.5)
    assert got["prediction_one_step.model"] == 0.05
    assert got["prediction_one_step.model_rmse_per_image_axis_px_lower_better"] == 4.0
    assert got["prediction_multi_step.model_mean_over_steps_1_to_50"] == 1.5  # the longest horizon scored
    assert got["prediction_one_step.hold"] == 0.4 and got["prediction_one_step.constant_velocity"] == 0.08
    assert (got["prediction_others.piano_human.model"], got["prediction_others.free_motion.model"]) == (0.7, 0.9)
    assert (got["closed_loop.babbling.model"], got["closed_loop.babbling.cartesian"]) == (0.3, 0.9)
    assert got["closed_loop.piano.model"] == 0.2 and got["closed_loop.piano.keys_recall_share_higher_better"] == 0.6667
    assert got["closed_loop.piano.keys_precision_share_higher_better"] == 0.8  # the model's keys, not the memory's
    assert (got["closed_loop.babbling.memory"], got["closed_loop.piano.memory"]) == (0.25, 0.1)  # the model-free reference
    assert (got["tracking.median_px_lower_better"], got["tracking.p95_px_lower_better"]) == (0.8, 2.1)
    assert got["tracking.lost_in_view_share_lower_better"] == 0.001
    assert got["protocol"] == "simulated test split, rows scored: all (800 rows)"
    assert 20 <= len(got) <= 60  # tens of columns, not hundreds
    assert all(v is None or isinstance(v, float) for k, v in got.items() if k != "protocol")
    only = H.headline(rec=reconstruction())
    assert set(only) == {"protocol", "cells"}


def test_one_cell_has_one_name_in_the_main_pipeline_and_the_real_data_study():
    """The study's headline names (its owners' scorer reads them) are the main pipeline's: the
    same cells under the same keys, and every other key says its unit and direction."""
    study = json.loads((ROOT / "studies" / "icub2019" / "metrics.json").read_text())
    main_ = H.headline(reconstruction(), prediction(), imitation(), tracking())
    assert set(main_["cells"]) == set(study["cells"])
    assert set(study["prediction_one_step"]) <= set(main_["prediction_one_step"])
    for key, value in leaves({k: v for k, v in main_.items() if k != "range"}).items():
        group, _, name = key.partition(".")
        mse = group in ("cells", "prediction_multi_step", "prediction_others", "closed_loop") or (
            group == "prediction_one_step" and name in ("model", "hold", "constant_velocity"))
        assert key == "protocol" or mse and "_px" not in name and "share" not in name or \
            re.search(r"_(px|share)_(lower|higher)_better$", key), key


def test_the_headline_scores_the_row_set_the_file_names():
    doc = reconstruction()
    window = json.loads(json.dumps(doc["scores"]["all"]))
    window["summary"]["forward_model"]["median"] = 9.5
    window["rows"] = 700
    doc["scores"]["rows_100_799"] = window
    assert H.headline(rec=doc)["cells"]["forward_model"] == 1.5  # no `scored`: all
    doc["scored"] = "rows_100_799"
    got = H.headline(rec=doc)
    assert got["cells"]["forward_model"] == 9.5 and got["protocol"].endswith("rows_100_799 (700 rows)")
    doc["scored"] = "rows_0_9"
    with pytest.raises(DataError, match="scored"):
        H.headline(rec=doc, sources=("r.json", "", "", ""))


def test_a_missing_field_is_named(tmp_path, capsys):
    doc = reconstruction()
    del doc["scores"]["all"]["summary"]["inverse_model"]
    with pytest.raises(DataError, match="inverse_model"):
        H.headline(rec=doc, sources=("r.json", "", "", ""))
    files = {}
    for name, make in (("r", reconstruction), ("p", prediction), ("i", imitation), ("t", tracking)):
        files[name] = tmp_path / f"{name}.json"
        files[name].write_text(json.dumps(make()))
    args = ["headline", "--reconstruction", str(files["r"]), "--prediction", str(files["p"]),
            "--imitation", str(files["i"]), "--tracking", str(files["t"]),
            "--out", str(tmp_path / "m" / "headline.json"), "--environment", str(tmp_path / "m" / "env.json")]
    assert main(args) == 0
    assert json.loads((tmp_path / "m" / "headline.json").read_text())["cells"]["imitation"] == 3.5
    env = json.loads((tmp_path / "m" / "env.json").read_text())
    assert env["python"].startswith("3.") and env["numpy"][0].isdigit()
    files["t"].write_text("{}")
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "t.json" in err and "overall" in err


def test_the_main_pipeline_keeps_its_headline_in_git():
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    metrics = [m for s in stages.values() for m in s.get("metrics", [])]
    assert metrics == [{"metrics/headline.json": {"cache": False}}]  # the diagnostics are plain outputs
    ignored = subprocess.run(["git", "check-ignore", "-q", "metrics/headline.json"], cwd=ROOT)
    assert ignored.returncode == 1, "metrics/headline.json is git-ignored: experiments would not keep it"


def test_the_values_are_medians_and_their_range_over_seeds_is_beside():
    from pipeline import headline as H

    per = {"reconstruction_complete.q": [0.1, 0.3, 0.2]}
    rec = {"scores": {"all": {"summary": {n: {"median": 0.2} for n in
                                          [f"reconstruction_{t}.{m}" for t in ("complete", "partial")
                                           for m in ("q", "v", "p", "s", "u")]
                                          + ["forward_model", "inverse_model", "imitation"]},
                              "per_seed": per}}}
    imi = {"targets": {"babbling": {"model": {"mse_percent": 0.4}}},
           "spread": {"targets": {"babbling": {"model": {"mse_percent": {"median": 0.4, "min": 0.3, "max": 0.9, "n": 3}}}}}}
    out = H.headline(rec, None, imi)
    assert out["cells"]["reconstruction_complete.q"] == 0.2 and out["closed_loop"]["babbling"]["model"] == 0.4
    assert out["range"]["cells"]["reconstruction_complete.q"] == {"min": 0.1, "max": 0.3}
    assert out["range"]["closed_loop"]["babbling"]["model"] == {"min": 0.3, "max": 0.9}
    assert "reconstruction_complete.v" not in out["range"]["cells"]  # one value: no range
    assert "range" not in H.headline({"scores": {"all": {"summary": rec["scores"]["all"]["summary"]}}})
