"""Step-to-step feedback: the DLQR, the input Jacobian, the [controller] step_feedback table and its modulator."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import biped
from biped.analysis.step_control import dlqr, input_jacobian
from biped.control.config import ControllerConfig
from biped.control.layout import PARAMS
from biped.control.modulation import Modulator
from biped.control.step_feedback import StepFeedbackConfig
from biped.errors import BipedError
from biped.sim.config import SimConfig
from biped.sim.section import COORDINATES, SECTION_NAMES, section_point, step_feedback

# --- the discrete LQR, by hand ------------------------------------------------------------


def scalar_riccati(a: float) -> tuple[float, float]:
    """x' = a x + u, Q = R = 1: P = q + a^2 P - a^2 P^2 / (1 + P), i.e. P^2 - a^2 P - 1 = 0; K = a P / (1 + P)."""
    p = (a * a + math.sqrt(a**4 + 4)) / 2
    return p, a * p / (1 + p)


def test_dlqr_of_an_unstable_scalar_system_is_the_golden_ratio():
    # a = 2: P = 2 + sqrt 5, K = 2 P / (1 + P) = (1 + sqrt 5) / 2, the closed loop 2 - K = 0.382
    d = dlqr([[2.0]], [[1.0]], [[1.0]], [[1.0]])
    assert d.cost[0, 0] == pytest.approx(2 + math.sqrt(5), rel=1e-12)
    assert d.gain[0, 0] == pytest.approx((1 + math.sqrt(5)) / 2, rel=1e-12)
    assert d.max_open_loop == 2.0 and d.max_closed_loop == pytest.approx(2 - (1 + math.sqrt(5)) / 2, rel=1e-12)


def test_dlqr_of_a_rotated_two_state_system_is_the_rotated_scalar_designs():
    # two decoupled axes a = 2 and a = 0.5 (B = Q = R = I), seen in a basis rotated by 30 degrees
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    t = np.array([[c, -s], [s, c]])
    a = t @ np.diag([2.0, 0.5]) @ t.T
    d = dlqr(a, t, np.eye(2), np.eye(2))
    (p1, k1), (p2, k2) = scalar_riccati(2.0), scalar_riccati(0.5)
    assert np.allclose(d.cost, t @ np.diag([p1, p2]) @ t.T, rtol=0, atol=1e-12)
    assert np.allclose(d.gain, np.diag([k1, k2]) @ t.T, rtol=0, atol=1e-12)  # u = K t^T x in the rotated input
    assert np.allclose(sorted(np.abs(d.closed_loop)), sorted([0.5 - k2, 2.0 - k1]), rtol=0, atol=1e-12)
    assert d.max_closed_loop < 1 < d.max_open_loop


def test_dlqr_refuses_bad_shapes_and_a_free_input():
    with pytest.raises(BipedError, match=r"B must be a 2 x n matrix, got shape \(3, 1\)"):
        dlqr(np.eye(2), np.ones((3, 1)), np.eye(2), np.eye(1))
    with pytest.raises(BipedError, match="R must be positive definite"):
        dlqr(np.eye(2), np.ones((2, 1)), np.eye(2), np.zeros((1, 1)))


def test_input_jacobian_is_exact_on_a_linear_response_and_skips_missing_samples():
    b = np.array([[1.0, -2.0], [0.5, 3.0], [0.0, 4.0]])
    jac, failed = input_jacobian(lambda u: b @ u + 1.0, [0.0, 0.0], [0.1, 0.2], points=3)
    assert np.allclose(jac, b, rtol=0, atol=1e-12) and failed == ()
    # the second input's negative side is missing (a fall): a one-sided fit of the same line
    jac, failed = input_jacobian(lambda u: None if u[1] < 0 else b @ u, [0.0, 0.0], [0.1, 0.2], points=2)
    assert np.allclose(jac, b, rtol=0, atol=1e-12) and failed == ()
    jac, failed = input_jacobian(lambda u: None if u[0] != 0 else b @ u, [0.0, 0.0], [0.1, 0.2])
    assert failed == (0,) and np.all(np.isnan(jac[:, 0])) and np.allclose(jac[:, 1], b[:, 1])


