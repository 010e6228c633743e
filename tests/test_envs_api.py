"""Every registered env against its ecosystem: check_env headless, exact copies, options, vector envs, edge cases."""

import copy
import os
import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import biped.envs  # noqa: E402  (registers the ids)
from biped.envs import ENVIRONMENTS, GAINS_ID, RESIDUAL_ID, TORQUE_ID  # noqa: E402
from biped.errors import BipedError  # noqa: E402
from biped.sim.config import EpisodeConfig, SimConfig  # noqa: E402
from gymnasium.error import ResetNeeded  # noqa: E402

SHORT = SimConfig(episode=EpisodeConfig(duration=0.3))  # the gains env's walks, kept short
STEPPED = (TORQUE_ID, RESIDUAL_ID)  # the envs with a state between steps


def _make(env_id, **kwargs):
    if env_id == GAINS_ID:
        kwargs.setdefault("sim", SHORT)
    return gymnasium.make(env_id, **kwargs).unwrapped


def _actions(env, n, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(env.action_space.low, env.action_space.high).astype(env.action_space.dtype) for _ in range(n)]


def test_every_registered_id_is_listed():
    assert set(ENVIRONMENTS) == {TORQUE_ID, RESIDUAL_ID, GAINS_ID}
    assert all(gymnasium.spec(env_id).entry_point == entry for env_id, entry in ENVIRONMENTS.items())


_CHECK_ENV = textwrap.dedent(
    """
    import warnings
    import gymnasium
    import biped.envs
    from biped.errors import BipedError
    from biped.robot import gl
    from gymnasium.utils.env_checker import check_env
    try:
        gl.backend()
    except BipedError as error:
        print("NO-GL", error)
        raise SystemExit(0)
    for env_id in biped.envs.ENVIRONMENTS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the checker's advice (an unbounded observation Box) is not a failure
            check_env(gymnasium.make(env_id).unwrapped)  # renders every declared mode
        print("PASSED", env_id)
    """
)


@pytest.mark.slow
def test_gymnasiums_check_env_passes_for_every_env_headless_with_mujoco_gl_unset():
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}
    run = subprocess.run([sys.executable, "-c", _CHECK_ENV], capture_output=True, text=True, env=env, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    if run.stdout.startswith("NO-GL"):
        pytest.skip(run.stdout.strip())
    assert run.stdout.split() == [w for env_id in ENVIRONMENTS for w in ("PASSED", env_id)]


@pytest.mark.parametrize("env_id", STEPPED)
@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_copy_made_mid_episode_steps_exactly_as_the_original(env_id, how):
    sim = SimConfig(episode=EpisodeConfig(push=(0.45, 3.0)))  # a push still to come after the copy
    env = _make(env_id, sim=sim)
    env.reset(seed=5)
    for action in _actions(env, 100, seed=1):
        env.step(action * 0.3)
    twin = copy.deepcopy(env) if how == "deepcopy" else pickle.loads(pickle.dumps(env))
    assert twin.data is not env.data and twin.physics.data is twin.data
    ahead = _actions(env, 50, seed=2)
    for action in ahead:
        expected, got = env.step(action), twin.step(action)
        assert np.array_equal(expected[0], got[0]) and expected[1:4] == got[1:4]
        assert expected[4]["x_position"] == got[4]["x_position"]
    # the original stepped on, unmoved by its copy's steps, and the copy resets as a fresh env does
    assert np.array_equal(twin.reset(seed=9)[0], _make(env_id, sim=sim).reset(seed=9)[0])


def test_a_copied_gains_env_walks_as_the_original():
    env = _make(GAINS_ID)
    env.reset(seed=0)
    twin = pickle.loads(pickle.dumps(env))
    action = _actions(env, 1)[0]
    first, second = env.step(action), twin.step(action)
    assert first[1] == second[1] and first[4]["summary"] == second[4]["summary"]


@pytest.mark.parametrize("env_id", ENVIRONMENTS)
def test_float32_and_a_normalised_action(env_id):
    env = _make(env_id, dtype="float32", normalize_action=True)
    assert env.action_space.dtype == np.float32 and env.observation_space.dtype == np.float32
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs in env.observation_space
    obs, reward, *_ = env.step(env.action_space.sample())
    assert obs.dtype == np.float32 and obs in env.observation_space and isinstance(reward, float)
    with pytest.raises(BipedError, match="dtype must be one of float64, float32"):
        _make(env_id, dtype="float16")
    with pytest.raises(BipedError, match="normalize_action"):
        _make(env_id, normalize_action="yes")


def test_a_normalised_action_is_the_fraction_of_each_motor_limit():
    plain, scaled = _make(TORQUE_ID, reset_noise_scale=0.0), _make(TORQUE_ID, reset_noise_scale=0.0, normalize_action=True)
    plain.reset(), scaled.reset()
    fraction = np.array([0.5, -1.0, 0.25, 3.0])  # the last is clipped to 1
    _, _, _, _, info = scaled.step(fraction)
    assert np.array_equal(info["torques"], np.clip(fraction, -1, 1) * plain.action_space.high)
    obs, *_ = plain.step(info["torques"])
    assert np.array_equal(obs, scaled._observe())


def test_a_normalised_gains_action_maps_onto_the_box():
    env = _make(GAINS_ID, normalize_action=True)
    env.reset()
    info = env.step(np.linspace(-1, 1, 13))[4]
    gains = np.array(list(info["gains"].values()))
    assert gains[0] == biped.envs.gains.LOW[0] and gains[-1] == biped.envs.gains.HIGH[-1]
    assert np.allclose(gains[6], 0.5 * (biped.envs.gains.LOW[6] + biped.envs.gains.HIGH[6]))


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec_steps_through_falls_and_resets(mode):
    envs = gymnasium.make_vec(TORQUE_ID, num_envs=2, vectorization_mode=mode)
    try:
        obs, _ = envs.reset(seed=[3, 4])
        assert obs.shape == (2, len(biped.envs.torque.OBSERVATION))
        ends = 0
        rows = [obs]
        for _ in range(200):  # no torque: both fall within ~0.5 s (about 170 steps) and are reset
            obs, reward, terminated, truncated, _ = envs.step(np.zeros((2, 4)))
            rows.append(obs)
            ends += int(terminated.sum())
            assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
        assert ends >= 2
    finally:
        envs.close()
    single = _make(TORQUE_ID)
    first, _ = single.reset(seed=3)
    assert np.array_equal(rows[0][0], first)
    for row in rows[1:50]:
        assert np.array_equal(row[0], single.step(np.zeros(4))[0])


def test_make_vec_sync_and_async_agree():
    rows = {}
    for mode in ("sync", "async"):
        envs = gymnasium.make_vec(RESIDUAL_ID, num_envs=2, vectorization_mode=mode)
        try:
            out = [envs.reset(seed=11)[0]]
            for action in np.random.default_rng(0).uniform(-5, 5, (30, 2, 4)):
                out.append(envs.step(action)[0])
        finally:
            envs.close()
        rows[mode] = np.array(out)
    assert np.array_equal(rows["sync"], rows["async"])


# --- edge cases: clear errors, never a raw AttributeError or TypeError --------------------------------
@pytest.mark.parametrize("env_id", ENVIRONMENTS)
def test_step_before_reset_and_after_the_end_needs_a_reset(env_id):
    env = _make(env_id)
    with pytest.raises(ResetNeeded, match="reset"):
        env.step(env.action_space.sample())
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, env.action_space.dtype) if env_id != GAINS_ID else env.action_space.sample()
    while True:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    with pytest.raises(ResetNeeded, match="reset"):  # no further reward after terminated
        env.step(action)
    env.reset(seed=0)
    env.step(action)


