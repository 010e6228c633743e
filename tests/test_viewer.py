"""biped view without a browser: the stepping is biped walk's, Studio's controls act on it, bad input is one line.

The Studio tests drive the simulation side exactly as ``biped view`` runs it
(Studio's ``ViewerHandle`` with biped's stepper and Studio's history
recorder), and play the viewer's part by sending what Studio's App sends over
the same in-process channels: the mouse-perturbation snapshot every frame, and
pause, speed, single-step, reset and scrub requests.  The wall clock is a fake
one, so the tests run faster than real time and always do the same.
"""

from __future__ import annotations

import math
import signal
import socket
import time
import urllib.request
from pathlib import Path

import mujoco
import numpy as np
import pytest
from mujoco.studio import launch_thread, messages, sim, sim_history, viewer_handle
from mujoco.studio.web import state_payload

import biped
from _cli import assert_one_line_error, run_cli
from _viewer import free_port, running_viewer
from biped.cli import build_parser
from biped.errors import BipedError
from biped.robot.spec import RobotSpec
from biped.sim.config import EpisodeConfig, SimConfig
from biped.sim.trajectory import Trajectory
from biped.viewer import DEFAULT_HOST, view
from biped.viewer.episode import LiveEpisode, episode_model
from biped.viewer.live import LiveStepper
from biped.viewer.messages import EpisodeStatus, SeekEvent
from biped.viewer.replay import Replay, ReplayPlayer
from biped.viewer.server import check_listen, is_loopback, url

PUSHED = SimConfig(episode=EpisodeConfig(slope_deg=2.0, push=(0.4, 2.5)))


class FakeClock:
    """A wall clock that moves ``step`` s every time it is read."""

    def __init__(self, step: float):
        self.now, self.step = 0.0, step

    def __call__(self) -> float:
        self.now += self.step
        return self.now


class Studio:
    """Studio's simulation side as ``biped view`` runs it, with the viewer's messages sent by hand."""

    def __init__(self, stepper, model, data, *, history: bool = True):
        self.viewer, sim_end = launch_thread.make_thread_endpoints()
        self.stepper = stepper
        self.history = sim_history.SimHistory(min_seconds=30.0)  # live only: a replay is its own history
        self.handle = viewer_handle.ViewerHandle(sim_end, sim_plugins=[stepper, self.history] if history else [stepper])
        self.handle.set_model(model, data=data)
        self.model, self.data = model, data
        self.received: dict[type, object] = {}  # the latest snapshot of each type the viewer got
        self.zero_force = np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_XFRC_APPLIED))

    def frame(self, xfrc: np.ndarray | None = None) -> None:
        """One viewer frame (Studio's App sends the mouse's perturbation forces every frame), then one sim sync."""
        force = self.zero_force if xfrc is None else xfrc
        self.viewer.send_to_sim(messages.PerturbSnapshot(state=force.copy(), state_sig=int(mujoco.mjtState.mjSTATE_XFRC_APPLIED)))
        self.handle.sync()
        self.viewer.get_sim_events()  # the viewer drains what the sim sent
        for snapshot in self.viewer.get_sim_snapshots():
            self.received[type(snapshot)] = snapshot

    def send(self, message) -> None:
        self.viewer.send_to_sim(message)
        self.frame()

    def pause(self, paused: bool = True, speed: float = 100.0) -> None:
        state = sim.PauseState.NORMAL_PAUSED if paused else sim.PauseState.UNPAUSED
        self.send(messages.StepControlSnapshot(pause_state=state, speed=speed))

    def status(self) -> EpisodeStatus:
        return self.stepper.status()

    def close(self) -> None:
        self.handle.close()


def live(gains="walker", config: SimConfig = SimConfig(), clock_step: float = 0.005) -> Studio:
    episode = LiveEpisode.from_config(gains, config)
    return Studio(LiveStepper(episode, source=str(gains), clock=FakeClock(clock_step)), episode.model, episode.data)


# --- the walk in the viewer is biped walk's walk ---------------------------------------