def test_input_jacobian_is_the_central_difference_by_default_and_a_design_is_read_only():
    """u^3 at 0 with step h: the central difference (h^3 + h^3) / 2h = h^2 from 3 calls; the 5-point line fit
    (points=2) would be sum(t y) / sum(t^2) = 34 h^4 / 10 h^2 = 3.4 h^2."""
    calls = []
    jac, failed = input_jacobian(lambda u: calls.append(u) or u**3, [0.0], [0.1])
    assert jac == pytest.approx(np.array([[0.01]]), rel=1e-12) and failed == () and len(calls) == 3
    jac, _ = input_jacobian(lambda u: u**3, [0.0], [0.1], points=2)
    assert jac == pytest.approx(np.array([[0.034]]), rel=1e-12)
    d = dlqr(np.array([[2.0]]), np.eye(1), np.eye(1), np.eye(1))
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.gain = np.zeros((1, 1))


# --- the table --------------------------------------------------------------------------------

TABLE = {
    "params": ["theta_sp2", "kpo"],
    "coordinates": ["hip_vx", "pitch"],
    "fixed_point": [0.7, 0.1],
    "gain": [[0.5, -1.0], [10.0, 0.0]],
    "limit": [0.05, 2.0],
}


def test_the_offset_is_minus_gain_times_error_clipped_to_the_limit():
    design = StepFeedbackConfig.from_mapping(TABLE)
    # x - x* = (0.02, -0.01): u = -(0.5 * 0.02 + 0.01, 10 * 0.02) = (-0.02, -0.2), inside the limits
    assert np.allclose(design.offset([0.72, 0.09]), [-0.02, -0.2], rtol=0, atol=1e-15)
    # x - x* = (-0.5, 0): u = (0.25, 5) clipped to (0.05, 2)
    assert np.array_equal(design.offset([0.2, 0.1]), [0.05, 2.0])
    assert np.array_equal(design.offset([1.2, 0.1]), [-0.05, -2.0])


@pytest.mark.parametrize("change, message", [
    ({"gain": [[0.5, -1.0]]}, r"step_feedback.gain must be 2 rows \(one per parameter\) of 2 numbers"),
    ({"params": ["theta_sp9", "kpo"]}, "step_feedback.params: unknown controller parameter 'theta_sp9'"),
    ({"limit": [0.05, 0.0]}, "every controller.step_feedback.limit must be > 0"),
    ({"fixed_point": [0.7]}, r"step_feedback.fixed_point must be a list of 2 numbers"),
    ({"gain": [[0.5, float("nan")], [10.0, 0.0]]}, r"step_feedback.gain\[0\]\[1\] must be finite, got nan"),
    ({"params": ["kpo", "kpo"]}, "step_feedback.params names an entry twice"),
    ({"extra": 1}, "unknown controller.step_feedback key 'extra'; known: params, coordinates, fixed_point, gain, limit"),
    # a string is not a list (its characters would be names or numbers), nor is a number
    ({"params": "kpo"}, r"step_feedback.params must be a non-empty list of names, got 'kpo'"),
    ({"coordinates": 7}, r"step_feedback.coordinates must be a non-empty list of names, got 7"),
    ({"params": []}, r"step_feedback.params must be a non-empty list of names, got \[\]"),
    ({"gain": "05"}, r"step_feedback.gain must be 2 rows \(one per parameter\) of 2 numbers, got '05'"),
    ({"gain": 5}, r"step_feedback.gain must be 2 rows \(one per parameter\) of 2 numbers, got 5"),
    ({"fixed_point": "07"}, r"step_feedback.fixed_point must be a list of 2 numbers, got '07'"),
    ({"limit": 0.05}, r"step_feedback.limit must be a list of 2 numbers, got 0.05"),
])  # fmt: skip
def test_a_bad_table_is_one_line_naming_the_key(change, message):
    with pytest.raises(BipedError, match=message) as info:
        ControllerConfig.from_mapping({"step_feedback": {**TABLE, **change}}, source="the test's controller")
    assert "\n" not in str(info.value) and "controller.step_feedback" in str(info.value)


