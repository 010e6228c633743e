"""tests/_cli.py's run_main: what the command prints in the test process is what its own process would show.

Tests that once started ``python -m biped`` for each case (about two seconds
of imports each) run :func:`biped.cli.main` in the test process instead; their
``stderr == ""`` and one-line checks must still see everything a user would.
"""

from __future__ import annotations

import os
import warnings

from _cli import run_main
from biped import cli


def _noisy_parser(monkeypatch, *, category=RuntimeWarning):
    real = cli.build_parser

    def noisy():
        warnings.warn("a warning the command raised", category)
        os.write(2, b"what C code wrote on fd 2\n")
        os.write(1, b"what C code wrote on fd 1\n")
        return real()

    monkeypatch.setattr(cli, "build_parser", noisy)


def test_warnings_and_c_level_output_reach_its_streams(capfd, monkeypatch):
    _noisy_parser(monkeypatch)
    proc = run_main(capfd, "model", "--json")
    assert proc.returncode == 0
    assert "what C code wrote on fd 2" in proc.stderr and "what C code wrote on fd 1" in proc.stdout
    assert "RuntimeWarning: a warning the command raised" in proc.stderr  # not kept back for pytest's summary
    assert '"torso_mass"' in proc.stdout


def test_a_warning_a_fresh_interpreter_hides_stays_hidden(capfd, monkeypatch):
    _noisy_parser(monkeypatch, category=DeprecationWarning)  # ignored outside __main__ by Python's defaults
    proc = run_main(capfd, "model", "--json")
    assert proc.returncode == 0 and "DeprecationWarning" not in proc.stderr


def test_argparse_errors_and_help_give_the_process_exit_codes(capfd, tmp_path):
    bad = run_main(capfd, "fly")
    assert bad.returncode == 2 and bad.stdout == "" and "invalid choice: 'fly'" in bad.stderr
    assert run_main(capfd, "--help").returncode == 0
    before = os.getcwd()
    (tmp_path / "here.toml").write_text("[episode]\nduration = 0.3\n")
    proc = run_main(capfd, "walk", "--config", "here.toml", "--json", cwd=tmp_path)  # found relative to cwd
    assert proc.returncode == 0, proc.stderr
    assert os.getcwd() == before
