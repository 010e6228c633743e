"""Tests of the Fig. 3 regeneration (biped/viz/powell_figure.py)."""

from __future__ import annotations

import pytest

from _images import assert_drawn, png_pixels
from biped.viz import powell_figure

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_plot_fig3_writes_a_png(tmp_path):
    path = powell_figure.plot_fig3(tmp_path / "figures" / "fig3.png", dpi=60)
    assert path == tmp_path / "figures" / "fig3.png"
    assert path.read_bytes().startswith(PNG_SIGNATURE)
    pixels = png_pixels(path, size=(round(11.0 * 60), round(4.8 * 60)))  # the 11 x 4.8 in figure at 60 dpi
    assert_drawn(pixels, min_colours=100)  # two panels: curves, a filled contour, text
    left, right = pixels[:, : pixels.shape[1] // 2], pixels[:, pixels.shape[1] // 2 :]
    assert_drawn(left)  # both panels are drawn on
    assert_drawn(right)


def test_plot_fig3_from_another_start_and_function(tmp_path):
    path = powell_figure.plot_fig3(
        tmp_path / "fig3.png", x0=(-2.0, 1.5), line_fun=lambda x: (x - 1.0) ** 4 + x, line_x0=2.0, dpi=50
    )
    pixels = png_pixels(path, size=(round(11.0 * 50), round(4.8 * 50)))
    assert_drawn(pixels)
    default = png_pixels(powell_figure.plot_fig3(tmp_path / "default.png", dpi=50))
    assert default.shape == pixels.shape and (default != pixels).any(axis=-1).mean() > 0.01  # another start, another figure


def test_fig3_function_is_the_papers():
    assert powell_figure.fig3_function([1.0, -2.0]) == pytest.approx(1 + 4 + 9)


def test_fig3_draws_the_function_the_parabolas_and_the_path(tmp_path, saved_figures):
    import numpy as np
    from PIL import Image

    path = powell_figure.plot_fig3(tmp_path / "fig3.png", dpi=60)
    (figure,) = saved_figures
    with Image.open(path) as image:
        assert image.size == (round(11.0 * 60), round(4.8 * 60))  # the 11 x 4.8 in figure at 60 dpi
    line_search, powell_path = figure.axes
    curve = next(line for line in line_search.get_lines() if line.get_label() == "f(x)")
    x, y = curve.get_data()
    assert len(x) == 400 and np.allclose(y, [powell_figure.line_function(v) for v in x])
    assert [line.get_label() for line in line_search.get_lines()].count("parabola 1") == 1
    # panel (b): the run ends at the minimum of x^2 + y^2 + (x - y)^2, drawn as a star
    star = next(line for line in powell_path.get_lines() if line.get_marker() == "*")
    assert np.allclose(np.ravel(star.get_data()), 0.0, atol=1e-3)
