"""biped/PassiveBiped-v0: the same robot and stepping as biped.simulate, seeded resets, reward terms."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import biped.envs  # noqa: E402  (registers the ids)
from biped.control import tick as T  # noqa: E402
from biped.control.layout import MEASUREMENT  # noqa: E402
from biped.control.controller import Controller, measurement_vector  # noqa: E402
from biped.control.fsm import FsmState, Phase  # noqa: E402
from biped.control.gains import load_gains  # noqa: E402
from biped.envs.torque import OBSERVATION, PassiveBipedEnv  # noqa: E402
from biped.errors import BipedError  # noqa: E402
from biped.sim.config import EpisodeConfig, Perturbations, SimConfig  # noqa: E402
from biped.sim.simulate import simulate  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

CASES = {
    "walker": ("walker", SimConfig()),
    "p0 falls": ("p0", SimConfig()),
    "pushed uphill": ("walker", SimConfig(episode=EpisodeConfig(slope_deg=3.0, push=(1.2, -4.0)))),
}


def _drive_with_the_papers_controller(env: PassiveBipedEnv, gains) -> tuple[np.ndarray, list[dict], bool]:
    """Runs one env episode with the paper's controller reading the env's observations.

    Returns the qpos before every step and after the last (rows), the step infos,
    and whether the episode terminated.
    """
    sim = env.sim
    controller = Controller(load_gains(gains), config=sim.controller, spec=sim.robot)
    controller.reset(FsmState(support=sim.initial.support, phase=Phase.BALANCE))
    memory, params = np.array(controller.memory), np.array(controller.params)
    obs, _ = env.reset(seed=0)
    qpos, infos = [env.data.qpos.copy()], []
    while True:
        torques = T.control_tick(obs, memory, params)
        obs, _, terminated, truncated, info = env.step(np.array(torques))
        qpos.append(env.data.qpos.copy())
        infos.append(info)
        if terminated or truncated:
            return np.array(qpos), infos, terminated


@pytest.mark.parametrize("case", CASES)
def test_the_papers_controller_on_the_env_reproduces_simulate_bit_for_bit(case):
    gains, sim = CASES[case]
    traj = simulate(gains, **sim.simulate_kwargs())
    env = PassiveBipedEnv(sim, reset_noise_scale=0.0)
    qpos, infos, terminated = _drive_with_the_papers_controller(env, gains)
    # simulate records the state at every tick it controls; the env's step k starts from row k
    assert np.array_equal(qpos[: len(traj.qpos)], traj.qpos)
    if traj.summary["fell"]:
        # the env's Robot Falling fires at the tick where the controller's does (simulate's last row)
        assert terminated and len(qpos) == len(traj.qpos)
        assert infos[-1]["fall_reason"] == traj.summary["fall_reason"]
        assert infos[-1]["time"] == pytest.approx(traj.summary["balance_time_s"])
    else:
        assert not terminated and len(infos) == env.max_episode_steps == len(traj.qpos)
        assert np.array_equal(qpos[-1], traj.final_state.qpos)


def test_observation_is_the_controllers_measurement_vector():
    env = PassiveBipedEnv()
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        # the measurement up to the torso rate (MEASUREMENT's last field, the torso damping's input)
        assert obs.dtype == np.float64 and obs.shape == (len(OBSERVATION),) == (MEASUREMENT.size - 1,)
        assert np.array_equal(obs, measurement_vector(env.physics.measure())[: len(OBSERVATION)])
        obs, *_ = env.step(np.zeros(4))
    m = env.physics.measure()
    named = dict(zip((e.name for e in OBSERVATION), obs))
    assert named["com_z"] == m.com_z and named["torso_pitch"] == m.torso_pitch
    assert named["knee_left"] == m.left.knee and named["heel_force_right"] == m.right.heel_force
    assert named["leg_rate_right"] == m.right.leg_rate and named["toe_force_left"] == m.left.toe_force


def test_same_seed_same_actions_give_bit_identical_observations():
    env = PassiveBipedEnv(reset_noise_scale=0.01)
    actions = np.random.default_rng(0).uniform(-1, 1, (60, 4)) * env.action_space.high

    def rollout(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for a in actions:
            obs, reward, terminated, truncated, _ = env.step(a)
            out.append(np.append(obs, reward))
            if terminated:
                break
        return out

    first, again, other = rollout(7), rollout(7), rollout(8)
    assert len(first) == len(again) and all(np.array_equal(a, b) for a, b in zip(first, again))
    assert not np.array_equal(first[0], other[0])  # the noise differs between seeds
    quiet = PassiveBipedEnv(reset_noise_scale=0.0)
    assert np.array_equal(quiet.reset(seed=1)[0], quiet.reset(seed=2)[0])  # no noise: the paper's start


def test_reset_noise_moves_the_initial_condition_within_its_scale():
    scale = 0.02
    env, quiet = PassiveBipedEnv(reset_noise_scale=scale), PassiveBipedEnv(reset_noise_scale=0.0)
    base, _ = quiet.reset()
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        assert abs(obs[MEASUREMENT.at.torso_pitch] - base[MEASUREMENT.at.torso_pitch]) <= scale + 1e-12
        # the support foot still stands flat on the ground, neither in it nor above it
        radius = env.sim.robot.contact_radius
        for point in ("heel_right", "toe_right"):
            assert env.data.geom(point).xpos[2] - radius == pytest.approx(0.0, abs=1e-9)


@pytest.mark.slow
def test_check_env_passes():
    check_env(gymnasium.make(biped.envs.TORQUE_ID).unwrapped, skip_render_check=True)


def test_make_gives_the_papers_episode_length_and_torque_limits():
    env = gymnasium.make(biped.envs.TORQUE_ID)
    spec = env.unwrapped.sim.robot
    assert env.unwrapped.max_episode_steps == round(5.5 / 0.003) == 1833
    assert env.unwrapped.metadata["render_fps"] == round(1 / env.unwrapped.period)
    limits = [spec.hip_torque_limit, spec.ankle_torque_limit, spec.hip_torque_limit, spec.ankle_torque_limit]
    assert np.array_equal(env.action_space.high, limits) and np.array_equal(env.action_space.low, -np.array(limits))


def test_torques_beyond_the_limits_are_clipped_as_the_motors_clip():
    env = PassiveBipedEnv(reset_noise_scale=0.0)
    env.reset()
    over, _, _, _, info = env.step(np.array([100.0, -100.0, -55.0, 21.0]))
    assert np.array_equal(info["torques"], [40.0, -20.0, -40.0, 20.0])
    env.reset()
    at_limit, *_ = env.step(info["torques"])
    assert np.array_equal(over, at_limit)


def test_reward_is_the_sum_of_its_terms():
    env = PassiveBipedEnv(reset_noise_scale=0.0, forward_reward_weight=2.0, healthy_reward=0.5, ctrl_cost_weight=0.3)
    _, info = env.reset()
    x = info["x_position"]
    action = np.array([10.0, -5.0, 20.0, 2.0])
    _, reward, terminated, _, info = env.step(action)
    assert not terminated
    assert info["reward_forward"] == pytest.approx(2.0 * (info["x_position"] - x) / 0.003)
    assert info["reward_survive"] == 0.5
    assert info["reward_ctrl"] == pytest.approx(-0.3 * ((10 / 40) ** 2 + (5 / 20) ** 2 + (20 / 40) ** 2 + (2 / 20) ** 2))
    assert reward == info["reward_forward"] + info["reward_survive"] + info["reward_ctrl"]


def test_without_torques_the_robot_falls_and_the_fall_terminates():
    env = PassiveBipedEnv(reset_noise_scale=0.0)
    env.reset()
    fall_height = env.sim.controller.fall_height_fraction * env.sim.robot.standing_torso_com_height
    for step in range(env.max_episode_steps):
        obs, reward, terminated, truncated, info = env.step(np.zeros(4))
        if terminated:
            break
        assert info["fall_reason"] is None and info["reward_survive"] == 1.0
        assert obs[MEASUREMENT.at.com_z] >= fall_height
    assert terminated and not truncated
    assert info["fall_reason"] == "torso fell" and obs[MEASUREMENT.at.com_z] < fall_height
    assert info["reward_survive"] == 0.0


def test_both_feet_off_the_ground_too_long_is_a_fall_at_the_controllers_tick():
    env = PassiveBipedEnv(reset_noise_scale=0.0)
    controller = Controller(load_gains("walker"), config=env.sim.controller, spec=env.sim.robot)
    controller.reset(FsmState(support="right", phase=Phase.BALANCE))
    obs, _ = env.reset()
    T.control_tick(obs, controller.memory, controller.params)
    env.data.qpos[1] += 0.2  # lift the whole robot 20 cm: about 0.2 s of free fall
    limit = env.sim.controller.max_airborne_time
    for _ in range(100):
        obs, _, terminated, _, info = env.step(np.zeros(4))
        T.control_tick(obs, controller.memory, controller.params)  # the controller's own Robot Falling
        assert terminated == (controller.state.phase == Phase.FALLEN)
        assert info["airborne_time"] == controller.airborne_time
        if terminated:
            break
    assert info["fall_reason"] == "left the ground" and info["airborne_time"] > limit
    assert obs[MEASUREMENT.at.com_z] > env.sim.controller.fall_height_fraction * env.sim.robot.standing_torso_com_height


def test_episode_is_truncated_at_the_max_duration():
    env = PassiveBipedEnv(max_episode_duration=0.03)
    env.reset(seed=0)
    assert env.max_episode_steps == 10
    flags = [env.step(np.zeros(4))[3] for _ in range(10)]
    assert flags == [False] * 9 + [True]
    assert PassiveBipedEnv(SimConfig(episode=EpisodeConfig(duration=1.2))).max_episode_steps == 400


def test_a_diverging_state_ends_the_episode_with_the_last_sound_observation():
    env = PassiveBipedEnv(reset_noise_scale=0.0)
    env.reset()
    obs, *_ = env.step(np.zeros(4))
    env.data.qvel[3] = np.nan  # MuJoCo resets such a state and warns
    bad, reward, terminated, _, info = env.step(np.zeros(4))
    assert terminated and info["fall_reason"] == "diverged" and info["reward_survive"] == 0.0
    assert np.array_equal(bad, obs) and np.isfinite(reward)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(sim=SimConfig(perturbations=Perturbations(slopes=(1.0,)))), "perturbations"),
        (dict(sim="paper"), "SimConfig"),
        (dict(max_episode_duration=0.0), "max_episode_duration"),
        (dict(reset_noise_scale=-1.0), "reset_noise_scale"),
        (dict(render_mode="human"), "render_mode"),
        (dict(render_mode="rgb_array", width=4000), "960 x 540"),
        (dict(render_mode="rgb_array", width=0), r"the rendered image's width must be a whole number of pixels in "
         r"1\.\.960 \(at most 960 x 540\), got 0"),
        (dict(render_mode="rgb_array", height=0), r"height must be a whole number of pixels in 1\.\.540"),
        (dict(sim=SimConfig(episode=EpisodeConfig(slope_deg=45.0))), "slope"),
        # past what a step counter, NumPy's uniform draw or a float reward holds (each an OverflowError or an
        # infinite reward before: research/hostile/probe.py, s13)
        (dict(max_episode_duration=1e308), r"max_episode_duration must be at most 2\.77e\+16 s \(9223372036854775807 "
         r"steps of 0\.003 s, what an int64 counts\), got 1e\+308"),
        (dict(reset_noise_scale=1e308), r"reset_noise_scale must be in \[0, 1\] \(m/s for the speed, rad for the "
         r"angles; Walker2d's is 0\.005\), got 1e\+308"),
        (dict(reset_noise_scale=1.01), r"reset_noise_scale must be in \[0, 1\]"),
        (dict(ctrl_cost_weight=1e308), r"ctrl_cost_weight must be within \+-1e\+06 \(a reward term is a few units a "
         r"step; larger weights overflow the reward\), got 1e\+308"),
        (dict(forward_reward_weight=-2e6), r"forward_reward_weight must be within \+-1e\+06"),
        (dict(healthy_reward=1e7), r"healthy_reward must be within \+-1e\+06"),
    ],
)
def test_bad_arguments_are_one_line_errors(kwargs, message):
    with pytest.raises(BipedError, match=message) as err:
        PassiveBipedEnv(**kwargs)
    assert "\n" not in str(err.value)


def test_the_largest_arguments_are_taken():
    env = PassiveBipedEnv(max_episode_duration=2e16, reset_noise_scale=0.0, ctrl_cost_weight=1e6,
                          forward_reward_weight=-1e6, healthy_reward=1e6)  # fmt: skip
    env.reset(seed=0)
    assert env.max_episode_steps == round(2e16 / 0.003)
    assert np.isfinite(env.step(np.full(4, 5.0))[1])
    assert PassiveBipedEnv(reset_noise_scale=1.0).reset_noise_scale == 1.0


@pytest.mark.parametrize("action, message", [
    (np.zeros(3), "shape"), (np.array([0, np.nan, 0, 0]), "finite"),
    # text, objects, flags and masked entries are not torques (np.asarray(dtype=float) took "1" as 1.0, True as 1.0
    # and a masked entry's hidden data)
    (np.array(["1", "0", "0", "0"]), "must be 4 real motor torques"), (["1", 0, 0, 0], "must be 4 real motor torques"),
    (np.ones(4, dtype=bool), "must be 4 real motor torques"),
    (np.array([1.0, None, 0, 0], dtype=object), "must be 4 real motor torques"),
    (np.ma.masked_array(np.zeros(4), mask=[0, 1, 0, 0]), "a masked array with masked entries"),
])  # fmt: skip
def test_bad_actions_are_one_line_errors(action, message):
    env = PassiveBipedEnv()
    env.reset()
    with pytest.raises(BipedError, match=message):
        env.step(action)
    with pytest.raises(BipedError, match="options"):
        env.reset(options={"speed": 1.0})


_RENDER_SCRIPT = textwrap.dedent(
    """
    try:
        import mujoco
        mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 8, 8).close()
    except Exception as exc:
        print("NO-GL", type(exc).__name__, exc)
        raise SystemExit(0)
    import gymnasium, numpy as np
    import biped.envs
    from gymnasium.utils.env_checker import check_env
    check_env(gymnasium.make(biped.envs.TORQUE_ID).unwrapped)  # renders every declared mode
    env = gymnasium.make(biped.envs.TORQUE_ID, render_mode="rgb_array", width=320, height=180)
    env.reset(seed=0)
    first = env.render()
    for _ in range(50):
        env.step(np.zeros(4))
    later = env.render()
    camera = env.unwrapped._camera  # from the side (azimuth 90), 2.2 m from the torso, 10 degrees from above
    assert (camera.distance, camera.azimuth, camera.elevation) == (2.2, 90.0, -10.0), camera
    env.close()
    assert first.shape == (180, 320, 3) and first.dtype == np.uint8, first.shape
    assert first.std() > 5 and not np.array_equal(first, later)
    print("RENDERED")
    """
)


@pytest.mark.slow
def test_rgb_array_rendering_where_an_offscreen_gl_exists():
    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "egl")
    run = subprocess.run([sys.executable, "-c", _RENDER_SCRIPT], capture_output=True, text=True, env=env, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    if "NO-GL" in run.stdout:
        pytest.skip(f"no offscreen OpenGL here (MUJOCO_GL={env['MUJOCO_GL']}): {run.stdout.strip()}")
    assert "RENDERED" in run.stdout
