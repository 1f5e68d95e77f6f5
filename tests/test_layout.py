import numpy as np
import pytest

from pipeline import layout


def test_28_named_channels_in_the_papers_order():
    assert layout.DIM == 28 and len(set(layout.CHANNELS)) == 28
    assert layout.CHANNELS[0] == "q_t.shoulder_pitch"
    assert layout.CHANNELS[7] == "q_prev.elbow"
    assert layout.CHANNELS[8] == "v_t.x_L" and layout.CHANNELS[15] == "v_prev.y_R"
    assert layout.CHANNELS[16] == "p_t.touch" and layout.CHANNELS[17] == "p_prev.touch"
    assert layout.CHANNELS[18] == "s_t.sound" and layout.CHANNELS[19] == "s_prev.sound"
    assert layout.CHANNELS[20] == "u_t.shoulder_pitch" and layout.CHANNELS[27] == "u_prev.elbow"


def test_modality_slices_match_the_authors_code():
    spans = {m: (s.start, s.stop) for m, s in layout.MODALITY_SLICES.items()}
    assert spans == {"q": (0, 8), "v": (8, 16), "p": (16, 18), "s": (18, 20), "u": (20, 28)}
    assert [layout.MODALITY_DIMS[m] for m in layout.MODALITIES] == [8, 8, 2, 2, 8]


def test_blocks_cover_every_column_once():
    cols = sorted(c for b in layout.BLOCKS.values() for c in b.columns)
    assert cols == list(range(28))


def test_mask_and_apply_mask_set_absent_columns_to_the_flag():
    y = np.full((3, 28), 0.5, dtype=np.float32)
    mask = layout.mask_of(["q_prev", "v_t", "v_prev"])
    assert mask.sum() == 12 and mask[4:16].all()
    x = layout.apply_mask(y, mask)
    assert (x[:, mask] == 0.5).all() and (x[:, ~mask] == layout.MISSING).all()
    assert (y == 0.5).all()  # the input is not changed


def test_columns_of_accepts_blocks_and_modalities_and_rejects_others():
    assert layout.columns_of(["p"]) == [16, 17]
    assert layout.columns_of(["q_t", "s_t"]) == [0, 1, 2, 3, 18]
    with pytest.raises(KeyError, match="unknown block"):
        layout.columns_of(["x_t"])


def test_shift_to_prev_moves_each_t_part_into_its_prev_slots():
    y = np.arange(layout.DIM, dtype=np.float32)[None] / 100.0
    s = layout.shift_to_prev(y)
    for sig in layout.MODALITIES:
        t, prev = layout.BLOCKS[f"{sig}_t"].slice, layout.BLOCKS[f"{sig}_prev"].slice
        assert np.array_equal(s[0, prev], y[0, t])
        assert (s[0, t] == layout.MISSING).all()
    # the shifted row is exactly the previous_only case's pattern
    assert np.array_equal(s[0] != layout.MISSING, layout.mask_of([f"{m}_prev" for m in layout.MODALITIES]))


def test_per_modality_maps_each_modalitys_width_in_network_order():
    assert layout.per_modality(lambda d: d) == {"q": 8, "v": 8, "p": 2, "s": 2, "u": 8}
    assert list(layout.per_modality(str)) == list(layout.MODALITIES)
