import json

import numpy as np
import pytest

from biped.control.gains import NAMES, PAPER_ORDER, Gains, load_gains, named_sets
from biped.errors import BipedError


def test_names_are_table_two():
    assert NAMES == ("kp1", "ki1", "ka1", "kw1", "kw2", "kp2", "ki2", "theta_sp2", "omega_sp2", "kp3", "ki3", "theta_sp3", "kpo")
    assert sorted(PAPER_ORDER) == sorted(NAMES)
    assert PAPER_ORDER[:3] == ("kp1", "ka1", "ki1") and PAPER_ORDER[-1] == "omega_sp2"


def test_vector_round_trip():
    g = load_gains("p0")
    v = g.to_vector()
    assert v.shape == (13,)
    assert Gains.from_vector(v) == g
    assert v[NAMES.index("theta_sp2")] == g.theta_sp2
    with pytest.raises(BipedError, match="needs 13 values"):
        Gains.from_vector(np.ones(12))


def test_shipped_sets_load_by_name():
    assert {"p0", "walker"} <= set(named_sets())
    assert load_gains("p0").kpo == 40.0


def test_save_and_load_both_file_forms(tmp_path):
    g = load_gains("walker")
    g.save(tmp_path / "plain.json")
    assert load_gains(tmp_path / "plain.json") == g
    (tmp_path / "best.json").write_text(json.dumps({"gains": g.to_dict(), "fitness": {"F_t": 1.0}}))
    assert load_gains(str(tmp_path / "best.json")) == g
    assert load_gains(tmp_path) == g  # a learn folder: its best.json


@pytest.mark.parametrize(
    "content, fragment",
    [
        ({"kp1": 1.0, "kpp": 2.0}, "unknown gain 'kpp'"),
        ({"kp1": 1.0}, "gain 'ki1' is missing"),
        ("NaN", "gain kp1 .* must be finite"),
        ("'nan'", "gain kp1 .* must be a number"),
        ("'fast'", "gain kp1 .* must be a number"),
        ("true", "gain kp1 .* must be a number"),
        ([1, 2, 3], "must be a JSON object"),
    ],
)
def test_bad_gains_files(tmp_path, content, fragment):
    path = tmp_path / "g.json"
    if isinstance(content, str):  # p0 with kp1's value replaced by this raw JSON text
        values = load_gains("p0").to_dict()
        values["kp1"] = "__X__"
        path.write_text(json.dumps(values).replace('"__X__"', content.replace("'", '"')))
    else:
        path.write_text(json.dumps(content))
    with pytest.raises(BipedError, match=fragment):
        load_gains(path)


def test_missing_file_and_broken_json(tmp_path):
    with pytest.raises(BipedError, match="no gains named 'nowhere.json' and no such file"):
        load_gains("nowhere.json")
    (tmp_path / "broken.json").write_text("{kp1: 1")
    with pytest.raises(BipedError, match="not valid JSON"):
        load_gains(tmp_path / "broken.json")


@pytest.mark.parametrize("value, line", [
    ({"kp1": 1.0}, "gains must be a Gains, a gain set's name or a JSON file's path, got dict {'kp1': 1.0}; build them "
                   "with Gains.from_mapping({...}) (all 13 gains)"),
    (None, "gains must be a Gains, a gain set's name or a JSON file's path, got NoneType None"),
    (3, "gains must be a Gains, a gain set's name or a JSON file's path, got int 3"),
])
def test_what_is_neither_gains_nor_a_name_nor_a_path_is_named_by_its_type(value, line):
    # str() of it was read as a name: "no gains named \"{'kp1': 1.0}\" and no such file"
    with pytest.raises(BipedError) as error:
        load_gains(value)
    assert str(error.value) == line


def test_gains_and_gain_sets_are_immutable_values():
    """Frozen (STYLE: the 13 variables are one named, frozen dataclass): a shared set cannot be changed under
    another user of it, and gains are hashable by their 13 values (the settings are not compared)."""
    import dataclasses

    from biped.control.gains import load_gain_set

    g = load_gains("p0")
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.ka1 = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        load_gain_set("p0").source = "elsewhere"
    assert {g: "p0"}[Gains.from_vector(g.to_vector())] == "p0"


@pytest.mark.parametrize("settings", [{"robots": {}}, {"robot": 3}, {"robots": 3}, [("robot", {})]])
def test_gain_settings_must_be_tables_among_the_three(settings):
    with pytest.raises(BipedError, match=r"^gain settings must be tables among robot, controller, initial, got "):
        Gains(**load_gains("p0").to_dict(), settings=settings)


def test_saved_gains_are_the_13_names_with_two_space_indents():
    """The file a user reads and edits by hand, as the shipped sets are written."""
    lines = load_gains("p0").to_json().splitlines()
    assert lines[:2] == ["{", '  "kp1": 10.0,'] and lines[-1] == "}" and len(lines) == 15


def test_a_gain_set_given_is_the_gain_set_taken():
    """load_gain_set passes a GainSet through as it is (its settings and source kept), and a Gains carries its own."""
    from biped.control.gains import GainSet, load_gain_set

    given = GainSet(load_gains("p0"), {"robot": {"timestep": 0.0005}}, "my set")
    assert load_gain_set(given) is given
    robust = load_gains("robust")
    taken = load_gain_set(robust)
    assert taken.gains is robust and taken.settings == robust.settings and taken.source == "gains"


@pytest.mark.parametrize("vector", ["x", {}, 10**400, None])
def test_from_vector_of_no_vector_of_numbers_is_one_line_naming_the_13_gains(vector):
    # a string or a dict was NumPy's ValueError/TypeError, 10**400 Python's OverflowError (hostile api3, s14)
    with pytest.raises(BipedError, match="a gains vector needs 13 (finite numbers|values)"):
        Gains.from_vector(vector)
