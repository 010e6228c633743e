"""biped.settings: config fields carry unit and meaning; describe() reads them back."""

import dataclasses

import pytest

from biped import settings
from biped.settings import describe, setting


@dataclasses.dataclass(frozen=True)
class _Spec:
    friction: float = setting(0.8, unit="-", doc="Sliding   friction,\n rubber on floor.")
    hip_range: tuple[float, float] = setting((-1.0, 1.5), unit="rad", doc="Extension to flexion.")
    weights: list = setting(unit="-", doc="Per criterion.", default_factory=lambda: [1.0, 2.0])
    plain: int = 3


def test_setting_is_a_field_with_unit_and_doc():
    spec = _Spec()
    assert spec.friction == 0.8 and spec.hip_range == (-1.0, 1.5) and spec.weights == [1.0, 2.0]
    assert _Spec().weights is not spec.weights  # the factory runs per instance
    assert settings.unit(_Spec, "friction") == "-"
    assert settings.doc(spec, "friction") == "Sliding friction, rubber on floor."  # whitespace folded


def test_describe_rows_in_declaration_order():
    rows = list(describe(_Spec))
    assert [r.name for r in rows] == ["friction", "hip_range", "weights", "plain"]
    assert rows[0] == ("friction", "float", 0.8, "-", "Sliding friction, rubber on floor.")
    assert rows[1].type == "tuple[float, float]" and rows[1].unit == "rad"
    assert rows[2].default == [1.0, 2.0]
    assert rows[3] == ("plain", "int", 3, "", "")
    assert list(describe(_Spec(friction=0.1)))[0].default == 0.8  # class defaults, not the instance's


def test_required_field_and_extra_metadata():
    @dataclasses.dataclass
    class Req:
        mass: float = setting(unit="kg", doc="Required.", metadata={"bounds": (0, 1)})

    (row,) = describe(Req)
    assert row.default is dataclasses.MISSING and row.unit == "kg"
    assert dataclasses.fields(Req)[0].metadata["bounds"] == (0, 1)
    with pytest.raises(TypeError):
        Req()


def test_misuse_is_a_type_error():
    with pytest.raises(TypeError, match="not both"):
        setting(1.0, unit="m", doc="x", default_factory=list)
    with pytest.raises(TypeError, match="unit and doc"):
        setting(1.0, unit=None, doc="x")
    with pytest.raises(TypeError, match="dataclass"):
        list(describe(int))
    with pytest.raises(KeyError, match="nope"):
        settings.unit(_Spec, "nope")