@pytest.mark.parametrize("gains, config", [("walker", SimConfig()), ("p0", SimConfig()), ("walker", PUSHED)])
def test_live_episode_reproduces_simulate_bit_for_bit(gains, config):
    traj = biped.simulate(gains, **{**config.simulate_kwargs(), "duration": 3.0})
    episode = LiveEpisode.from_config(gains, config)
    rows = []
    for _ in range(len(traj.time)):
        episode.tick()
        rows.append(episode.tick_qpos.copy())
    assert np.array_equal(np.array(rows), traj.qpos)
    if traj.summary["fell"]:
        assert episode.fall_time == traj.summary["balance_time_s"]
        assert episode.fall_reason == traj.summary["fall_reason"]
    else:
        assert episode.fall_time is None and episode.steps == traj.summary["steps"]


@pytest.mark.parametrize("config", [SimConfig(), PUSHED], ids=["flat", "slope-and-push"])
def test_studio_stepping_reproduces_simulate_bit_for_bit(config):
    """Through Studio's ViewerHandle, untouched: after k ticks the state is simulate's state at tick k, every frame."""
    traj = biped.simulate("walker", **{**config.simulate_kwargs(), "duration": 2.0})
    studio = live("walker", config)
    episode = studio.stepper.episode
    checked = set()
    try:
        while episode.ticks < len(traj.time):
            studio.frame()
            k = episode.ticks
            if k == len(traj.time):  # simulate's state after its last tick
                expected_qpos, expected_qvel = traj.final_state.qpos, traj.final_state.qvel
            elif k < len(traj.time):
                expected_qpos, expected_qvel = traj.qpos[k], traj.qvel[k]
            else:
                break
            assert np.array_equal(studio.data.qpos, expected_qpos) and np.array_equal(studio.data.qvel, expected_qvel), k
            checked.add(k)
    finally:
        studio.close()
    assert len(checked) > len(traj.time) / 10  # many frames, several ticks each (the pacing at work)


def test_pacing_follows_the_wall_clock_and_the_speed():
    """Simulated time advances at the chosen speed times the wall clock, to within a tick."""
    clock_step = 0.004  # s of wall time per clock read; the stepper reads it twice per frame
    studio = live(clock_step=clock_step)
    period = studio.stepper.episode.period
    try:
        for speed in (100.0, 25.0):
            studio.pause(False, speed=speed)
            for _ in range(20):  # past the new anchor
                studio.frame()
            start, frames = studio.data.time, 100
            for _ in range(frames):
                studio.frame()
            expected = speed / 100.0 * frames * 2 * clock_step
            assert abs((studio.data.time - start) - expected) <= period + 1e-9, speed
    finally:
        studio.close()


def test_pause_and_single_step():
    studio = live()
    episode = studio.stepper.episode
    try:
        for _ in range(50):
            studio.frame()
        studio.pause(True)
        ticks = episode.ticks
        for _ in range(50):
            studio.frame()
        assert episode.ticks == ticks
        studio.send(messages.SingleStepEvent())
        assert episode.ticks == ticks + 1
        assert studio.status().speed < 0  # no speed while paused
    finally:
        studio.close()


def test_reset_restarts_the_episode_with_the_controller():
    """Studio's Reset (ViewerHandle zeroes the data) ends in biped's initial condition and a new controller."""
    studio = live("walker")
    episode = studio.stepper.episode
    fresh = LiveEpisode("walker")
    try:
        while episode.steps < 2:
            studio.frame()
        studio.pause(True)
        studio.send(messages.ResetEvent(key=-1))
        assert episode.ticks == 0 and episode.fall_time is None
        shown = studio.received[EpisodeStatus]  # what the panel shows, though nothing stepped since
        assert shown == studio.status() and shown.time == 0.0 and shown.steps == 0
        studio.pause(False)
        assert np.array_equal(studio.data.qpos, fresh.data.qpos) and np.array_equal(studio.data.qvel, fresh.data.qvel)
        assert np.array_equal(episode.memory, fresh.memory)
        # ... and from there it walks biped walk's walk again
        traj = biped.simulate("walker", duration=0.6)
        studio.frame()
        while episode.ticks < len(traj.time):
            assert np.array_equal(studio.data.qpos, traj.qpos[episode.ticks])
            studio.frame()
    finally:
        studio.close()


def test_reload_button_also_starts_over():
    studio = live()
    try:
        for _ in range(40):
            studio.frame()
        assert studio.stepper.episode.ticks > 0
        studio.send(messages.LoadModelEvent(path=""))
        assert studio.stepper.episode.ticks == 0
    finally:
        studio.close()