def test_a_missing_key_names_it_and_the_command_that_writes_a_table():
    table = {k: v for k, v in TABLE.items() if k != "limit"}
    with pytest.raises(BipedError, match="controller.step_feedback needs the key 'limit'.*`biped analyze --design-step-feedback FILE.json`"):
        ControllerConfig(step_feedback=table)


def test_an_unknown_section_coordinate_is_refused_when_the_walk_starts():
    config = ControllerConfig(step_feedback={**TABLE, "coordinates": ["hip_vx", "tilt"]})
    with pytest.raises(BipedError, match="unknown section coordinate 'tilt'; the coordinates are hip_z, pitch"):
        biped.simulate("walker", duration=0.1, controller=config)


def test_off_by_default_and_absent_from_the_controller_table():
    assert ControllerConfig().step_feedback is None and step_feedback(ControllerConfig()) is None
    assert "step_feedback" not in ControllerConfig().to_dict()
    on = ControllerConfig(step_feedback=TABLE)
    assert on.to_dict()["step_feedback"] == TABLE
    assert ControllerConfig.from_mapping(on.to_dict()) == on  # the table round-trips


# --- the modulator in a walk -----------------------------------------------------------------


class ParamsSpy(Modulator):
    def __init__(self):
        self.rows = []

    def at_tick(self, tick, time, params):
        self.rows.append(params.copy())


def test_at_every_exchange_exactly_the_named_params_move_by_the_computed_offset():
    config = ControllerConfig(step_feedback=TABLE)
    spy = ParamsSpy()
    traj = biped.simulate("walker", duration=4.0, controller=config, modulators=spy)
    plain = biped.simulate("walker", duration=0.003, modulators=(nominal := ParamsSpy()))
    assert plain.summary["steps"] == 0
    p0, rows = nominal.rows[0], np.array(spy.rows)
    idx = [getattr(PARAMS.at, n) for n in TABLE["params"]]
    cols = [COORDINATES.index(c) for c in TABLE["coordinates"]]
    states = traj.exchange_states
    assert len(states) >= 3
    ticks = np.searchsorted(traj.time, [s.time for s in states])
    expected = np.tile(p0, (rows.shape[0], 1))
    for k, (tick, state) in enumerate(zip(ticks, states)):
        e = section_point(state)[cols] - np.array(TABLE["fixed_point"])  # by hand: -G e, clipped
        g = np.array(TABLE["gain"])
        u = np.clip(-g @ e, -np.array(TABLE["limit"]), np.array(TABLE["limit"]))
        expected[tick:, idx] = p0[idx] + u
    assert np.allclose(rows, expected, rtol=0, atol=1e-12)
    assert np.array_equal(rows[: ticks[0]], np.tile(p0, (ticks[0], 1)))  # the first step: nominal


def test_restarting_from_an_exchange_state_reproduces_the_fed_back_walk_bit_for_bit():
    config = ControllerConfig(step_feedback=TABLE)
    whole = biped.simulate("walker", duration=4.0, controller=config)
    state = whole.exchange_states[2]
    assert state.at_exchange
    rest = biped.simulate("walker", duration=4.0 - state.time, start=state, controller=config)
    i = np.searchsorted(whole.time, state.time)
    n = rest.time.size
    assert np.array_equal(rest.qpos, whole.qpos[i : i + n])


def test_a_walk_without_step_feedback_is_unchanged_by_the_new_table_and_flag():
    plain = biped.simulate("robust-v1", duration=5.5)
    sim = SimConfig.for_gains("robust-v1")
    same = biped.simulate("robust-v1", duration=5.5, controller=dataclasses.replace(sim.controller, step_feedback=None))
    assert np.array_equal(plain.qpos, same.qpos) and plain.summary == same.summary


# --- the design on the shipped robust -------------------------------------------------------


