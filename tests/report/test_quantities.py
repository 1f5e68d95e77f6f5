"""One value per quantity: every simulated cell the page shows in more than one place (the
reconstruction table, the comparison, the summary, the prediction and imitation tables) has one
value there and the headline's, and every reader scores the one row set reconstruction.json
names (`scored`, `evaluate --rows`)."""

from __future__ import annotations

import json

from pipeline.cli import main
from tests.report.quantities import against, conflicts, quantities
from tests.report.test_page import built, inputs, opt  # noqa: F401 (the page built from the real stages)


def headline_of(paths: dict, tmp_path, rec=None) -> dict:
    out = tmp_path / "headline.json"
    m = paths["metrics"]
    assert main(["headline", "--reconstruction", str(rec or m / "reconstruction.json"),
                 "--prediction", str(m / "prediction.json"), "--imitation", str(m / "imitation.json"),
                 "--tracking", str(m / "tracking.json"), "--out", str(out), "--environment", ""]) == 0
    return json.loads(out.read_text())


def test_every_quantity_on_the_page_has_one_value_and_it_is_the_headlines(inputs, built, tmp_path):
    found = quantities(built.read_text())
    twice = [k for k, v in found.items() if len(v) > 1]
    assert {"cells.forward_model", "cells.reconstruction_partial.s", "prediction_one_step.model",
            "closed_loop.babbling.model"} <= set(twice), sorted(twice)  # the test reads where they stand
    assert conflicts(found) == {}
    assert against(found, headline_of(inputs["paths"], tmp_path)) == {}


def test_a_second_value_for_one_quantity_is_caught(built):
    text = built.read_text()
    found = quantities(text)
    value, decimals, _ = found["cells.inverse_model"][0]
    old = f"{value:.{decimals}f}"
    summary = text.index("## Comparison")
    doctored = text[:summary] + text[summary:].replace(f"| {old} (1 seed) |", f"| {value + 0.5:.{decimals}f} (1 seed) |", 1)
    assert doctored != text
    assert "cells.inverse_model" in conflicts(quantities(doctored))
    assert "cells.inverse_model" in against(quantities(doctored), {"cells": {"inverse_model": value}})


def test_every_reader_scores_the_row_set_the_metrics_name(inputs, tmp_path):
    """A second row set with other values, named as the scored one: the summary, the comparison,
    the page and the headline all show its values, and the page names it once."""
    p = inputs["paths"]
    rec = json.loads((p["metrics"] / "reconstruction.json").read_text())
    window = json.loads(json.dumps(rec["scores"]["all"]))
    window["rows"] = 7
    for name, s in window["summary"].items():
        for k in ("median", "q1", "q3"):
            s[k] *= 1.37
        window["per_seed"][name] = [x * 1.37 for x in window["per_seed"][name]]
    rec["scores"]["rows_100_106"] = window
    rec["scored"] = "rows_100_106"
    path = tmp_path / "reconstruction.json"
    path.write_text(json.dumps(rec))
    m = p["metrics"]
    assert main(["summarise", "--reconstruction", str(path), "--prediction", str(m / "prediction.json"),
                 "--imitation", str(m / "imitation.json"), "--babbling", "", "--study", "",
                 "--table", str(tmp_path / "summary.md"), "--json", str(tmp_path / "summary.json")]) == 0
    assert main(["compare", "--model", f"mvae={path}", "--out", str(tmp_path / "comparison.md"),
                 "--json", str(tmp_path / "comparison.json"), "--chart", ""]) == 0
    args = inputs["args"]
    for key, value in (("--reconstruction", path), ("--summary", tmp_path / "summary.json"),
                       ("--comparison", tmp_path / "comparison.json"), ("--test", tmp_path / "none.parquet"),
                       ("--frames", tmp_path / "none.parquet"), ("--one-step", tmp_path / "none.parquet"),
                       ("--multi-step", tmp_path / "none.parquet"), ("--trajectories", tmp_path / "none.parquet"),
                       ("--dvclive", tmp_path / "none")):
        args = opt(args, key, str(value))
    page = tmp_path / "out" / "README.md"
    assert main(["report", *args, "--out", str(page), "--figures", str(tmp_path / "out" / "figures")]) == 0
    text = page.read_text()
    assert text.count("**Rows scored:**") == 1 and "**Rows scored:** `rows_100_106`, 7 rows" in text
    found = quantities(text)
    assert len(found["cells.forward_model"]) == 2  # the reconstruction table and the comparison
    assert len(found["cells.reconstruction_complete.q"]) == 2  # the reconstruction table and the summary
    assert conflicts(found) == {}
    head = headline_of(p, tmp_path, path)
    assert head["protocol"].endswith("rows_100_106 (7 rows)")
    assert head["cells"]["forward_model"] == round(window["summary"]["forward_model"]["median"], 4)
    assert against(found, head) == {}


def test_evaluate_names_the_set_it_was_told_to_score(small, tmp_path):
    """`evaluate --rows window` on a sequential file names its window as `scored` (the study's
    evaluate); the default names all rows; the headline reads the named one."""
    import yaml

    prm = yaml.safe_load(small["params"].read_text())
    prm["evaluate"] = {"window": [2, 8]}
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(prm))
    base = ["evaluate", "--params", str(tmp_path / "params.yaml"), "--test", str(small["test"]),
            "--models", str(small["model"]), "--table", str(tmp_path / "t.md")]
    for rows, scored in ((None, "all"), ("window", "rows_2_7")):
        out = tmp_path / f"{rows}.json"
        assert main([*base, "--metrics", str(out), *(["--rows", rows] if rows else [])]) == 0
        doc = json.loads(out.read_text())
        assert doc["scored"] == scored and set(doc["scores"]) == {"all", "rows_2_7"}
        assert f"Rows scored: {scored} (" in (tmp_path / "t.md").read_text().split("(the scored set")[0].splitlines()[-1]
        from pipeline import headline as H

        head = H.headline(rec=doc)
        assert head["cells"]["forward_model"] == round(doc["scores"][scored]["summary"]["forward_model"]["median"], 4)