def test_mouse_perturbation_pushes_the_robot():
    """Studio turns a mouse drag into xfrc_applied; the next ticks feel it."""
    pushed, untouched = live(), live()
    torso = pushed.model.body("torso").id
    force = np.zeros_like(pushed.zero_force).reshape(-1, 6)
    force[torso, 0] = 40.0  # N forward on the torso, as a Ctrl+right-drag would apply
    try:
        for _ in range(10):
            pushed.frame(force.ravel())
            untouched.frame()
        assert pushed.stepper.episode.ticks == untouched.stepper.episode.ticks
        assert pushed.data.qvel[0] > untouched.data.qvel[0]  # the hip moves forward faster
        pushed.frame()
        assert not pushed.data.xfrc_applied.any()  # released: no force left behind
    finally:
        pushed.close()
        untouched.close()


def test_scrubbing_back_restores_the_controller_memory():
    """Studio's timeline puts an old physics state back; the stepper puts that tick's controller memory back."""
    studio = live("walker")
    episode = studio.stepper.episode
    try:
        while episode.steps < 3:
            studio.frame()
        studio.pause(True)
        ticks_before = episode.ticks
        studio.send(sim_history.SimHistorySnapshot(index=-(studio.history.sim_history.size() // 2)))
        tick = round(studio.data.time / episode.period)
        assert 0 < tick < ticks_before
        reference = LiveEpisode("walker")
        for _ in range(tick):
            reference.tick()
        assert episode.ticks == tick
        assert np.array_equal(episode.memory, reference.memory)
        assert episode.steps == reference.steps < 3
    finally:
        studio.close()


# --- replay ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def saved_walk(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("walk") / "trajectory.npz"
    biped.simulate("walker", duration=1.5).save(path)
    return path


def replayer(path: Path, clock_step: float = 0.005) -> Studio:
    recorded = Replay.load(path)
    model = episode_model(RobotSpec(), 0.0)
    data = mujoco.MjData(model)
    return Studio(ReplayPlayer(recorded, model, data, clock=FakeClock(clock_step)), model, data, history=False)


def test_replay_plays_the_recorded_states_in_order_then_pauses(saved_walk):
    traj = Trajectory.load(saved_walk)
    studio = replayer(saved_walk)
    player = studio.stepper
    try:
        frames = []
        while not player.at_end:
            studio.frame()
            frames.append(player.frame)
            assert np.array_equal(studio.data.qpos, traj.qpos[player.frame])
            assert studio.data.time == traj.time[player.frame]
        assert frames == sorted(frames) and len(set(frames)) > 10
        studio.frame()  # the player asked Studio to pause at the end
        assert player.step_control.get_pause_state() == sim.PauseState.NORMAL_PAUSED
        assert player.status().steps == traj.summary["steps"]
        assert player.status().distance == round(traj.summary["distance_m"], 3)
        studio.pause(False)  # Run at the last frame plays it again
        assert player.frame == 0
        for _ in range(5):
            studio.frame()
        assert 0 < player.frame < len(traj.time) // 2
    finally:
        studio.close()


def test_replay_seek_step_and_reset(saved_walk):
    traj = Trajectory.load(saved_walk)
    studio = replayer(saved_walk)
    player = studio.stepper
    try:
        studio.pause(True)
        middle = len(traj.time) // 2
        studio.send(SeekEvent(time=float(traj.time[middle])))
        assert player.frame == middle and np.array_equal(studio.data.qpos, traj.qpos[middle])
        studio.send(messages.SingleStepEvent())
        assert player.frame == middle + 1
        studio.send(messages.ResetEvent())
        assert player.frame == 0 and np.array_equal(studio.data.qpos, traj.qpos[0])
    finally:
        studio.close()


def test_studios_timeline_scrubs_the_whole_recording(saved_walk):
    """In a replay, Studio's history is the recording: its slider, Step Back and arrows reach every tick."""
    traj = Trajectory.load(saved_walk)
    studio = replayer(saved_walk)
    player = studio.stepper
    last = len(traj.time) - 1
    try:
        studio.frame()
        told = studio.received[sim_history.SimHistorySnapshot]
        assert told.size == len(traj.time) and told.tail_time == traj.time[0] and told.head_time == traj.time[-1]
        studio.send(sim_history.SimHistorySnapshot(index=-last))  # the slider dragged to the start
        assert player.frame == 0 and np.array_equal(studio.data.qpos, traj.qpos[0])
        assert player.step_control.get_pause_state() == sim.PauseState.NORMAL_PAUSED
        studio.send(sim_history.SimHistorySnapshot(index=-last + 10))  # ... ten ticks on
        assert player.frame == 10 and studio.received[sim_history.SimHistorySnapshot].index == 10 - last
        assert studio.received[EpisodeStatus].time == round(traj.time[10], 2)  # the panel follows
    finally:
        studio.close()


def _npz(path: Path, **arrays) -> Path:
    np.savez(path, **arrays)
    return path


def _junk(path: Path) -> Path:
    path.write_bytes(b"not a zip archive at all")
    return path


@pytest.mark.slow
@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda d: d / "missing.npz", "does not exist"),
        (lambda d: _junk(d / "junk.npz"), "is not an array file written by biped (BadZipFile"),
        (lambda d: _npz(d / "other.npz", x=np.zeros(3)), "is not a trajectory written by biped (it has no summary or info)"),
        (lambda d: d, "is a folder"),
    ],
    ids=["missing", "corrupt", "not-a-trajectory", "folder"],
)
def test_bad_replay_file_is_one_line_exit_2(tmp_path, make, fragment):
    assert_one_line_error(run_cli("view", "--replay", make(tmp_path), "--port", free_port()), fragment)