def test_the_designed_gain_shrinks_robusts_multipliers_and_walks():
    from biped.experiments.step_feedback import design_step_feedback, gain_set_with

    design = design_step_feedback("robust-v1")
    r = design.a.shape[0]
    assert design.a.shape == (r, r) and design.b.shape == (r, 3) and r >= 1
    assert design.lqr.max_closed_loop < design.lqr.max_open_loop
    assert np.allclose(sorted(np.abs(np.linalg.eigvals(design.a - design.b @ design.lqr.gain))),
                       sorted(np.abs(design.lqr.closed_loop)))  # fmt: skip
    table = design.config
    assert table.params == ("theta_sp2", "kpo", "theta_sp3") and table.coordinates == SECTION_NAMES
    assert np.array(table.gain).shape == (3, len(SECTION_NAMES))
    assert table.limit == pytest.approx((0.08, 4.0, 0.08))
    data = gain_set_with("robust-v1", design, source="robust-v1")
    assert data["controller"]["balance_feedback"] == "swing-hip"  # robust's own settings kept
    walk = biped.simulate(biped.control.gains.Gains.from_mapping(data["gains"]), duration=20.0,
                          spec=SimConfig.for_gains("robust-v1").robot,
                          controller=ControllerConfig.from_mapping(data["controller"]))  # fmt: skip
    assert not walk.summary["fell"]


def test_a_design_under_a_config_writes_the_configs_settings_so_the_file_walks_the_designed_cycle(tmp_path):
    """Designed on robust-v1 with [robot] friction 0.9, the file carries friction 0.9: walked alone it is the design's walk."""
    from biped.control.gains import load_gain_set
    from biped.experiments.step_feedback import design_step_feedback, write_gain_set

    sim = SimConfig.for_gains("robust-v1", {"robot": {"friction": 0.9}})
    design = design_step_feedback("robust-v1", sim=sim, duration=20.0)
    path = write_gain_set(tmp_path / "sf.json", "robust-v1", design, source="robust-v1", sim=sim, config_source="c.toml")
    data = json.loads(path.read_text())
    own = load_gain_set("robust-v1").settings
    assert data["robot"] == {**own["robot"], "friction": 0.9}  # only what the config changed is added
    assert {k: v for k, v in data["controller"].items() if k != "step_feedback"} == own["controller"]
    assert "initial" not in data  # the config left the start alone
    assert "--config c.toml  (the gains and settings are robust-v1's, with c.toml's where they differ;" in data["provenance"][0]
    alone = SimConfig.for_gains(str(path))
    assert alone.robot == sim.robot and alone.controller.step_feedback == design.config
    designed = dataclasses.replace(sim, controller=dataclasses.replace(sim.controller, step_feedback=design.config))
    a = biped.simulate(load_gain_set(str(path)).gains, **{**alone.simulate_kwargs(), "duration": 5.0})
    b = biped.simulate(load_gain_set("robust-v1").gains, **{**designed.simulate_kwargs(), "duration": 5.0})
    assert np.array_equal(a.qpos, b.qpos)


def test_the_shipped_robust_step_is_its_own_design_and_off_takes_it_out():
    from biped.control.gains import load_gain_set
    from biped.experiments.step_feedback import design_step_feedback

    shipped = load_gain_set("robust-step")
    table = ControllerConfig.from_mapping(shipped.settings["controller"]).step_feedback
    again = design_step_feedback("robust-step").config  # designed on its own gains, its step feedback taken out
    assert again.params == table.params and again.coordinates == table.coordinates and again.limit == table.limit
    assert np.allclose(again.gain, table.gain, rtol=1e-9, atol=0) and np.allclose(again.fixed_point, table.fixed_point)
    # [controller] step_feedback = "off" walks the same gains and settings without it, bit for bit
    off = SimConfig.for_gains("robust-step", {"controller": {"step_feedback": "off"}})
    assert off.controller.step_feedback is None
    assert shipped.gains.to_dict() == json.loads((Path(biped.__file__).parent / "gains" / "robust-step.json")
                                                 .read_text())["gains"]  # fmt: skip
    without = {**shipped.settings["controller"]}
    del without["step_feedback"]
    plain = biped.simulate(shipped.gains, duration=5.5, controller=ControllerConfig.from_mapping(without))
    same = biped.simulate("robust-step", duration=5.5, controller=off.controller)
    assert np.array_equal(plain.qpos, same.qpos)
    fed = biped.simulate("robust-step", duration=5.5)
    assert not fed.summary["fell"] and not np.array_equal(plain.qpos[: fed.qpos.shape[0]], fed.qpos[: plain.qpos.shape[0]])