def test_the_torque_env_pays_nothing_after_a_fall():
    env = _make(TORQUE_ID, reset_noise_scale=0.0)
    env.reset()
    rewards = []
    for _ in range(1000):
        _, reward, terminated, _, info = env.step(np.zeros(4))
        rewards.append(reward)
        if terminated:
            break
    assert terminated and info["reward_survive"] == 0.0
    with pytest.raises(ResetNeeded, match="terminated: torso fell"):
        env.step(np.zeros(4))


@pytest.mark.parametrize("env_id", ENVIRONMENTS)
@pytest.mark.parametrize(
    "action, message",
    [
        ("complex", "real"),
        ("text", "real"),
        ("nan", "finite"),
        ("short", "shape"),
    ],
)
def test_bad_actions_are_refused_never_truncated(env_id, action, message):
    env = _make(env_id)
    env.reset(seed=0)
    n = env.action_space.shape[0]
    value = {
        "complex": np.full(n, 1 + 1j),
        "text": ["a"] * n,
        "nan": np.full(n, np.nan),
        "short": np.zeros(n - 1),
    }[action]
    with pytest.raises(BipedError, match=message) as err:
        env.step(value)
    assert "\n" not in str(err.value)
    env.step(env.action_space.sample())  # the refused action changed nothing: the episode goes on


@pytest.mark.parametrize("env_id", ENVIRONMENTS)
@pytest.mark.parametrize("options, message", [(5, "must be a dict or None, got 5 .int."), ({"speed": 1}, "takes no reset options"), ("x", "dict or None")])
def test_bad_reset_options_are_one_line_errors(env_id, options, message):
    env = _make(env_id)
    with pytest.raises(BipedError, match=message):
        env.reset(options=options)
    env.reset(options={})
    env.reset(options=None)


@pytest.mark.parametrize("env_id", ENVIRONMENTS)
@pytest.mark.parametrize("render_mode", [5, "human", ["rgb_array"]])
def test_bad_render_modes_are_clear_errors(env_id, render_mode):
    # The class itself: gymnasium.make's own check calls render_mode.endswith(...) first, an
    # AttributeError for a non-string inside gymnasium, before any env is made.
    make = gymnasium.envs.registration.load_env_creator(ENVIRONMENTS[env_id])
    with pytest.raises(BipedError, match="render") as err:
        make(render_mode=render_mode)
    assert "\n" not in str(err.value)


def test_render_without_a_render_mode_warns_and_returns_none():
    env = _make(TORQUE_ID)
    env.reset()
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
