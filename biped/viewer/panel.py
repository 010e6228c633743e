"""The Studio viewer plugin: a camera that follows the biped, and the biped panel.

:class:`BipedPanel` runs on Studio's viewer thread.  When the model arrives it
points the camera at the torso from the side and tracks it (the model's floor
is 200 m long, so Studio's default camera would frame the floor, not the
robot), and selects the torso for Studio's mouse push.  Every frame it draws
a small "biped" window with what the simulation side reports (:class:`~biped.viewer.messages.EpisodeStatus`): the gains or
file shown, the time, the steps and distance so far, and the fall; in a
replay, a time slider that jumps anywhere in the walk.
"""

from __future__ import annotations

from typing import Callable

import mujoco
from mujoco.studio import messages, plugin, ux
from mujoco.studio import app as studio_app
from mujoco.studio.dear_imgui import dear_imgui as imgui

from biped.viewer.messages import EpisodeStatus, SeekEvent, SpeedEvent

CAMERA_DISTANCE = 2.4  # m from the torso: the whole 1.2 m robot and a step either side
CAMERA_ELEVATION = -12.0  # degrees, looking slightly down onto the floor
CAMERA_AZIMUTH = 90.0  # degrees: from the robot's right side, walking to the right of the picture
CAMERA_LOOKAT_HEIGHT = 0.45  # m above the floor, about the hips, before tracking takes over
_WINDOW_POS = (200.0, 40.0)  # px, top left of the biped window when first shown
_SLIDER_WIDTH = 240.0  # px, the replay's time slider
#: The panel's + and - keys and buttons change the commanded speed by this (m/s).
SPEED_STEP = 0.05  # m/s


class BipedPanel(plugin.ViewerPlugin):
    """Follow camera and status window, on Studio's viewer thread.

    Args:
      on_ready: called with the Studio viewer once it serves the biped (its
        ``port`` bound, the biped's model in place of Studio's empty start-up one).
    """

    def __init__(self, *, on_ready: Callable[[object], None] | None = None):
        self._on_ready = on_ready
        self._app: studio_app.App | None = None
        self.status: EpisodeStatus | None = None
        self.visible = True  # until its window is closed

    @messages.handler
    def _on_app_init(self, event: studio_app.InitEvent) -> None:
        self._app = event.app

    @messages.handler(priority=messages.Priority.INTERNAL - 1)  # after the App has aligned its default camera
    def _on_post_model(self, event: messages.PostModelEvent) -> None:
        if mujoco.mj_name2id(event.model, mujoco.mjtObj.mjOBJ_BODY, "torso") < 0:
            return  # not the biped
        follow_torso(self.viewer.camera, event.model)
        select_torso(self.viewer.perturb, event.model)
        if self._app is not None:
            self._app.ux_state.camera_index = ux.TRACKING_CAMERA_IDX
        if self._on_ready is not None:  # the web viewer has swapped the biped in (its handler runs first)
            self._on_ready(self.viewer)
            self._on_ready = None

    @messages.handler
    def _on_status(self, status: EpisodeStatus) -> None:
        self.status = status

    @messages.handler
    def _on_build_gui(self, _: messages.BuildGuiEvent) -> None:
        status = self.status
        if not self.visible:
            return
        imgui.SetNextWindowPos(imgui.Vec2(*_WINDOW_POS), imgui.Cond.FirstUseEver)
        expanded, self.visible = imgui.Begin("biped", self.visible, int(imgui.WindowFlags.AlwaysAutoResize))
        if expanded and status is not None:
            for line in status_lines(status):
                imgui.TextUnformatted(line)
            if status.mode == "live" and status.commanded_speed is not None:
                delta = speed_keys(imgui.IsKeyChordPressed, imgui.GetIO().WantCaptureKeyboard)
                if imgui.Button(f"-{SPEED_STEP:g} m/s"):
                    delta = -SPEED_STEP
                imgui.SameLine()
                if imgui.Button(f"+{SPEED_STEP:g} m/s"):
                    delta = SPEED_STEP
                if delta:
                    self.viewer.send_to_sim(SpeedEvent(delta=delta))
            if status.mode == "replay" and status.end_time > 0:
                imgui.SetNextItemWidth(_SLIDER_WIDTH)
                changed, t = imgui.SliderFloat("time", status.time, 0.0, status.end_time, "%.2f s")
                if changed:
                    self.viewer.send_to_sim(SeekEvent(time=float(t)))
        imgui.End()  # always, even when collapsed (Dear ImGui's rule)


def follow_torso(camera: mujoco.MjvCamera, model: mujoco.MjModel) -> None:
    """Points ``camera`` at the torso from the side and makes it track the torso."""
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = model.body("torso").id
    camera.fixedcamid = -1
    camera.distance = CAMERA_DISTANCE
    camera.azimuth = CAMERA_AZIMUTH
    camera.elevation = CAMERA_ELEVATION
    camera.lookat[:] = (0.0, 0.0, CAMERA_LOOKAT_HEIGHT)


def select_torso(perturb: mujoco.MjvPerturb, model: mujoco.MjModel) -> None:
    """Selects the torso for Studio's mouse perturbation, held at its centre of mass.

    Studio pushes the selected body when the mouse drags with Ctrl held; with
    the torso selected from the start, Ctrl + right-drag pushes the robot like
    ``biped walk --push`` does, without first double-clicking the torso
    (double-clicking another body still selects that one).
    """
    torso = model.body("torso").id
    perturb.select = torso
    perturb.localpos[:] = model.body_ipos[torso]


def speed_keys(pressed: Callable[[int], bool], typing: bool = False) -> float:
    """m/s, how the keys pressed this frame change the commanded speed: ``+`` (Shift and ``=``) or the
    keypad's ``+`` raise it by SPEED_STEP, ``_`` (Shift and ``-``) or the keypad's ``-`` lower it; plain
    ``-`` and ``=`` stay Studio's (its Speed slider).  Nothing while a text field has the keyboard."""
    if typing:
        return 0.0
    shift = int(imgui.Key.Shift)
    if pressed(int(imgui.Key.KeypadAdd)) or pressed(int(imgui.Key.Equal) | shift):
        return SPEED_STEP
    if pressed(int(imgui.Key.KeypadSubtract)) or pressed(int(imgui.Key.Minus) | shift):
        return -SPEED_STEP
    return 0.0


def status_lines(status: EpisodeStatus) -> list[str]:
    """The biped window's text, one line each."""
    what = "gains" if status.mode == "live" else "replay of"
    lines = [f"{what} {status.source}", f"t = {status.time:.2f} s   steps {status.steps}   {status.distance:.2f} m"]
    if status.fall_time is not None:
        lines.append(f"fell at {status.fall_time:.2f} s ({status.fall_reason})")
        if status.mode == "live":
            lines.append("Reset (Backspace) starts over")
    if status.commanded_speed is not None:
        measured = "-" if status.measured_speed is None else f"{status.measured_speed:.2f}"
        lines.append(f"speed {measured} m/s, commanded {status.commanded_speed:.2f} m/s   (+ / _ change it)")
    if status.speed >= 0:
        lines.append(f"running at {status.speed:.0f} % of real time")
    return lines