def test_a_design_is_a_value_hashable_and_read_only_as_its_controller_config_is():
    config = ControllerConfig(step_feedback=TABLE)
    assert hash(config) == hash(ControllerConfig(step_feedback=TABLE))  # a config with a design is a dict key
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.step_feedback.limit = (1.0,)  # a shipped design is not edited in place


def test_the_table_round_trips_through_a_run_folders_config_toml():
    from biped.experiments.config import to_toml
    from biped.inputs import parse_toml

    config = ControllerConfig(step_feedback=TABLE)
    text = to_toml({"controller": config.to_dict()})
    assert ControllerConfig.from_mapping(parse_toml(text, source="config.toml")["controller"]) == config
    assert "step_feedback" not in to_toml({"controller": ControllerConfig().to_dict()})


@pytest.mark.slow
def _same_to_rounding(a, b, rel: float = 1e-9) -> bool:
    """``a == b`` for JSON-like values, floats within ``rel`` of each other (the kinds and every key exact)."""
    if isinstance(a, float) or isinstance(b, float):
        return isinstance(a, (int, float)) and isinstance(b, (int, float)) and math.isclose(a, b, rel_tol=rel, abs_tol=1e-12)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same_to_rounding(a[k], b[k], rel) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(_same_to_rounding(x, y, rel) for x, y in zip(a, b))
    return a == b


def test_same_to_rounding_is_exact_but_for_the_last_digits():
    assert _same_to_rounding({"k": [[1.0, -2.5e-6]], "p": ["kpo"]}, {"k": [[1.0 + 1e-14, -2.5e-6 * (1 + 1e-13)]], "p": ["kpo"]})
    assert not _same_to_rounding({"k": [[1.0]]}, {"k": [[1.0 + 1e-6]]})
    assert not _same_to_rounding({"k": [1.0], "p": "kpo"}, {"k": [1.0], "p": "kp1"})
    assert not _same_to_rounding({"k": [1.0]}, {"k": [1.0], "extra": 1})
    assert not _same_to_rounding([1.0, 2.0], [1.0])


def test_biped_analyze_designs_and_writes_a_gain_set_that_walks(tmp_path, capfd):
    from _cli import assert_one_line_error, run_main

    from biped.control.gains import load_gain_set

    assert_one_line_error(run_main(capfd, "analyze", "--gains", "robust-v1", "--design-step-feedback", tmp_path / "x.txt"),
                          "--design-step-feedback takes the gain set file to write, FILE.json")  # fmt: skip
    out = tmp_path / "robust-step.json"
    # robust-step's own gains and settings (its step feedback taken out): robust's as it shipped with it
    proc = run_main(capfd, "analyze", "--gains", "robust-step", "--design-step-feedback", out)
    assert proc.returncode == 0, proc.stderr
    assert "A (state)             3 x 3" in proc.stdout and "max |lambda|          0.595 -> 0.323" in proc.stdout
    written, shipped = load_gain_set(out), load_gain_set("robust-step")
    # The shipped set is its output: every setting the same, the design's numbers (finite-difference Jacobians,
    # then the Riccati solve, through this machine's BLAS) to the last digits a machine differs by (1e-14
    # relative seen between two machines here; the guide's ~1e-11 across machines).
    assert written.gains == shipped.gains
    assert _same_to_rounding(written.settings, shipped.settings), (written.settings, shipped.settings)
    proc = run_main(capfd, "analyze", "--gains", "robust-v1", "--design-step-feedback", out, "--step-feedback-params", "theta_sp2")
    assert proc.returncode == 0, proc.stderr
    assert "B (params)            3 x 1: theta_sp2" in proc.stdout
    assert load_gain_set(out).settings["controller"]["step_feedback"]["params"] == ["theta_sp2"]


