"""biped/PassiveBipedResidual-v0: the gain set's controller walks; a zero residual is biped.simulate bit for bit."""

import dataclasses
import re

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import biped.envs  # noqa: E402  (registers the ids)
from biped.envs import residual as residual_module  # noqa: E402
from biped.envs.residual import EXTRA_OBSERVATION, PassiveBipedResidualEnv  # noqa: E402
from biped.envs.torque import OBSERVATION  # noqa: E402
from biped.errors import BipedError  # noqa: E402
from biped.sim.config import EpisodeConfig, SimConfig  # noqa: E402
from biped.sim.simulate import simulate  # noqa: E402

CASES = {
    "robust (its own settings)": ("robust", None, 3.0),
    "p0 falls": ("p0", SimConfig(), 5.5),
    "walker pushed uphill": ("walker", SimConfig(episode=EpisodeConfig(slope_deg=3.0, push=(1.2, -4.0), duration=2.0)), 2.0),
    "robust-step (its step feedback)": ("robust-step", None, 5.0),
    "cruise (its commanded speed)": ("cruise", None, 4.0),
    "robust-start from 1.1 m/s (its start phase)": ("robust-start", "start 1.1", 3.0),
    # uneven ground: a 66 ms flight off an edge at 7.3 s (the airborne test's allowance), and steps down that take
    # the torso COM below the plane's fall height (the controller's test measures it above the floor)
    "robust-brake on rough ground": ("robust-brake", "terrain rough 0.01 12", 8.0),
    "robust-v1 down six 3 cm steps": ("robust-v1", "terrain stairs", 10.0),
    "robust-rough on rough ground (its push-off step law)": ("robust-rough", "terrain rough 0.01 5", 6.0),
}


def _sim(gains, sim):
    """``sim``, where "start V" is the gain set's own settings with the initial speed V m/s, "terrain rough H SEED"
    and "terrain stairs" its settings on rough ground or down six 3 cm floor steps."""
    if isinstance(sim, str) and sim.startswith("terrain "):
        from biped.sim.terrain import Terrain

        words = sim.split()
        terrain = (Terrain.rough(float(words[2]), int(words[3])) if words[1] == "rough"
                   else Terrain(floor_steps=tuple((1.0 + 0.5 * k, -0.03) for k in range(6))))  # fmt: skip
        return SimConfig.for_gains(gains, {"terrain": terrain.to_dict()})
    if not (isinstance(sim, str) and sim.startswith("start ")):
        return sim
    own = residual_module._gain_set_sim(residual_module.load_gain_set(gains))
    return dataclasses.replace(own, initial=dataclasses.replace(own.initial, speed=float(sim.split()[1])))


@pytest.mark.parametrize("case", CASES)
def test_a_zero_residual_reproduces_simulate_bit_for_bit(case):
    gains, sim, duration = CASES[case]
    sim = _sim(gains, sim)
    kwargs = {"duration": duration} if sim is None else {**sim.simulate_kwargs(), "duration": duration}
    traj = simulate(gains, **kwargs)
    env = PassiveBipedResidualEnv(sim, gains=gains, reset_noise_scale=0.0, max_episode_duration=duration)
    env.reset(seed=0)
    qpos, torques = [env.data.qpos.copy()], []
    while True:
        obs, _, terminated, truncated, info = env.step(np.zeros(4))
        qpos.append(env.data.qpos.copy())
        torques.append(info["torques"])
        if terminated or truncated:
            break
    qpos = np.array(qpos)
    assert np.array_equal(qpos[: len(traj.qpos)], traj.qpos)
    assert np.array_equal(np.array(torques), traj.torque[: len(torques)])  # (a fall's last row is its unapplied tick)
    if traj.summary["fell"]:
        assert terminated and len(qpos) == len(traj.qpos) and info["fall_reason"] == traj.summary["fall_reason"]
    else:
        assert truncated and not terminated and np.array_equal(qpos[-1], traj.final_state.qpos)
        assert info["steps"] == traj.summary["steps"]


def test_the_residual_is_added_to_the_controllers_command_within_its_bound():
    env = PassiveBipedResidualEnv(reset_noise_scale=0.0)
    obs, _ = env.reset()
    limits = np.array([40.0, 20.0, 40.0, 20.0])
    assert np.array_equal(env.action_space.high, 0.25 * limits)
    command = obs[len(OBSERVATION) : len(OBSERVATION) + 4]
    residual = np.array([100.0, -1.0, 2.0, -100.0])  # the first and last beyond the bound
    _, _, _, _, info = env.step(residual)
    expected = np.clip(command + np.clip(residual, -0.25 * limits, 0.25 * limits), -limits, limits)
    assert np.array_equal(info["torques"], expected)
    bounded = np.clip(residual, -0.25 * limits, 0.25 * limits)
    assert info["reward_ctrl"] == pytest.approx(-0.1 * float(np.sum((bounded / limits) ** 2)))
    env.reset()
    assert env.step(np.zeros(4))[4]["reward_ctrl"] == 0.0  # the controller's own torques cost nothing


