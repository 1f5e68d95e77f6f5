import json

import pytest

from pipeline.cli import main
from pipeline.errors import DataError
from pipeline.evaluation import summary as S


def reconstruction():
    summ = {f"reconstruction_{c}.{m}": {"median": v, "q1": v, "q3": v, "n": 1}
            for c, v in (("complete", 0.1), ("partial", 2.0)) for m in "qvpsu"}
    return {"scores": {"all": {"summary": summ, "physical": {"complete.q": {"unit": "deg", "mae": 1.1, "rmse": 1.5}}}}}


def prediction():
    step = lambda x: {"mse_percent": x, "px_mean": 10 * x, "px_rmse": 8 * x, "rows": 550,
                      "mean_to": {"mse_percent": x / 2, "px_mean": 5 * x, "px_rmse": 4 * x}}
    return {"self": {"starts": 795, "one_step": {"mse_percent": 0.05, "px_mean": 6.0, "px_rmse": 4.5},
                     "multi_step": {"1": step(0.05), "50": step(3.0)}},
            "others": {"piano_human": {"one_step": {"mse_percent": 0.7, "px_mean": 7.0, "px_rmse": 5.5}}}}


def imitation():
    notes = {"demonstrated": [60, 62, 64], "played": [60, 64], "precision": 1.0, "recall": 2 / 3}
    return {"seeds": [0, 1, 2],
            "targets": {"babbling": {"model": {"mse_percent": 0.3, "px_mean": 5.0, "px_rmse": 6.0, "steps": 264},
                                     "cartesian": {"mse_percent": 0.9, "px_mean": 9.0, "px_rmse": 12.0, "steps": 257,
                                                   "steps_run": 264}},
                        "piano_human": {"model": {"mse_percent": 0.2, "px_mean": 4.0, "px_rmse": 4.5, "notes": notes}}}}


def test_the_table_has_the_papers_rows_with_ours_beside():
    table = S.rows(reconstruction(), prediction(), imitation())
    assert len(table) == 10 + 2 + 2 + 3
    by = {(r["task"], r["measure"]): r for r in table}
    q = by[("Reconstruction", "Joint pos.")]
    assert (q["paper"], q["ours"], q["ours_units"]) == (0.46, 0.1, "1.50 deg RMSE")  # the paper's 1.29 deg is an RMS
    multi = [r for r in table if r["measure"].startswith("Multi-step")][0]
    assert multi["ours"] == 1.5 and "at step 50: 3.00 %" in multi["ours_units"]
    free = [r for r in table if r["measure"].startswith("Free motion")][0]
    assert free["ours"] is None  # not in prediction.json: not run
    keys = [r for r in table if r["measure"].startswith("Playing keys")][0]
    assert "recall 0.67 (2 played, 3 demonstrated)" in keys["ours_units"]
    short = prediction()
    short["self"]["multi_step"]["50"] = {"rows": 0, "mean_to": {}}  # test runs shorter than 50 steps
    multi = [r for r in S.rows(prediction=short) if r["measure"].startswith("Multi-step")][0]
    assert multi["measure"].startswith("Multi-step (1 steps")
    doc = imitation()
    doc["targets"]["piano_human"]["model"]["notes"].update(played=[], precision=None, recall=0.0)
    keys = [r for r in S.rows(imitation=doc) if r["measure"].startswith("Playing keys")][0]
    assert "precision n/a, recall 0.00 (0 played, 3 demonstrated)" in keys["ours_units"]
    assert "no: not every key demonstrated was hit (recall 0.00)" in S.markdown([keys])
    md = S.markdown(table)  # no babbling.json: no verdict against the paper
    assert "| Reconstruction | Joint pos. | 0.46 % (≈ 1.29 deg) | 0.10 % | 1.50 deg RMSE |  |  | scale not checked |" in md
    assert "| Free motion | 0.69 % (≈ 6 px) | not run |" in md and "Imperial-PRL-KSC)" not in md
    assert "1 not run" in md
    # imitate's px_rmse is per eye (Euclidean): per image axis it is / sqrt(2)
    assert "| 1.07 % | 0.90 % | 8.5 px RMSE per image axis |  | baseline: the model's loop, 0.30 %, is better |" in md
    assert "| 0.48 % (≈ 5 px) | 0.30 % | 4.2 px RMSE per image axis |" in md
    assert "| 0.21 % (< 4 px) | 0.05 % | 4.5 px RMSE per image axis |" in md
    # the protocols, where the number stands, read from the metrics
    assert "- Imitation, Motor babbling targets, Cartesian baseline: ours, not the iCub's controller; the paper's " \
           "1.07 % is the iCub's built-in Cartesian controller (the paper's text, Section 4.4; not in its Table 3); " \
           "scored on 257 of 264 steps (the model's loop: 264)" in md
    assert "- Imitation, Playing keys (piano-human demonstration): the paper: 3 runs on 2 keys; ours: one repetition " \
           "per seed (3) of a 3-note melody on 3 keys." in md
    assert "ours: a rollout from every start of the test split (795 starts; 550 reach step 50), the mean over " \
           "steps 1-50 (and at step 50); the paper: one rollout started 2 samples into one swing" in md
    assert "Kinect 3D positions of a person with one coordinate dropped" in md


