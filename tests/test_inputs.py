"""Reading users' files (biped/inputs.py): only regular files, bounded, UTF-8, safe to parse."""

from __future__ import annotations

import math
import os

import pytest

from biped.errors import BipedError
from biped.inputs import parse_json, parse_toml, read_bytes, read_text


def test_reads_a_regular_file_up_to_the_limit(tmp_path):
    path = tmp_path / "f"
    path.write_bytes(b"x" * 100)
    assert read_bytes(path, what="file", max_bytes=100) == b"x" * 100
    with pytest.raises(BipedError, match="is 101 bytes, more than the 100 bytes a file may have"):
        path.write_bytes(b"x" * 101)
        read_bytes(path, what="file", max_bytes=100)


@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda p: os.mkfifo(p), r"is a FIFO \(named pipe\), not a regular file"),
        (lambda p: p.mkdir(), "is a folder"),
        (lambda p: None, "does not exist"),
    ],
)
def test_refuses_what_is_not_a_regular_file(tmp_path, make, fragment):
    path = tmp_path / "thing"
    make(path)
    with pytest.raises(BipedError, match=fragment):
        read_bytes(path, what="file", max_bytes=1000)


def test_refuses_a_device_without_reading_it():
    with pytest.raises(BipedError, match="/dev/zero is a character device"):
        read_bytes("/dev/zero", what="file", max_bytes=1000)


def test_text_must_be_utf8(tmp_path):
    path = tmp_path / "t"
    path.write_bytes("ok \u00e9".encode())
    assert read_text(path, what="file", max_bytes=100) == "ok \u00e9"
    path.write_bytes(b"ok \xe9")  # Latin-1
    with pytest.raises(BipedError, match=r"is not UTF-8 text \(byte 3 is 0xe9\)"):
        read_text(path, what="file", max_bytes=100)


def test_json_numbers_beyond_the_float_range_become_inf_not_errors():
    data = parse_json('{"a": 1e999, "b": ' + "9" * 5000 + ', "c": NaN, "d": 12}', source="s")
    assert data["a"] == math.inf and data["b"] == math.inf and math.isnan(data["c"]) and data["d"] == 12


def test_nesting_up_to_the_limit_is_read_and_one_level_more_is_refused():
    from biped.inputs import MAX_NESTING

    assert MAX_NESTING == 64
    deepest = "[" * MAX_NESTING + "1" + "]" * MAX_NESTING
    assert parse_json(deepest, source="s") is not None
    assert parse_json('{"a": ' * MAX_NESTING + "1" + "}" * MAX_NESTING, source="s") is not None
    with pytest.raises(BipedError, match="more than 64 levels"):
        parse_json("[" + deepest + "]", source="s")
    toml_deepest = "a = " + "[" * MAX_NESTING + "1" + "]" * MAX_NESTING  # the table itself is one level
    with pytest.raises(BipedError, match="more than 64 levels"):
        parse_toml(toml_deepest, source="s")
    assert parse_toml("a = " + "[" * (MAX_NESTING - 1) + "1" + "]" * (MAX_NESTING - 1), source="s") is not None


@pytest.mark.parametrize("text, fragment", [("[" * 100_000, "too deeply"), ("{x", "is not valid JSON")])
def test_json_that_cannot_be_read_is_one_line(text, fragment):
    with pytest.raises(BipedError, match=fragment):
        parse_json(text, source="s")


@pytest.mark.parametrize(
    "text, fragment",
    [("a = " + "[" * 100_000, "too deeply"), ("a = " + "1" * 5000, "too long"), ("[a", "is not valid TOML")],
)
def test_toml_that_cannot_be_read_is_one_line(text, fragment):
    with pytest.raises(BipedError, match=fragment):
        parse_toml(text, source="s")


def test_a_config_with_a_utf8_bom_is_read(tmp_path):
    from biped.experiments.config import read_toml

    path = tmp_path / "bom.toml"
    path.write_bytes("\ufeff[learn]\nseed = 3\n".encode("utf-8"))
    assert read_toml(path) == {"learn": {"seed": 3}}


@pytest.mark.parametrize("name", ["\\u001b[31mred", "a\\u0007bell", "\\u009b2J"])
def test_an_unknown_table_name_reaches_the_terminal_escaped(tmp_path, name, capfd):
    from _cli import assert_one_line_error, run_main

    path = tmp_path / "esc.toml"
    path.write_text(f'["{name}"]\nx = 1\n')
    proc = run_main(capfd, "learn", "--config", path, "--out", tmp_path / "run")
    assert_one_line_error(proc, "unknown table")
    assert not any(ord(c) < 0x20 or 0x7F <= ord(c) < 0xA0 for c in proc.stderr.rstrip("\n"))
    assert "\\x" in proc.stderr and not (tmp_path / "run").exists()


def test_a_path_the_system_cannot_look_up_is_one_line_not_an_oserror(tmp_path):
    from biped.inputs import check_examinable

    assert check_examinable(tmp_path / "missing.json", "gains file") == tmp_path / "missing.json"  # missing: the caller's
    (tmp_path / "f").write_text("x")
    assert check_examinable(tmp_path / "f" / "under.png", "--out") == tmp_path / "f" / "under.png"  # under a file: too
    with pytest.raises(BipedError, match=r"^--screenshot .*x{300}\.png cannot be examined \(File name too long\); "
                                         r"give a shorter name \(the file system allows 255 bytes a name\)$"):
        check_examinable(tmp_path / ("x" * 300 + ".png"), "--screenshot")


#: A file name longer than the file system's 255 bytes, for every option that tests a user's path before reading it.
LONG = "x" * 300


@pytest.mark.parametrize("args, fragment", [
    (["walk", "--gains", LONG + ".json"], "gains file"),
    (["learn", "--start", LONG + ".json", "--max-evals", "1"], "gains file"),
    (["view", "--replay", LONG + ".npz", "--screenshot", "x.png"], "replay file"),
    (["view", "--screenshot", LONG + ".png"], "--screenshot"),
    (["figure", "fig3", "--out", LONG + ".png"], "--out"),
    (["analyze", "--design-step-feedback", LONG + ".json"], "--design-step-feedback"),
])  # fmt: skip
def test_a_name_too_long_for_the_file_system_is_one_line_from_every_command(tmp_path, capfd, args, fragment):
    """Path.exists() / is_file() / is_dir() raise OSError for a name past 255 bytes (they return False only for a
    missing one): each of these was a traceback (research/hostile/probe.py, s13)."""
    from _cli import assert_one_line_error, run_main

    proc = run_main(capfd, *args, cwd=tmp_path)
    assert_one_line_error(proc, f"{fragment} {LONG}")
    assert "cannot be examined (File name too long); give a shorter name" in proc.stderr
