import numpy as np
import pytest

from pipeline import layout
from pipeline.dataset.matfile import identify_cases, load_mat
from pipeline.errors import DataError
from tests.conftest import REAL_TRAIN, paired_mat, paper_cases, write_mat


def test_28_column_file_loads_complete_rows(tmp_path, rows):
    mat = load_mat(write_mat(tmp_path / "t.mat", rows, "final_database_test"))
    assert not mat.paired and mat.targets.shape == (200, 28)
    assert np.allclose(mat.targets, rows)


def test_56_column_file_loads_input_and_target(tmp_path, rows):
    mat = load_mat(write_mat(tmp_path / "t.mat", paired_mat(rows)))
    assert mat.paired and mat.inputs.shape == (800, 28)
    assert (mat.inputs[200:] == layout.MISSING).any()


@pytest.mark.parametrize("shape", [(10, 27), (10, 57), (0, 28)])
def test_wrong_shape_names_the_file_and_the_shape(tmp_path, shape):
    path = write_mat(tmp_path / "bad.mat", np.zeros(shape))
    with pytest.raises(DataError, match=r"bad\.mat.*shape"):
        load_mat(path)


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_non_finite_value_names_row_and_column(tmp_path, rows, value):
    rows = rows.astype(np.float64)
    rows[7, 9] = value
    with pytest.raises(DataError) as e:
        load_mat(write_mat(tmp_path / "nan.mat", rows))
    assert e.value.row == 7 and "9 (v_t.y_L" in str(e.value.column)
    assert "nan.mat" in str(e.value) and "not finite" in str(e.value)


def test_value_outside_range_names_row_and_column(tmp_path, rows):
    x = paired_mat(rows).astype(np.float64)
    x[3, 20] = 1.5
    with pytest.raises(DataError, match=r"row 3, column 20 \(u_t.shoulder_pitch\).*outside \[-1, 1\]"):
        load_mat(write_mat(tmp_path / "range.mat", x))


def test_flag_is_not_accepted_in_a_complete_28_column_file(tmp_path, rows):
    rows = rows.copy()
    rows[5, 0] = layout.MISSING
    with pytest.raises(DataError, match=r"row 5, column 0 .*missing flag"):
        load_mat(write_mat(tmp_path / "flag.mat", rows))
    assert load_mat(tmp_path / "flag.mat", complete=False).targets[5, 0] == layout.MISSING


def test_flag_in_the_target_half_is_an_error(tmp_path, rows):
    x = paired_mat(rows)
    x[11, 28 + 16] = layout.MISSING
    with pytest.raises(DataError) as e:
        load_mat(write_mat(tmp_path / "target.mat", x))
    assert e.value.row == 11 and "target" in str(e.value.column) and "missing flag" in str(e.value)


def test_not_a_mat_file(tmp_path):
    path = tmp_path / "junk.mat"
    path.write_bytes(b"not a matlab file")
    with pytest.raises(DataError, match="junk.mat"):
        load_mat(path)


def test_cases_are_identified_by_their_missing_pattern(rows):
    x = paired_mat(rows)
    names = identify_cases(x[:, :28], {k: layout.mask_of(v["present"]) for k, v in paper_cases().items()})
    assert list(names[::200]) == list(paper_cases())


@pytest.mark.skipif(not REAL_TRAIN.exists(), reason="the authors' file is not beside the project")
def test_the_authors_training_file():
    mat = load_mat(REAL_TRAIN)
    assert mat.inputs.shape == (7380, 28)
    found = identify_cases(mat.inputs, {k: layout.mask_of(v["present"]) for k, v in paper_cases().items()})
    # every row is one of the paper's four cases, 1845 each (the file's block order is
    # complete, vision_only, previous_only, imitation, whatever its README says)
    assert {n: int((found == n).sum()) for n in paper_cases()} == {n: 1845 for n in paper_cases()}
    assert list(found[[0, 1845, 3690, 5535]]) == ["complete", "vision_only", "previous_only", "imitation"]
