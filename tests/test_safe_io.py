"""Nothing outside the folder, nothing unbounded (biped/outputs.py, biped/inputs.py, report/read.py, viewer/replay.py):
planted links, procfs, sparse files, deep or long values, lying npz headers.  Each class with a few variants."""

from __future__ import annotations

import io
import json
import os
import time
import zipfile

import numpy as np
import pytest

from biped.errors import BipedError
from biped.experiments.artifacts import write_csv_rows, write_json
from biped.experiments.journal import Journal
from biped.inputs import MAX_IMAGE_BYTES, MAX_NESTING, confined, load_npz, parse_json, parse_toml, read_bytes
from biped.outputs import atomic_open, write_text

PNG = b"\x89PNG\r\n\x1a\n" + b"\x00" * 64


# --- the one writer ------------------------------------------------------------------------------


@pytest.mark.parametrize("planted", ["best.json.tmp", ".best.json.tmp", "best.json.part"])
def test_a_link_planted_at_an_old_temporary_name_is_never_followed(tmp_path, planted):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    run = tmp_path / "run"
    run.mkdir()
    (run / planted).symlink_to(victim)
    write_json(run / "best.json", {"a": 1})
    assert victim.read_text() == "precious" and json.loads((run / "best.json").read_text()) == {"a": 1}
    assert (run / planted).is_symlink()  # left alone


@pytest.mark.parametrize("target", ["file", "dangling", "folder"])
def test_a_target_that_is_a_link_is_refused_in_one_line(tmp_path, target):
    victim = tmp_path / "victim"
    if target == "file":
        victim.write_text("precious")
    elif target == "folder":
        victim.mkdir()
    link = tmp_path / "out.csv"
    link.symlink_to(victim)
    for write in (lambda: write_csv_rows(link, ["a"], [[1]]), lambda: write_text(link, "x"), lambda: write_json(link, {})):
        with pytest.raises(BipedError, match="is a symbolic link .* remove the link or write into another folder"):
            write()
    assert link.is_symlink() and (target != "file" or victim.read_text() == "precious")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv", "victim"] if target != "dangling" else ["out.csv"]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "summary.json"
    path.write_text("old")
    with pytest.raises(ZeroDivisionError), atomic_open(path, "w") as stream:
        stream.write("half")
        1 / 0
    with pytest.raises(ValueError):  # not JSON: refused before the file is touched
        write_json(path, {"x": float("nan")})
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_every_run_file_writer_goes_through_the_one_writer():
    """No module writes a file by itself: grep, as the issue did."""
    import pathlib
    import re

    root = pathlib.Path(__file__).resolve().parents[1] / "biped"
    pattern = re.compile(r"\.write_text\(|\.write_bytes\(|np\.savez\w*\((?!stream)|\.savefig\(path|open\([^)]*[\"'][wa]\+?[\"']|\.tmp\b")
    allowed = {
        "outputs.py": "the writer itself",
        "_jit.py": "numba's cache folder probe, not a run file",
        "viewer/server.py": "reopens a duplicated stdout descriptor, not a file",
    }
    offenders = [f"{p.relative_to(root)}:{n}: {line.strip()}" for p in root.rglob("*.py")
                 if str(p.relative_to(root)) not in allowed
                 for n, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line) and "atomic_open(" not in line]  # fmt: skip
    assert offenders == []


# --- the one reader --------------------------------------------------------------------------------


def _learn_folder(folder):
    """A learn folder as a report reads it: a journal with two evaluations (nothing simulated)."""
    with Journal(folder / "journal.sqlite") as journal:
        journal.set_meta("config", {"learn": {"seed": 0}})
        for k in range(2):
            journal.add([float(k)] + [1.0] * 12, {"fitness": {"F_t": 1.0 + k}, "summary": {
                "steps": k, "fell": True, "distance_m": 0.1, "balance_time_s": 1.0, "fall_reason": "torso"}})  # fmt: skip
    return folder


@pytest.mark.parametrize("name, target", [
    ("learning_curve.png", "/etc/passwd"),
    ("before.gif", "/proc/self/environ"),
    ("after.gif", "/proc/self/cmdline"),
    ("before_filmstrip.png", "../secret.png"),
    ("config.toml", "/etc/hostname"),
    ("best.json", "../other/best.json"),
])  # fmt: skip
def test_a_report_never_reads_through_a_link_out_of_its_folder(tmp_path, name, target):
    from biped.report.page import write_report

    (tmp_path / "secret.png").write_bytes(PNG + b"SECRET")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "best.json").write_text("{}")
    run = _learn_folder(tmp_path / "run")
    (run / name).symlink_to(target)
    with pytest.raises(BipedError, match="leads (out of|to /proc)") as info:
        write_report(run)
    assert "\n" not in str(info.value) and not (run / "report.html").exists()


