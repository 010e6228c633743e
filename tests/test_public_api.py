"""The public surface of ``biped`` (biped/__init__.py): what it exports, documents and refuses.

Every name of ``biped.__all__``, and every public method, property and
classmethod its classes define, carries a docstring; the names load on first
use, so importing ``biped`` (and the command line) costs no MuJoCo or numba.
"""

from __future__ import annotations

import inspect
import math
import subprocess
import sys

import numpy as np
import pytest

import biped
from biped.errors import BipedError


def _members(cls) -> list[tuple[str, object]]:
    """The public callables and properties ``cls`` defines itself (not those it inherits)."""
    out = []
    for attr, value in vars(cls).items():
        if attr.startswith("_"):
            continue
        if isinstance(value, (classmethod, staticmethod)):
            out.append((attr, value.__func__))
        elif isinstance(value, property):
            out.append((attr, value.fget))
        elif inspect.isfunction(value):
            out.append((attr, value))
    return out


def test_all_is_sorted_and_every_name_resolves():
    assert biped.__all__ == sorted(biped.__all__)
    for name in biped.__all__:
        assert getattr(biped, name) is not None, name
    assert set(biped.__all__) <= set(dir(biped))
    # what a shell completes "biped." with: no helper of the package's own __init__
    assert not {"Any", "TYPE_CHECKING", "annotations", "importlib", "types"} & set(dir(biped))
    assert {"__version__", "robot"} <= set(dir(biped))  # a dunder, and a submodule already imported
    from importlib import metadata

    assert biped.__version__ == metadata.version("biped")  # as cma.__version__, mujoco.__version__


@pytest.mark.parametrize("name", biped.__all__)
def test_every_public_name_and_its_public_methods_have_a_docstring(name):
    obj = getattr(biped, name)
    if not (inspect.isclass(obj) or inspect.isfunction(obj)):
        return  # NAMES, PAPER_ORDER: tuples, documented in their module
    assert (obj.__doc__ or "").strip(), f"biped.{name} has no docstring"
    if inspect.isclass(obj):
        undocumented = [attr for attr, fn in _members(obj) if not (inspect.getdoc(fn) or "").strip()]
        assert not undocumented, f"biped.{name}: no docstring on {', '.join(undocumented)}"


def test_the_library_entry_points_of_the_commands_are_exported():
    from biped.evaluate.objective import GaitObjective
    from biped.experiments.cycle import analyze
    from biped.experiments.learn import Scaling, learn_in_folder, run_learning
    from biped.experiments.robustness import robustness

    assert biped.GaitObjective is GaitObjective and biped.Scaling is Scaling
    assert biped.learn is run_learning and biped.learn_in_folder is learn_in_folder
    assert biped.robustness is robustness and biped.analyze is analyze


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        biped.simulat  # noqa: B018


@pytest.mark.slow
def test_importing_biped_loads_neither_mujoco_nor_numba():
    code = "import sys, biped, biped.cli; print(sorted(m for m in ('mujoco', 'numba', 'numpy') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_scaling_maps_to_and_from_the_optimisers_coordinates():
    start = biped.load_gains("p0")
    scaling = biped.Scaling.around(start, 0.25)
    x = start.to_vector()
    z = scaling.to_scaled(x)
    np.testing.assert_allclose(scaling.to_gains_vector(z), x, rtol=1e-15)
    # one unit is a quarter of each start value, at least a quarter of its floor
    assert all(u == pytest.approx(0.25 * max(abs(v), 0.1 if n.startswith("theta") else 1.0))
               for u, v, n in zip(scaling.unit, x, biped.NAMES))  # fmt: skip


# --- the API refuses wrong types (issue 19 item 19) -----------------------------------------


@pytest.mark.parametrize("arg, wanted", [("spec", "RobotSpec"), ("controller", "ControllerConfig"), ("initial", "InitialCondition")])
def test_a_config_of_the_wrong_type_is_refused_naming_the_type(arg, wanted):
    from biped.sim.limits import check_config_types

    for bad in ({}, [], "robot", 5):
        with pytest.raises(BipedError, match=f"{arg} must be a {wanted} or None, got {type(bad).__name__}"):
            check_config_types(**{arg: bad})
    check_config_types(**{arg: None})
    check_config_types(**{arg: getattr(biped, wanted)()})


def _state(**changes):
    return biped.simulate("walker", duration=0.3).final_state.replace(**changes)


def _model():
    from biped.robot.mjcf import build_model

    return build_model()


def test_a_captured_state_records_its_models_body_count_and_passes():
    from biped.sim.state import check_start

    state = _state()
    model = _model()
    assert state.nbody == model.nbody
    assert check_start(state, model) is state


