import dataclasses
import math

import numpy as np
import pytest

from biped.errors import BipedError
from biped.criteria import PAPER_WEIGHTS, Fitness, FitnessConfig, fall_at_start, fitness
from biped.sim.simulate import simulate
from biped.sim.trajectory import Trajectory

CFG = FitnessConfig()


def hand_built(*, t_b=2.1, t_e=5.5, distance=1.1, energy=50.0, torso=0.1, swing_thigh=0.15, sp2=0.3, sp3=0.05, support=0):
    """A trajectory with constant angles, so every integral is a product."""
    period = 0.003
    n = round(t_b / period)
    thigh = np.zeros((n, 2))
    thigh[:, 1 - support] = swing_thigh  # the non-support leg swings
    thigh[:, support] = -0.2  # the support thigh does not count in IAE_h1
    summary = dict(steps=3, distance_m=distance, balance_time_s=t_b, fell=t_b < t_e, fall_reason=None, energy_J=energy, cost_of_transport=None, mean_speed_mps=0.0, duration_s=t_e)
    info = dict(gains=dict(theta_sp2=sp2, theta_sp3=sp3), control_period_s=period)
    return Trajectory(
        time=np.arange(n) * period,
        torso_pitch=np.full(n, torso),
        thigh=thigh,
        support=np.full(n, support, dtype=np.int8),
        summary=summary,
        info=info,
    )


def test_each_criterion_against_a_hand_computation():
    f = fitness(hand_built())
    assert f.F_l == pytest.approx(1.1 / (CFG.max_speed * 5.5))  # eq. (7)
    assert f.F_b == pytest.approx(2.1 / 5.5)  # eq. (8)
    e_max = CFG.e_max_step * CFG.max_step_rate * 5.5  # eq. (10)
    assert f.F_e == pytest.approx(1 - 50.0 * 5.5 / (e_max * 2.1))  # eq. (11)
    iae_h1 = abs(1 - 0.15 / 0.3) * 2.1  # eqs. (12), (14)
    iae_h2 = abs(1 - 0.1 / 0.05) * 2.1  # eqs. (13), (15), as printed: 0.05 rad is far above the guard
    assert f.F_c == pytest.approx(1 - (iae_h1 + iae_h2) / (2 * 2.1))  # eq. (16)
    assert f.F_t == pytest.approx(3 * f.F_l + 2 * f.F_b + 1 * f.F_e + 1 * f.F_c)  # eq. (6)
    assert f.F_f == 0.0  # a summary without foot_flat_fraction (a record built by hand): no flat stance counted


def test_a_record_without_its_control_period_takes_it_from_its_ticks_or_the_controllers_3_ms():
    """A record built by hand that starts at 1.5 s (as a walk restarted from an exchange state does), its info
    without control_period_s: the IAEs hold each tick for the ticks' spacing (eqs. 14-15 by hand), nothing
    counts before the first tick, and a one-tick episode has balanced one control period (3 ms): it is scored."""
    from biped.criteria import controller_iae

    traj = hand_built()
    later = dataclasses.replace(traj, time=traj.time + 1.5, info={"gains": traj.info["gains"]})
    iae_h1, iae_h2 = abs(1 - 0.15 / 0.3) * 2.1, abs(1 - 0.1 / 0.05) * 2.1
    assert controller_iae(later, 0.3, 0.05, floor=CFG.setpoint_floor) == pytest.approx((iae_h1, iae_h2), rel=1e-12)
    assert controller_iae(later, 0.3, 0.05, floor=CFG.setpoint_floor, until=1.5) == (0.0, 0.0)
    one = hand_built(t_b=0.003, energy=0.0)
    one = dataclasses.replace(one, info={"gains": one.info["gains"]})
    assert fitness(one).F_e == 1.0  # eq. (11) with no energy spent, not the criterion floor of a start fall


def test_the_criteria_without_weight_are_reported_and_only_periodicity_waits_for_one():
    """With the paper's weights F_f, F_v, F_cot and F_u carry no weight but are computed all the same (the
    journal and the report show them); F_p, the one lazy criterion (it costs a section point per exchange), is
    0 until it has a weight."""
    traj = simulate("learned", record="fitness", duration=10.0)
    plain = fitness(traj)
    assert plain.F_f == pytest.approx(traj.summary["foot_flat_fraction"]) and plain.F_f > 0.0
    assert plain.F_v != 0.0 and plain.F_cot != 0.0 and plain.F_u != 0.0
    assert plain.F_p == 0.0 and fitness(traj, config=FitnessConfig(periodic_weight=1.0)).F_p > 0.3