def test_a_link_inside_the_folder_is_read(tmp_path):
    from biped.report.page import write_report

    run = _learn_folder(tmp_path / "run")
    (run / "figures").mkdir()
    (run / "figures" / "curve.png").write_bytes(PNG)
    (run / "learning_curve.png").symlink_to("figures/curve.png")
    assert "data:image/png;base64," in write_report(run).read_text()


def test_a_huge_sparse_gif_is_refused_at_once(tmp_path):
    from biped.report.page import write_report

    run = _learn_folder(tmp_path / "run")
    with open(run / "before.gif", "wb") as stream:
        stream.write(b"GIF89a")
        stream.truncate(1 << 30)  # 1 GiB, sparse: nothing on disk
    t0 = time.perf_counter()
    with pytest.raises(BipedError, match=r"figure .*before.gif is 1 GiB, more than the 64 MiB"):
        write_report(run)
    assert time.perf_counter() - t0 < 2.0


def test_an_image_that_is_not_one_is_refused(tmp_path):
    from biped.report.read import read_image

    (tmp_path / "x.png").write_bytes(b"#!/bin/sh\n")
    with pytest.raises(BipedError, match="is not a PNG or GIF image"):
        read_image(tmp_path / "x.png")
    (tmp_path / "y.gif").write_bytes(b"GIF89a" + b"\0" * (MAX_IMAGE_BYTES - 5))
    with pytest.raises(BipedError, match="more than the 64 MiB"):
        read_image(tmp_path / "y.gif")


def test_confined_resolves_links_and_refuses_pseudo_files(tmp_path):
    (tmp_path / "a").write_text("x")
    (tmp_path / "b").symlink_to("a")
    assert confined(tmp_path / "b", tmp_path, what="f") == (tmp_path / "a").resolve()
    with pytest.raises(BipedError, match="leads to /proc"):
        confined("/proc/self/status", "/", what="f")
    with pytest.raises(BipedError, match="leads out of"):
        read_bytes(tmp_path / "b", what="f", max_bytes=10, within=tmp_path / "sub")


@pytest.mark.parametrize("name, text, fragment", [
    ("best.json", "[" * 200 + "]" * 200, "too deeply"),
    ("best.json", '{"gains": ' * 100_000, "too deeply"),
    ("robustness.json", '{"nominal": ' * 70 + "{}" + "}" * 70, "too deeply"),
    ("config.toml", "[learn]\nseed = " + "9" * 5000 + "\n", "too long"),
    ("config.toml", "a = " + "[" * 80 + "]" * 80 + "\n", "too deeply"),
    ("config.toml", "\ufeff[learn\n", "not valid TOML"),
])  # fmt: skip
def test_deep_or_long_values_in_run_files_are_one_line(tmp_path, name, text, fragment):
    from biped.report.read import read_folder

    run = _learn_folder(tmp_path / "run")
    (run / name).write_text(text)
    with pytest.raises(BipedError, match=fragment) as info:
        read_folder(run)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("table, fragment", [
    ("weights,F_t,folder\n3 2 1 1,1.0\n", "shorter or longer"),
    ("weights,F_t,folder\n3 2 1 1,1.0,w_3-2-1-1,extra\n", "shorter or longer"),
    ("weights,F_t\n\x00\xff\n", "not UTF-8"),
])  # fmt: skip
def test_a_short_or_long_row_of_a_sweep_table_is_one_line(tmp_path, table, fragment):
    from biped.report.read import read_folder

    (tmp_path / "sweep.csv").write_bytes(table.encode("latin-1"))
    with pytest.raises(BipedError, match=fragment):
        read_folder(tmp_path)


def test_a_sweep_member_that_links_to_another_run_is_refused(tmp_path):
    from biped.report.page import write_report

    other = _learn_folder(tmp_path / "other")
    (other / "best.json").write_text("{}")
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "sweep.csv").write_text("weights,F_t,folder\n3 2 1 1,1.0,w_3-2-1-1\n")
    (sweep / "w_3-2-1-1").symlink_to(other)
    with pytest.raises(BipedError, match="is a link to another folder"):
        write_report(sweep)
    assert not (other / "report.html").exists()