def babbling(**in_tolerance):
    keys = ("range.q", "range.v", "range.u", "share.touch", "share.sound", "hold_mse_percent.v")
    return {"statistics": {k: {"in_tolerance": in_tolerance.get(k.replace(".", "_"), True)} for k in keys}}


def losing():
    """The model loses to holding still (others) and to the Cartesian controller (piano)."""
    one = lambda x, hold, cv: {"mse_percent": x, "px_mean": 10 * x, "within_1std": {"x_L": 0.4, "y_L": 0.5},
                               "baselines": {"hold": {"mse_percent": hold, "px_mean": 10 * hold},
                                             "constant_velocity": {"mse_percent": cv, "px_mean": 10 * cv}}}
    pred = prediction()
    pred["self"]["one_step"] = one(0.05, 0.08, 0.02) | {"within_1std_uncalibrated": {"x_L": 0.3, "y_L": 0.2}}
    pred["others"] = {"piano_human": {"one_step": one(0.058, 0.040, 0.07)},
                      "free_motion": {"one_step": one(0.75, 0.049, 0.06),
                                      "outside_babbled_range": {"share": 0.181, "samples": 361}}}
    imi = imitation()
    imi["targets"]["piano_human"]["cartesian"] = {"mse_percent": 0.1, "px_mean": 3.0,
                                                  "notes": {"demonstrated": [60], "played": [60], "recall": 1.0}}
    imi["targets"]["piano_human"]["cartesian_hand_centre"] = {"mse_percent": 0.05, "px_mean": 2.0}
    return pred, imi


