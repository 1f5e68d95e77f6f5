"""`compare`: Table 4 from any set of metrics files, with the paper's numbers beside its rows."""

import json
import xml.etree.ElementTree as ET
from types import SimpleNamespace

import pytest

from pipeline.errors import DataError, PipelineError
from pipeline.evaluation import compare


def metrics_file(path, forward, inverse, imitation, rows="all"):
    """A metrics.json as `evaluate` writes it (only the parts compare reads)."""
    per_seed = {"forward_model": forward, "inverse_model": inverse, "imitation": imitation,
                "reconstruction_complete.q": [0.1] * len(forward)}
    path.write_text(json.dumps({"seeds": list(range(len(forward))), "checkpoints": [],
                                "scores": {rows: {"rows": 369, "per_seed": per_seed, "summary": {}}}}))
    return path


@pytest.fixture
def two(tmp_path):
    a = metrics_file(tmp_path / "a.json", [1.0, 2.0, 3.0, 4.0, 5.0], [2.0] * 5, [1.5] * 5)
    b = metrics_file(tmp_path / "b.json", [0.5] * 5, [9.0, 10.0, 11.0, 12.0, 13.0], [3.0] * 5)
    return a, b


def test_rows_are_models_and_cells_median_and_quartiles(tmp_path, two):
    a, b = two
    result = compare.build([("mvae", str(a)), ("mine", str(b))])
    table = compare.markdown(result)
    lines = [l for l in table.splitlines() if l.startswith("| ")]
    assert lines[0].startswith("| model | seeds | forward (ours) | forward (paper) | inverse (ours)")
    mvae, mine = lines[1], lines[2]
    # numpy's quartiles of 1..5: 2 and 4; the paper's numbers beside the MVAE's row
    assert "| 3.00 [2.00; 4.00] | 1.13 [0.96; 1.22] |" in mvae and "2.31 [2.28; 2.34]" in mvae
    assert mvae.startswith("| mvae (MVAE") and "| 5 |" in mvae
    # an unknown label has no paper row; the best median of a column is bold
    assert mine.startswith("| mine | 5 | **0.50 [0.50; 0.50]** | - |")
    assert "| 11.00 [10.00; 12.00] | - |" in mine
    assert "**2.00 [2.00; 2.00]**" in mvae


def test_paper_row_mapping_and_unknown_rows(tmp_path, two):
    a, b = two
    result = compare.build([("ffnets_mean", str(b))], {"ffnets_mean": "ffnets"})
    assert result["models"][0]["paper"]["inverse_model"] == {"median": 0.24, "q1": 0.23, "q3": 0.26}
    assert compare.build([("vae", str(a))], {"vae": "none"})["models"][0]["paper"] is None
    with pytest.raises(PipelineError):
        compare.build([("x", str(a))], {"x": "gpt"})


def test_the_papers_six_rows_are_table_4():
    medians = {k: tuple(v[c][0] for c in compare.CASES) for k, v in compare.PAPER.items()}
    assert medians == {"mvae": (1.13, 2.31, 1.52), "vae": (19.37, 22.65, 8.43), "vae_aug": (1.75, 3.31, 1.76),
                       "droniou": (2.36, 5.72, 3.56), "droniou_aug": (1.09, 3.03, 1.45),
                       "ffnets": (0.51, 0.24, 3.39)}


def test_a_missing_row_set_or_file_is_named(tmp_path, two):
    a, _ = two
    with pytest.raises(DataError, match="rows_100_1099"):
        compare.build([("a", str(a))], rows="rows_100_1099")
    with pytest.raises(DataError, match="no such metrics file"):
        compare.build([("a", str(tmp_path / "nothing.json"))])


def test_run_writes_table_json_and_a_valid_svg(tmp_path, two):
    a, b = two
    args = SimpleNamespace(model=[f"mvae={a}", f"vae={b}"], paper_row=[], rows="all", title="T",
                           out=str(tmp_path / "c.md"), json=str(tmp_path / "c.json"), chart=str(tmp_path / "c.svg"))
    assert compare.run(args) == 0
    data = json.loads((tmp_path / "c.json").read_text())
    assert [m["label"] for m in data["models"]] == ["mvae", "vae"]
    assert data["models"][1]["scores"]["inverse_model"]["median"] == 11.0
    assert data["models"][1]["paper"]["forward_model"]["median"] == 19.37
    svg = (tmp_path / "c.svg").read_text()
    root = ET.fromstring(svg)
    assert root.tag.endswith("svg")
    texts = {"".join(t.itertext()).strip() for t in root.iter() if t.tag.endswith("text")}
    assert {"forward", "inverse", "imitation", "mvae (5 seeds)", "vae (5 seeds)"} <= texts
    assert (tmp_path / "c.md").read_text().startswith("# T")
    assert compare.run(args) == 0 and (tmp_path / "c.svg").read_text() == svg  # the same bytes: no date, fixed ids


