"""Tests of the Fig. 3 regeneration (biped/viz/powell_figure.py)."""

from __future__ import annotations

import pytest

from biped.viz import powell_figure

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_plot_fig3_writes_a_png(tmp_path):
    path = powell_figure.plot_fig3(tmp_path / "figures" / "fig3.png", dpi=60)
    data = path.read_bytes()
    assert path == tmp_path / "figures" / "fig3.png"
    assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000


def test_plot_fig3_from_another_start_and_function(tmp_path):
    path = powell_figure.plot_fig3(
        tmp_path / "fig3.png", x0=(-2.0, 1.5), line_fun=lambda x: (x - 1.0) ** 4 + x, line_x0=2.0, dpi=50
    )
    assert path.read_bytes().startswith(PNG_SIGNATURE)


def test_fig3_function_is_the_papers():
    assert powell_figure.fig3_function([1.0, -2.0]) == pytest.approx(1 + 4 + 9)
