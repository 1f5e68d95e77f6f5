import pytest

from pipeline import seeds as S


def test_spread_gives_the_range_and_quartiles_only_from_five_values():
    s = S.spread([3.0, 1.0, 2.0])
    assert s == {"median": 2.0, "min": 1.0, "max": 3.0, "n": 3}
    s5 = S.spread([1, 2, 3, 4, 5])
    assert s5["q1"] == 2.0 and s5["q3"] == 4.0
    assert S.spread([None, float("nan")])["n"] == 0


def test_combine_keeps_the_structure_with_medians_and_spreads_numbers_only():
    docs = {"0": {"a": {"x": 1.0, "name": "m", "n": 10}, "l": [1, 2]},
            "1": {"a": {"x": 3.0, "name": "m", "n": 10}, "l": [5]},
            "2": {"a": {"x": 2.0, "name": "m", "n": 12}, "l": [7]}}
    med, spr = S.combine(docs)
    assert med == {"a": {"x": 2.0, "name": "m", "n": 10}, "l": [1, 2]}
    assert spr["a"]["x"] == {"median": 2.0, "min": 1.0, "max": 3.0, "n": 3}
    assert "name" not in spr["a"] and "l" not in spr
    with pytest.raises(ValueError):
        S.combine({})


def test_a_verdict_needs_every_seed_to_agree():
    assert S.verdict([0.1, 0.2, 0.3], 0.5) == S.BELOW
    assert S.verdict([0.6, 0.7], 0.5) == S.ABOVE
    assert S.verdict([0.4, 0.6], 0.5) == S.INSIDE
    # paired by seed: each seed against its own baseline run
    assert S.verdict([0.4, 0.6], [0.5, 0.7]) == S.BELOW
    with pytest.raises(ValueError):
        S.verdict([0.4, 0.6], [0.5])
    assert S.at_or_below([0.1, 0.13], 0.13) == "yes"
    assert S.at_or_below([0.1, 0.2], 0.13) == S.INSIDE
    assert S.at_or_below([0.2, 0.3], 0.13) == "no"
    assert S.fmt(S.spread([1.0, 2.0, 3.0])) == "2.000 [1.000-3.000]"