def test_nesting_and_bom_in_the_parsers():
    assert parse_json("[" * MAX_NESTING + "]" * MAX_NESTING, source="s") is not None
    with pytest.raises(BipedError, match="too deeply"):
        parse_json("[" * (MAX_NESTING + 1) + "]" * (MAX_NESTING + 1), source="s")
    assert parse_toml("\ufeff[learn]\nseed = 3\n", source="s") == {"learn": {"seed": 3}}


# --- npz: headers checked before allocating ------------------------------------------------------------


def _npz(**members: bytes) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as archive:
        for name, data in members.items():
            archive.writestr(f"{name}.npy", data)
    return out.getvalue()


def _npy_header(shape, descr="<f8") -> bytes:
    out = io.BytesIO()
    np.lib.format.write_array_header_1_0(out, {"descr": descr, "fortran_order": False, "shape": shape})
    return out.getvalue()


@pytest.mark.parametrize("member, fragment", [
    (_npy_header((10**13,)) + b"\0" * 80, "declares shape (10000000000000,)"),
    (_npy_header((10, 10**6)) + b"\0" * 80, "more than the file holds"),
    (_npy_header((4,), "|O") + b"\0" * 32, "Python objects"),
    (b"not an array at all", "not an array file"),
])  # fmt: skip
def test_an_npz_whose_header_lies_is_refused_before_allocating(member, fragment):
    t0 = time.perf_counter()
    with pytest.raises(BipedError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        load_npz(_npz(time=member), source="t.npz", max_bytes=1 << 28)
    assert time.perf_counter() - t0 < 1.0


def _replay_file(tmp_path, *, info=None, summary=None, **arrays):
    n = 5
    data = {"time": np.arange(n) * 0.003, "torso_pitch": np.zeros(n), "thigh": np.zeros(n), "support": np.zeros(n, np.int8),
            "qpos": np.zeros((n, 9)), "qvel": np.zeros((n, 9))} | arrays  # fmt: skip
    summary = {"steps": 0, "fell": False, "distance_m": 0.0, "balance_time_s": 0.015} if summary is None else summary
    info = {"slope_deg": 0.0, "control_period_s": 0.003} if info is None else info
    path = tmp_path / "trajectory.npz"
    np.savez(path, **data, summary=np.array(json.dumps(summary)), info=np.array(json.dumps(info)))
    return path


@pytest.mark.parametrize("change, fragment", [
    ({"info": {"slope_deg": 1e308}}, "slope_deg must be within"),
    ({"info": {"slope_deg": "steep"}}, "slope_deg must be a number"),
    ({"info": {"control_period_s": -0.003}}, "control_period_s must be in (0, 0.1]"),
    ({"info": {"control_period_s": 1e9}}, "control_period_s must be in (0, 0.1]"),
    ({"info": [1, 2]}, "its info is a JSON list"),
    ({"summary": "walked"}, "its summary is a JSON str"),
    ({"summary": {"fell": "yes", "balance_time_s": 1.0}}, "its summary's fell is 'yes'"),
    ({"summary": {"fell": True, "balance_time_s": [1]}}, "balance_time_s must be a number"),
    ({"support_ankle_x": np.array([0, 1, np.nan, 2, 3.0])}, "support_ankle_x column has non-finite"),
])  # fmt: skip
def test_view_replay_refuses_wrong_types_and_ranges_in_one_line(tmp_path, change, fragment):
    from biped.viewer.replay import Replay

    path = _replay_file(tmp_path, **change)
    with pytest.raises(BipedError, match="replay file") as info:
        Replay.load(path)
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_view_replay_refuses_a_huge_declared_array_and_a_link_out(tmp_path):
    from biped.viewer.replay import Replay

    good = _replay_file(tmp_path)
    assert len(Replay.load(good)) == 5
    (tmp_path / "huge.npz").write_bytes(_npz(time=_npy_header((10**13,)) + b"\0" * 80))
    with pytest.raises(BipedError, match="declares shape"):
        Replay.load(tmp_path / "huge.npz")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "link.npz").symlink_to(good)
    with pytest.raises(BipedError, match="leads out of"):
        Replay.load(tmp_path / "sub" / "link.npz")


def test_a_pseudo_file_given_directly_is_refused():
    with pytest.raises(BipedError, match="leads to /proc"):
        read_bytes("/proc/self/environ", what="figure", max_bytes=100, within="/proc/self")
    assert os.path.exists("/proc/self/environ")
