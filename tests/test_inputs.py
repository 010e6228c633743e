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


def _sparse(path, size):
    """A file of ``size`` zero bytes that takes no disk space."""
    with open(path, "wb") as f:
        f.truncate(size)
    return path


def _readers():
    from biped.control.gains import load_gains
    from biped.experiments.config import read_toml
    from biped.report.read import read_csv, read_json
    from biped.sim.trajectory import Trajectory

    return [  # (reader, file name, what it calls the file, its bound as the module docstring gives it)
        (lambda p: load_gains(str(p)), "g.json", "gains file", 1 << 20),
        (read_toml, "c.toml", "config file", 1 << 20),
        (Trajectory.load, "t.npz", "trajectory file", 1 << 28),
        (lambda p: read_json(p, what="biped learn"), "r.json", "result file", 1 << 26),
        (read_csv, "s.csv", "table", 1 << 26),
    ]


@pytest.mark.parametrize("index", range(5), ids=["gains", "config", "trajectory", "result", "table"])
def test_each_reader_refuses_a_file_one_byte_past_its_bound(tmp_path, index):
    """The bounds of the module docstring (1 MiB gains and configs, 256 MiB trajectories, 64 MiB results and
    tables), each named in the message and checked with fstat before a byte is read: a sparse file one byte
    larger is refused at once."""
    read, name, what, bound = _readers()[index]
    text = {1 << 20: "1 MiB", 1 << 26: "64 MiB", 1 << 28: "256 MiB"}[bound]
    path = _sparse(tmp_path / name, bound + 1)
    with pytest.raises(BipedError, match=rf"is {text}, more than the {text} a {what} may have"):
        read(path)


def test_a_users_file_given_by_a_symbolic_link_is_read(tmp_path):
    """Without ``within`` (a user's own path, not a run folder's file) a link is followed: only a run folder's
    files are opened with O_NOFOLLOW, after their links were resolved."""
    (tmp_path / "real.json").write_text("{}")
    (tmp_path / "link.json").symlink_to(tmp_path / "real.json")
    assert read_bytes(tmp_path / "link.json", what="gains file", max_bytes=100) == b"{}"


def test_a_file_that_grows_after_fstat_is_read_in_chunks_and_never_past_its_bound(tmp_path, monkeypatch):
    """The size is checked with fstat, then the file is read in chunks of at most 1 MiB up to one byte past the
    bound: a file that grew in between (a log still written) costs neither a read nor a buffer of the bound's
    size (256 MiB for a trajectory), and what is read stops one byte past the bound."""
    path = tmp_path / "growing"
    path.write_bytes(b"x" * (1 << 20))
    bound = 3 << 19  # 1.5 MiB
    real_fstat, real_read, asked, got = os.fstat, os.read, [], []

    def fstat_then_grow(fd):
        info = real_fstat(fd)
        with open(path, "ab") as f:  # the writer appends a second MiB after biped checked the size
            f.write(b"y" * (1 << 20))
        return info

    def read(fd, n):
        asked.append(n)
        got.append(len(data := real_read(fd, n)))
        return data

    monkeypatch.setattr(os, "fstat", fstat_then_grow)
    monkeypatch.setattr(os, "read", read)
    with pytest.raises(BipedError, match=r"growing is more than the 1\.5 MiB a log may have"):
        read_bytes(path, what="log", max_bytes=bound)
    assert max(asked) == 1 << 20 and sum(got) == bound + 1


def test_a_key_given_twice_is_named():
    with pytest.raises(BipedError, match=r"gives the key 'ka1' twice in one object"):
        parse_json('{"ka1": 50, "kp1": 1, "ka1": 999}', source="g.json")
    assert parse_json('{"a": {"k": 1}, "b": {"k": 2}}', source="g.json") == {"a": {"k": 1}, "b": {"k": 2}}  # per object


def _npz_bytes(**members: bytes) -> bytes:
    import io
    import zipfile

    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as archive:
        for name, data in members.items():
            archive.writestr(f"{name}.npy", data)
    return out.getvalue()


def _npy(array) -> bytes:
    import io

    import numpy as np

    out = io.BytesIO()
    np.save(out, array)
    return out.getvalue()


def test_an_npz_array_cut_short_is_refused_by_its_declared_bytes():
    """100 float64 declare 800 bytes; a member holding 400 of them is refused before numpy reads it (shape times
    item size against what the member holds)."""
    import numpy as np

    from biped.inputs import load_npz

    whole = _npy(np.arange(100.0))
    with pytest.raises(BipedError, match=r"'qpos' declares shape \(100,\) of float64 \(800 bytes\), more than the file holds"):
        load_npz(_npz_bytes(qpos=whole[:-400]), source="t.npz", max_bytes=1 << 20)
    assert load_npz(_npz_bytes(qpos=whole), source="t.npz", max_bytes=1 << 20)["qpos"][99] == 99.0


def test_npz_arrays_of_exactly_the_bound_are_read():
    """The bound is on all arrays together, inclusive: 800 + 80 bytes read under a bound of 880, not under 879."""
    import numpy as np

    from biped.inputs import load_npz

    data = _npz_bytes(qpos=_npy(np.zeros(100)), time=_npy(np.ones(10)))
    assert sorted(load_npz(data, source="t.npz", max_bytes=880)) == ["qpos", "time"]
    with pytest.raises(BipedError, match=r"'time' declares shape \(10,\) of float64 \(80 bytes\), more than the file holds or the 879 bytes allowed"):
        load_npz(data, source="t.npz", max_bytes=879)


@pytest.mark.parametrize("path", [None, {}, 5, True, b"x", ""])
def test_a_path_argument_that_is_no_path_is_one_line(path, tmp_path):
    # Path(None) and os.stat({}) were Python's TypeErrors; os.stat(5) read file descriptor 5 (hostile api3, s14)
    from biped.inputs import check_examinable, check_path

    with pytest.raises(BipedError, match="the file must be a path|the file is empty"):
        check_path(path, "the file")
    with pytest.raises(BipedError, match="--screenshot must be a path|--screenshot is empty"):
        check_examinable(path, "--screenshot")
    with pytest.raises(BipedError, match="gains file must be a path|gains file is empty"):
        read_bytes(path, what="gains file", max_bytes=10)
    (tmp_path / "a.json").write_text("{}")
    if path is not None:  # within=None: no folder to stay in
        with pytest.raises(BipedError, match="must stay in must be a path|must stay in is empty"):
            read_bytes(tmp_path / "a.json", what="gains file", max_bytes=10, within=path)
