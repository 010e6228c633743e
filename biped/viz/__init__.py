"""Figures and videos of the biped, drawn from saved trajectories and results.

* :mod:`biped.viz.stick`: the robot's points from MuJoCo's kinematics, and one
  stick figure drawn into a matplotlib Axes.
* :mod:`biped.viz.filmstrip`: stroboscopic strips of a walk, and the paper's
  Fig. 6 (before / after optimization).
* :mod:`biped.viz.animation`: a stick-figure GIF/MP4 with a following camera,
  and an optional MuJoCo offscreen rendering.

Everything draws on matplotlib's Agg canvas; no display is needed.  Import
from the modules (``from biped.viz.filmstrip import filmstrip``): the package
itself imports nothing, so a function never hides the module of its name.
"""
