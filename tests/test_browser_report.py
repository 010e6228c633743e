"""biped report in a real browser (headless Chromium, tests/_browser.py): it renders, its script runs, no other does.

Skipped, with the reason, only where no Chromium is on PATH and none can be
installed (tests/_browser.py installs Debian's chromium when running as root).
"""

import json
import re
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from _browser import dump_dom, screenshot
from _cli import run_cli
from _html import Page
from test_report import INJECTED, INJECTED_IMG, tamper

from biped.report import write_report

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def learn_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("browser") / "learn"
    proc = run_cli("learn", "--max-evals", 6, "--no-render", "--quiet", "--executor", "serial", "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out


def test_the_report_renders_with_the_runs_numbers(learn_run, tmp_path):
    page = write_report(learn_run)
    png = screenshot(page, tmp_path / "report.png", size=(1280, 1400))
    pixels = np.asarray(Image.open(png).convert("RGB"), dtype=float)
    assert pixels.shape == (1400, 1280, 3)
    assert pixels.std() > 20  # text, tables and a figure, not a blank page (a blank one has std 0)
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 100  # anti-aliased text and the learning curve's colours

    best = json.loads((learn_run / "best.json").read_text())
    dom = dump_dom(page)
    text = Page(dom).text
    assert f"F_t = {best['fitness']['F_t']:.3f}" in text
    assert f"{best['summary']['steps']} steps" in text
    assert 'data-sortable="ready"' in dom  # the page's own script ran under its Content-Security-Policy


def test_no_script_from_the_folder_runs(learn_run, tmp_path):
    folder = Path(shutil.copytree(learn_run, tmp_path / "run"))
    tamper(folder)
    dom = dump_dom(write_report(folder))
    assert "data-pwned" not in dom.split("<body", 1)[0]  # the <html> tag carries no attribute an injected script set
    assert re.search(r"<html[^>]*data-pwned", dom) is None
    text = Page(dom).text
    assert INJECTED in text and INJECTED_IMG in text  # shown as text instead


def _sorting_page(report: Path, out: Path, clicks: list[str]) -> Path:
    """The report without its CSP, plus a script that clicks the headers of the journal's gains table (one row per
    evaluation, ties included) and records the column it sorted."""
    html = re.sub(r'<meta http-equiv="Content-Security-Policy"[^>]*>', "", report.read_text())
    script = """<script>
var table = document.getElementById("table-journal-gains"), heads = Array.prototype.slice.call(table.tHead.rows[0].cells);
var names = heads.map(function (h) { return h.textContent.trim(); }), results = [];
CLICKS.forEach(function (name) {
  heads[names.indexOf(name)].querySelector("button").click();
  var k = names.indexOf(name);
  results.push(Array.prototype.map.call(table.tBodies[0].rows, function (r) { return r.cells[k].getAttribute("data-sort"); }).join(" "));
});
document.documentElement.setAttribute("data-sorted", results.join("|"));
</script>""".replace("CLICKS", json.dumps(clicks))
    out.write_text(html.replace("</body>", script + "</body>"))
    return out


def test_clicking_a_header_sorts_the_journal_by_that_column(learn_run, tmp_path):
    with sqlite3.connect(f"file:{learn_run / 'journal.sqlite'}?mode=ro", uri=True) as db:
        rows = db.execute("SELECT seq, F_t FROM evaluations").fetchall()
    page = _sorting_page(write_report(learn_run), tmp_path / "sorting.html", ["eval", "eval", "F_t", "F_t"])
    found = re.search(r'data-sorted="([^"]*)"', dump_dom(page))
    assert found, "the sorting script did not run"
    by_seq, by_seq_up, by_f, by_f_up = [[float(v) for v in part.split()] for part in found.group(1).split("|")]
    seqs, f_t = [float(s) for s, _ in rows], [f for _, f in rows]
    assert by_seq == sorted(seqs, reverse=True) and by_seq_up == sorted(seqs)  # first click descending, then ascending
    assert by_f == sorted(f_t, reverse=True) and by_f_up == sorted(f_t)  # as numbers: -1.1 before -0.7
