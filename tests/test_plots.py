"""Learning curves and criteria bars (biped/viz/plots.py): what they draw, not only that a PNG exists."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from biped.viz import plots

ROWS = [
    {"fitness": {"F_l": 0.1 * k, "F_b": 0.5, "F_e": 0.2, "F_c": -0.1, "F_t": f}, "summary": {"fell": f < 2, "steps": k}}
    for k, f in enumerate([1.0, 0.5, 2.5, 1.5, 3.0, 2.0])
]


def test_learning_curve_draws_every_evaluation_and_the_running_best(tmp_path, saved_figures):
    path = plots.learning_curve(ROWS, tmp_path / "curve.png", title="t")
    (figure,) = saved_figures
    with Image.open(path) as image:
        assert image.size == (8 * 120, round(6.5 * 120))
    top, criteria, steps = figure.axes
    points = np.vstack([c.get_offsets() for c in top.collections])
    assert sorted(map(tuple, points)) == sorted((k + 1, r["fitness"]["F_t"]) for k, r in enumerate(ROWS))
    best = next(line for line in top.get_lines() if line.get_label() == "best so far")
    assert list(best.get_ydata()) == [1.0, 1.0, 2.5, 2.5, 3.0, 3.0]
    f_l = next(line for line in criteria.get_lines() if line.get_label().startswith("$F_l$"))
    assert list(f_l.get_ydata()) == pytest.approx([0.0, 0.0, 0.2, 0.2, 0.4, 0.4])  # F_l of the best so far
    assert list(steps.get_lines()[0].get_ydata()) == [0, 0, 2, 2, 4, 4]


def test_learning_curve_draws_the_weighted_criteria_with_their_weights_and_whole_steps(tmp_path, saved_figures):
    rows = [dict(r, fitness=dict(r["fitness"], F_cot=0.05 * k)) for k, r in enumerate(ROWS)]
    plots.learning_curve(rows, tmp_path / "curve.png", weights={"F_b": 1.0, "F_cot": 0.5})
    (figure,) = saved_figures
    _, criteria, steps = figure.axes
    assert [line.get_label() for line in criteria.get_lines()] == ["$F_b$ (w 1) of the best", "$F_{cot}$ (w 0.5) of the best"]
    assert list(criteria.get_lines()[1].get_ydata()) == pytest.approx([0.0, 0.0, 0.1, 0.1, 0.2, 0.2])
    figure.canvas.draw()
    assert all(float(t).is_integer() for t in steps.get_yticks()) and all(float(t).is_integer() for t in criteria.get_xticks())


def test_criteria_bars_draw_each_value(tmp_path, saved_figures):
    values = [
        {"F_l": 0.3, "F_b": 1.0, "F_e": 0.3, "F_c": 0.7, "F_t": 4.0},
        {"F_l": 0.1, "F_b": 0.8, "F_e": -0.2, "F_c": 0.0, "F_t": 1.5},
    ]
    plots.criteria_bars(["a", "b"], values, tmp_path / "bars.png")
    (figure,) = saved_figures
    (ax,) = figure.axes
    heights = [bar.get_height() for bar in ax.patches]
    keys = ("F_l", "F_b", "F_e", "F_c", "F_t")
    assert heights == pytest.approx([v[key] for key in keys for v in values])
