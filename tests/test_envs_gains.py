"""biped/PassiveBipedGains-v0: one step is one GaitObjective evaluation; deterministic; bounded by RANGES."""

import re

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import biped.envs  # noqa: E402
from biped.control.gains import NAMES, load_gains  # noqa: E402
from biped.envs import gains as gains_module  # noqa: E402
from biped.envs.gains import PassiveBipedGainsEnv  # noqa: E402
from biped.errors import BipedError  # noqa: E402
from biped.evaluate.objective import GaitObjective  # noqa: E402
from biped.experiments.autostart import RANGES  # noqa: E402
from biped.sim.config import EpisodeConfig, SimConfig  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

SHORT = SimConfig(episode=EpisodeConfig(duration=1.5))  # keeps the walks cheap


@pytest.mark.slow
def test_check_env_passes():
    check_env(gymnasium.make(biped.envs.GAINS_ID, sim=SHORT).unwrapped)


def test_one_step_is_one_gait_objective_evaluation_and_ends_the_episode():
    env = gymnasium.make(biped.envs.GAINS_ID)
    obs, _ = env.reset(seed=0)
    p0 = load_gains("p0").to_vector()
    obs, reward, terminated, truncated, info = env.step(p0)
    expected = GaitObjective()(p0)  # the paper's 5.5 s walk, W = [3 2 1 1]
    assert terminated and not truncated and np.array_equal(obs, [0.0])
    assert reward == expected["fitness"]["F_t"]
    assert {k: info[k] for k in expected["fitness"]} == expected["fitness"]
    assert info["summary"] == expected["summary"] and info["summary"]["fell"]  # p0 falls at 1.56 s
    assert info["gains"] == load_gains("p0").to_dict()


def test_weights_and_the_episode_are_configurable():
    env = PassiveBipedGainsEnv(SHORT, weights=(1, 1, 1, 1))
    env.reset()
    _, reward, _, _, info = env.step(load_gains("walker").to_vector())
    assert reward == pytest.approx(info["F_l"] + info["F_b"] + info["F_e"] + info["F_c"])
    assert info["summary"]["duration_s"] == 1.5


def test_the_same_gains_give_the_same_result_whatever_the_seed():
    env = PassiveBipedGainsEnv(SHORT)
    action = env.action_space.sample()
    env.reset(seed=1)
    first = env.step(action)
    env.reset(seed=2)
    second = env.step(action)
    assert first[1] == second[1] and first[4] == second[4]


def test_actions_are_clipped_to_the_box_unless_told_not_to():
    paper = load_gains("learned").to_vector()  # its kp3 lies above the box
    kp3 = NAMES.index("kp3")
    assert paper[kp3] > RANGES[kp3].high
    clipped = PassiveBipedGainsEnv(SHORT)
    clipped.reset()
    info = clipped.step(paper)[4]
    assert info["gains"]["kp3"] == RANGES[kp3].high
    free = PassiveBipedGainsEnv(SHORT, clip=False)
    free.reset()
    _, reward, _, _, info = free.step(paper)
    assert info["gains"]["kp3"] == paper[kp3]
    assert reward == GaitObjective(sim=SHORT)(paper)["fitness"]["F_t"]


def test_the_action_box_is_the_automatic_starts_ranges_and_the_docstring_says_so():
    env = PassiveBipedGainsEnv()
    assert np.array_equal(env.action_space.low, [r.low for r in RANGES])
    assert np.array_equal(env.action_space.high, [r.high for r in RANGES])
    rows = re.findall(r"^\| (\d+) \| `(\w+)` \| ([\d.]+) \| ([\d.]+) \| ([^|]+) \|", gains_module.__doc__, re.M)
    assert [(int(i), name) for i, name, *_ in rows] == list(enumerate(NAMES))
    for (_, name, low, high, unit), r in zip(rows, RANGES):
        assert (float(low), float(high), unit.strip()) == (r.low, r.high, r.unit), name


@pytest.mark.parametrize("action, message", [(np.zeros(12), "13 gains"), (np.full(13, np.inf), "finite")])
def test_bad_actions_are_one_line_errors(action, message):
    env = PassiveBipedGainsEnv(SHORT)
    env.reset()
    with pytest.raises(BipedError, match=message) as err:
        env.step(action)
    assert "\n" not in str(err.value)


def test_render_without_a_render_mode_is_none_as_the_other_environments():
    env = PassiveBipedGainsEnv(SHORT)
    env.reset(seed=0)
    assert env.render() is None  # Gymnasium's Env.render raised NotImplementedError (research/hostile/probe.py, s13)


def test_bad_arguments_are_one_line_errors():
    with pytest.raises(BipedError, match="weights"):
        PassiveBipedGainsEnv(weights=(1, 2))
    with pytest.raises(BipedError, match="renders nothing"):
        PassiveBipedGainsEnv(render_mode="rgb_array")
    with pytest.raises(BipedError, match="FitnessConfig"):
        PassiveBipedGainsEnv(fitness={"max_speed": 1.0})