def test_swing_error_follows_whichever_leg_swings():
    assert fitness(hand_built(support=0)).F_c == pytest.approx(fitness(hand_built(support=1)).F_c)


def test_weights_weigh_the_criteria():
    traj = hand_built()
    base = fitness(traj)
    f = fitness(traj, weights=(1, 0, 0, 0))
    assert f.F_t == pytest.approx(base.F_l)
    assert fitness(traj, weights=(0, 0, 2, 1)).F_t == pytest.approx(2 * base.F_e + base.F_c)


def test_setpoint_near_zero_does_not_explode():
    f = fitness(hand_built(sp3=0.0, sp2=1e-12))
    assert all(math.isfinite(v) for v in f)
    # with the floor, a torso at 0.005 rad against a setpoint of 0 counts as error 0.5 (not infinity)
    f2 = fitness(hand_built(sp3=0.0, torso=0.005, sp2=0.3, swing_thigh=0.3))
    assert f2.F_c == pytest.approx(1 - (0 + 0.5 * 2.1) / (2 * 2.1))


def test_the_setpoint_guard_acts_only_near_zero():
    """Eq. (13) as printed for every setpoint a gait can track; the floor only below 0.01 rad."""
    assert CFG.setpoint_floor == 0.01
    for sp3 in (0.07, 0.03, 0.011):  # the torso 50 % past its setpoint: a normalised error of 0.5, as printed
        f = fitness(hand_built(sp3=sp3, torso=1.5 * sp3))
        assert f.F_c == pytest.approx(1 - (abs(1 - 0.15 / 0.3) * 2.1 + 0.5 * 2.1) / (2 * 2.1))
    smaller = [fitness(hand_built(sp3=sp3, torso=0.06)).F_c for sp3 in (0.07, 0.05, 0.03)]
    assert smaller == sorted(smaller, reverse=True)  # shrinking theta_sp3 below the pitch is penalised


def test_runaway_power_and_errors_are_bounded():
    f = fitness(hand_built(energy=1e6, torso=50.0))
    assert f.F_e == CFG.criterion_floor and f.F_c == CFG.criterion_floor


def test_immediate_fall_is_finite():
    traj = hand_built(t_b=0.003, energy=1.0)
    assert all(math.isfinite(v) for v in fitness(traj))


def test_walking_beats_falling_with_the_papers_weights():
    walk, fall = fitness(simulate("walker", record="fitness")), fitness(simulate("p0", record="fitness"))
    assert walk.F_b == 1.0 and fall.F_b < 0.5
    assert walk.F_t > fall.F_t


@pytest.mark.parametrize("weights", [(1, 2, 3), (1, 2, "x", 4), "3,2,1,1", (1, 1, float("nan"), 1)])
def test_bad_weights(weights):
    with pytest.raises(BipedError, match="weight"):
        fitness(hand_built(), weights=weights)


def test_bad_fitness_config():
    with pytest.raises(BipedError, match="fitness.max_speed must be > 0"):
        FitnessConfig(max_speed=0.0)
    with pytest.raises(BipedError, match="unknown fitness parameter 'x_max'"):
        FitnessConfig.from_mapping({"x_max": 5.0})


@pytest.mark.parametrize("traj, config, fragment", [
    (None, None, "fitness scores a biped.simulate trajectory, got NoneType"),
    ("walk.npz", None, "fitness scores a biped.simulate trajectory, got str"),
    ("hand", {"max_speed": 2.0}, "fitness's config must be a FitnessConfig"),
])
def test_a_wrong_argument_is_one_line(traj, config, fragment):
    with pytest.raises(BipedError) as info:
        fitness(hand_built() if traj == "hand" else traj, config=config)
    assert str(info.value).startswith(fragment) and "\n" not in str(info.value)


def test_paper_weights():
    assert PAPER_WEIGHTS == (3, 2, 1, 1)