def test_the_design_flags_bad_input_is_one_line(tmp_path, capfd):
    from _cli import assert_one_line_error, run_main

    assert_one_line_error(run_main(capfd, "analyze", "--gains", "robust-v1", "--design-step-feedback", tmp_path / "a.json",
                                  "--step-feedback-params", "theta_sp2,ki3"),
                          "step feedback cannot move 'ki3'; it can move theta_sp2, kpo, theta_sp3, omega_sp2")  # fmt: skip
    assert_one_line_error(run_main(capfd, "analyze", "--gains", "robust-v1", "--step-feedback-params", "kpo"),
                          "--step-feedback-params chooses what --design-step-feedback moves; give that too")
    assert not (tmp_path / "a.json").exists()
    (tmp_path / "file").write_text("")
    (tmp_path / "link.json").symlink_to(tmp_path / "nowhere")
    for target, fragment in [(tmp_path / "absent" / "a.json", "absent does not exist"),
                             (tmp_path / "file" / "a.json", "file is not a folder"),
                             (tmp_path / "link.json", "is a symbolic link")]:  # fmt: skip
        assert_one_line_error(run_main(capfd, "analyze", "--gains", "robust-v1", "--design-step-feedback", target), fragment)


@pytest.mark.slow
def test_a_tail_that_strays_past_the_tolerance_is_designed_with_a_larger_one(tmp_path, capfd):
    """robust with the swing-foot clearance: now and then a step lands 1.5-1.9 scaled units off its cycle."""
    from _cli import assert_one_line_error, run_main

    from biped.control.gains import load_gain_set

    config = tmp_path / "clearance.toml"
    config.write_text('[controller]\npush_off_end = "toe-off"\nswing_foot_pitch = -0.05\n')
    out = tmp_path / "sf.json"
    args = ("analyze", "--gains", "robust", "--config", config, "--design-step-feedback", out)
    refused = run_main(capfd, *args)
    assert_one_line_error(refused, "no limit cycle to design step feedback on: the section points do not settle within 1 "
                                   "of the fixed point")  # fmt: skip
    assert "a larger tolerance (biped analyze --tolerance) accepts" in refused.stderr
    assert not out.exists()
    proc = run_main(capfd, *args, "--tolerance", "2", "--json")
    assert proc.returncode == 0, proc.stderr
    design = json.loads(proc.stdout)
    assert design["tolerance"] == 2.0 and design["state_dimension"] == 7  # 5 without the clearance
    assert design["max_closed_loop"] < design["max_open_loop"]
    written = json.loads(out.read_text())
    assert "--tolerance 2" in written["provenance"][0]
    assert load_gain_set(out).settings["controller"]["step_feedback"]["params"] == ["theta_sp2", "kpo", "theta_sp3"]
    assert_one_line_error(run_main(capfd, "analyze", "--gains", "robust", "--tolerance", "0"),
                          "--tolerance is a distance in scaled RMS units and must be > 0, got 0; the default is 1")


def test_every_parameter_the_design_can_move_is_a_params_entry():
    from biped.experiments.step_feedback import INPUT_SCALE, PARAMS_DEFAULT

    assert set(INPUT_SCALE) <= set(PARAMS.names) and set(PARAMS_DEFAULT) <= set(INPUT_SCALE)


