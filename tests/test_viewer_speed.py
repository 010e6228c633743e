"""The commanded speed in the live viewer: the panel shows it and the measured speed, + and - change it."""

import dataclasses

import pytest
from mujoco.studio.dear_imgui import dear_imgui as imgui

from biped.control.gains import load_gain_set
from biped.experiments.config import ExperimentConfig
from biped.viewer.episode import LiveEpisode
from biped.viewer.live import LiveStepper
from biped.viewer.messages import EpisodeStatus, SpeedEvent
from biped.viewer.panel import SPEED_STEP, speed_keys, status_lines
from test_viewer import FakeClock, Studio


def cruise_at(speed: str) -> Studio:
    sim = ExperimentConfig.load(None, base=load_gain_set("cruise").settings).sim
    sim = dataclasses.replace(sim, controller=dataclasses.replace(sim.controller, speed=speed))
    episode = LiveEpisode.from_config("cruise", sim)
    return Studio(LiveStepper(episode, source="cruise", clock=FakeClock(0.005)), episode.model, episode.data)


def test_the_panel_shows_the_command_and_a_key_changes_it():
    studio = cruise_at("0.6")
    episode = studio.stepper.episode
    try:
        while episode.steps < 8:
            studio.frame()
        shown = studio.received[EpisodeStatus]
        assert shown.commanded_speed == 0.6 and shown.measured_speed == pytest.approx(0.6, rel=0.1)
        assert any(line.startswith("speed 0.") and "commanded 0.60 m/s" in line for line in status_lines(shown))
        t = episode.time
        studio.send(SpeedEvent(delta=SPEED_STEP))  # what the + key sends
        assert episode.speed.command.segments[-1] == (pytest.approx(t, abs=0.01), 0.65)
        while episode.time < t + 1.0:
            studio.frame()
        rate = episode.config.speed_rate  # cruise's: 0.1 m/s per s, so 0.05 m/s takes 0.5 s
        assert studio.received[EpisodeStatus].commanded_speed == 0.65 and rate == 0.1
        studio.send(SpeedEvent(delta=-4 * SPEED_STEP))
        assert episode.speed.command.target(episode.time) == pytest.approx(0.45)
        studio.send(__import__("mujoco").studio.messages.ResetEvent(key=-1))
        assert episode.speed.command.segments == ((0.0, 0.6),)  # Reset: the command as given
    finally:
        studio.close()


def test_without_a_command_the_panel_shows_no_speed_line():
    episode = LiveEpisode("walker")
    assert episode.commanded_speed is None and episode.change_speed(0.05) is None
    status = EpisodeStatus(mode="live", source="walker", time=1.0, steps=2, distance=0.5)
    assert not any("commanded" in line for line in status_lines(status))


def test_the_keys():
    shift = int(imgui.Key.Shift)
    assert speed_keys(lambda k: k == int(imgui.Key.Equal) | shift) == SPEED_STEP  # +
    assert speed_keys(lambda k: k == int(imgui.Key.KeypadAdd)) == SPEED_STEP
    assert speed_keys(lambda k: k == int(imgui.Key.Minus) | shift) == -SPEED_STEP  # _
    assert speed_keys(lambda k: k == int(imgui.Key.KeypadSubtract)) == -SPEED_STEP
    assert speed_keys(lambda k: k in (int(imgui.Key.Minus), int(imgui.Key.Equal))) == 0.0  # Studio's speed slider
    assert speed_keys(lambda k: True, typing=True) == 0.0