def test_replay_needs_the_full_record(tmp_path, saved_walk):
    fitness_only = tmp_path / "fitness.npz"
    biped.simulate("walker", duration=0.3, record="fitness").save(fitness_only)
    with pytest.raises(BipedError, match="no qpos"):
        Replay.load(fitness_only)
    with np.load(saved_walk) as f:
        arrays = {name: f[name] for name in f.files}
    arrays["qpos"] = arrays["qpos"].copy()
    arrays["qpos"][5, 3] = np.nan
    with pytest.raises(BipedError, match="non-finite"):
        Replay.load(_npz(tmp_path / "nan.npz", **arrays))
    arrays["qpos"] = arrays["qpos"][:, :5]
    with pytest.raises(BipedError, match="shape"):
        Replay.load(_npz(tmp_path / "narrow.npz", **arrays))


# --- the command line ----------------------------------------------------------------------


def test_host_defaults_to_loopback():
    args = build_parser().parse_args(["view"])
    assert args.host == DEFAULT_HOST == "127.0.0.1" and is_loopback(args.host)
    assert view.__kwdefaults__["host"] == DEFAULT_HOST
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.4") and is_loopback("::1")
    assert url("0.0.0.0", 8080) == "http://127.0.0.1:8080/" and url("::1", 8080) == "http://[::1]:8080/"


@pytest.mark.parametrize("host", ["127.1", "127.0.0.2", "localhost", "0x7f000001", "::1"])
def test_every_spelling_of_loopback_is_loopback(host):
    assert is_loopback(host)


@pytest.mark.parametrize("host", ["0.0.0.0", "::", "8.8.8.8", "192.168.1.4", "no such host.invalid"])
def test_other_hosts_are_not_loopback(host):
    assert not is_loopback(host)


@pytest.mark.slow
def test_a_host_of_another_machine_is_named_as_such_not_as_a_port_in_use():
    for port in (0, free_port()):
        with pytest.raises(BipedError, match="host 8.8.8.8 is not an address of this machine") as info:
            check_listen("8.8.8.8", port)
        assert "in use" not in str(info.value)
    proc = run_cli("view", "--host", "8.8.8.8")
    assert_one_line_error(proc, "host 8.8.8.8 is not an address of this machine")
    assert "warning" not in proc.stderr and proc.stdout == ""


@pytest.mark.slow
def test_127_1_serves_without_the_warning():
    with running_viewer("--host", "127.1", "--port", free_port()) as viewer:
        viewer.wait_page()
        assert "warning" not in "".join(viewer.stderr)


