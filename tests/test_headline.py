"""The headline metrics: copied cells of the stages' metrics files, small, for `dvc exp show`."""

import json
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
    return {"scores": {"all": {"summary": summ}}}


def prediction():
    step = lambda x: {"mse_percent": x, "px_mean": 10 * x, "mean_to": {"mse_percent": x / 2}}
    base = {"hold": {"mse_percent": 0.4, "px_mean": 9.0}, "constant_velocity": {"mse_percent": 0.08, "px_mean": 3.0}}
    return {"self": {"one_step": {"mse_percent": 0.05, "px_mean": 6.0, "baselines": base},
                     "multi_step": {"1": step(0.05), "50": step(3.0), "100": {"rows": 0, "mse_percent": None}}},
            "others": {"piano_human": {"one_step": {"mse_percent": 0.7}}, "free_motion": {"one_step": {"mse_percent": 0.9}}}}


def imitation():
    return {"targets": {"babbling": {"model": {"mse_percent": 0.3}, "cartesian": {"mse_percent": 0.9}},
                        "piano_human": {"model": {"mse_percent": 0.2, "notes": {"recall": 2 / 3}}}}}


def tracking():
    return {"overall": {"lost_in_view": 0.001, "visible": {"median_px": 0.8, "p95_px": 2.1}}}


def leaves(d, prefix=""):
    out = {}
    for k, v in d.items():
        out.update(leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


def test_headline_copies_the_cells():
    got = leaves(H.headline(reconstruction(), prediction(), imitation(), tracking()))
    assert got["table2.complete.q"] == 0.1 and got["table2.vision_only.u"] == 2.04
    assert (got["table4.forward"], got["table4.inverse"], got["table4.imitation"]) == (1.5, 2.5, 3.5)
    assert got["table3.predict_self_1step"] == 0.05
    assert got["table3.predict_self_50steps"] == 1.5  # mean over steps 1-50, the longest horizon scored
    assert got["table3.predict_self_1step_hold"] == 0.4 and got["table3.predict_self_1step_constant_velocity"] == 0.08
    assert (got["table3.predict_piano_human_1step"], got["table3.predict_free_motion_1step"]) == (0.7, 0.9)
    assert (got["table3.imitate_babbling"], got["table3.imitate_babbling_cartesian"]) == (0.3, 0.9)
    assert got["table3.imitate_piano_keys_recall"] == 0.6667
    assert (got["tracking.median_px"], got["tracking.p95_px"]) == (0.8, 2.1)
    assert 20 <= len(got) <= 60  # tens of columns, not hundreds
    assert all(v is None or isinstance(v, float) for v in got.values())
    only = H.headline(rec=reconstruction())
    assert set(only) == {"table2", "table4"}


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
    assert json.loads((tmp_path / "m" / "headline.json").read_text())["table4"]["imitation"] == 3.5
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
    assert out["table2"]["complete"]["q"] == 0.2 and out["table3"]["imitate_babbling"] == 0.4
    assert out["range"]["table2"]["complete"]["q"] == {"min": 0.1, "max": 0.3}
    assert out["range"]["table3"]["imitate_babbling"] == {"min": 0.3, "max": 0.9}
    assert "v" not in out["range"]["table2"]["complete"]  # one value: no range
    assert "range" not in H.headline({"scores": {"all": {"summary": rec["scores"]["all"]["summary"]}}})