def test_a_row_that_loses_to_a_baseline_says_so_and_the_paper_needs_the_scale():
    pred, imi = losing()
    table = S.rows(reconstruction(), pred, imi, babbling=babbling(hold_mse_percent_v=False, share_sound=False))
    by = {r["measure"]: r for r in table}
    self1, piano, free = by["Single step"], by["Piano playing"], by["Free motion"]
    assert self1["loses_to"] == ["constant_velocity"] and piano["loses_to"] == ["hold"]
    assert free["loses_to"] == ["hold", "constant_velocity"]
    assert free["outside_babbled_range"] == 0.181 and "18.1 % of samples outside the babbled range" in free["ours_units"]
    assert piano["outside_babbled_range"] is None
    keys = by["Playing keys (piano-human demonstration)"]
    assert keys["loses_to"] == ["cartesian", "cartesian_hand_centre"]
    assert keys["baselines"]["cartesian"]["keys_recall"] == 1.0
    # the scale: prediction needs the per-step motion (hold MSE%), sound its share; joints match
    assert self1["paper_verdict"] == "different scale" and by["Sound"]["paper_verdict"] == "different scale"
    joints = table[0]  # reconstruction from complete input: 0.10 % against the paper's 0.46 %
    assert joints["measure"] == "Joint pos." and joints["paper_verdict"] == "yes" and joints["scale_matches"] is True
    md = S.markdown(table)
    assert ("| Piano playing | 0.64 % (≈ 6 px) | 0.06 % | - | hold still 0.040 %; constant velocity 0.070 % "
            "| **loses to hold still** (every seed); beats constant velocity | different scale |") in md
    assert "**loses to Cartesian controller, hand-centre oracle** (every seed)" in md
    assert "Losing to a simple baseline: 4 of" in md
    assert "- Prediction of others' motion, Piano playing: x_L 40 %, y_L 50 %" in md
    assert "- Prediction of self motion, Single step: x_L 40 % (30 %), y_L 50 % (20 %)" in md
    winning = S.rows(prediction=prediction() | {"self": {**prediction()["self"], "one_step": {
        **losing()[0]["self"]["one_step"], "mse_percent": 0.01}}}, babbling=babbling())
    row = [r for r in winning if r["measure"] == "Single step"][0]
    assert row["loses_to"] == [] and row["paper_verdict"] == "yes"
    assert "| beats hold still, constant velocity | yes |" in S.markdown([row])


def test_a_verdict_needs_every_seed_and_otherwise_says_inside_the_spread():
    pred = prediction()
    one = {**pred["self"]["one_step"], "baselines": {"hold": {"mse_percent": 0.2, "px_mean": 5.0}}}
    seeds = {k: {"self": {"one_step": {**one, "mse_percent": v, "baselines": one["baselines"]}}}
             for k, v in (("0", 0.05), ("1", 0.30), ("2", 0.08))}
    doc = {**pred, "seeds": ["0", "1", "2"], "per_seed": seeds,
           "self": {**pred["self"], "one_step": {**one, "mse_percent": 0.08}}}
    row = [r for r in S.rows(prediction=doc, babbling=babbling()) if r["measure"] == "Single step"][0]
    hold = one["baselines"]["hold"]["mse_percent"]
    assert min(0.05, 0.30, 0.08) < hold < 0.30  # one seed above the baseline, two below
    assert "hold" in row["inside_spread_of"] and "hold" not in row["loses_to"] + row["beats"]
    assert row["ours_spread"]["min"] == 0.05 and row["ours_spread"]["max"] == 0.30
    assert row["paper_verdict"] in ("yes", "no", "inside the spread")
    md = S.markdown([row])
    assert "0.08 % [0.05-0.30]" in md and "inside the spread of hold still" in md


def test_the_stage_reads_files_and_names_a_missing_field(tmp_path, capsys):
    for name, doc in (("r", reconstruction()), ("p", prediction()), ("i", imitation())):
        (tmp_path / f"{name}.json").write_text(json.dumps(doc))
    args = ["summarise", "--reconstruction", str(tmp_path / "r.json"), "--prediction", str(tmp_path / "p.json"),
            "--imitation", str(tmp_path / "i.json"), "--babbling", "", "--table", str(tmp_path / "s.md"),
            "--json", str(tmp_path / "s.json")]
    assert main(args) == 0
    assert (tmp_path / "s.md").read_text().startswith("# Accuracy summary")
    assert len(json.loads((tmp_path / "s.json").read_text())["rows"]) == 17
    (tmp_path / "p.json").write_text(json.dumps({"others": {}}))
    assert main(args) == 2
    assert "p.json" in capsys.readouterr().err
    with pytest.raises(DataError, match="no such file"):
        S._load(tmp_path / "absent.json")


