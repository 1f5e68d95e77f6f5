import numpy as np
import pytest

from pipeline import layout
from pipeline.metrics import SCORES, mse_percent, score_all, summarise
from tests.conftest import paper_cases


def _masks():
    return {k: layout.mask_of(v["present"]) for k, v in paper_cases().items()}


def test_mse_percent_is_the_papers_unit():
    # the data README's example: a per-modality MSE of 0.0184 is 0.46 %
    truth = np.zeros((10, 28))
    pred = np.full((10, 28), np.sqrt(0.0184))
    assert mse_percent(pred, truth) == pytest.approx(0.46)


def test_a_constant_offset_gives_a_known_error_everywhere(rows):
    scores = score_all(lambda x: np.where(x == layout.MISSING, 0, 0) + rows + 0.2, rows, _masks())
    assert len(scores) == 13
    assert all(v == pytest.approx(1.0) for v in scores.values())  # 0.04 / 4 * 100


def test_scores_use_the_right_input_and_columns(rows):
    # a "model" that returns its input: missing columns stay at -2
    scores = score_all(lambda x: x, rows, _masks())
    assert scores["reconstruction_complete.q"] == 0.0
    assert scores["reconstruction_partial.v"] == 0.0  # vision given
    # inverse model: u_t missing from vision-only input -> error of -2 against the truth
    expected = np.mean((layout.MISSING - rows[:, 20:24]) ** 2) / 4 * 100
    assert scores["inverse_model"] == pytest.approx(expected)
    # forward model: q_t, v_t, p_t, s_t are all missing from previous_only input
    cols = layout.columns_of(["q_t", "v_t", "p_t", "s_t"])
    assert scores["forward_model"] == pytest.approx(np.mean((layout.MISSING - rows[:, cols]) ** 2) / 4 * 100)
    # imitation: v_t present, q_t p_t s_t missing
    err = (layout.MISSING - rows[:, cols]) ** 2
    err[:, 4:8] = 0
    assert scores["imitation"] == pytest.approx(err.mean() / 4 * 100)


def test_the_papers_medians_are_listed():
    paper = {s.name: s.paper for s in SCORES}
    assert paper["reconstruction_complete.q"] == 0.46 and paper["reconstruction_partial.p"] == 9.42
    assert (paper["forward_model"], paper["inverse_model"], paper["imitation"]) == (1.13, 2.31, 1.52)


def test_missing_case_is_an_error(rows):
    masks = _masks()
    del masks["imitation"]
    with pytest.raises(KeyError, match="imitation"):
        score_all(lambda x: x, rows, masks)


def test_summary_is_median_and_quartiles():
    s = summarise([1, 2, 3, 4, 5])
    assert (s["median"], s["q1"], s["q3"], s["n"]) == (3, 2, 4, 5)