def test_extra_horizon_scores_balance_over_the_whole_simulation():
    cfg = FitnessConfig(extra_horizon=4.5)
    scored = fitness(simulate("walker", record="fitness"))  # the paper's 5.5 s
    longer = fitness(simulate("walker", record="fitness", duration=10.0), config=cfg)
    assert longer.F_b == 1.0
    assert longer.F_l == pytest.approx(scored.F_l, rel=1e-3)  # scored over the first 5.5 s
    assert longer.F_c == pytest.approx(scored.F_c, abs=1e-3)
    # knocked over after the scored 5.5 s: the paper's score would not see it, this one does
    knocked = simulate("walker", record="fitness", duration=10.0, push=(7.0, 25.0))
    assert knocked.summary["fell"] and knocked.summary["balance_time_s"] > 5.5
    f = fitness(knocked, config=cfg)
    assert f.F_b == pytest.approx(knocked.summary["balance_time_s"] / 10.0)
    assert f.F_l == pytest.approx(longer.F_l)
    with pytest.raises(BipedError, match="extra_horizon"):
        fitness(simulate("walker", record="fitness", duration=4.0), config=cfg)


def test_flat_and_periodic_terms_add_to_the_total():
    traj = simulate("learned", record="fitness", duration=20.0)
    plain = fitness(traj)
    extended = fitness(traj, config=FitnessConfig(flat_weight=2.0, periodic_weight=1.0))
    assert extended.F_f == pytest.approx(traj.summary["foot_flat_fraction"])
    assert 0.3 < extended.F_p <= 1.0
    assert extended.F_t == pytest.approx(plain.F_t + 2.0 * extended.F_f + extended.F_p)


def test_periodicity_of_a_falling_walk_is_zero_and_of_an_exact_repeat_is_one():
    from biped.criteria import periodicity

    assert periodicity(simulate("p0", record="fitness")) == 0.0
    walk = simulate("learned", record="fitness", duration=10.0)
    one = walk.exchange_states[4]
    twin = one.replace(
        controller=dataclasses.replace(one.controller, state=dataclasses.replace(one.controller.state, support="left" if one.controller.state.support == "right" else "right")),
        qpos=np.concatenate([one.qpos[:3], one.qpos[6:9], one.qpos[3:6]]),
        qvel=np.concatenate([one.qvel[:3], one.qvel[6:9], one.qvel[3:6]]),
    )  # the same section point with the legs' roles swapped
    walk.exchange_states = [one, twin] * 5
    assert periodicity(walk) == pytest.approx(1.0)


def test_a_fall_at_t0_scores_below_any_walk():
    """A robot that diverges before its first tick has no power and no controller error to average."""
    import dataclasses

    traj = simulate("p0", record="fitness")
    start = dataclasses.replace(traj, summary={**traj.summary, "balance_time_s": 0.0, "fell": True, "fall_reason": "diverged",
                                               "energy_J": 0.0, "distance_m": 0.0, "steps": 0},
                                time=traj.time[:0], torso_pitch=traj.torso_pitch[:0], thigh=traj.thigh[:0],
                                support=traj.support[:0], support_ankle_x=traj.support_ankle_x[:0], work=traj.work[:0])  # fmt: skip
    at_once = fitness(start)
    config = FitnessConfig()
    assert at_once.F_e == at_once.F_c == config.criterion_floor and at_once.F_l == at_once.F_b == 0.0
    assert at_once.F_t < fitness(traj).F_t  # p0 walks four steps before it falls: better
    for weights, cfg in ((PAPER_WEIGHTS, config), ((0, 1, 0, 0), FitnessConfig(speed_weight=0.3, transport_weight=1.0, flat_weight=0.5))):
        assert fall_at_start(weights=weights, config=cfg) == fitness(start, weights=weights, config=cfg)  # the unsimulated episode's score


def test_the_speed_term_scores_the_distance_to_the_target_speed():
    traj = hand_built(distance=1.05, t_b=2.1)  # 0.5 m/s over the balance time
    at = fitness(traj, config=FitnessConfig(speed_weight=2.0, target_speed=0.5))
    assert at.F_v == pytest.approx(1.0)
    off = fitness(traj, config=FitnessConfig(speed_weight=2.0, target_speed=0.8))
    assert off.F_v == pytest.approx(1 - 0.3 / 0.8)
    plain = fitness(traj)
    assert off.F_t == pytest.approx(plain.F_t + 2.0 * off.F_v) and plain.F_t == pytest.approx(
        3 * plain.F_l + 2 * plain.F_b + plain.F_e + plain.F_c)  # off by default: the paper's F_t
    assert fitness(hand_built(distance=10.0), config=FitnessConfig(target_speed=0.5)).F_v == CFG.criterion_floor


