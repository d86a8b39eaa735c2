"""The cache of which model numbers vary with the parameters (bike_pin.compiled.spec, issue 23 fast start).

A cached answer must be the one the two perturbed rebuilds give: the spec text (the compiled build's
key) is the same with a cold cache, a warm one and a corrupt entry; a warm cache rebuilds no
perturbed model; another parameter set, or a changed number, is another key.
"""
import json

import pytest

from bike_pin.compiled import spec
from bike_pin.model import build_numpy_model
from bike_pin.params import get_preset


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("BIKE_PIN_CACHE_DIR", str(tmp_path))
    return tmp_path / "spec"


def _refuse(*args):
    raise AssertionError("the perturbed models were rebuilt")


@pytest.mark.parametrize("name", ["seed", "meijaard2007"])
def test_a_warm_cache_gives_the_perturbations_answer_without_rebuilding(cache, monkeypatch, name):
    model = build_numpy_model(get_preset(name))
    cold = spec.model_spec(model, build_numpy_model)  # found by perturbation, written
    (entry,) = cache.glob("varying-*.json")
    doc = json.loads(entry.read_text())
    assert doc["format"] == spec.VARYING_FORMAT and len(doc["varying"]) > sum(doc["varying"]) == len(cold.p)
    monkeypatch.setattr(spec, "perturbed_varying", _refuse)
    warm = spec.model_spec(model, build_numpy_model)
    assert warm.text == cold.text and warm.key == cold.key
    assert (warm.p == cold.p).all()


def test_a_corrupt_entry_is_found_again_and_rewritten(cache):
    model = build_numpy_model(get_preset("seed"))
    cold = spec.model_spec(model, build_numpy_model)
    (entry,) = cache.glob("varying-*.json")
    good = entry.read_text()
    for bad in ("{not json", json.dumps({**json.loads(good), "varying": [True]}),
                json.dumps({**json.loads(good), "key": "another"})):
        entry.write_text(bad)
        assert spec.model_spec(model, build_numpy_model).text == cold.text
        assert json.loads(entry.read_text()) == json.loads(good)


def test_another_parameter_set_or_number_is_another_key():
    seed, meijaard = (build_numpy_model(get_preset(n)) for n in ("seed", "meijaard2007"))
    tokens, base = ["joint a"], [1.0, 2.0]
    assert spec.varying_key(seed, tokens, base) != spec.varying_key(meijaard, tokens, base)
    assert spec.varying_key(seed, tokens, base) != spec.varying_key(seed, tokens, [1.0, 2.0 + 1e-15])
    assert spec.varying_key(seed, tokens, base) == spec.varying_key(seed, list(tokens), list(base))
