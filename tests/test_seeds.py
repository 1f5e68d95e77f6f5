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


def test_a_folder_of_checkpoints_must_hold_exactly_the_seeds_named(tmp_path):
    """seeds.checked: the folder's seed_<n>.pt in the order of the seeds; a missing seed or a
    checkpoint of a seed not listed is a DataError naming the folder, the seeds and the params
    file; a single checkpoint file passes as it is. of_split: every seed on the main data and a
    test split, the first seeds_per_fold on a validation fold."""
    from types import SimpleNamespace

    from pipeline.errors import DataError
    from pipeline.seeds import checked, of_split

    for n in (2, 0, 10):
        (tmp_path / f"seed_{n}.pt").write_bytes(b"")
    found = sorted(tmp_path.glob("*.pt"))
    assert checked(found, tmp_path, [0, 2, 10]) == [tmp_path / "seed_0.pt", tmp_path / "seed_2.pt", tmp_path / "seed_10.pt"]
    with pytest.raises(DataError, match=r"no checkpoint for seed\(s\) \[1\] of the seeds \[0, 1, 2, 10\] that train.seeds in p.yaml"):
        checked(found, tmp_path, [0, 1, 2, 10], "p.yaml")
    with pytest.raises(DataError, match=r"seed_10.pt.*not of the seeds \[0, 2\] that train.seeds"):
        checked(found, tmp_path, [0, 2])
    one = tmp_path / "seed_0.pt"
    assert checked([one], one, [5]) == [one]
    prm = SimpleNamespace(train=SimpleNamespace(seeds=[3, 4, 5]), data=SimpleNamespace(validation=SimpleNamespace(seeds_per_fold=2)))
    assert of_split(prm) == [3, 4, 5] and of_split(prm, "test") == [3, 4, 5] and of_split(prm, "fold_0") == [3, 4]
    assert of_split(SimpleNamespace(train=SimpleNamespace(seeds=[1]), data=None), "fold_0") == [1]