@pytest.mark.parametrize("floor_step", [None, (0.4, -0.02)])
def test_the_viewers_episode_feeds_back_as_simulate_does(floor_step):
    from biped.sim.terrain import Terrain
    from biped.viewer.episode import LiveEpisode

    # on the step, the table feeds the hip's height back too (measured above the floor it stands on)
    table = TABLE if floor_step is None else {**TABLE, "coordinates": ["hip_vx", "hip_z"], "fixed_point": [0.7, 0.5],
                                              "gain": [[0.5, 1.0], [10.0, 0.0]]}  # fmt: skip
    config = ControllerConfig(step_feedback=table)
    terrain = None if floor_step is None else Terrain.step(*floor_step)
    traj = biped.simulate("walker", duration=3.0, controller=config, terrain=terrain)
    if terrain is not None:
        assert traj.qpos[-1, 0] > floor_step[0] + 0.3 and not traj.summary["fell"]  # it walked down the step
    episode = LiveEpisode("walker", controller=config, terrain=terrain)
    rows = []
    for _ in range(len(traj.time)):
        episode.tick()
        rows.append(episode.tick_qpos.copy())
    assert np.array_equal(np.array(rows), traj.qpos) and len(traj.exchange_states) >= 3
    assert not np.array_equal(traj.qpos, biped.simulate("walker", duration=3.0).qpos)  # it did feed back


def test_after_a_floor_step_the_fed_back_hip_height_counts_from_the_new_floor():
    # The section's hip_z is the hip's height above the floor under the support ankle: 2 cm lower
    # ground is not a 2 cm state error (it would move theta_sp2 at every exchange from there on).
    from biped.sim.terrain import Terrain

    class Sections(Modulator):
        def __init__(self):
            self.points = []

        def at_exchange(self, section, params):
            self.points.append(section.copy())

    edge, dz = 3.5, -0.02
    terrain = Terrain.step(edge, dz)
    seen = Sections()
    traj = biped.simulate("robust-step", duration=12.0, terrain=terrain, modulators=seen)
    assert not traj.summary["fell"] and traj.qpos[-1, 0] > edge + 1.0
    states = traj.exchange_states
    assert len(seen.points) == len(states) - (states[-1].time >= traj.time[-1])  # (the last one may be the end)
    x = [states[k].qpos[0] for k in range(len(seen.points))]  # m, the hip's x at each exchange
    low = [k for k in range(len(x)) if x[k] > edge + 0.6]  # the support foot well past the edge
    high = [k for k in range(3, len(x)) if x[k] < edge - 0.3]
    assert len(low) >= 3 and len(high) >= 3
    fed = np.array([seen.points[k][0] for k in low])
    raw = np.array([states[k].qpos[1] for k in low])
    assert np.allclose(fed, raw - dz, rtol=0, atol=1e-12)  # measured above the lower floor
    before = np.mean([seen.points[k][0] for k in high])
    assert abs(fed.mean() - before) < 0.005  # the plane's hip height again, not 2 cm less


def test_input_jacobian_refuses_bad_steps_and_points_and_needs_two_samples_a_column():
    line = lambda u: np.array([2.0 * u[0]])  # noqa: E731
    for inputs, steps in (([0.0], [0.1, 0.1]), ([[0.0]], [[0.1]])):  # lengths differ; 2-D though equal
        with pytest.raises(BipedError, match="inputs and steps must be 1-D of the same length"):
            input_jacobian(line, inputs, steps)
    for steps in ([0.0], [-0.1], [float("nan")]):
        with pytest.raises(BipedError, match="every finite-difference step must be finite and > 0"):
            input_jacobian(line, [0.0], steps)
    for points in (0, True, 1.0, "2"):
        with pytest.raises(BipedError, match="points must be an integer >= 1"):
            input_jacobian(line, [0.0], [0.1], points=points)
    # only the nominal and one side at one step: two samples, a slope all the same
    jac, failed = input_jacobian(lambda u: None if abs(u[0]) > 0.15 or u[0] < 0 else line(u), [0.0], [0.1], points=2)
    assert failed == () and jac[0, 0] == pytest.approx(2.0)
    # the nominal alone: no slope
    jac, failed = input_jacobian(lambda u: line(u) if u[0] == 0 else None, [0.0], [0.1])
    assert failed == (0,) and np.isnan(jac[0, 0])
