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
           "imitation_profiles", "comparison", "training")


def tracking_metrics() -> dict:
    eye = lambda m: {"lost_in_view": 0.0, "frames_in_view": 8, "visible": {"median_px": m, "p95_px": 2 * m, "max_px": 3 * m},
                     "mesh_centroid": {"median_px": 4.0}}
    return {"left": eye(0.25), "right": eye(0.5), "overall": eye(0.375), "frames": 8, "frames_per_second": 100.0,
            "redetections": {"left": 1, "right": 0}, "meets_targets": True,
            "targets": {"median_px": 1.5, "p95_px": 4.0, "lost_in_view": 0.02, "reference": "visible"}}


def imitation_metrics() -> dict:
    notes = {"demonstrated": [60, 62], "played": [60], "matched": 1, "precision": 1.0, "recall": 0.5}
    return {"targets": {"babbling": {"model": {"mse_percent": 0.321, "px_mean": 5.43, "steps": 8},
                                     "cartesian": {"mse_percent": 0.987, "px_mean": 9.01, "steps": 8},
                                     "cartesian_hand_centre": {"mse_percent": 0.111, "px_mean": 2.22, "steps": 8}},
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
    prm["predict"] = {**prm.get("predict", {}), "horizons": [1, 2, 4]}  # reachable on 12 rows
    prm["report"] = {**prm.get("report", {}), "dpi": 40}  # small figures: fast
    (d / "params.yaml").write_text(yaml.safe_dump(prm))
    base = ["--params", str(d / "params.yaml")]
    assert main(["evaluate", *base, "--test", str(small["test"]), "--models", str(small["model"]),
                 "--normalisation", str(small["norm"]), "--metrics", str(p["metrics"] / "reconstruction.json"),
                 "--table", str(p["tables"] / "reconstruction.md")]) == 0
    assert main(["predict", *base, "--model", str(small["model"]), "--test", str(small["test"]),
                 "--normalisation", str(small["norm"]), "--out-dir", str(p["pred"]),
                 "--metrics", str(p["metrics"] / "prediction.json")]) == 0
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
    traj, _ = imitation_tables()
    write(p["im"] / "trajectories.parquet", traj)
    assert main(["summarise", "--reconstruction", str(p["metrics"] / "reconstruction.json"),
                 "--prediction", str(p["metrics"] / "prediction.json"), "--imitation", str(p["metrics"] / "imitation.json"),
                 "--table", str(p["tables"] / "summary.md"), "--json", str(p["metrics"] / "summary.json")]) == 0
    live = d / "dvclive" / "plots" / "metrics"
    for sub, name in (("train", "loss"), ("train", "recon"), ("heldout", "forward_model"), ("heldout", "imitation")):
        (live / sub).mkdir(parents=True, exist_ok=True)
        (live / sub / f"{name}.tsv").write_text(f"step\t{name}\n0\t2.0\n1\t1.0\n2\t0.5\n")
    args = [*base, "--test", str(small["test"]), "--model", str(small["model"]), "--normalisation", str(small["norm"]),
            "--reconstruction", str(p["metrics"] / "reconstruction.json"),
            "--reconstruction-table", str(p["tables"] / "reconstruction.md"),
            "--summary-table", str(p["tables"] / "summary.md"), "--comparison-table", str(p["tables"] / "comparison.md"),
            "--comparison", str(p["metrics"] / "comparison.json"), "--tracking", str(p["metrics"] / "tracking.json"),
            "--tracking-others", str(p["metrics"] / "tracking_piano_human.json"),
            "--prediction", str(p["metrics"] / "prediction.json"), "--one-step", str(p["pred"] / "one_step.parquet"),
            "--multi-step", str(p["pred"] / "multi_step.parquet"), "--imitation", str(p["metrics"] / "imitation.json"),
            "--trajectories", str(p["im"] / "trajectories.parquet"), "--dvclive", str(d / "dvclive"),
            "--recordings", str(d / "recordings")]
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
    for table in ("reconstruction.md", "comparison.md", "summary.md"):
        assert (inputs["paths"]["tables"] / table).resolve() in names
    assert (inputs["paths"]["metrics"] / "tracking.json").resolve() in names
    assert (inputs["paths"]["metrics"] / "tracking_piano_human.json").resolve() in names
    assert "not available" not in built.read_text().split("## Recordings")[0]


def test_numbers_on_the_page_are_read_from_the_metrics(inputs, built):
    text = built.read_text()
    pred = json.loads((inputs["paths"]["metrics"] / "prediction.json").read_text())
    assert f"{pred['self']['one_step']['px_mean']:.2f} px per eye" in text
    assert f"| piano_human | 1 (one step) | {pred['others']['piano_human']['one_step']['mse_percent']:.3f} |" in text
    rec = json.loads((inputs["paths"]["metrics"] / "reconstruction.json").read_text())
    assert f"joints with MSE% {rec['scores']['all']['summary']['reconstruction_complete.q']['median']:.2f}" in text
    assert "| babbling | Cartesian (end-effector) | 0.987 | 9.01 | 8 | - | 1.07 |" in text
    assert "| babbling | model (MVAE loop) | 0.321 | 5.43 | 8 | - | 0.48 |" in text
    assert "| babbling | oracle: Cartesian on the hand centre | 0.111 | 2.22 | 8 | - | - |" in text
    imitation = text.split("## Imitation")[1].split("\n## ")[0]
    assert "the model (MVAE loop) keeps its hand on average 5.43 px" in imitation
    assert "the paper's baseline, the Cartesian controller placing its end-effector (palm) frame" in imitation
    assert "9.01 px (MSE% 0.987, paper 1.07)" in imitation
    assert "As a reference, not a contender, an oracle Cartesian controller" in imitation and "2.22 px" in imitation
    assert "| left | 8 | 0.0 % | 0.25 | 0.50 | 0.75 | 4.00 | 1 |" in text
    # the embedded tables keep their rows, headings pushed below the page's
    assert "| q | " in text and "\n# " not in text.split("\n", 1)[1]


def test_missing_inputs_leave_sections_not_available(inputs, tmp_path):
    args = opt(inputs["args"], "--prediction", str(tmp_path / "none.json"))
    args = opt(args, "--one-step", str(tmp_path / "none.parquet"))
    args = opt(args, "--multi-step", str(tmp_path / "none2.parquet"))
    args = opt(args, "--imitation", str(tmp_path / "none3.json"))
    args = opt(args, "--trajectories", str(tmp_path / "none4.parquet"))
    args = opt(args, "--comparison-table", str(tmp_path / "none.md"))
    args = opt(args, "--tracking-others", str(tmp_path / "tracking_free_motion.json"))
    page = tmp_path / "README.md"
    assert main(["report", *args, "--out", str(page), "--figures", str(tmp_path / "figures")]) == 0
    text = page.read_text()
    assert "*Prediction scores: not available: " in text and "none.json` does not exist" in text
    assert "*Imitation figures: not available: " in text
    assert "*Comparison table: not available: " in text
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


def test_prediction_table_reads_every_horizon_and_the_swing():
    from pipeline.report.page import prediction_table

    step = lambda x: {"mse_percent": x, "px_mean": 10 * x, "std_px_mean": 1.0, "mean_to": {"mse_percent": x / 2}}
    m = {"self": {"one_step": step(0.05), "multi_step": {"1": step(0.05), "50": step(3.0)},
                  "within_swing": {"1": {"rows": 9, "mse_percent": 0.06, "px_mean": 6.5}}},
         "others": {"free_motion": {"one_step": step(0.7)}},
         "paper": {"self": {"one_step": 0.21, "multi_step_50": 0.42}, "others": {"free_motion": 0.69}}}
    text = "\n".join(prediction_table(m, "prediction.json"))
    assert "| self | 1 | 0.050 | 0.50 | 1.00 | 0.025 | 0.21 |" in text
    assert "| self | 50 | 3.000 | 30.00 | 1.00 | 1.500 | 0.42 |" in text
    assert "| free_motion | 1 (one step) | 0.700 | 7.00 | 1.00 | - | 0.69 |" in text
    assert "| 1 | 9 | 0.060 | 6.50 |" in text
