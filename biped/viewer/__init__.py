"""``biped view``: the biped live in MuJoCo Studio's web viewer, or a saved walk played back.

The walk in the viewer is the walk of ``biped walk``: the same model, the
same initial condition and the same compiled control tick, stepped at the
real control period (:mod:`biped.viewer.episode`).  Studio's simulation side
runs biped's stepper (:mod:`biped.viewer.live`, :mod:`biped.viewer.replay`),
its viewer side biped's camera and status panel (:mod:`biped.viewer.panel`);
:mod:`biped.viewer.server` puts them together and serves the page, and
:mod:`biped.viewer.screenshot` has headless Chromium (:mod:`biped.viewer.browser`)
draw it into a PNG (``biped view --screenshot``).
"""

from biped.viewer.screenshot import screenshot
from biped.viewer.server import DEFAULT_HOST, view

__all__ = ["DEFAULT_HOST", "screenshot", "view"]