def _listening_addresses(port: int) -> set[str]:
    """Local addresses (hex, as in /proc/net/tcp{,6}) of the sockets listening on ``port``."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not Path(table).exists():
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                found.add(address)
    return found


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads Linux's /proc/net/tcp")
def test_viewer_listens_on_127_0_0_1_only_by_default():
    port = free_port()
    with running_viewer("--port", port) as viewer:
        assert viewer.wait_url() == f"http://127.0.0.1:{port}/"
        with urllib.request.urlopen(viewer.url + "model", timeout=30) as response:  # as soon as the URL is out:
            assert response.read() == state_payload.serialize_model_bundle(episode_model(RobotSpec(), 0.0))  # the biped
        assert _listening_addresses(port) == {"0100007F"}  # 127.0.0.1, little-endian hex
        assert "warning" not in "".join(viewer.stderr)
        viewer.stop(signal.SIGINT)
    # stdout is the one address: not Studio's banner (its localhost address), its log or its "Model changed"
    assert viewer.stdout == [f"biped view: serving http://127.0.0.1:{port}/ (Ctrl-C to stop)\n"], viewer.stdout
    assert "Model changed" not in "".join(viewer.stderr) and "localhost" not in "".join(viewer.stderr)


@pytest.mark.slow
def test_verbose_shows_studios_output_on_stderr_and_stdout_stays_the_address():
    port = free_port()
    with running_viewer("--port", port, "--verbose") as viewer:
        viewer.wait_page()
        time.sleep(0.5)
        viewer.stop(signal.SIGINT)
    assert viewer.stdout == [f"biped view: serving http://127.0.0.1:{port}/ (Ctrl-C to stop)\n"], viewer.stdout
    assert f"http://localhost:{port}/" in "".join(viewer.stderr)  # Studio's banner


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads Linux's /proc/net/tcp")
def test_another_host_is_explicit_and_warns():
    port = free_port("0.0.0.0")
    with running_viewer("--port", port, "--host", "0.0.0.0") as viewer:
        viewer.wait_page()
        assert _listening_addresses(port) == {"00000000"}  # 0.0.0.0: every interface
        warning = "".join(viewer.stderr)
        assert "warning" in warning and "no authentication" in warning and "0.0.0.0" in warning


@pytest.mark.slow
@pytest.mark.parametrize("sig, code, how", [(signal.SIGTERM, 143, "terminated (SIGTERM)"), (signal.SIGINT, 130, "interrupted (Ctrl-C)")],
                         ids=["SIGTERM", "SIGINT"])  # fmt: skip
def test_signal_stops_it_within_seconds_leaving_no_process(sig, code, how):
    with running_viewer("--port", free_port()) as viewer:
        viewer.wait_page()
        exit_code, seconds = viewer.stop(sig)
        assert exit_code == code and seconds < 5.0, (exit_code, seconds, viewer.stderr)
        assert not viewer.group_alive()
    assert viewer.stderr == [f"biped view: {how}; the viewer stopped\n"], viewer.stderr
    assert len(viewer.stdout) == 1 and viewer.stdout[0].startswith("biped view: serving "), viewer.stdout


@pytest.mark.slow
def test_port_in_use_is_one_line_exit_2():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert_one_line_error(run_cli("view", "--port", port), f"port {port} on 127.0.0.1 is in use")
        with pytest.raises(BipedError, match="in use"):
            check_listen("127.0.0.1", port)


@pytest.mark.slow
@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--gains", "nosuchgait"], "no gains named 'nosuchgait'"),
        (["--port", "70000"], "must be from 0 to 65535"),
        (["--host", "no such host.invalid"], "cannot listen on host"),
        (["--gains", "walker", "--replay", "x.npz"], "drop --gains"),
        (["--at", "-1"], "must be 0 s or later"),
        (["--at", "nan"], "must be finite"),
        (["--at", "601"], "longer than a live walk may be started at (600 s)"),
        (["--screenshot", "/no/such/folder/v.png"], "the folder /no/such/folder does not exist"),
    ],
)
def test_bad_arguments_are_one_line_exit_2(args, fragment):
    assert_one_line_error(run_cli("view", *args), fragment)


@pytest.mark.slow
def test_config_is_the_walks_config(tmp_path):
    """--config changes the robot the viewer serves and steps, as it changes biped walk's."""
    heavy = SimConfig(robot=RobotSpec(torso_mass=7.0), episode=EpisodeConfig(slope_deg=1.5))
    config = tmp_path / "heavy.toml"
    config.write_text("[robot]\ntorso_mass = 7.0\n[episode]\nslope_deg = 1.5\n")
    with running_viewer("--config", config, "--port", free_port()) as viewer:
        with urllib.request.urlopen(viewer.wait_url() + "model", timeout=30) as response:
            served = response.read()
    assert served == state_payload.serialize_model_bundle(episode_model(heavy.robot, math.radians(1.5)))
    episode = LiveEpisode.from_config("walker", heavy)
    traj = biped.simulate("walker", **{**heavy.simulate_kwargs(), "duration": 0.5})
    for _ in range(len(traj.time)):
        episode.tick()
    assert np.array_equal(episode.tick_qpos, traj.qpos[-1])