def test_the_speed_floor_scores_only_walking_slower_than_the_target():
    # 1.4 m over 2 s: 0.7 m/s
    fast, slow, still = hand_built(distance=1.4, t_b=2.0), hand_built(distance=1.2, t_b=2.0), hand_built(distance=0.0)
    floor = FitnessConfig(speed_weight=3.0, target_speed=0.66, speed_mode="floor")
    target = FitnessConfig(speed_weight=3.0, target_speed=0.66)
    assert fitness(fast, config=floor).F_v == 1.0  # above the floor: no penalty
    assert fitness(fast, config=target).F_v == pytest.approx(1 - (0.7 - 0.66) / 0.66, rel=1e-12)
    # 0.6 m/s, below the floor: the same linear fall-off as "target" mode
    assert fitness(slow, config=floor).F_v == pytest.approx(1 - (0.66 - 0.6) / 0.66, rel=1e-12)
    assert fitness(slow, config=floor).F_v == fitness(slow, config=target).F_v
    assert fitness(still, config=floor).F_v == 0.0  # standing still: 0, as in "target" mode
    # 10 m in 2.1 s: "target" clips at the floor (beyond twice the target), "floor" does not count it
    assert fitness(hand_built(distance=10.0), config=floor).F_v == 1.0
    assert fitness(fast, config=floor).F_t == pytest.approx(fitness(fast).F_t + 3.0 * 1.0, rel=1e-12)


def test_speed_mode_is_checked_and_left_out_of_the_settings_while_it_is_the_default():
    from biped.experiments.config import fitness_config_from_mapping

    with pytest.raises(BipedError, match="fitness.speed_mode must be one of 'target', 'floor', got 'least'"):
        FitnessConfig(speed_mode="least")
    with pytest.raises(BipedError, match=r"speed_mode must be one of 'target', 'floor', got 1.0 \(in \[fitness\] of x.toml\)"):
        fitness_config_from_mapping({"fitness": {"speed_mode": 1.0}}, source="x.toml")
    # a run journalled before speed_mode existed keeps its identity: the default is not written
    assert "speed_mode" not in FitnessConfig().to_dict()
    everything = dataclasses.asdict(FitnessConfig())
    assert everything.pop("speed_mode") == "target" and FitnessConfig().to_dict() == everything
    floor = FitnessConfig(speed_mode="floor", target_speed=0.66)
    assert floor.to_dict()["speed_mode"] == "floor"
    assert fitness_config_from_mapping({"fitness": floor.to_dict()}) == floor  # the table reads back


def test_the_transport_term_counts_the_cost_of_transport_down_from_one():
    walk = simulate("learned", record="fitness")
    f = fitness(walk, config=FitnessConfig(transport_weight=1.5))
    cot = walk.summary["cost_of_transport"]
    assert f.F_cot == pytest.approx(1 - cot) and f.F_t == pytest.approx(fitness(walk).F_t + 1.5 * f.F_cot)
    standing = hand_built(distance=0.0)
    assert fitness(standing).F_cot == CFG.criterion_floor  # no distance: no cost of transport to speak of


def test_the_transport_term_is_floored_for_a_short_costly_walk():
    """F_cot = 1 - W / (m g d) against a hand computation, on both sides of its floor (RobotSpec: 13.3 kg, 9.81 m/s^2)."""
    weight = 13.3 * 9.81  # N
    costly = hand_built(t_b=0.3, distance=0.05, energy=20.0)  # CoT = 20 / (130.473 x 0.05) = 3.07
    assert 1 - 20.0 / (weight * 0.05) < -2
    f = fitness(costly, config=FitnessConfig(transport_weight=2.0))
    assert f.F_cot == CFG.criterion_floor == -1.0
    plain = fitness(costly)
    assert plain.F_cot == -1.0 and f.F_t == pytest.approx(plain.F_t + 2.0 * -1.0, abs=1e-12)
    assert fitness(costly, config=FitnessConfig(criterion_floor=-0.5)).F_cot == -0.5  # the floor is the config's
    cheap = hand_built(t_b=0.3, distance=0.05, energy=1.0)  # CoT = 0.153: above the floor, not clipped
    assert fitness(cheap).F_cot == pytest.approx(1 - 1.0 / (weight * 0.05), rel=1e-12)
    assert fitness(hand_built(distance=0.02, energy=1.0)).F_cot == pytest.approx(1 - 1.0 / (weight * 0.02), rel=1e-12)
    assert fitness(hand_built(distance=0.01, energy=1.0)).F_cot == -1.0  # at MIN_COT_DISTANCE: no CoT, the floor



