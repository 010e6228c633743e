"""Hostile config files and gains files: every bad value is one line naming the value, the file and the fix.

Each case runs :func:`biped.cli.main` in this process (``run_main``) on a
command that reads the whole config and simulates nothing (``biped model``
builds every table), so a case costs milliseconds, not a walk.
"""

from __future__ import annotations

import pytest

from _cli import assert_one_line_error, run_main


@pytest.mark.parametrize(
    "toml, fragment",
    [
        # one table's value (the dataclass's own check): the key's message, then the table and file
        ("[sampling]\nslopes = [0, 90]\n", "sampling.slopes must be within +-30 degrees, got 90 (in [sampling] of "),
        ("[learn]\nmax_evals = -3\n", "learn.max_evals must be >= 1, got -3; give a positive budget (in [learn] of "),
        ("[perturbations]\ncvar_alpha = 2\n", "perturbations.cvar_alpha must be in (0, 1]"),
        ("[metastability]\nheight = -1\n", "must be in (0, 0.1] m, got -1; e.g. 0.01 for +-1 cm (in [metastability] of "),
        ("[controller]\nspeed_rate = 0\n", "controller.speed_rate must be > 0, got 0.0 (in [controller] of "),
        # a TOML integer of any length: a count beyond the float range is refused, not an OverflowError
        ("[controller]\nloading_brake_from = 1" + "0" * 400 + "\n", "controller.loading_brake_from must be a whole "
         "number of support exchanges >= 0, got an integer beyond the float range (1.8e308); e.g. 2 lets the first "
         "two steps launch unbraked (in [controller] of "),
        # fractions: a robot standing up counted as fallen at 0.000 s, a centre of pressure beyond the sole
        ("[controller]\nfall_height_fraction = 5\n", "controller.fall_height_fraction is a fraction of the torso "
         "COM's standing height, in (0, 1), got 5; at 1 or more a robot standing up counts as fallen (in [controller] of "),
        ("[controller]\ncop_margin = 1.5\n", "controller.cop_margin is the fraction of the sole's heel and toe levers "
         "the centre of pressure may use, in (0, 1], got 1.5; 1 lets it reach the sole's edge (in [controller] of "),
        ("[initial]\nspeed = nan\n", "initial.speed must be finite, got nan; give a finite decimal (in [initial] of "),
        ("[robot]\ntimestep = -1\n", "timestep must be > 0, got -1.0 (in [robot] of "),
        ("[episode]\nduration = 1e9\n", "more than the 600 s one episode may simulate"),
        # what tables fail on together (SimConfig): the file
        ("[episode]\nduration = 2\npush = [5, 1]\n", "the push at 5 s comes after the episode ends"),
    ],
)
def test_a_bad_value_in_a_config_table_names_the_file(tmp_path, capfd, toml, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(toml)
    proc = run_main(capfd, "model", "--json", "--config", path)
    assert_one_line_error(proc, fragment)
    assert str(path) in proc.stderr, proc.stderr
    assert proc.stderr.startswith("biped model: error: ")


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["walk", "--config", "{f}/c.toml"], "config file {f}/c.toml lies inside the file {f}, not a folder; check the path"),
        (["model", "--config", "{f}/a/c.toml"], "config file {f}/a/c.toml lies inside the file {f}, not a folder"),
        (["figure", "fig3", "--out", "{f}/x.png"], "--out {f}/x.png lies inside the file {f}, not a folder; give a path in a folder"),
        (["view", "--screenshot", "{f}/a/x.png"], "--screenshot {f}/a/x.png lies inside the file {f}, not a folder"),
        (["view", "--replay", "{f}/x.npz"], "replay file '{f}/x.npz' lies inside the file {f}, not a folder"),
    ],
)
def test_a_path_under_a_file_names_that_file(tmp_path, capfd, args, fragment):
    """The user's path runs through a file (a typo, a file where a folder was meant): that file is named."""
    blocker = tmp_path / "notes.txt"
    blocker.write_text("a file, not a folder\n")
    proc = run_main(capfd, *(a.format(f=blocker) for a in args))
    assert_one_line_error(proc, fragment.format(f=blocker))
    assert not (tmp_path / "fig3.png").exists() and sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


@pytest.mark.parametrize(
    "args, toml",
    [
        (["walk", "--push", "1e308,1"], None),  # (1e308 - 0) // Ts is inf ticks: int() of it was an OverflowError
        (["walk", "--push", "1e20,5", "--duration", "1"], None),
        (["model", "--config", "{c}"], "[perturbations]\npushes = [[1e308, 1]]\n"),
        (["model", "--config", "{c}"], "[episode]\npush = [1e308, 1]\n"),
    ],
)
def test_a_push_far_beyond_the_episode_is_one_line(tmp_path, capfd, args, toml):
    config = tmp_path / "c.toml"
    if toml is not None:
        config.write_text(toml)
    proc = run_main(capfd, *(a.format(c=config) for a in args))
    assert_one_line_error(proc, "comes after the episode ends")
    assert "so it would never be applied; push earlier or simulate longer" in proc.stderr