def test_summarise_without_any_metrics_file_is_a_named_error(tmp_path, capsys):
    from pipeline.cli import main

    assert main(["summarise", "--reconstruction", "", "--prediction", "", "--imitation", "", "--table",
                 str(tmp_path / "s.md"), "--json", str(tmp_path / "s.json")]) == 2
    assert "no metrics file given" in capsys.readouterr().err
    # typed alone, it reads the pipeline's files: here there are none, and it says which
    import os
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        assert main(["summarise"]) == 2
    finally:
        os.chdir(cwd)
    assert "reports/metrics/reconstruction.json" in capsys.readouterr().err
    assert not (tmp_path / "s.md").exists()


def test_a_verdict_resting_on_a_tuned_statistic_is_not_given():
    from pipeline.capture.statistics import TUNED
    from pipeline.report import verdicts as VD

    tuned = {"statistics": {k: {**v, "tuned_by": TUNED[k]} for k, v in babbling()["statistics"].items()}}
    table = S.rows(reconstruction(), babbling=tuned)
    joints = table[0]
    assert joints["measure"] == "Joint pos." and joints["paper_verdict"] == "not judged (tuned scale)"
    assert "not judged: the scale statistics were tuned" in S.markdown([joints])
    # the same statistics held out (no tuned_by): a verdict
    assert S.rows(reconstruction(), babbling=babbling())[0]["paper_verdict"] == "yes"
    # the page's verdicts: the same rule
    c = VD.check({"statistics": {"range.q": {"in_tolerance": True, "tuned_by": "babble.joint_limits"}}}, "q")
    assert not c.ok and "tuned" in c.short
    assert VD.versus_paper(0.1, 0.46, [c], "Table 2").startswith("not judged")
    held = VD.check({"statistics": {"range.q": {"in_tolerance": True}}}, "q")
    assert held.ok and VD.versus_paper(0.1, 0.46, [held], "Table 2").startswith("at or below")


def test_the_same_codes_real_data_cell_stands_beside_with_the_ratio():
    study = {"validation": {"mean": {"reconstruction_complete.q": 0.2, "forward_model": 0.9}},
             "prediction": {"one_step": {"median": 0.1}}}
    table = S.rows(reconstruction(), prediction(), study=study)
    q = table[0]
    assert q["real"] == 0.2 and q["sim_to_real"] == pytest.approx(0.1 / 0.2) and "validation folds" in q["real_is"]
    one = [r for r in table if r["measure"] == "Single step"][0]
    assert one["real"] == 0.1 and one["sim_to_real"] == pytest.approx(0.5)
    md = S.markdown(table)
    assert "0.20 % (0.50)" in md and "the twin's error is lower in 2 of 2 cells" in md
    assert all(r["real"] is None for r in S.rows(reconstruction()))  # no study: nothing beside


def test_the_blended_variant_of_others_stands_beside_with_the_model_free_reference():
    pred = prediction()
    one = {"mse_percent": 0.3, "px_mean": 4.0, "baselines": {"hold": {"mse_percent": 0.25, "px_mean": 3.7},
                                                           "constant_velocity": {"mse_percent": 0.26, "px_mean": 3.9}}}
    pred["others"]["piano_human"] = {"one_step": one, "variants": {
        "blend_cv": {"one_step": {"mse_percent": 0.22, "px_mean": 3.9}},
        "damped_cv": {"one_step": {"mse_percent": 0.19, "px_mean": 3.5}}}}
    rows = [r for r in S.rows(prediction=pred) if r["task"] == "Prediction of others' motion"]
    model, blend = rows[0], rows[1]
    assert model["loses_to"] == ["hold", "constant_velocity"]
    assert "blend_cv" in blend["measure"] and blend["ours"] == 0.22
    assert blend["beats"] == ["hold", "constant_velocity"] and blend["loses_to"] == ["damped_cv"]
    assert "damped constant velocity (no model)" in S.markdown(rows)