# --- the criteria registry -------------------------------------------------------------


def test_every_declared_criterion_is_a_fitness_field_with_a_weight():
    from biped.criteria import CRITERIA, PAPER_WEIGHT_KEYS

    assert Fitness._fields == (*CRITERIA, "F_t")
    config_fields = {f.name for f in dataclasses.fields(FitnessConfig)}
    for c in CRITERIA.values():
        assert c.weight in PAPER_WEIGHT_KEYS or c.weight in config_fields, c.name
        assert c.doc and c.label and c.equation
    assert [c.name for c in CRITERIA.values() if c.paper] == ["F_l", "F_b", "F_e", "F_c"]


def test_the_total_is_the_weighted_sum_over_the_registry():
    from biped.criteria import CRITERIA, weighted

    config = FitnessConfig(flat_weight=0.5, speed_weight=0.25, transport_weight=2.0, upright_weight=1.5, periodic_weight=0.75)
    traj = simulate("walker", duration=3.0, record="fitness")
    fit = fitness(traj, weights=(3, 2, 1, 1), config=config)
    w = weighted((3, 2, 1, 1), config)
    assert w == {"F_l": 3.0, "F_b": 2.0, "F_e": 1.0, "F_c": 1.0, "F_f": 0.5, "F_p": 0.75, "F_v": 0.25, "F_cot": 2.0, "F_u": 1.5}
    assert fit.F_t == pytest.approx(sum(w[name] * getattr(fit, name) for name in CRITERIA), abs=1e-12)
    # off: a weight of zero drops the term, and F_p (lazy) is not even computed
    plain = fitness(traj, weights=(3, 2, 1, 1))
    assert plain.F_p == 0.0 and plain.F_t == pytest.approx(3 * plain.F_l + 2 * plain.F_b + plain.F_e + plain.F_c, abs=1e-12)


def test_upright_criterion_against_a_hand_computation():
    config = FitnessConfig(upright_weight=1.0, upright_scale=0.4)
    traj = simulate("walker", duration=2.0, record="fitness")
    n = int(np.searchsorted(traj.time, 2.0 - 1e-9))
    by_hand = 1.0 - np.abs(traj.torso_pitch[:n]).mean() / 0.4
    fit = fitness(traj, weights=(1, 0, 0, 0), config=config)
    assert fit.F_u == pytest.approx(max(by_hand, -1.0), abs=1e-12)
    assert fit.F_t == pytest.approx(fit.F_l + fit.F_u, abs=1e-12)
    # a torso leaning far past the scale is clipped at the floor
    assert fitness(traj, config=FitnessConfig(upright_scale=1e-3)).F_u == -1.0


def test_an_episode_of_exactly_one_control_period_is_scored_not_given_its_start_values():
    """T_b = one control period is the least balance eqs. (11) and (16) divide by: it is scored by them."""
    from biped.control.gains import load_gains

    traj = simulate(load_gains("p0"), duration=0.003)
    s, cfg = traj.summary, FitnessConfig()
    assert s["balance_time_s"] == traj.info["control_period_s"] == 0.003
    fit = fitness(traj)
    by_hand = 1.0 - s["energy_J"] * s["duration_s"] / (cfg.e_max(s["duration_s"]) * s["balance_time_s"])  # eq. (11)
    assert fit.F_e == pytest.approx(by_hand, rel=1e-12) and fit.F_e > cfg.criterion_floor


def test_a_criterion_declared_twice_or_named_f_t_is_refused():
    from biped.criteria import CRITERIA, criterion

    before = dict(CRITERIA)
    for name in ("F_l", "F_t"):
        with pytest.raises(ValueError, match=f"criterion '{name}' is declared twice"):
            criterion(name, label="x", equation="x", weight="w_l")(lambda m, c: 0.0)
    assert CRITERIA == before


def test_fall_at_start_scores_every_criterion_at_its_start_value():
    from biped.criteria import CRITERIA

    config = FitnessConfig(criterion_floor=-0.5, upright_weight=1.0)
    worst = fall_at_start(weights=(1, 1, 1, 1), config=config)
    expected = {name: (-0.5 if name in ("F_e", "F_c", "F_cot", "F_u") else 0.0) for name in CRITERIA}
    assert worst.criteria() == expected
    assert worst.F_t == pytest.approx(-0.5 * 3)  # F_e + F_c + F_u