@pytest.mark.slow  # one evaluation of learning (about a second), then the report
def test_report_top_beyond_sqlites_integers_lists_every_evaluation(tmp_path, capfd):
    run = tmp_path / "run"
    learned = run_main(capfd, "learn", "--max-evals", "1", "--executor", "serial", "--no-render", "--quiet", "--out", run)
    assert learned.returncode == 0, learned.stderr
    proc = run_main(capfd, "report", "--top", str(10**23), run)  # was: OverflowError, SQLite's LIMIT is 64-bit
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert "The 1 best of 1 evaluations by F_t" in (run / "report.html").read_text()


@pytest.mark.parametrize(
    "options, fragment",
    [
        ('optimizer = "cma"\noptions = {sigma0 = nan}', "learn.options: option 'sigma0' of method 'cma' must be finite, got nan"),
        ('optimizer = "cma"\noptions = {sigma0 = "abc"}', "learn.options: option 'sigma0' of method 'cma' must be a number"),
        ('optimizer = "cma"\noptions = {popsize = -1}', "learn.options: popsize must be an integer >= 2, got -1"),
        ("options = {xtol = -1}", "learn.options: xtol must be > 0, got -1.0"),
        ("options = {ftol = inf}", "learn.options: option 'ftol' of method 'powell' must be finite, got inf"),
    ],
)
@pytest.mark.parametrize("command", ["walk", "learn"])
def test_a_bad_optimizer_option_value_is_refused_by_every_command_naming_the_file(tmp_path, capfd, options, fragment, command):
    """[learn] options' values are checked when the config is read (they were: only when biped learn built its optimiser)."""
    config = tmp_path / "c.toml"
    config.write_text(f"[learn]\n{options}\n")
    extra = ["--out", tmp_path / "run"] if command == "learn" else []
    proc = run_main(capfd, command, "--config", config, *extra)
    assert_one_line_error(proc, fragment)
    assert f"(in [learn] of {config})" in proc.stderr
    assert not (tmp_path / "run").exists()


def _gains_json() -> str:
    """p0's 13 gains as the inside of a JSON object."""
    from biped.control.gains import load_gains

    return ", ".join(f'"{k}": {v}' for k, v in load_gains("p0").to_dict().items())


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("{" + _gains_json() + ', "ka1": 999}', "gives the key 'ka1' twice in one object"),  # was: walked with ka1 = 999
        ('{"gains": {' + _gains_json() + '}, "gains": {}}', "gives the key 'gains' twice in one object"),
    ],
)
def test_a_key_given_twice_in_a_gains_file_is_refused(tmp_path, capfd, text, fragment):
    path = tmp_path / "g.json"
    path.write_text(text)
    proc = run_main(capfd, "walk", "--gains", path, "--duration", "0.1")
    assert_one_line_error(proc, f"{path} {fragment} (JSON would keep the last, silently); keep one of them")


def test_a_gains_file_with_a_byte_order_mark_reads_as_without(tmp_path, capfd):
    """Windows editors write a UTF-8 BOM; a TOML config with one was read already, a gains JSON was refused."""
    from biped.control.gains import load_gains

    path = tmp_path / "g.json"
    path.write_bytes(b"\xef\xbb\xbf{" + _gains_json().encode() + b"}")
    assert load_gains(path) == load_gains("p0")


@pytest.mark.parametrize("name", ["v.jpg", "v.txt", "v"])
def test_view_screenshot_refuses_a_name_that_is_not_png_before_it_starts(tmp_path, capfd, name):
    """It writes PNG bytes whatever the name: v.jpg used to start the viewer (a walk, a browser) instead."""
    proc = run_main(capfd, "view", "--screenshot", tmp_path / name)
    assert_one_line_error(proc, f"--screenshot writes a PNG image; give a file name ending in .png, got '{tmp_path / name}'")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "toml, fragment",
    [
        ("order = 3", "learn.order must name each learned variable once: kp1 ka1"),  # was: 'int' object is not iterable
        ("order = [1, 2]", "; got (1, 2) (in [learn] of "),
        ('address = 5\nexecutor = "ray"', 'learn.address must be text like "127.0.0.1:6379"'),  # was: after the run folder
    ],
)
def test_learn_table_types_are_refused_before_the_run_folder(tmp_path, capfd, toml, fragment):
    config = tmp_path / "c.toml"
    config.write_text(f"[learn]\n{toml}\n")
    proc = run_main(capfd, "learn", "--config", config, "--max-evals", "1", "--quiet", "--no-render", "--out", tmp_path / "run")
    assert_one_line_error(proc, fragment)
    assert str(config) in proc.stderr and not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    "toml, fragment",
    [  # each was Python's own words: "object of type 'bool' has no len()", "unhashable type: 'dict'"
        ("[episode]\npush = true\n", "episode.push must be [time_s, impulse_Ns], got True"),
        ("[episode]\npush = 1.5\n", "episode.push must be [time_s, impulse_Ns], got 1.5"),
        ("[learn]\noptimizer = {a = 1}\n", "unknown optimizer {'a': 1}; choose one of powell"),
        ("[learn]\noptimizer = [[1]]\n", "unknown optimizer ([1],); choose one of powell"),  # lists read as tuples
        ("[learn]\nvariables = [{a = 1}]\n", "learn.variables: {'a': 1} is not a learnable controller constant"),
    ],
)
def test_a_value_of_the_wrong_toml_type_is_named_not_pythons_error(tmp_path, capfd, toml, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(toml)
    proc = run_main(capfd, "model", "--json", "--config", path)
    assert_one_line_error(proc, fragment)
    assert str(path) in proc.stderr and "bad value in" not in proc.stderr
