import pytest
import yaml

from pipeline import params as P
from pipeline.errors import ParamError
from pipeline.models import check_model_params
from tests.conftest import STUDY_PARAMS


def _with(tmp_path, edit):
    d = yaml.safe_load(STUDY_PARAMS.read_text())
    edit(d)
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


def test_the_study_params_load():
    prm = P.load(STUDY_PARAMS)
    assert list(prm.cases) == ["complete", "previous_only", "imitation", "vision_only"]
    assert prm.case_masks["vision_only"].sum() == 8
    assert len(prm.train.seeds) == 10 and prm.data.validation.folds == 5
    assert prm.data.validation.by == "fragments" and prm.data.validation.seeds_per_fold == 2


@pytest.mark.parametrize("edit, key", [
    (lambda d: d["train"].update(lrr=1), "train.lrr"),
    (lambda d: d["train"].update(lr=-1), "train.lr"),
    (lambda d: d["train"].update(epochs="many"), "train.epochs"),
    (lambda d: d["train"]["kl"].update(schedule="cubic"), "train.kl.schedule"),
    (lambda d: d["cases"]["imitation"].update(present=["q_prev", "x_t"]), "cases.imitation.present[1]"),
    (lambda d: d["cases"].update(extra={"present": ["v_t"], "trian": True}), "cases.extra.trian"),
    (lambda d: d["model"].update(name="gpt"), "model.name"),
    (lambda d: d["model"].update(activation=3), "model.activation"),
    (lambda d: d["data"].update(holdout=0.2), "data.holdout"),
    (lambda d: d["data"]["validation"].update(folds=1), "data.validation.folds"),
    (lambda d: d["data"]["validation"].update(by="time"), "data.validation.by"),
    (lambda d: d["data"]["validation"].update(seeds_per_fold=11), "data.validation.seeds_per_fold"),
    (lambda d: d["train"].update(input_noise_cases={"complet": 0.0}), "train.input_noise_cases.complet"),
    (lambda d: d["evaluate"].update(window=[10, 5]), "evaluate.window"),
])
def test_a_wrong_key_or_value_is_named(tmp_path, edit, key):
    # the model section is the registry's: the stages that use a model pass its validator
    with pytest.raises(ParamError) as e:
        P.load(_with(tmp_path, edit), check_model_params)
    assert e.value.key == key and key in str(e.value)


def test_params_alone_leaves_the_model_section_to_the_registry(tmp_path):
    prm = P.load(_with(tmp_path, lambda d: d["model"].update(name="gpt")))
    assert prm.model["name"] == "gpt"


def test_a_new_case_can_be_added(tmp_path):
    prm = P.load(_with(tmp_path, lambda d: d["cases"].update(touch_only={"present": ["p_t", "p_prev"]})))
    assert "touch_only" in prm.train_cases and prm.case_masks["touch_only"].sum() == 2


def test_kl_schedules():
    const = P.KLWeight("constant", 0.0)
    linear = P.KLWeight("linear", 1.0, 0.0, 1000)
    assert const.at(0) == 0.0 and const.at(5000) == 0.0
    assert linear.at(0) == 1.0 and linear.at(500) == 0.5 and linear.at(1000) == 0.0 and linear.at(2000) == 0.0