def test_periodicity_needs_six_exchanges_and_uses_the_second_half():
    from biped.criteria import periodicity
    from biped.sim.section import SECTION_SCALE, section_vector

    walk = simulate("walker", record="fitness")
    assert len(walk.exchange_states) >= 8
    five = dataclasses.replace(walk, exchange_states=walk.exchange_states[:5])
    six = dataclasses.replace(walk, exchange_states=walk.exchange_states[:6])
    assert periodicity(five) == 0.0
    points = np.array([section_vector(s) for s in walk.exchange_states[3:6]]) / SECTION_SCALE  # the last 3 of 6
    d = np.sqrt(np.mean(np.diff(points, axis=0) ** 2, axis=1))
    assert periodicity(six) == pytest.approx(math.exp(-np.median(d)), rel=1e-12) and 0 < periodicity(six) < 1


def test_a_walk_past_the_scored_episode_is_scored_over_its_first_t_e_seconds():
    """With extra_horizon, T_b is capped at T_e in eqs. (11) and (16), and E and d are taken at T_e."""
    base = hand_built(t_b=6.0, t_e=6.0)  # 2000 ticks of 3 ms, no fall, simulated 6 s
    n = base.time.size
    traj = dataclasses.replace(base, support_ankle_x=np.linspace(0.0, 3.0, n), work=0.01 * np.arange(1, n + 1))
    cfg = FitnessConfig(extra_horizon=0.5)  # scored: the first 5.5 s
    f = fitness(traj, config=cfg)
    k = 1834  # the ticks before 5.5 s: 5.5 / 0.003 = 1833.3
    energy, distance = 0.01 * k, traj.support_ankle_x[k - 1]
    assert f.F_b == 1.0  # balanced the whole 6 s simulated
    assert f.F_l == pytest.approx(distance / (CFG.max_speed * 5.5), rel=1e-12)
    assert f.F_e == pytest.approx(1 - energy * 5.5 / (CFG.e_max(5.5) * 5.5), rel=1e-12)
    iae = (abs(1 - 0.15 / 0.3) + abs(1 - 0.1 / 0.05)) * k * 0.003
    assert f.F_c == pytest.approx(max(1 - iae / (2 * 5.5), CFG.criterion_floor), rel=1e-12)


def test_a_negative_paper_weight_is_refused_as_the_extra_criteria_weights_are():
    from biped.criteria import check_weights

    assert check_weights((3, 2, 0, 1)) == (3.0, 2.0, 0.0, 1.0)  # 0 leaves a criterion out
    for weights, name in (((-1, 2, 1, 1), "w_l"), ((3, 2, 1, -1e-9), "w_c")):
        with pytest.raises(BipedError, match=f"weight {name} is .*: a weight must be >= 0"):
            check_weights(weights)
    with pytest.raises(BipedError, match="fitness.upright_weight must be >= 0"):
        FitnessConfig(upright_weight=-1)


def test_the_normalised_errors_of_a_negative_setpoint_and_of_a_one_tick_record_by_hand():
    """Eqs. (12)-(15) with a torso setpoint of -0.05 rad (the divisor keeps its sign: (sp - theta) / sp) and on a
    record of a single tick (its errors held for one control period)."""
    from biped.criteria import controller_iae

    traj = hand_built(sp3=-0.05)
    _, iae_h2 = controller_iae(traj, 0.3, -0.05, floor=CFG.setpoint_floor)
    assert iae_h2 == pytest.approx(abs((-0.05 - 0.1) / -0.05) * 2.1, rel=1e-12)
    one = hand_built(t_b=0.003)
    assert controller_iae(one, 0.3, 0.05, floor=CFG.setpoint_floor) == pytest.approx(
        (abs(1 - 0.15 / 0.3) * 0.003, abs(1 - 0.1 / 0.05) * 0.003), rel=1e-12)


def test_a_criterion_floor_of_1_and_an_episode_no_longer_than_the_horizon_are_refused():
    with pytest.raises(BipedError, match="fitness.criterion_floor must be < 1, got 1"):
        FitnessConfig(criterion_floor=1.0)
    with pytest.raises(BipedError, match=r"is no longer than fitness.extra_horizon \(5.5 s\)"):
        fitness(hand_built(), config=FitnessConfig(extra_horizon=5.5))