def test_the_comparison_chart_draws_points_not_bars_and_whiskers_only_from_five_seeds(tmp_path, monkeypatch):
    s = lambda m, n: {"median": m, "q1": m * 0.9, "q3": m * 1.1, "n": n}
    result = {"title": "t", "models": [
        {"label": "mvae", "seeds": list(range(10)), "scores": {c: s(1.0, 10) for c in compare.CASES},
         "paper": {c: {"median": 1.1, "q1": 1.0, "q3": 1.2} for c in compare.CASES}},
        {"label": "vae", "seeds": [0, 1], "scores": {c: s(2.0, 2) for c in compare.CASES}, "paper": None}]}
    seen = {}
    save = compare.save_figure

    def spy(fig, path, dpi, **kw):
        seen["title"] = fig._suptitle.get_text()
        seen["bars"] = sum(len(a.patches) for a in fig.axes)
        seen["errorbars"] = [(c.has_xerr, a.get_title()) for a in fig.axes for c in a.containers
                             if hasattr(c, "has_xerr")]
        return save(fig, path, dpi, **kw)

    monkeypatch.setattr(compare, "save_figure", spy)
    path = compare.chart(tmp_path / "cmp.png", result, 30)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "mvae, vae" in seen["title"]
    assert seen["bars"] == 0  # no bar lengths on a log axis
    # per panel: mvae (10 seeds) with whiskers, the paper's, vae (2) without
    assert [x for x, t in seen["errorbars"] if t == "forward"] == [True, True, False]
    import matplotlib.pyplot as plt

    assert not plt.get_fignums()  # closed after saving


def test_a_bad_model_argument_is_an_error(tmp_path):
    args = SimpleNamespace(model=["no-equals-sign"], paper_row=[], rows="all", title="T",
                           out=str(tmp_path / "c.md"), json=str(tmp_path / "c.json"), chart="")
    with pytest.raises(PipelineError, match="LABEL=VALUE"):
        compare.run(args)


def test_a_file_without_the_all_row_set_is_scored_on_the_one_it_has_and_says_so(tmp_path, capsys):
    from pipeline.cli import main

    a = metrics_file(tmp_path / "a.json", [1.0, 2.0, 3.0], [2.0] * 3, [1.5] * 3, rows="validation")
    out = tmp_path / "out"
    rc = main(["compare", "--model", f"mvae={a}", "--out", str(out / "c.md"), "--json", str(out / "c.json"),
               "--chart", ""])
    assert rc == 0
    table = (out / "c.md").read_text()
    assert "rows scored: validation (369 rows); scored on the row set 'validation'" in table
    assert "the files have no 'all'" in table
    assert json.loads((out / "c.json").read_text())["rows"] == "validation"
    # a second file without that row set: refused by name, nothing written
    b = metrics_file(tmp_path / "b.json", [1.0] * 3, [2.0] * 3, [1.5] * 3, rows="all")
    out2 = tmp_path / "out2"
    rc = main(["compare", "--model", f"mvae={a}", "--model", f"vae={b}", "--out", str(out2 / "c.md"),
               "--json", str(out2 / "c.json"), "--chart", str(out2 / "c.svg")])
    err = capsys.readouterr().err
    assert rc == 2 and f"error: {b} (column scores/validation): no row set 'validation'" in err, err
    assert not out2.exists() or not any(out2.iterdir())
    # a file with no row set compare knows: refused by name
    c = metrics_file(tmp_path / "c.json", [1.0] * 3, [2.0] * 3, [1.5] * 3, rows="other")
    rc = main(["compare", "--model", f"x={c}", "--out", str(out2 / "c.md"), "--json", str(out2 / "c.json"),
               "--chart", ""])
    assert rc == 2 and f"error: {c} (column scores): no row set to score" in capsys.readouterr().err


def test_per_seed_scores_that_are_not_numbers_are_named(tmp_path):
    a = metrics_file(tmp_path / "a.json", [1.0, "x", 3.0], [2.0] * 3, [1.5] * 3)
    with pytest.raises(DataError, match="scores/all/per_seed/forward_model.*expected a non-empty list of finite numbers"):
        compare.build([("a", str(a))])