# --- starting at a later moment, and screenshots ---------------------------------------------------


def test_advance_to_reaches_the_walk_of_biped_walk_at_that_time():
    stepper = LiveStepper(LiveEpisode.from_config("walker", SimConfig()))
    stepper.advance_to(0.6)
    traj = biped.simulate("walker", duration=0.6)
    assert stepper.episode.ticks == len(traj.time)
    assert np.array_equal(stepper.episode.tick_qpos, traj.qpos[-1])  # the state the last tick started from, bit for bit
    stepper.advance_to(0.3)  # never backwards
    assert stepper.episode.ticks == len(traj.time)


@pytest.mark.slow
def test_at_past_the_end_of_a_replay_is_one_line_exit_2(saved_walk):
    end = float(Trajectory.load(saved_walk).time[-1])
    assert_one_line_error(run_cli("view", "--replay", saved_walk, "--at", end + 1, "--port", free_port()),
                          "is past the end of the replayed walk")  # fmt: skip


@pytest.mark.slow
def test_screenshot_without_chromium_is_one_line_exit_2(tmp_path):
    import os
    import subprocess
    import sys

    env = dict(os.environ, PATH=str(tmp_path), PYTHONUNBUFFERED="1")  # no browser on this PATH
    proc = subprocess.run([sys.executable, "-m", "biped", "view", "--screenshot", tmp_path / "v.png"], capture_output=True,
                          text=True, env=env, timeout=300)  # fmt: skip
    assert_one_line_error(proc, "no Chromium on PATH")
    assert "apt-get install chromium" in proc.stderr and not (tmp_path / "v.png").exists() and proc.stdout == ""


@pytest.mark.parametrize("kwargs, message", [
    (dict(sim="x"), "the viewer's sim must be a SimConfig"), (dict(sim={}), "the viewer's sim must be a SimConfig"),
    (dict(at=True), "--at must be a time in seconds"), (dict(host=None), "host must be an interface address"),
])
def test_view_refuses_arguments_of_the_wrong_kind_before_it_serves(kwargs, message):
    # sim="x" was AttributeError: 'str' object has no attribute 'robot' and {} was SimConfig(); at=True was 1 s;
    # host=None "argument of type 'NoneType' is not iterable" (hostile api3, s14)
    with pytest.raises(BipedError, match=message):
        view(**kwargs)


@pytest.mark.parametrize("kwargs, message", [
    (dict(sim="x"), "the viewer's sim must be a SimConfig"), (dict(size=None), "the screenshot size must be"),
    (dict(size=5), "the screenshot size must be"), (dict(size=(100, 100, 100)), "the screenshot size must be"),
])
def test_screenshot_refuses_arguments_of_the_wrong_kind_before_a_browser(kwargs, message, tmp_path):
    from biped.viewer import screenshot

    with pytest.raises(BipedError, match=message):
        screenshot(tmp_path / "x.png", **kwargs)


@pytest.mark.parametrize("extra", [["--speed", "0.6"], ["--speed", "0.5,0.8@5"]])
def test_replay_with_a_speed_is_one_line_before_a_browser(extra, capfd, tmp_path):
    # --speed was ignored without a word for a replay, as --gains, --floor-step and --rough are not (hostile rare, s14)
    from _cli import run_main

    proc = run_main(capfd, "view", "--replay", tmp_path / "walk.npz", *extra, "--screenshot", tmp_path / "v.png")
    assert_one_line_error(proc, "--replay shows a saved walk at the speed it was walked; drop --speed")