def test_weights_label_writes_the_vector_as_the_paper_does():
    from biped.criteria import weights_label

    assert weights_label((3.0, 2.0, 1.0, 1.0)) == "[3 2 1 1]" and weights_label((0.5, 0, 0, 2)) == "[0.5 0 0 2]"


def test_the_speed_term_of_a_commanded_walk_by_hand_and_the_default_target_of_half_a_metre_per_second():
    """Each speed-command segment scores 1 - |v_k - V_k| / V_k (the floor where it has no settled speed), F_v their
    mean; without a command F_v counts from target_speed, 0.5 m/s by default."""
    traj = hand_built(distance=1.05, t_b=2.1)  # 0.5 m/s
    cfg = FitnessConfig(speed_weight=1.0)
    assert fitness(traj, config=cfg).F_v == pytest.approx(1.0, abs=1e-12)  # the default v* = 0.5 m/s
    assert fitness(hand_built(distance=1.26, t_b=2.1), config=cfg).F_v == pytest.approx(1 - 0.1 / 0.5, rel=1e-12)
    segments = [dict(command_mps=0.5, measured_mps=0.6), dict(command_mps=0.8, measured_mps=0.7),
                dict(command_mps=0.8, measured_mps=None)]  # fmt: skip
    commanded = dataclasses.replace(traj, summary={**traj.summary, "speed_segments": segments})
    by_hand = ((1 - 0.1 / 0.5) + (1 - 0.1 / 0.8) + CFG.criterion_floor) / 3
    assert fitness(commanded, config=cfg).F_v == pytest.approx(by_hand, rel=1e-12)


def test_upright_counts_the_ticks_before_t_e_only_and_a_config_is_read_only():
    """3.3 s simulated, 0.3 s past the scored 3 s: the tick at exactly 3.0 s (1000 x 3 ms) and later ones,
    leaning 0.7 rad, are not scored; the 1000 before it lean 0.1 rad: F_u = 1 - 0.1 / 0.4."""
    base = hand_built(t_b=3.3, t_e=3.3)
    assert base.time[1000] == 3.0
    pitch = np.where(np.arange(base.time.size) < 1000, 0.1, 0.7)
    n = base.time.size
    traj = dataclasses.replace(base, torso_pitch=pitch, support_ankle_x=np.linspace(0.0, 1.5, n), work=np.ones(n))
    cfg = FitnessConfig(extra_horizon=0.3, upright_weight=1.0, upright_scale=0.4)
    assert fitness(traj, config=cfg).F_u == pytest.approx(1 - 0.1 / 0.4, rel=1e-12)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.upright_scale = 1.0


def test_a_one_tick_record_without_its_control_period_holds_its_errors_for_the_controllers_3_ms():
    from biped.criteria import controller_iae

    one = hand_built(t_b=0.003)
    one = dataclasses.replace(one, info={"gains": one.info["gains"]})  # no control_period_s, no second tick
    assert controller_iae(one, 0.3, 0.05, floor=CFG.setpoint_floor) == pytest.approx(
        (abs(1 - 0.15 / 0.3) * 0.003, abs(1 - 0.1 / 0.05) * 0.003), rel=1e-12)


@pytest.mark.parametrize("duration, fragment", [
    ("5.5", "an episode's duration must be a"), (np.array(["x"]), "an episode's duration must be a"),
    (float("nan"), "must be finite"), (True, "an episode's duration must be a"), (0.0, "an episode's duration must be > 0, got"),
    (-1.0, "an episode's duration must be > 0, got"), (1.7e308, "beyond the float range"),
])  # fmt: skip
def test_the_normalisers_refuse_a_duration_that_is_no_duration(duration, fragment):
    """x_max and E_max of a string array were NumPy's UFuncTypeError, of 1e308 inf, of NaN or True a number."""
    cfg = FitnessConfig()
    for normaliser in (cfg.x_max, cfg.e_max):
        with pytest.raises(BipedError, match=fragment):
            normaliser(duration)
    assert cfg.x_max(5.5) == pytest.approx(1.1 * 5.5) and cfg.e_max(5.5) == pytest.approx(18.2 * 15 / 5.5 * 5.5)


@pytest.mark.parametrize("mode", [np.array(["floor"]), None, 1, ("floor",)])
def test_speed_mode_must_be_one_text(mode):
    with pytest.raises(BipedError, match="fitness.speed_mode must be one of"):
        FitnessConfig(speed_mode=mode)
