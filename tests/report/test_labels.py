"""The imitation controllers' readable labels and distinct colours, shared by the figures, the
recordings and the page."""

from __future__ import annotations

from pipeline.report import figures as FIG, inputs as I, page as PG


def test_each_imitation_controller_has_its_label_and_a_colour_of_its_own():
    assert I.controller_label("model") == "model (MVAE loop)"
    assert I.controller_label("cartesian") == "Cartesian (end-effector)"
    assert I.controller_label("cartesian_hand_centre") == "oracle: Cartesian on the hand centre"
    assert I.controller_label("something_new") == "something_new"  # an unknown one keeps its name
    colours = [I.controller_colour(c) for c in ("model", "cartesian", "cartesian_hand_centre", "something_new")]
    assert len(set(colours)) == len(colours)


def test_the_figures_draw_the_oracle_dashed_with_its_label():
    model, oracle = FIG.controller_style("model"), FIG.controller_style("cartesian_hand_centre")
    assert model["ls"] == "-" and oracle["ls"] == "--"
    assert oracle["label"] == "oracle: Cartesian on the hand centre" and model["color"] != oracle["color"]
    assert all(0 <= c <= 1 for c in model["color"])


def test_the_imitation_table_names_the_controllers_by_their_labels():
    m = {"targets": {"babbling": {"cartesian_hand_centre": {"mse_percent": 0.1, "px_rmse": 2.0 * 2 ** 0.5,
                                                            "steps": 3}}}}
    row = PG.imitation_table(m, "imitation.json")[2]  # px: RMSE per image axis (imitate's per eye / sqrt 2)
    assert row.startswith("| babbling | oracle: Cartesian on the hand centre | 0.100 % (2.00 px) | - | 3 |")