def test_the_observation_ends_with_the_controllers_command_support_and_phase():
    env = PassiveBipedResidualEnv(reset_noise_scale=0.0)
    obs, _ = env.reset()
    assert obs.shape == env.observation_space.shape == (len(OBSERVATION) + len(EXTRA_OBSERVATION),) == (28,)
    extra = dict(zip((e.name for e in EXTRA_OBSERVATION), obs[len(OBSERVATION) :]))
    assert extra["support"] == 0.0 and extra["phase"] == 1.0  # right foot, balance
    _, _, _, _, info = env.step(np.zeros(4))
    assert [extra[f"command_{name}"] for name in ("hip_right", "ankle_right", "hip_left", "ankle_left")] == info["torques"].tolist()


def test_the_docstring_tables_list_the_extra_observation():
    rows = re.findall(r"^\| (\d+) \| `(\w+)` \| ([^|]+) \| ([^|]+) \|$", residual_module.__doc__, re.M)
    assert [(int(i), name, unit.strip(), meaning.strip()) for i, name, unit, meaning in rows] == [
        (len(OBSERVATION) + i, *entry) for i, entry in enumerate(EXTRA_OBSERVATION)
    ]
    for section in ("## Action Space", "## Observation Space", "## Rewards", "## Arguments", "## Version History"):
        assert section in residual_module.__doc__


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(gains="no-such-set"), "no-such-set"),
        (dict(gains=5), "gains must be"),
        (dict(residual_fraction=0.0), "residual_fraction"),
        (dict(residual_fraction=float("nan")), "residual_fraction"),
        (dict(residual_fraction=3.0), "residual_fraction"),
    ],
)
def test_bad_arguments_are_one_line_errors(kwargs, message):
    with pytest.raises(BipedError, match=message) as err:
        PassiveBipedResidualEnv(**kwargs)
    assert "\n" not in str(err.value)


def test_made_by_gymnasium_with_a_normalised_action():
    env = gymnasium.make(biped.envs.RESIDUAL_ID, normalize_action=True, residual_fraction=0.5)
    assert np.all(env.action_space.high == 1.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1.0, 0.0, 0.0, 0.0]))
    assert type(env.unwrapped).__name__ == "PassiveBipedResidualEnv" and info["torques"].shape == (4,)


def test_the_gain_set_may_be_a_path_and_dtype_a_numpy_dtype(tmp_path):
    from biped.control.gains import load_gains

    path = tmp_path / "mine.json"
    load_gains("walker").save(path)
    env = PassiveBipedResidualEnv(gains=path, dtype=np.dtype("float32"))
    assert env.gains == load_gains("walker") and env.observation_space.dtype == np.float32
    assert env.reset(seed=0)[0].dtype == np.float32


def test_the_arguments_it_passes_on_default_as_the_torque_envs():
    """Every argument the residual env hands to PassiveBipedEnv defaults to the same value there (the docstring:
    'the other arguments of PassiveBipedEnv'), and those defaults reach the env."""
    import inspect

    from biped.envs.torque import PassiveBipedEnv

    own = inspect.signature(PassiveBipedResidualEnv).parameters
    base = inspect.signature(PassiveBipedEnv).parameters
    shared = [name for name in base if name != "sim"]
    assert len(shared) == 10 and all(own[name].default == base[name].default for name in shared), shared
    env = PassiveBipedResidualEnv()
    assert (env.forward_reward_weight, env.healthy_reward, env.ctrl_cost_weight) == (1.0, 1.0, 0.1)
    assert (env.normalize_action, env.width, env.height, env.render_mode) == (False, 640, 360, None)


def test_a_normalised_action_is_its_fraction_of_the_bound_and_clipped_to_one():
    """normalize_action: the box is [-1, 1]^4 and an action a adds clip(a, -1, 1) x (fraction x limit) to the
    controller's command: -1 is the whole bound below it, 0.5 half of it above, -2 no more than -1."""
    env = PassiveBipedResidualEnv(normalize_action=True, residual_fraction=0.5, reset_noise_scale=0.0)
    assert np.array_equal(env.action_space.low, -np.ones(4)) and np.array_equal(env.action_space.high, np.ones(4))
    obs, _ = env.reset()
    command = obs[len(OBSERVATION) : len(OBSERVATION) + 4]
    limits = np.array([40.0, 20.0, 40.0, 20.0])
    info = env.step(np.array([-1.0, 0.5, -2.0, 0.0]))[4]
    assert np.array_equal(info["torques"], np.clip(command + np.array([-20.0, 5.0, -20.0, 0.0]), -limits, limits))
    assert info["reward_ctrl"] == pytest.approx(-0.1 * (0.25 + 0.0625 + 0.25))  # (residual / limit)^2, summed