@pytest.mark.parametrize("changes, message", [
    ({"time": math.nan}, "time must be finite"),
    ({"time": math.inf}, "time must be finite"),
    ({"time": "0.1"}, "time must be a number"),
    ({"qvel": np.full(9, np.nan)}, "qvel is not finite"),
    ({"qpos": np.zeros(7)}, r"qpos has shape \(7,\), this robot needs 9"),
    ({"qacc_warmstart": np.zeros((3, 3))}, r"qacc_warmstart has shape \(3, 3\)"),
    ({"sensordata": np.zeros(6)}, "sensordata has shape"),
    ({"qpos": ["a"] * 9}, "qpos must be a vector of numbers"),
    ({"nbody": 12}, "taken from a model of 12 bodies, this robot has 8"),
    ({"controller": {}}, "controller must be a ControllerSnapshot, got dict"),
])  # fmt: skip
def test_a_start_state_that_does_not_fit_the_robot_is_refused_in_one_line(changes, message):
    from biped.sim.state import check_start

    state = _state(**changes)
    model = _model()
    with pytest.raises(BipedError, match=message) as err:
        check_start(state, model)
    assert "\n" not in str(err.value)
    with pytest.raises(BipedError, match=message):  # applying it checks it too: no path writes it unchecked
        import mujoco

        state.apply(model, mujoco.MjData(model))


@pytest.mark.parametrize("bad", [{}, None.__class__, 3.0, "final_state"])
def test_a_start_that_is_not_a_sim_state_is_refused(bad):
    from biped.sim.state import check_start

    with pytest.raises(BipedError, match="start must be a SimState"):
        check_start(bad)


# --- plain values in what the API returns (issue 18 item 4) ---------------------------------------


def test_plain_makes_every_numpy_value_a_python_one_recursively():
    from biped.sim.gait import plain

    summary = {"fell": np.bool_(True), "steps": np.int64(3), "distance_m": np.float64(0.25), "reason": "torso",
               "cot": None, "joints": ["ankle_left"], "pair": (np.float32(0.5), 2), "series": np.arange(3.0)}  # fmt: skip
    out = plain(summary)
    assert out == {"fell": True, "steps": 3, "distance_m": 0.25, "reason": "torso", "cot": None,
                   "joints": ["ankle_left"], "pair": (0.5, 2), "series": [0.0, 1.0, 2.0]}  # fmt: skip
    kinds = {key: type(value) for key, value in out.items()}
    assert kinds == {"fell": bool, "steps": int, "distance_m": float, "reason": str, "cot": type(None), "joints": list,
                     "pair": tuple, "series": list}  # fmt: skip
    assert type(out["pair"][0]) is float and all(type(v) is float for v in out["series"])


@pytest.mark.parametrize("gains, duration", [("walker", 1.0), ("p0", 5.5)])  # p0 falls, walker does not
def test_a_plain_summary_holds_only_python_numbers_whether_the_robot_fell_or_not(gains, duration):
    from biped.sim.gait import plain

    summary = plain(biped.simulate(gains, duration=duration).summary)

    def walk(value):
        if isinstance(value, dict):
            for item in value.values():
                walk(item)
        elif isinstance(value, (list, tuple)):
            for item in value:
                walk(item)
        else:
            assert value is None or type(value) in (bool, int, float, str), (value, type(value))

    walk(summary)


def test_the_objective_scores_a_vector_as_a_fitness_like_biped_fitness():
    objective = biped.GaitObjective()
    gains = biped.load_gains("walker")
    scored = objective.score(gains.to_vector())
    assert isinstance(scored, biped.Fitness)
    assert scored.F_t == pytest.approx(biped.fitness(biped.simulate(gains)).F_t, rel=1e-12)


def test_a_start_state_of_an_integer_beyond_the_float_range_and_apply_of_no_model_are_one_line():
    # qpos=10**400 was Python's OverflowError; apply(None, None) MuJoCo's many-line TypeError, apply(model, "x") an
    # AttributeError (hostile api3, s14)
    import mujoco

    from biped.sim.state import check_start

    state = _state()
    model = _model()
    with pytest.raises(BipedError, match="qpos must be a vector of numbers"):
        check_start(state.replace(qpos=10**400), model)
    for args, name in (((None, None), "model"), ((model, "x"), "data"), (("x", mujoco.MjData(model)), "model")):
        with pytest.raises(BipedError, match=f"SimState.apply's {name} must be a mujoco") as err:
            state.apply(*args)
        assert "\n" not in str(err.value)
