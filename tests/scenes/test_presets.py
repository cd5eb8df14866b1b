import json

import pytest

from scenes import LAYOUTS, PRESETS, TURBIDITY, validate_spec


def test_every_preset_validates_to_a_full_dict():
    for name in PRESETS:
        params = validate_spec({"preset": name})
        assert params["preset"] == name
        assert params["layout"] in LAYOUTS


def test_the_study_file_example_normalises():
    params = validate_spec({"preset": "aerial_sand", "images": 10, "size": "640x480",
                            "turbidity": "T1", "seed": 1})
    assert params["size"] == [640, 480]
    assert params["images"] == 10 and params["turbidity"] == "T1" and params["seed"] == 1
    assert params["sand_cover"] == PRESETS["aerial_sand"]["sand_cover"]


def test_normalised_spec_survives_json_and_revalidation():
    params = validate_spec({"preset": "close_range", "size": [320, 240]})
    assert json.loads(json.dumps(params)) == params
    assert validate_spec(params) == params


def test_size_accepts_string_and_pair():
    assert validate_spec({"size": "320x240"})["size"] == validate_spec({"size": (320, 240)})["size"]


@pytest.mark.parametrize("spec, message", [
    ({"preset": "aerial_snad"}, "preset: unknown preset 'aerial_snad'"),
    ({"turbidty": "T1"}, "turbidty: unknown parameter"),
    ({"turbidity": "T5"}, "turbidity: unknown value 'T5'"),
    ({"layout": "arial"}, "layout: unknown value 'arial'"),
    ({"size": "640"}, "size: expected WIDTHxHEIGHT such as 640x480, got '640'"),
    ({"images": 1.5}, "images: expected an integer, got 1.5"),
    ({"overlap": 0.99}, "overlap: must be between 0.3 and 0.95, got 0.99"),
])
def test_bad_specs_name_the_key(spec, message):
    with pytest.raises(ValueError) as error:
        validate_spec(spec)
    assert str(error.value).startswith(message)


@pytest.mark.parametrize("spec, hint", [
    ({"preset": "aerial_snad"}, "(did you mean 'aerial_sand'?)"),
    ({"turbidty": "T1"}, "(did you mean 'turbidity'?)"),
    ({"layout": "arial"}, "(did you mean 'aerial'?)"),
    ({"turbidity": "t2"}, "(did you mean 'T2'?)"),
])
def test_misspellings_get_a_suggestion(spec, hint):
    with pytest.raises(ValueError, match=hint.replace("(", r"\(").replace(")", r"\)").replace("?", r"\?")):
        validate_spec(spec)


def test_turbidity_levels_follow_coastal_water_types():
    assert list(TURBIDITY) == ["clear", "T1", "T2", "T2.5", "T3", "T3.5", "T4"]
    assert [TURBIDITY[k]["jerlov"] for k in TURBIDITY] == ["1C", "3C", "5C", "6C", "7C", "8C", "9C"]
    clear, worst = TURBIDITY["clear"]["beta_D"], TURBIDITY["T4"]["beta_D"]
    assert clear[0] == max(clear)                      # red attenuates most in clearer water
    assert worst[2] == max(worst) and worst[1] == min(worst)  # 9C: blue worst, green best
    for a, b in zip(list(TURBIDITY.values()), list(TURBIDITY.values())[1:]):
        assert all(y > x for x, y in zip(a["beta_D"], b["beta_D"]))
