"""The report stage on small inputs made by the real stages (evaluate, predict, compare,
summarise): every figure and table the page links exists, numbers come from the files, and a
missing input leaves its section "not available" instead of failing."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from pipeline.cli import main
from pipeline.errors import ParamError
from pipeline.report.config import from_params
from tests.report.conftest import imitation_tables, write

FIGURES = ("reconstruction", "prediction_one_step", "prediction_multi_step", "prediction_others", "imitation_image",
           "imitation_profiles", "comparison", "training", "babbling")
VERDICT = re.compile(r"(at or below|above) the paper's")


def babbling_frames(first: int = 90, n: int = 30, cycle: int = 6):
    """A frames table around the fixture's test samples (100-111): a babbling cycle every
    ``cycle`` samples, the hand lost at one sample."""
    import numpy as np
    import pandas as pd

    from pipeline.dataset import frames as frames_table

    sample = np.arange(first, first + n)
    d = {"sample": sample, "cycle": sample // cycle}
    for f, (lo, hi) in {"q": (-30, 40), "v": (50, 250), "u": (-10, 10)}.items():
        for i, c in enumerate(frames_table.columns(f)):
            d[c] = lo + (hi - lo) * (0.5 + 0.4 * np.sin(sample / 3 + i))
    d["v.x_L"][5] = np.nan
    d["p.touch"] = (sample % 7 == 0).astype(np.int64)
    d["s.sound"] = np.where(sample % 9 == 0, 64, -1).astype(np.int64)
    return pd.DataFrame(d)


def study_metrics(validation: bool = False, seeds: int = 10) -> dict:
    """The real-data study's metrics.json in its contract's shape: ten seeds per cell."""
    import numpy as np

    from pipeline.metrics import SCORES, summarise

    rng = np.random.default_rng(5)

    def block(rows, scale):
        per = {s.name: list(s.paper * scale * (1 + 0.05 * rng.standard_normal(seeds))) for s in SCORES}
        return {"rows": rows, "summary": {k: summarise(v) for k, v in per.items()}, "per_seed": per}

    out = {"seeds": list(range(seeds)), "scores": {"rows_100_1099": block(1000, 0.9), "all": block(1487, 1.1)}}
    if validation:
        out["scores"] = {"validation": block(1845, 0.8)}
        out["validation"] = {
            "protocol": "5 folds of whole fragments", "mean": {s.name: s.paper * 0.8 for s in SCORES},
            "spread": {s.name: 0.01 for s in SCORES}, "worst_margin": {"cell": "reconstruction_partial.p", "ratio": 0.93},
            "folds": [{"fold": k, "rows": 369, "seeds": [0, 1], "summary": block(369, 0.8)["summary"]} for k in range(5)]}
    return out


def tracking_metrics() -> dict:
    eye = lambda m: {"lost_in_view": 0.0, "frames_in_view": 8, "visible": {"median_px": m, "p95_px": 2 * m, "max_px": 3 * m},
                     "mesh_centroid": {"median_px": 4.0}}
    return {"left": eye(0.25), "right": eye(0.5), "overall": eye(0.375), "frames": 8, "frames_per_second": 100.0,
            "redetections": {"left": 1, "right": 0}, "meets_targets": True,
            "targets": {"median_px": 1.5, "p95_px": 4.0, "lost_in_view": 0.02, "reference": "visible"}}


def imitation_metrics() -> dict:
    notes = {"demonstrated": [60, 62], "played": [60], "matched": 1, "precision": 1.0, "recall": 0.5}
    gt = lambda mse, px: {"mse_percent": mse, "px_mean": px, "px_rmse": px * 2 ** 0.5}
    return {"seeds": [0, 1, 2],
            "targets": {"babbling": {"model": {"mse_percent": 0.321, "px_mean": 5.43, "steps": 8, "steps_run": 8,
                                               "px_rmse": 5.43 * 2 ** 0.5, "vs_ground_truth": gt(0.4, 6.0)},
                                     "cartesian": {"mse_percent": 0.987, "px_mean": 9.01, "steps": 7, "steps_run": 8,
                                                   "px_rmse": 9.01 * 2 ** 0.5, "vs_ground_truth": gt(1.1, 9.9),
                                                   "skipped": [{"target": "babbling_0", "step": 3,
                                                                "reason": "out of reach"}]},
                                     "cartesian_calibrated": {"mse_percent": 0.15, "px_mean": 3.0, "steps": 8,
                                                              "px_rmse": 3.0 * 2 ** 0.5, "vs_ground_truth": gt(0.12, 2.5)},
                                     "cartesian_hand_centre": {"mse_percent": 0.111, "px_mean": 2.22, "steps": 8,
                                                               "px_rmse": 2.22 * 2 ** 0.5,
                                                               "vs_ground_truth": gt(0.05, 1.5)}},
                        "piano_human": {"model": {"mse_percent": 0.2, "px_mean": 4.0, "steps": 4, "notes": notes}}},
            "paper": {"babbling": {"model": 0.48, "cartesian": 1.07}, "piano_human": {"model": 0.13}}}


@pytest.fixture(scope="module")
def inputs(small, tmp_path_factory):
    d = tmp_path_factory.mktemp("report_inputs")
    p = {"metrics": d / "metrics", "tables": d / "tables", "pred": d / "predictions", "im": d / "imitation"}
    for x in p.values():
        x.mkdir()
    import yaml

    prm = yaml.safe_load(Path(small["params"]).read_text())
    prm["predict"] = {**prm.get("predict", {}), "horizons": [1, 2, 4],  # reachable on 12 rows
                      "calibrate": False, "variants": []}  # no training table here (tests/evaluation/test_predict.py checks them)
    prm["report"] = {**prm.get("report", {}), "dpi": 40}  # small figures: fast
    (d / "params.yaml").write_text(yaml.safe_dump(prm))
    base = ["--params", str(d / "params.yaml")]
    assert main(["evaluate", *base, "--test", str(small["test"]), "--models", str(small["model"]),
                 "--normalisation", str(small["norm"]), "--metrics", str(p["metrics"] / "reconstruction.json"),
                 "--table", str(p["tables"] / "reconstruction.md")]) == 0
    assert main(["predict", *base, "--model", str(small["model"]), "--test", str(small["test"]),
                 "--normalisation", str(small["norm"]), "--out-dir", str(p["pred"]), "--frames", "", "--train", "",
                 "--others", "--metrics", str(p["metrics"] / "prediction.json")]) == 0
    # an other agent: predict's own output for self, copied under another source name (the
    # observed tables' schema belongs to the observe stage)
    import pandas as pd

    from pipeline.dataset.tables import read_table, write_table

    for name in ("one_step", "multi_step"):
        path = p["pred"] / f"{name}.parquet"
        df, meta = read_table(path, ["source"], name)
        full = pd.read_parquet(path)
        write_table(path, pd.concat([full, full.assign(source="piano_human")], ignore_index=True), meta)
    pm = json.loads((p["metrics"] / "prediction.json").read_text())
    pm["others"] = {"piano_human": {"one_step": pm["self"]["one_step"]}}
    (p["metrics"] / "prediction.json").write_text(json.dumps(pm))
    assert main(["compare", "--model", f"mvae={p['metrics'] / 'reconstruction.json'}",
                 "--model", f"vae={p['metrics'] / 'reconstruction.json'}", "--out", str(p["tables"] / "comparison.md"),
                 "--json", str(p["metrics"] / "comparison.json"), "--chart", str(p["tables"] / "comparison.svg")]) == 0
    (p["metrics"] / "tracking.json").write_text(json.dumps(tracking_metrics()))
    (p["metrics"] / "tracking_piano_human.json").write_text(json.dumps({**tracking_metrics(), "agent": "piano_human"}))
    (p["metrics"] / "imitation.json").write_text(json.dumps(imitation_metrics()))
    traj, notes = imitation_tables()
    write(p["im"] / "trajectories.parquet", traj)
    write(p["im"] / "notes.parquet", notes)
    write(d / "frames.parquet", babbling_frames())
    assert main(["summarise", "--reconstruction", str(p["metrics"] / "reconstruction.json"),
                 "--prediction", str(p["metrics"] / "prediction.json"), "--imitation", str(p["metrics"] / "imitation.json"),
                 "--babbling", "", "--table", str(p["tables"] / "summary.md"),
                 "--json", str(p["metrics"] / "summary.json")]) == 0
    study = d / "study" / "reports"
    study.mkdir(parents=True)
    (study / "metrics.json").write_text(json.dumps(study_metrics()))
    (study / "vae.json").write_text(json.dumps(study_metrics()))
    assert main(["compare", "--model", f"mvae={study / 'metrics.json'}", "--model", f"ffnets={study / 'vae.json'}",
                 "--rows", "rows_100_1099", "--out", str(study / "comparison.md"), "--json", str(study / "comparison.json"),
                 "--chart", ""]) == 0
    live = d / "dvclive" / "plots" / "metrics"
    for sub, name in (("train", "loss"), ("train", "recon"), ("heldout", "forward_model"), ("heldout", "imitation")):
        (live / sub).mkdir(parents=True, exist_ok=True)
        (live / sub / f"{name}.tsv").write_text(f"step\t{name}\n0\t2.0\n1\t1.0\n2\t0.5\n")
    args = [*base, "--test", str(small["test"]), "--model", str(small["model"]), "--normalisation", str(small["norm"]),
            "--reconstruction", str(p["metrics"] / "reconstruction.json"),
            "--comparison", str(p["metrics"] / "comparison.json"), "--tracking", str(p["metrics"] / "tracking.json"),
            "--tracking-others", str(p["metrics"] / "tracking_piano_human.json"),
            "--prediction", str(p["metrics"] / "prediction.json"), "--one-step", str(p["pred"] / "one_step.parquet"),
            "--multi-step", str(p["pred"] / "multi_step.parquet"), "--imitation", str(p["metrics"] / "imitation.json"),
            "--trajectories", str(p["im"] / "trajectories.parquet"), "--dvclive", str(d / "dvclive"),
            "--recordings", str(d / "recordings"), "--summary", str(p["metrics"] / "summary.json"),
            "--frames", str(d / "frames.parquet"), "--notes", str(p["im"] / "notes.parquet"),
            "--observed", str(d / "none.parquet"), "--babbling", str(d / "no_babbling.json"),
            "--comparison-params", str(d / "no_params"), "--study-metrics", str(study / "metrics.json"),
            "--study-comparison", str(study / "comparison.json")]
    return {"dir": d, "paths": p, "args": args}


def linked(page: Path) -> list[Path]:
    return [page.parent / m for m in re.findall(r"\]\(([^)#\s]+)\)", page.read_text())]


def opt(args, key, value):
    args = list(args)
    args[args.index(key) + 1] = value
    return args


@pytest.fixture(scope="module")
def built(inputs):
    d = inputs["dir"]
    page = d / "out" / "README.md"
    assert main(["report", *inputs["args"], "--out", str(page), "--figures", str(d / "out" / "figures")]) == 0
    return page


def test_the_page_links_every_figure_and_table_and_they_exist(inputs, built):
    links = linked(built)
    assert links and all(p.exists() for p in links), [p for p in links if not p.exists()]
    names = {p.resolve() for p in links}
    for name in FIGURES:
        png = built.parent / "figures" / f"{name}.png"
        assert png.resolve() in names
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for table in ("reconstruction.json", "comparison.json", "summary.json", "prediction.json", "imitation.json"):
        assert (inputs["paths"]["metrics"] / table).resolve() in names
    assert (inputs["paths"]["metrics"] / "tracking.json").resolve() in names
    assert (inputs["paths"]["metrics"] / "tracking_piano_human.json").resolve() in names
    assert "not available" not in built.read_text().split("## Recordings")[0]


def test_numbers_on_the_page_are_read_from_the_metrics(inputs, built):
    text = built.read_text()
    pred = json.loads((inputs["paths"]["metrics"] / "prediction.json").read_text())
    o1 = pred["self"]["one_step"]
    assert f"| self | 1 | {o1['mse_percent']:.3f} % ({o1['px_rmse']:.2f} px) |" in text  # px RMSE per image axis
    po = pred["others"]["piano_human"]["one_step"]
    assert f"| piano_human | 1 | {po['mse_percent']:.3f} % ({po['px_rmse']:.2f} px) |" in text
    rec = json.loads((inputs["paths"]["metrics"] / "reconstruction.json").read_text())
    q = rec["scores"]["all"]["summary"]["reconstruction_complete.q"]["median"]
    assert f"| complete | q | q | {q:.2f} (1 seed) | 0.46 [0.45; 0.48] |" in text
    rmse = rec["scores"]["all"]["physical"]["complete.q"]["rmse"]
    assert f"| {rmse:.2f} deg | ≈ 1.29 deg |" in text  # RMSE beside the paper's RMS error, not the MAE
    imitation = text.split("## Imitation")[1].split("\n## ")[0]
    # px RMSE per image axis: imitate's px_rmse (per eye) / sqrt(2)
    assert "| babbling | Cartesian (end-effector) | 0.987 % (9.01 px) | 1.100 % (9.90 px) | 7 of 8 |" in imitation
    assert "| babbling | model (MVAE loop) | 0.321 % (5.43 px) | 0.400 % (6.00 px) | 8 of 8 |" in imitation
    assert "| babbling | oracle: Cartesian on the hand centre | 0.111 % (2.22 px) |" in imitation
    # a controller the page does not know is shown under its own name, with both scores
    assert "| babbling | cartesian_calibrated | 0.150 % (3.00 px) | 0.120 % (2.50 px) | 8 |" in imitation
    assert "Cartesian (end-effector) on 7 of 8 steps (the first repetition's skips: 1 out of reach)" in imitation
    assert "one repetition per seed (3, each with its own tracker-noise stream) of a melody of 2 notes on 2 keys" \
           in imitation
    assert "the paper's 1.07 % is the iCub's built-in Cartesian controller" in imitation
    assert "the paper's baseline, the Cartesian controller" not in imitation  # ours, not the paper's
    assert "| left | 8 | 0.0 % | 0.25 | 0.50 | 4.00 |" in text
    # a headline reference named in the tracking file is the one the page leads with
    assert "headline reference `visible`" in text
    assert "\n# " not in text.split("\n", 1)[1]


def test_no_verdict_on_simulated_mse_without_a_scale_check(inputs, built, tmp_path):
    """Without babbling.json no simulated MSE% is judged; with it, only the modalities whose
    scale is within tolerance are, and every verdict names its reference and its check."""
    text = built.read_text()
    simulated = text.split("## Simulated data")[1]
    assert not VERDICT.search(simulated), VERDICT.findall(simulated)
    assert "different scale (image-axis range: not checked)" in simulated
    real = text.split("## Simulated data")[0].split("## The real iCub data")[1]
    for line in real.splitlines():  # the authors' own data: judged, and says why that is like for like
        if VERDICT.search(line):
            assert "like for like" in line, line
    babbling = tmp_path / "babbling.json"
    babbling.write_text(json.dumps({"statistics": {
        "range/image_axis": {"ours": 90.0, "robot": 83.0, "within_tolerance": True},
        "range/joint": {"ours": 50.0, "robot": 19.0, "within_tolerance": False},
        "autocorrelation/lag1/u": {"ours": 0.95, "robot": 0.951, "within_tolerance": True}}}))
    page = tmp_path / "README.md"
    assert main(["report", *opt(inputs["args"], "--babbling", str(babbling)), "--out", str(page),
                 "--figures", str(tmp_path / "f")]) == 0
    text = page.read_text()
    text = text.split("## Simulated data")[1]
    verdicts = [line for line in text.splitlines() if VERDICT.search(line)]
    assert verdicts, "vision is within tolerance: its cells are judged"
    for line in verdicts:
        for cell in line.split(" | "):
            if VERDICT.search(cell):
                assert "scale check: image-axis range: within tolerance" in cell and "Table" in cell, cell
    assert "| complete | q |" in text and "different scale (joint range: out of tolerance)" in text
    assert "forward model (prediction of the sensory state)" in text  # scored on q too: not judged
    forward = next(line for line in text.splitlines() if "| forward model (prediction" in line)
    assert not VERDICT.search(forward)


def test_every_prediction_row_has_its_baselines(built):
    text = built.read_text().split("## Prediction")[1].split("\n## ")[0]
    rows = [line for line in text.splitlines() if re.match(r"\| (self|piano_human) \| \d+ \|", line)]
    assert len(rows) == 4  # self at horizons 1, 2, 4 and the other agent's one step
    for line in rows:
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert re.fullmatch(r"\d+\.\d{3} % \(\d+\.\d{2} px\)", cells[3]), line  # hold still
        assert re.fullmatch(r"\d+\.\d{3} % \(\d+\.\d{2} px\)", cells[4]), line  # constant velocity
        assert "loses to" in cells[5] or "beats" in cells[5], line


def test_a_row_where_the_model_loses_says_so():
    from pipeline.report.page import prediction_table

    step = lambda x, hold, cv: {"mse_percent": x, "px_rmse": 10 * x, "std_px_mean": 1.0, "mean_to": {"mse_percent": x},
                                "baselines": {"hold": {"mse_percent": hold, "px_rmse": 10 * hold},
                                              "constant_velocity": {"mse_percent": cv, "px_rmse": 10 * cv}}}
    m = {"self": {"one_step": step(0.05, 0.08, 0.025), "multi_step": {"1": step(0.05, 0.08, 0.025),
                                                                      "50": step(13.6, 9.1, 40.0)}},
         "others": {"free_motion": {"one_step": step(0.7, 0.05, 0.001)}},
         "paper": {"self": {"one_step": 0.21, "multi_step_50": 0.42}, "others": {"free_motion": 0.69}}}
    text = "\n".join(prediction_table(m, "prediction.json"))
    assert "| self | 1 | 0.050 % (0.50 px) | 0.080 % (0.80 px) | 0.025 % (0.25 px) | **loses to constant velocity**; " \
           "beats hold still |" in text
    assert "| self | 50 | 13.600 % (136.00 px) | 9.100 % (91.00 px) | 40.000 % (400.00 px) | **loses to hold still**; " \
           "beats constant velocity |" in text
    assert "| free_motion | 1 | 0.700 % (7.00 px) | 0.050 % (0.50 px) | 0.001 % (0.01 px) | " \
           "**loses to hold still, constant velocity** |" in text
    # no baselines in the file: the row says so instead of leaving them out
    del m["others"]["free_motion"]["one_step"]["baselines"]
    text = "\n".join(prediction_table(m, "prediction.json"))
    assert "| free_motion | 1 | 0.700 % (7.00 px) | not in the metrics file | not in the metrics file |" in text


def test_missing_inputs_leave_sections_not_available(inputs, tmp_path):
    args = opt(inputs["args"], "--prediction", str(tmp_path / "none.json"))
    args = opt(args, "--one-step", str(tmp_path / "none.parquet"))
    args = opt(args, "--multi-step", str(tmp_path / "none2.parquet"))
    args = opt(args, "--imitation", str(tmp_path / "none3.json"))
    args = opt(args, "--trajectories", str(tmp_path / "none4.parquet"))
    args = opt(args, "--comparison", str(tmp_path / "none5.json"))
    args = opt(args, "--tracking-others", str(tmp_path / "tracking_free_motion.json"))
    page = tmp_path / "README.md"
    assert main(["report", *args, "--out", str(page), "--figures", str(tmp_path / "figures")]) == 0
    text = page.read_text()
    assert "*Prediction scores: not available: " in text and "none.json` does not exist" in text
    assert "*Imitation figures: not available: " in text
    assert "*Comparison: not available: " in text
    assert "*Tracking of free_motion: not available: " in text
    assert not (tmp_path / "figures" / "prediction_one_step.png").exists()
    assert all(p.exists() for p in linked(page))


def test_a_bad_input_file_is_an_error_not_a_missing_section(inputs, tmp_path):
    bad = tmp_path / "prediction.json"
    bad.write_text("{not json")
    args = opt(inputs["args"], "--prediction", str(bad))
    assert main(["report", *args, "--out", str(tmp_path / "README.md"), "--figures", str(tmp_path / "f")]) == 2
    assert not (tmp_path / "README.md").exists()


def test_report_params_are_checked():
    cases = {"complete": {"present": ["q_t"]}, "vision_only": {"present": ["v_t"]}}
    assert from_params({"cases": cases}).tracking_samples == 200
    with pytest.raises(ParamError, match="report.reconstruction_cases"):
        from_params({"cases": cases, "report": {"reconstruction_cases": ["nope"]}})
    with pytest.raises(ParamError, match="report.colour"):
        from_params({"cases": cases, "report": {"colour": "red"}})
    with pytest.raises(ParamError, match="report.figure_rows"):
        from_params({"cases": cases, "report": {"figure_rows": [5, 2]}})


def test_the_page_without_the_study_and_with_its_validation_only(inputs, tmp_path):
    page = tmp_path / "README.md"
    args = opt(inputs["args"], "--study-metrics", str(tmp_path / "none.json"))
    assert main(["report", *args, "--out", str(page), "--figures", str(tmp_path / "f")]) == 0
    text = page.read_text()
    assert "*The real-data study: not available: " in text and "dvc repro studies/icub2019/dvc.yaml" in text
    m = study_metrics(validation=True)
    (tmp_path / "study.json").write_text(json.dumps(m))
    args = opt(inputs["args"], "--study-metrics", str(tmp_path / "study.json"))
    assert main(["report", *args, "--out", str(page), "--figures", str(tmp_path / "f")]) == 0
    text = page.read_text().split("## Simulated data")[0]
    assert "Validation protocol: 5 folds of whole fragments." in text and "| spread over folds |" in text


def test_the_others_note_says_why_the_model_loses_and_shows_the_variant():
    from pipeline.report.page import others_note

    def step(x, hold, cv):
        return {"mse_percent": x, "baselines": {"hold": {"mse_percent": hold}, "constant_velocity": {"mse_percent": cv}}}

    others = {"piano_human": {"one_step": step(0.32, 0.25, 0.26),
                              "multi_step": {"5": step(2.6, 2.8, 3.1), "10": step(6.0, 5.0, 9.0)},
                              "variants": {"blend_cv": {"one_step": {"mse_percent": 0.23}},
                                           "damped_cv": {"one_step": {"mse_percent": 0.19}}}}}
    text = others_note(others)
    assert "piano_human: the model 0.320 against hold 0.250, the variant blend_cv 0.230, the model-free damped " \
           "constant velocity 0.190; at 5 steps the model beats both baselines" in text
    assert "Where the default model loses" in text and "Why the default cannot" in text
    # a model that beats both says so without the explanation
    others["piano_human"]["one_step"] = step(0.2, 0.25, 0.26)
    assert "loses" not in others_note(others) and others_note(others).startswith("**Others, one step ahead**")
    assert others_note({}) == ""


def test_the_tracking_caveats_name_the_ground_truth_fit_the_noise_and_the_papers_point():
    from pipeline.report.page import tracking_caveats

    m = {"headline": "mesh_centroid", "overall": {"mesh_centroid": {"median_px": 1.42, "feature_mean": {"median_px": 20.4}}},
         "centre_model": {"applied": True, "label": "the hand's true projection", "left": {"fit_residual_median_px": 0.062},
                          "right": {"fit_residual_median_px": 0.046}}}
    text = " ".join(tracking_caveats(m, "tracking.json", {"tracker_noise": {"px": 1.2, "seed": 0}}))
    assert "fitted to the hand's true projection: a reference no robot has" in text
    assert "left 0.06, right 0.05 px" in text and "white noise of 1.20 px per image axis" in text
    assert "headline's 1.42 px is mostly that noise" in text and "20.40 px (median)" in text
    # no noise in the frames' info: no noise claim
    assert "noise" not in " ".join(tracking_caveats(m, "tracking.json", None)).replace("noise_px", "")
    assert tracking_caveats({"headline": "mesh_centroid", "overall": {}}, "t", None) == []


def test_the_twin_table_says_when_the_exact_projection_is_out_of_tolerance():
    from pipeline.report.stage import twin_table

    stat = {"value": 0.2, "authors": 0.19, "accepted": [0.114, 0.266], "in_tolerance": True, "tolerance": {"kind": "rel", "size": 0.4},
            "source": "s", "tuned_by": "track.noise_px"}
    b = {"statistics": {"constant_velocity_mse_percent.v": stat}, "out_of_tolerance": [],
         "exact_projection": {"constant_velocity_mse_percent.v": {**stat, "value": 0.016, "in_tolerance": False}}}
    text = twin_table(b, "babbling.json")
    assert "`constant_velocity_mse_percent.v` is 0.016 (accepted 0.114-0.266): out of tolerance" in text
    assert "White noise is injected" in text
    del b["exact_projection"]
    assert "White noise" not in twin_table(b, "babbling.json")


def test_the_first_section_is_the_like_for_like_result_on_the_real_data(built):
    headings = [line for line in built.read_text().splitlines() if line.startswith("## ") and line != "## Contents"]
    assert headings[0].startswith("## The real iCub data"), headings[:3]
