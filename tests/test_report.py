"""biped report: one self-contained page per run folder (no browser here: tests/test_browser_report.py has it)."""

import base64
import hashlib
import json
import shutil
import sqlite3
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest
from PIL import Image

from _cli import assert_one_line_error, run_cli, run_main
from _html import Page

from biped.errors import BipedError
from biped.report import REPORT_NAME, TOP_DEFAULT, read_folder, write_report
from biped.report import read as report_read

pytestmark = pytest.mark.slow  # every test here runs the CLI or a learning run end to end

EVALS = 6  # a learning run of a few seconds


@pytest.fixture(scope="module")
def learn_run(tmp_path_factory):
    """A small real learning run (no filmstrips or animations: they take longer than the whole run)."""
    out = tmp_path_factory.mktemp("report") / "learn"
    proc = run_cli("learn", "--max-evals", EVALS, "--no-render", "--quiet", "--executor", "serial", "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.fixture
def run_copy(learn_run, tmp_path):
    """A copy of the learning run that a test may change (without a report yet)."""
    return Path(shutil.copytree(learn_run, tmp_path / "run", ignore=shutil.ignore_patterns(REPORT_NAME)))


def journal(folder):
    with sqlite3.connect(f"file:{folder / 'journal.sqlite'}?mode=ro", uri=True) as db:
        rows = db.execute("SELECT seq, F_t, summary, gains FROM evaluations").fetchall()
    return [{"seq": s, "F_t": f, "summary": json.loads(summary), "gains": json.loads(g)} for s, f, summary, g in rows]


def page_of(folder, **kwargs) -> tuple[str, Page]:
    path = write_report(folder, **kwargs)
    assert path == Path(folder) / REPORT_NAME
    html = path.read_text()
    return html, Page(html)


# --- a learning run --------------------------------------------------------------------------------


def test_learn_report_says_whether_it_walked_with_the_runs_numbers(learn_run):
    from biped.sim.gait import verdict

    best = json.loads((learn_run / "best.json").read_text())
    html, page = page_of(learn_run)
    assert best["verdict"] == verdict(best["summary"])
    assert f"Did it walk? {'Yes' if best['verdict'] == 'walks' else 'No'}" in page.text
    assert f"F_t = {best['fitness']['F_t']:.3f}" in page.text
    assert f"{best['summary']['steps']} steps" in page.text
    assert f"after {best['evaluations']} evaluations" in page.text
    start = best["start"]
    assert start["verdict"] == "falls"  # p0, the paper's start
    s = start["summary"]
    assert (f"From the start (p0) it falls at {s['balance_time_s']:.2f} s ({s['fall_reason']}) after {s['steps']} steps "
            f"and {s['distance_m']:.2f} m, F_t = {start['fitness']['F_t']:.3f}") in page.text  # fmt: skip
    # the summary and the criteria, start and best side by side
    walk = page.tables["table1"]  # after the criteria's
    assert walk["head"] == ["", "start", "best"]
    assert ["verdict", start["verdict"], best["verdict"]] in walk["rows"]
    criteria = page.tables["table-criteria"]
    assert criteria["head"] == ["criterion", "what it measures", "from", "weight", "per evaluation", "start", "best"]
    assert ["F_t", "total fitness, the weighted sum", "eq. (6)", "–", "eq. (6) of the criteria", f"{start['fitness']['F_t']:.3f}",
            f"{best['fitness']['F_t']:.3f}"] in criteria["rows"]  # fmt: skip
    weights = dict((row[0], row[3]) for row in criteria["rows"])
    assert [weights[c] for c in ("F_l", "F_b", "F_e", "F_c")] == [f"{w:g}" for w in best["weights"]]


def test_each_criterion_has_one_line_with_its_equation_and_how_it_was_combined(learn_run):
    from biped.criteria import CRITERIA

    best = json.loads((learn_run / "best.json").read_text())
    _, page = page_of(learn_run)
    rows = {row[0]: row for row in page.tables["table-criteria"]["rows"]}
    assert list(rows) == ["F_l", "F_b", "F_e", "F_c", "F_t"]  # the paper's run weighs no other criterion
    for name in ("F_l", "F_b", "F_e", "F_c"):
        c = CRITERIA[name]
        assert rows[name][1] == f"{c.label}: {c.doc}" and rows[name][2] == c.equation
        assert rows[name][4] == "the nominal walk (one episode)"  # the paper's run has no perturbed episodes
        assert rows[name][6] == f"{best['fitness'][name]:.3f}"
    assert [rows[n][2] for n in ("F_l", "F_b")] == ["eq. (7)", "eq. (8)"]


def _learn_run(folder: Path, config: dict, summary: dict | None = None):
    """The LearnRun of ``folder`` with its settings (and its best's summary) replaced."""
    import dataclasses

    run = read_folder(folder).learn
    best = dict(run.best, summary=summary) if summary is not None else run.best
    return dataclasses.replace(run, config=config, best=best)


@pytest.mark.parametrize("perturbations, expected", [
    ({"combine": "mean"}, {"F_l": "mean over 20 episodes", "F_b": "mean over 20 episodes"}),
    ({"combine": "min"}, {"F_e": "the worst of 20 episodes (by F_t)"}),
    ({"combine": "cvar", "cvar_alpha": 0.25}, {"F_b": "mean of the worst 5 of 20 episodes by F_t (CVaR, α = 0.25)"}),
    ({"combine": "mean", "combined": "balance"}, {"F_b": "mean over 20 episodes", "F_l": "the nominal walk's",
                                                  "F_c": "the nominal walk's"}),
])  # fmt: skip
def test_the_page_says_how_the_perturbed_episodes_were_combined(learn_run, perturbations, expected):
    from biped.report.page import combination

    episodes = [{"label": f"e{k}", "F_t": 1.0, "fell": False, "balance_time_s": 5.5} for k in range(20)]
    run = _learn_run(learn_run, {"perturbations": perturbations})
    how = combination(run, {"episodes": episodes})
    assert {name: how[name] for name in expected} == expected
    assert combination(run, {"steps": 3}) ["F_b"] == "the nominal walk (one episode)"  # no episodes list: one episode


def test_the_verdict_says_whether_the_best_gains_walk_a_minute(learn_run, run_copy):
    import time

    import biped
    from biped.report.page import LONG_WALK, _walks, long_walk

    best = json.loads((learn_run / "best.json").read_text())
    minute = biped.simulate(biped.Gains.from_mapping(best["gains"]), duration=LONG_WALK, record="fitness").summary
    _, page = page_of(learn_run)
    if minute["fell"]:
        assert "For 60 s? No." in page.text
        assert f"they fall at {minute['balance_time_s']:.2f} s ({minute['fall_reason']}) after {minute['steps']} steps" in page.text
    # walker walks a minute on the default robot: put its gains and 5.5 s walk in place of the run's best
    walker = biped.load_gains("walker").to_dict()
    summary = biped.simulate("walker", duration=5.5).summary
    minute = biped.simulate("walker", duration=LONG_WALK, record="fitness").summary
    best.update(gains=walker, summary=summary, verdict="walks")
    (run_copy / "best.json").write_text(json.dumps(best))
    _, page = page_of(run_copy)
    assert "For 60 s? Yes." in page.text
    assert f"they walk the whole 60 s: {minute['steps']} steps, {minute['distance_m']:.1f} m" in page.text
    assert [a["class"] for tag, a in page.tags if tag == "div" and "verdict" in a.get("class", "")] == ["verdict walks"]
    run = read_folder(run_copy).learn
    t0 = time.perf_counter()
    assert long_walk(run, _walks(run)[1])["walks"]
    print(f"the {LONG_WALK:g} s walk of the verdict took {time.perf_counter() - t0:.2f} s")


def test_a_walk_that_falls_within_the_minute_is_not_called_walks(learn_run, run_copy):
    """The paper's trap: the best gains walk the 5.5 s episode and fall at 7.93 s; the verdict must not say Walks."""
    import biped

    best = json.loads((learn_run / "best.json").read_text())
    p0 = biped.load_gains("p0").to_dict()  # falls at 1.56 s: stands in for a gait that falls after its episode
    best.update(gains=p0, summary=dict(best["summary"], fell=False, steps=13, distance_m=4.4, balance_time_s=5.5), verdict="walks")
    (run_copy / "best.json").write_text(json.dumps(best))
    _, page = page_of(run_copy)
    word = page.text.split("Did it walk?")[0]
    assert "Walks, then falls" in word and "For 60 s? No." in page.text
    assert [a["class"] for tag, a in page.tags if tag == "div" and "verdict" in a.get("class", "")] == ["verdict stands"]


def test_the_run_context_is_on_the_page(learn_run):
    from biped.experiments.learn import biped_version

    assert "run" not in json.loads((learn_run / "best.json").read_text())  # best.json is the same however it was run
    context = json.loads((learn_run / "run.json").read_text())
    rows = journal(learn_run)
    assert context["evaluations_simulated"] == len(rows) and context["evaluations_replayed"] == 0
    assert context["simulated_s"] == pytest.approx(sum(r["summary"]["balance_time_s"] for r in rows), abs=1e-6)
    assert context["biped_version"] == biped_version() and context["finished_utc"].endswith("+00:00")
    _, page = page_of(learn_run)
    assert f"{len(rows)} in the journal: {len(rows)} simulated, 0 replayed from the journal" in page.text
    assert f"{context['simulated_s']:.0f} s of robot time" in page.text
    assert f"{context['wall_s']:.1f} s" in page.text and context["finished_utc"] in page.text and biped_version() in page.text
    assert "of simulation)" not in page.text  # the old "172 (20.8 s of simulation)" that read as a time


def test_ties_are_one_row_and_the_gains_table_lists_each(learn_run):
    import dataclasses

    from biped.report.page import journal_gains_table, journal_table

    run = read_folder(learn_run).learn
    first = run.top[0]
    fitness = dict(first.fitness, F_t=first.fitness["F_t"] + 1.0)  # above every other row
    tied = [dataclasses.replace(first, seq=first.seq + 100 * k, fitness=fitness, gains=dict(first.gains, kp1=float(k)))
            for k in range(3)]  # fmt: skip
    run = dataclasses.replace(run, top=tied + run.top)
    rows = journal_table(run).rows
    head = journal_table(run).columns
    assert [c.text for c in rows[0][:3]] == ["1–3", str(first.seq), "3 tie"]
    assert rows[1][0].text.split("–")[0] == "4" and rows[1][1].text == str(first.seq)  # the real first row, after the three
    gains = journal_gains_table(run)
    assert [r[1].text for r in gains.rows[:3]] == [str(e.seq) for e in tied] and [r[3].text for r in gains.rows[:3]] == ["0", "1", "2"]
    assert head[:4] == ["rank", "eval", "ties", "F_t"] and "kp1" not in head  # the gains are in their own table


def test_learn_report_has_its_sections_and_no_before_after_without_renders(learn_run):
    html, page = page_of(learn_run)
    ids = [a.get("id") for tag, a in page.tags if tag == "section"]
    assert ids == ["walk", "curve", "journal", "settings"]  # no before/after: the run was learned with --no-render
    config = (learn_run / "config.toml").read_text()
    assert "max_evals = 6" in config and "max_evals = 6" in page.text  # the config that made it, as text
    assert f"data:image/png;base64,{base64.b64encode((learn_run / 'learning_curve.png').read_bytes()).decode()}" in html


def test_journal_table_lists_the_best_evaluations_with_gains_and_verdict(learn_run):
    from biped.sim.gait import verdict

    rows = journal(learn_run)
    _, page = page_of(learn_run, top=4)
    expected = sorted(rows, key=lambda r: (-r["F_t"], r["seq"]))[:4]
    assert page.column("table-journal", "eval") == [str(r["seq"]) for r in expected]
    assert page.column("table-journal", "F_t") == [f"{r['F_t']:.3f}" for r in expected]
    assert page.column("table-journal", "verdict") == [verdict(r["summary"]) for r in expected]
    head = page.tables["table-journal-gains"]["head"]
    assert head[-13:] == list(expected[0]["gains"])  # the 13 gains, Table II order
    assert page.column("table-journal-gains", "eval") == [str(r["seq"]) for r in expected]
    head = page.tables["table-journal"]["head"]
    sort = page.tables["table-journal"]["sort"]
    k = head.index("F_t")
    assert [float(s[k]) for s in sort] == [r["F_t"] for r in expected]  # sorts by the full value, not the rounded text
    assert f"The 4 best of {len(rows)} evaluations" in page.text


def test_top_defaults_and_the_cli_option(learn_run, run_copy, capfd):
    _, page = page_of(learn_run)
    assert len(page.tables["table-journal"]["rows"]) == min(TOP_DEFAULT, len(journal(learn_run)))
    proc = run_main(capfd, "report", "--top", 2, run_copy)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"wrote {run_copy / REPORT_NAME}"
    assert len(Page((run_copy / REPORT_NAME).read_text()).tables["table-journal"]["rows"]) == 2


def test_filmstrips_and_animations_are_embedded_and_nothing_is_fetched(run_copy):
    for name, colour in (("before_filmstrip.png", "red"), ("after_filmstrip.png", "green")):
        Image.new("RGB", (40, 20), colour).save(run_copy / name)
    for name, colour in (("before.gif", "blue"), ("after.gif", "yellow")):
        Image.new("RGB", (20, 20), colour).save(run_copy / name, save_all=True,
                                                append_images=[Image.new("RGB", (20, 20), "white")])  # fmt: skip
    html, page = page_of(run_copy)
    assert [a.get("id") for tag, a in page.tags if tag == "section"] == ["walk", "curve", "before-after", "journal", "settings"]
    for name in ("before_filmstrip.png", "after_filmstrip.png", "before.gif", "after.gif"):
        mime = "image/gif" if name.endswith(".gif") else "image/png"
        assert f"data:{mime};base64,{base64.b64encode((run_copy / name).read_bytes()).decode()}" in html
    sources = [a["src"] for tag, a in page.tags if "src" in a]
    assert len(sources) == 5 and all(src.startswith("data:") for src in sources)
    full = [a["href"] for tag, a in page.tags if tag == "a" and a.get("title", "").startswith("full size")]
    assert full == ["learning_curve.png", "after_filmstrip.png", "before_filmstrip.png", "before.gif", "after.gif"]  # beside the page
    assert not [tag for tag, a in page.tags if tag == "link"]
    assert not [a for tag, a in page.tags if tag == "a" and a["href"].startswith(("http:", "https:", "//"))]


def test_an_unfinished_run_is_reported_from_its_journal(run_copy):
    (run_copy / "best.json").unlink()
    (run_copy / "learning_curve.png").unlink()
    best = max(journal(run_copy), key=lambda r: (r["F_t"], -r["seq"]))
    _, page = page_of(run_copy)
    assert "This run has not finished" in page.text
    assert f"F_t = {best['F_t']:.3f}" in page.text and "best so far" in page.text


def test_an_empty_journal_says_so(tmp_path):
    from biped.experiments.journal import Journal

    with Journal(tmp_path / "journal.sqlite"):
        pass  # a run killed before its first evaluation
    _, page = page_of(tmp_path)
    assert "The journal holds no evaluation yet." in page.text and "has not finished" in page.text


@pytest.mark.parametrize("summary, expected", [
    ({"fell": False, "steps": 8, "distance_m": 2.771, "duration_s": 5.5}, "walks the whole 5.5 s: 8 steps, 2.77 m"),
    ({"fell": False, "steps": 2, "distance_m": 0.3, "duration_s": 5.5}, "stays up the whole 5.5 s but hardly walks: 2 steps, 0.30 m"),
    ({"fell": True, "steps": 4, "distance_m": 0.731, "duration_s": 5.5, "balance_time_s": 1.557, "fall_reason": "torso fell"},
     "falls at 1.56 s (torso fell) after 4 steps and 0.73 m"),
])  # fmt: skip
def test_describe_walk_follows_the_verdict(summary, expected):
    from biped.sim.gait import verdict
    from biped.report.page import describe_walk

    assert describe_walk(summary, verdict(summary)) == expected


def test_the_journal_is_only_read(learn_run):
    before = hashlib.sha256((learn_run / "journal.sqlite").read_bytes()).hexdigest()
    write_report(learn_run)
    assert hashlib.sha256((learn_run / "journal.sqlite").read_bytes()).hexdigest() == before


# --- escaping -------------------------------------------------------------------------------------

INJECTED = "<script>document.documentElement.setAttribute('data-pwned', '1')</script>"
INJECTED_IMG = "<img src=x onerror=\"document.documentElement.setAttribute('data-pwned', '2')\">"


def tamper(folder: Path) -> None:
    """Puts markup into the best walk's fall reason, the optimizer's message and a config string of a run folder.

    (Not into a gain: a gain that is not a number is refused in one line, test_a_corrupt_run_folder_...)
    """
    best = json.loads((folder / "best.json").read_text())
    best["summary"].update(fell=True, fall_reason=INJECTED)
    best["optimizer_message"] = INJECTED_IMG
    (folder / "best.json").write_text(json.dumps(best))
    config = (folder / "config.toml").read_text()
    assert 'start = "p0"' in config
    (folder / "config.toml").write_text(config.replace('start = "p0"', 'start = "</pre>' + INJECTED.replace("'", "") + '"'))


def test_strings_from_the_folder_render_as_text(run_copy, tmp_path):
    folder = Path(shutil.copytree(run_copy, tmp_path / "<b>folder</b>"))
    tamper(folder)
    html, page = page_of(folder)
    own = (resources.files("biped.report") / "templates" / "sort.js").read_text()
    assert html.count("<script") == 1 and f"<script>{own}</script>" in html  # the page's own, only
    assert "<img src=x" not in html and "<b>folder</b>" not in html and "</pre><script" not in html
    assert "&lt;script&gt;document.documentElement" in html
    assert INJECTED in page.text and INJECTED_IMG in page.text  # shown as the text it is
    assert "<b>folder</b>" in page.text
    assert [a for tag, a in page.tags if tag == "img" and a.get("src") == "x"] == []


# --- sweeps, comparisons, robustness, analyses --------------------------------------------------


def test_sweep_report_links_a_page_per_run(tmp_path, capfd):
    out = tmp_path / "sweep"
    proc = run_main(capfd, "sweep", "--weights-list", "3,2,1,1;1,1,1,1", "--max-evals", 3, "--no-render", "--quiet",
                   "--executor", "serial", "--out", out)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    html, page = page_of(out)
    assert page.column("table-sweep", "W") == ["[3 2 1 1]", "[1 1 1 1]"]
    with (out / "sweep.csv").open() as stream:
        rows = list(__import__("csv").DictReader(stream))
    assert page.column("table-sweep", "F_t (own W)") == [f"{float(r['F_t']):.3f}" for r in rows]
    links = [row[-1] for row in page.tables["table-sweep"]["links"]]
    assert links == ["w_3-2-1-1/report.html", "w_1-1-1-1/report.html"]
    for link in links:
        sub = Page((out / link).read_text())  # each run's own page was written too
        assert "Did it walk?" in sub.text
    for name in ("sweep.png", "fig4.png", "fig5.png"):
        assert base64.b64encode((out / name).read_bytes()).decode() in html


def test_compare_report_has_the_table_every_run_and_links(tmp_path, capfd):
    out = tmp_path / "compare"
    proc = run_main(capfd, "compare", "--optimizers", "powell,random", "--seeds", 2, "--max-evals", 3, "--quiet",
                   "--executor", "serial", "--out", out)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    table = json.loads((out / "compare.json").read_text())
    html, page = page_of(out)
    assert page.column("table-compare", "optimizer") == list(table)
    assert page.column("table-compare", "runs") == ["1 (deterministic)", "2"]
    f_t = table["random"]["F_t"]
    assert page.column("table-compare", "best F_t")[1].startswith(f"{f_t['mean']:.2f} ± {f_t['std']:.2f}")
    links = [row[-1] for row in page.tables["table-runs"]["links"]]
    assert links == ["powell/seed_0/report.html", "random/seed_0/report.html", "random/seed_1/report.html"]
    assert all((out / link).is_file() for link in links)
    assert base64.b64encode((out / "compare.png").read_bytes()).decode() in html


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    """A robustness study and a limit-cycle analysis written into one folder (small grids, short walks)."""
    from biped.experiments.cycle import analyze, write_analysis
    from biped.experiments.robustness import Grid, robustness, write_robustness

    out = tmp_path_factory.mktemp("studies")
    grid = Grid(push_impulses=(1.0, -1.0, 3.0), push_phases=(0.0, 0.5), push_step=1, slopes=(1.0,), start_speeds=(0.7,),
                mass_changes=(10.0,), torso_mass_changes=(), frictions=(0.5,), motor_strength_changes=(),
                floor_steps=(), rough_heights=())  # fmt: skip
    result = robustness("walker", duration=3.0, grid=grid, executor="serial")
    write_robustness(result, out)
    write_analysis(analyze("walker", duration=4.0), out)
    return out


def test_robustness_and_analysis_in_one_folder(studies):
    data = json.loads((studies / "robustness.json").read_text())
    analysis = json.loads((studies / "analysis.json").read_text())
    html, page = page_of(studies)
    assert [a.get("id") for tag, a in page.tags if tag == "section"] == ["robustness", "analysis"]
    pushes = {row[0]: row[1:3] for row in page.tables["table0"]["rows"]}
    overall = data["largest_push_Ns"]["overall"]
    assert pushes["overall (every phase)"] == [f"{overall['forward']:g}", f"{overall['backward']:g}"]
    ranges = {row[0]: row[1] for row in page.tables["table1"]["rows"]}
    assert ranges["slope"] == f"{data['ranges']['slope'][0]:g} .. {data['ranges']['slope'][1]:g}"
    assert ("survives" if data["nominal"]["survived"] else "does not survive") in page.text
    assert f"{analysis['steps']}" in page.text and f"{analysis['step_length_m']:.3f} m" in page.text
    for name in ("survival.png", "phase_portraits.png", "convergence.png", "steps.png"):
        assert base64.b64encode((studies / name).read_bytes()).decode() in html


# --- errors ---------------------------------------------------------------------------------------


def _corrupt(folder: Path, what: str) -> None:
    if what == "journal":
        (folder / "journal.sqlite").write_bytes(b"not a database, just bytes" * 100)
        for extra in folder.glob("journal.sqlite-*"):
            extra.unlink()
    elif what == "journal table":
        with sqlite3.connect(folder / "journal.sqlite") as db:
            db.execute("DROP TABLE evaluations")
    elif what == "best.json":
        (folder / "best.json").write_text('{"gains": ')
    elif what == "best.json object":
        (folder / "best.json").write_text('{"gains": {}, "fitness": {}}')
    elif what in ("best.json NaN gain", "best.json text gain", "best.json missing gain"):
        best = json.loads((folder / "best.json").read_text())
        if what == "best.json missing gain":
            del best["gains"]["kw2"]
        else:
            best["gains"]["kp1"] = float("nan") if what == "best.json NaN gain" else "fast"
        (folder / "best.json").write_text(json.dumps(best))  # json writes the NaN as Python reads it back
    elif what == "config":
        (folder / "config.toml").write_text("[learn\n")
    elif what == "no journal":
        for path in folder.glob("journal.sqlite*"):
            path.unlink()


@pytest.mark.parametrize("what, fragment", [
    ("journal", "journal.sqlite is not a usable journal database (file is not a database)"),
    ("journal table", "journal.sqlite is not a readable biped journal (no such table: evaluations)"),
    ("best.json", "best.json is not valid JSON (Expecting value"),
    ("best.json object", "it lacks the object 'summary'"),
    ("best.json NaN gain", "gain kp1 in RUN/best.json (its 'gains' entry) must be finite, got nan"),
    ("best.json text gain", "gain kp1 in RUN/best.json (its 'gains' entry)"),
    ("best.json missing gain", "kw2"),
    ("config", "config.toml"),
    ("no journal", "holds a learning run without its journal.sqlite"),
])  # fmt: skip
def test_a_corrupt_run_folder_is_one_line_and_exit_2(run_copy, what, fragment, capfd):
    _corrupt(run_copy, what)
    assert_one_line_error(run_main(capfd, "report", run_copy), fragment.replace("RUN/", f"{run_copy}/"))
    assert not (run_copy / REPORT_NAME).exists()


def test_no_folder_or_no_run_is_one_line_and_exit_2(tmp_path, capfd):
    assert_one_line_error(run_main(capfd, "report", tmp_path / "missing"), "does not exist")
    (tmp_path / "a file").write_text("x")
    assert_one_line_error(run_main(capfd, "report", tmp_path / "a file"), "is a file")
    (tmp_path / "empty").mkdir()
    assert_one_line_error(run_main(capfd, "report", tmp_path / "empty"), "holds no biped run: none of journal.sqlite (biped learn)")


def test_read_folder_checks_top(learn_run):
    with pytest.raises(BipedError, match="top must be an integer >= 1"):
        read_folder(learn_run, top=0)


# --- what reading needs -----------------------------------------------------------------------------


def test_file_names_agree_with_the_writers():
    from biped.experiments import autostart, comparison as compare, cycle, journal as journal_module, robustness, runfolder, sweep

    assert report_read.JOURNAL_NAME == journal_module.JOURNAL_NAME
    assert report_read.BEST_NAME == runfolder.BEST_NAME
    assert report_read.CONFIG_NAME == runfolder.CONFIG_NAME
    assert report_read.AUTOSTART_NAME == autostart.REPORT_NAME
    assert report_read.SWEEP_CSV_NAME == sweep.CSV_NAME and report_read.SWEEP_FIGURES[0] == sweep.PNG_NAME
    assert set(report_read.SWEEP_FIGURES[1:]) == {f"{name}.png" for name in sweep.FIGURE_WEIGHTS}
    assert (report_read.COMPARE_JSON_NAME, report_read.COMPARE_RUNS_NAME, report_read.COMPARE_FIGURE) == (
        compare.JSON_NAME, compare.RUNS_CSV_NAME, compare.PNG_NAME)  # fmt: skip
    assert (report_read.ROBUSTNESS_NAME, report_read.ROBUSTNESS_FIGURE) == (robustness.RESULT_NAME, robustness.FIGURE_NAME)
    assert (report_read.ANALYSIS_NAME, report_read.ANALYSIS_FIGURES) == (cycle.ANALYSIS_NAME, cycle.FIGURE_NAMES)
    from biped.experiments.artifacts import INPUTS_NAME

    assert report_read.INPUTS_NAME == INPUTS_NAME


def test_reading_imports_no_learning_code(studies):
    """Only the verdict of journal rows and the journal's own checks import it (lazily); a robustness folder or the
    package itself do not."""
    code = (
        "import sys; import biped.report as r; r.read_folder(sys.argv[1]); "
        "print(sorted(m for m in sys.modules if m.startswith(('biped.experiments', 'biped.optimize', 'biped.evaluate'))))"
    )
    proc = subprocess.run([sys.executable, "-c", code, str(studies)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


@pytest.mark.parametrize("folder", [None, {}, 5, True])
def test_read_folder_of_no_path_is_one_line(folder):
    # Path(None) was "expected str, bytes or os.PathLike object, not NoneType" (hostile api3, s14)
    from biped.report import read_folder

    with pytest.raises(BipedError, match="the report's folder must be a path"):
        read_folder(folder)


def test_render_of_no_read_folder_and_write_report_of_no_flag_are_one_line(tmp_path):
    # render("x") was AttributeError: 'str' object has no attribute 'learn'; sub_reports="no" was taken as True
    from biped.report import render, write_report

    with pytest.raises(BipedError, match="render takes what biped.report.read_folder"):
        render(str(tmp_path))
    with pytest.raises(BipedError, match="sub_reports must be True or False"):
        write_report(tmp_path, sub_reports="no")
