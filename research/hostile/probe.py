"""A throwaway hostile-input driver over every ``biped`` command, config key and Python API entry point.

Prints one JSON line per probe::

    {"kind": "cli", "probe": "walk --duration nan", "expect": "error", "rc": 2, "traceback": false,
     "lines": 1, "last": "biped walk: error: ...", "verdict": "ok"}

``verdict`` is ``ok`` (an expected error: exit 2, one line, no traceback; or an accepted valid input),
``traceback`` (an exception escaped), ``rc`` (a wrong exit code), ``lines`` (an error of more than one
line), ``accepted`` (nonsense accepted without a word), ``nonfinite`` (a NaN or inf in a result) or ``diverged``
(a walk of an accepted setting that diverged: a value the config should have refused).
The last line is a summary: probes run, and failures by verdict.

Each CLI probe runs :func:`biped.cli.main` in this process (its streams captured, an alarm as its
timeout), so a probe costs milliseconds; run it niced::

    nice -n 10 .venv/bin/python research/hostile/probe.py [--only SECTION ...] [--failures] [--walk-ranges]

Sections: cli, config, files, api, learn (rounds 1-3) and, added in round 4 (s13), laws (every opt-in controller law's
mode and numbers: wrong kinds, walked with the law on at extremes, in gain files, through every command and
``ControllerConfig``/``dataclasses.replace``), terrain (``--floor-step``, ``--rough``, ``[terrain]``, with ``--slope``),
inputs (``inputs.json`` and gain files edited by hand, corrupt and foreign journals, report on damaged folders),
envs (hostile actions, steps after the end, constructor arguments), outputs (file arguments of view and the
exporting commands), robustness (the referee's list flags, --sample, --workers, --push-phases, --push-step) and
api2 (Controller, Terrain, build_model/mjcf's ground, fitness's weights, biped.learn, Grid's counts); and, added in
round 5 (s14), interrupt (SIGINT/SIGTERM at seeded random moments to learn, robustness, compare, sweep, walk and analyze
with --out, in processes of their own: exit code, one line, files that read back, the resumed run's best bit for bit;
two learns in one folder), api3 (every parameter of every public name of biped.__all__ and the subpackages' __all__
that rounds 3-4 left out, at 13 hostile values: verdict "bare" is Python's or NumPy's own words) and rare (every flag
of every command, the least probed first, at empty / wrong-typed / negative / NaN / huge values and twice, and flags
that contradict each other).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import json
import math
import os
import shutil
import signal
import sys
import tempfile
import traceback
from pathlib import Path

# A process pool's worker imports this file again as __mp_main__: only the probe itself makes a folder (round 5 found
# one left in /tmp per worker of every run with process evaluators)
TMP = Path(tempfile.mkdtemp(prefix="biped_probe_")) if __name__ == "__main__" else Path(tempfile.gettempdir())
RESULTS: list[dict] = []
SHOW_ALL = True


class ProbeTimeout(Exception):
    pass


def _alarm(signum, frame):
    raise ProbeTimeout()


def _emit(record: dict) -> None:
    RESULTS.append(record)
    if SHOW_ALL or record["verdict"] != "ok":
        print(json.dumps(record), flush=True)


def _nonfinite(text: str) -> bool:
    return any(word in text for word in ("NaN", "Infinity", " nan", " inf"))


def cli(*args, expect: str = "error", timeout: int = 60, check_output=None) -> dict:
    """Runs ``biped ARGS``; ``expect`` "error" (exit 2, one line) or "ok" (exit 0) or "any"."""
    from biped import cli as cli_module

    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    tb = False
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(timeout)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = cli_module.main(argv)
            except SystemExit as exc:
                rc = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except ProbeTimeout:
        rc, tb = "timeout", False
    except BaseException:  # what the process would print as a traceback
        rc, tb = 1, True
        err.write(traceback.format_exc())
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    stderr = err.getvalue()
    lines = [line for line in stderr.strip().splitlines() if line.strip()]
    tb = tb or "Traceback" in stderr
    if tb:
        verdict = "traceback"
    elif rc == "timeout":
        verdict = "timeout"
    elif rc not in (0, 2):  # whatever the expectation: an error is exit 2
        verdict = "rc"
    elif rc == 2 and len(lines) != 1:
        verdict = "lines"
    elif expect == "error" and rc == 0:
        verdict = "accepted"
    elif expect == "error" and rc != 2:
        verdict = "rc"
    elif expect == "error" and len(lines) != 1:
        verdict = "lines"
    elif expect == "ok" and rc != 0:
        verdict = "rc"
    elif rc == 0 and _nonfinite(out.getvalue()):
        verdict = "nonfinite"
    elif rc == 0 and check_output is not None and not check_output(out.getvalue()):
        verdict = "accepted"
    else:
        verdict = "ok"
    if rc == 0 and verdict == "ok":
        try:
            summary = json.loads(out.getvalue())
            if isinstance(summary, dict) and "fall_reason" in summary:
                verdict = "diverged" if summary["fall_reason"] == "diverged" else "ok"
                lines = [f"fall_reason {summary['fall_reason']} at {summary.get('balance_time_s')} s"]
        except ValueError:
            pass
    shown = []
    for a in argv:  # a config written for the probe is shown by its text
        path = Path(a)
        shown.append(f"<{path.read_text().strip()}>" if a.startswith(str(TMP)) and a.endswith(".toml") and path.is_file()
                     else a)
    record = dict(kind="cli", probe=" ".join(shown).replace(str(TMP), "$TMP"), expect=expect, rc=rc, traceback=tb,
                  lines=len(lines), last=(lines[-1] if lines else "")[:300].replace(str(TMP), "$TMP"), verdict=verdict)
    _emit(record)
    return record


def api(name: str, fn, *, expect: str = "error", check=None, timeout: int = 60, allow: type | None = None) -> dict:
    """Calls ``fn()``; an expected error is a one-line BipedError."""
    from biped.errors import BipedError

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(timeout)
    result, exc_type, message = None, None, ""
    try:
        result = fn()
    except ProbeTimeout:
        exc_type = "timeout"
    except BipedError as exc:
        exc_type, message = "BipedError", str(exc)
    except BaseException as exc:
        if allow is not None and isinstance(exc, allow):
            exc_type, message = "BipedError", f"({type(exc).__name__}) {exc}"
        else:
            exc_type, message = type(exc).__name__, f"{exc}"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    if exc_type == "timeout":
        verdict = "timeout"
    elif exc_type not in (None, "BipedError"):
        verdict = "traceback"  # what a researcher sees: Python's own error, not the one line
    elif expect == "error" and exc_type is None:
        verdict = "accepted"
    elif exc_type == "BipedError" and "\n" in message:
        verdict = "lines"
    elif expect == "ok" and exc_type is not None:
        verdict = "rc"
    elif exc_type is None and check is not None and not check(result):
        verdict = "nonfinite"
    else:
        verdict = "ok"
    record = dict(kind="api", probe=name, expect=expect, error=exc_type, last=message[:300].replace(str(TMP), "$TMP"),
                  verdict=verdict)
    _emit(record)
    return record


# --- the command line's options ----------------------------------------------------------------

BAD_NUMBERS = ["nan", "inf", "-inf", "abc", "", "1e999", "0x10"]


#: robustness with every grid axis off and short serial walks: an accepted probe costs a second, not the grid.
ROB_AXES = ("--slopes", "--mass-changes", "--torso-mass-changes", "--start-speeds", "--frictions",
            "--motor-strength-changes", "--push-impulses", "--floor-steps", "--rough-heights", "--commanded-speeds")


def rob(*args, **kwargs):
    given = {a.split("=")[0] for a in map(str, args)}
    base = [f"{a}=none" for a in ROB_AXES if a not in given]
    return cli("robustness", *args, *base, "--executor", "serial", *([] if "--duration" in given else ["--duration", "0.3"]),
               **kwargs)


def probe_cli() -> None:
    out = TMP / "cli_out"
    # every float option of every command with non-numbers
    float_options = {
        "walk": ["--duration", "--slope"],
        "analyze": ["--duration"],
        "robustness": ["--duration", "--mfpt", "--mfpt-duration"],
        "view": ["--at"],
    }
    for command, options in float_options.items():
        for option in options:
            for bad in BAD_NUMBERS:
                extra = ["--screenshot", TMP / "x.png"] if command == "view" else []
                if command == "robustness":
                    rob(f"{option}={bad}", timeout=30)
                else:
                    cli(command, f"{option}={bad}", *extra, timeout=30)
    # out-of-range numbers
    for args in (["walk", "--duration", "-1"], ["walk", "--duration", "0"], ["walk", "--slope", "90", "--duration", "0.3"],
                 ["walk", "--slope", "1e6", "--duration", "0.3"], ["walk", "--slope", "-45", "--duration", "0.3"],
                 ["analyze", "--duration", "-5"], ["analyze", "--duration", "0"],
                 ["view", "--at", "-1", "--screenshot", TMP / "x.png"], ["view", "--at", "1e9", "--screenshot", TMP / "x.png"],
                 ["view", "--port", "-1", "--screenshot", TMP / "x.png"], ["view", "--port", "70000", "--screenshot", TMP / "x.png"],
                 ["view", "--port", "abc", "--screenshot", TMP / "x.png"], ["view", "--host", "", "--screenshot", TMP / "x.png"]):
        cli(*args, timeout=120 if "--host" in args else 30, expect="any" if "--host" in args else "error")  # a screenshot serves on no host
    for args in (["--duration", "-1"], ["--duration", "0"], ["--mfpt", "-0.01"], ["--mfpt", "0"], ["--mfpt", "5"],
                 ["--mfpt", "0.01", "--mfpt-duration", "-1"], ["--mfpt", "0.01", "--mfpt-duration", "1e6"],
                 ["--mfpt-only"], ["--mfpt-seeds", "3"], ["--sample", "1", "--mfpt-only"]):
        rob(*args, timeout=30)
    # integer options
    int_options = {
        "learn": ["--max-evals", "--seed", "--workers"],
        "sweep": ["--max-evals", "--seed", "--workers"],
        "compare": ["--max-evals", "--seeds", "--workers"],
        "robustness": ["--push-step", "--mfpt-seeds", "--mfpt-warmup", "--sample", "--sample-seed", "--workers"],
        "report": ["--top"],
    }
    for command, options in int_options.items():
        for option in options:
            for bad in ("abc", "1.5", "-1", "nan", "", "1e3"):
                positional = [TMP / "nowhere"] if command == "report" else []
                extra = (["--out", out / command, "--executor", "serial", "--quiet", "--max-evals", "1"]
                         if command in ("learn", "sweep", "compare") and option != "--max-evals" else [])
                if command == "compare":
                    extra += ["--optimizers", "powell"] + (["--seeds", "1"] if option != "--seeds" else [])
                if command == "robustness":
                    rob(f"{option}={bad}", timeout=30)
                else:
                    cli(command, *positional, f"{option}={bad}", *extra, timeout=30)
    # unbounded work: refused before the first walk
    many = ",".join(f"{0.01 * i:.2f}" for i in range(1, 1001))
    phases = ",".join(f"{i / 1000:.3f}" for i in range(1000))
    cli("robustness", "--push-impulses", many, "--push-phases", phases, "--executor", "serial", timeout=60)
    cli("robustness", "--speeds", ",".join(f"{0.3 + 0.01 * i:.2f}" for i in range(60)), "--executor", "serial", timeout=60)
    rob("--sample", "1000000000", timeout=60)
    rob("--mfpt", "0.01", "--mfpt-seeds", "1000000000", "--mfpt-only", timeout=60)
    big = TMP / "big.toml"
    big.write_text(f"[perturbations]\npush_impulses = [{many}]\npush_phases = [{phases}]\n")
    cli("model", "--json", "--config", big, timeout=60)
    cli("learn", "--seed", str(2**70), "--max-evals", "1", "--executor", "serial", "--quiet", "--no-render",
        "--out", out / "bigseed", expect="any", timeout=30)
    rob("--sample-seed", str(2**70), "--sample", "1", expect="any", timeout=30)
    rob("--rough-seeds", str(2**70), "--rough-heights", "0.01", expect="any", timeout=30)
    # list options
    for option in ("--slopes", "--mass-changes", "--torso-mass-changes", "--start-speeds", "--frictions",
                   "--motor-strength-changes", "--push-impulses", "--floor-steps", "--rough-heights",
                   "--commanded-speeds", "--push-phases", "--speeds", "--rough-seeds"):
        for bad in ("nan", "1,abc", "inf", "1e999", "1;2"):
            rob(f"{option}={bad}", timeout=30)
    for args in (["--push-phases", "1"], ["--push-phases", "-0.1"], ["--push-phases", "1.5"], ["--frictions", "-1"],
                 ["--frictions", "0"], ["--start-speeds", "1e6"], ["--mass-changes", "-100"], ["--mass-changes", "-200"],
                 ["--torso-mass-changes", "-100"], ["--motor-strength-changes", "-200"], ["--rough-heights", "-0.01"],
                 ["--rough-heights", "5"], ["--floor-steps", "5"], ["--commanded-speeds", "1e6"], ["--speeds", "1e6"],
                 ["--slopes", "90"], ["--push-impulses", "1e9"], ["--rough-seeds", "-1"], ["--sample", "0"]):
        rob(*args, timeout=30)
    # pairs and schedules
    for args in (["--push", "1"], ["--push", "1,2,3"], ["--push", "nan,1"], ["--push", "1,inf"], ["--push", "a,b"],
                 ["--push", "1,1e9"], ["--floor-step", "1"], ["--floor-step", "nan,0.01"], ["--floor-step", "0,0.01"],
                 ["--floor-step", "1,5"], ["--floor-step", "1,-5"], ["--rough", "nan"], ["--rough", "-0.01"],
                 ["--rough", "5"], ["--rough", "0.01,-1"], ["--rough", "0.01,1.5"], ["--rough", "0.01,1,2"],
 ["--speed", "nan"], ["--speed", "1e6"], ["--speed", "-1"],
                 ["--speed", "abc"], ["--speed", "0.5@nan"], ["--speed", "0.5@-1"], ["--speed", "0.5@1,0.6@0.5"],
                 ["--speed", "@"], ["--speed", ","], ["--speed", "0.5@1e9"]):
        cli("walk", *args, "--duration", "0.1", timeout=30)
    for args in (["--weights", "1,2,3"], ["--weights", "nan,1,1,1"], ["--weights", "1,1,1,inf"], ["--weights", "-1,-1,-1,-1"],
                 ["--optimizer", "nope"], ["--optimizer", ""], ["--start", "nope"], ["--start", ""],
                 ["--experiment", "nope"], ["--experiment", ""], ["--executor", "nope"], ["--address", "garbage"]):
        cli("learn", *args, "--max-evals", "1", "--quiet", "--no-render", "--out", out / "learn_bad",
            *([] if "--executor" in args else ["--executor", "serial"]), timeout=30)
    for args in (["--weights-list", "1,2"], ["--weights-list", ""], ["--weights-list", "nan,1,1,1"],
                 ["--weights-list", "0,0,0,0"], ["--weights-list", "a"]):
        cli("sweep", *args, "--max-evals", "1", "--quiet", "--no-render", "--executor", "serial", "--out", out / "sweep_bad",
            timeout=30)
    for args in (["--optimizers", "nope"], ["--optimizers", ""], ["--optimizers", ",,"], ["--optimizers", "powell,powell"],
                 ["--weights", "0,0,0,0"], ["--seeds", "0"]):
        extra = [] if "--optimizers" in args else ["--optimizers", "powell"]
        extra += [] if "--seeds" in args else ["--seeds", "1"]
        cli("compare", *args, *extra, "--max-evals", "1", "--quiet", "--executor", "serial", "--out", out / "compare_bad",
            timeout=30)
    for args in (["--speed", "nan"], ["--speed", "1e6"], ["--speed", "0.5,0.6"], ["--step-feedback-params", "nope"],
                 ["--step-feedback-params", ""], ["--design-step-feedback", TMP / "missing.json"]):
        cli("analyze", *args, "--duration", "1", timeout=60)
    cli("figure", "nope", timeout=30)
    cli("figure", "fig4", "--from", TMP / "missing", timeout=30)
    cli("figure", "fig4", "--from", TMP, timeout=30)  # an empty folder
    cli("figure", "fig3", "--out", TMP / "x.jpg", expect="ok", timeout=60)  # matplotlib writes a real JPEG
    cli("figure", "fig3", "--out", TMP, timeout=30)  # a folder where a file goes
    cli("model", "--mjcf", "--json", timeout=30)
    for command in ("walk", "analyze", "view"):
        cli(command, "--gains", "nope", *(["--screenshot", TMP / "x.png"] if command == "view" else []), timeout=30)
        cli(command, "--gains", "", *(["--screenshot", TMP / "x.png"] if command == "view" else []), timeout=30)
    rob("--gains", "nope", timeout=30)
    rob("--gains", "", timeout=30)
    cli("report", TMP / "missing", timeout=30)
    cli("report", TMP / "empty_folder_that_does_not_exist_yet", timeout=30)
    cli("view", "--replay", TMP / "missing.npz", "--screenshot", TMP / "x.png", timeout=30)
    for args in (["walk", "--out", ""], ["analyze", "--out", "", "--duration", "1"], ["learn", "--resume", ""],
                 ["learn", "--out", "", "--max-evals", "1", "--executor", "serial", "--quiet", "--no-render"],
                 ["walk", "--config", ""], ["walk", "--gains", " "], ["report", ""], ["figure", "fig4", "--from", ""],
                 ["view", "--gains", "", "--screenshot", TMP / "x.png"], ["view", "--replay", "", "--screenshot", TMP / "x.png"],
                 ["view", "--screenshot", ""], ["analyze", "--design-step-feedback", ""],
                 ["learn", "--start", "", "--max-evals", "1", "--executor", "serial", "--out", TMP / "o3"]):
        cli(*args, timeout=30)
    if any((TMP / "cwd").iterdir()):
        _emit(dict(kind="cli", probe="the working folder", verdict="accepted",
                   last=f"written there: {sorted(p.name for p in (TMP / 'cwd').iterdir())}"))


# --- every config table and key ----------------------------------------------------------------


def _tables():
    from biped.control.config import ControllerConfig
    from biped.criteria import FitnessConfig
    from biped.experiments.config import LearnConfig
    from biped.experiments.metastability import MFPTConfig
    from biped.experiments.sampling import SamplingConfig
    from biped.robot.spec import RobotSpec
    from biped.sim.config import EpisodeConfig, Perturbations
    from biped.sim.initial import InitialCondition
    from biped.sim.terrain import Terrain

    return {"robot": RobotSpec, "controller": ControllerConfig, "initial": InitialCondition, "episode": EpisodeConfig,
            "perturbations": Perturbations, "terrain": Terrain, "fitness": FitnessConfig, "learn": LearnConfig,
            "metastability": MFPTConfig, "sampling": SamplingConfig}


#: TOML values of the wrong kind for a number, and whether each must be refused for a field of this type.
WRONG_KIND = ['"abc"', "nan", "inf", "-inf", "true", "{a = 1}", "[[1]]", "1e999"]


def _config(text: str) -> Path:
    path = TMP / f"c{len(RESULTS)}.toml"
    path.write_text(text)
    return path


def probe_config(walk_ranges: bool) -> None:
    import typing

    tables = _tables()
    # whole-table kinds
    for table in tables:
        for body in (f"{table} = 1\n", f"{table} = [1]\n", f"{table} = \"x\"\n", f"[{table}]\nnope = 1\n",
                     f"[{table}.sub]\na = 1\n"):
            cli("model", "--json", "--config", _config(body), timeout=30)
    for body in ("", "[nope]\n", "[robot\n", "= 1\n", "[robot]\n[robot]\n", "[robot]\nfoot_mass = 1\nfoot_mass = 2\n"):
        cli("model", "--json", "--config", _config(body), expect="ok" if body == "" else "error", timeout=30)
    for table, cls in tables.items():
        for f in dataclasses.fields(cls):
            if not f.init:
                continue
            type_text = str(f.type)
            numeric = any(word in type_text for word in ("float", "int")) and "str" not in type_text
            sequence = "tuple" in type_text or "Sequence" in type_text or "list" in type_text
            boolean = type_text.strip() == "bool"
            for value in WRONG_KIND:
                if value == "true" and boolean:
                    continue
                if value == '"abc"' and not (numeric or boolean):
                    expect = "any"
                elif value in ("{a = 1}", "[[1]]") and not (numeric or boolean or sequence):
                    expect = "any"
                elif not (numeric or boolean or sequence):
                    expect = "any"
                else:
                    expect = "error"
                cli("model", "--json", "--config", _config(f"[{table}]\n{f.name} = {value}\n"), expect=expect, timeout=30)
                if sequence and value not in ("{a = 1}", "[[1]]"):
                    cli("model", "--json", "--config", _config(f"[{table}]\n{f.name} = [{value}]\n"), expect=expect, timeout=30)
            if walk_ranges and table in ("robot", "controller", "initial", "episode", "terrain", "perturbations"):
                for value in ("-1", "0", "1e6", "-1e6", "1e308"):
                    if sequence:
                        value = f"[{value}]"
                    cli("walk", "--duration", "0.3", "--json", "--config", _config(f"[{table}]\n{f.name} = {value}\n"),
                        expect="any", timeout=60)


# --- files: gains JSON, config TOML, run folders ----------------------------------------------------


def probe_files(run: Path | None) -> None:
    from biped.control.gains import load_gains

    p0 = load_gains("p0").to_dict()
    gains_bodies = {
        "empty": "", "spaces": "   \n", "truncated": json.dumps(p0)[:40], "list": "[1, 2, 3]", "string": '"p0"',
        "null": "null", "number": "3", "missing_key": json.dumps({k: v for k, v in p0.items() if k != "kp1"}),
        "extra_key": json.dumps({**p0, "kp99": 1}), "nan": json.dumps({**p0, "kp1": float("nan")}),
        "inf": json.dumps({**p0, "kp1": float("inf")}), "string_value": json.dumps({**p0, "kp1": "1.0"}),
        "bool_value": json.dumps({**p0, "kp1": True}), "null_value": json.dumps({**p0, "kp1": None}),
        "list_value": json.dumps({**p0, "kp1": [1]}), "dict_value": json.dumps({**p0, "kp1": {}}),
        "gains_list": json.dumps({"gains": [1, 2]}), "gains_null": json.dumps({"gains": None}),
        "settings_bad": json.dumps({"gains": p0, "robot": {"foot_mass": "x"}}),
        "settings_nan": json.dumps({"gains": p0, "controller": {"speed_rate": float("nan")}}),
        "settings_list": json.dumps({"gains": p0, "robot": [1]}),
        "settings_unknown_key": json.dumps({"gains": p0, "initial": {"nope": 1}}),
        "settings_start_speed": json.dumps({"gains": p0, "initial": {"speed": 1e6}}),
        "gains_nested_bad": json.dumps({"gains": {**p0, "kp1": "x"}}),
        "huge_value": json.dumps({**p0, "kp1": 1e308}),
    }
    for label, body in gains_bodies.items():
        path = TMP / f"gains_{label}.json"
        path.write_text(body)
        cli("walk", "--gains", path, "--duration", "0.1", "--json", expect="any" if label == "huge_value" else "error",
            timeout=30)
        # load_gains keeps a set's settings as written (validated where they are applied: walk above, simulate)
        lenient = label == "huge_value" or label.startswith("settings_")
        api(f"load_gains({label})", lambda path=path: load_gains(path), expect="any" if lenient else "error")
    (TMP / "gdir.json").mkdir(exist_ok=True)
    cli("walk", "--gains", TMP / "gdir.json", timeout=30)
    cli("walk", "--config", TMP / "gdir.json", timeout=30)
    cli("walk", "--config", TMP / "missing.toml", timeout=30)
    cli("walk", "--gains", TMP / "missing.json", timeout=30)
    cli("learn", "--start", TMP / "gains_truncated.json", "--max-evals", "1", "--out", TMP / "o1", timeout=30)
    cli("learn", "--start", TMP / "gdir.json", "--max-evals", "1", "--out", TMP / "o2", timeout=30)
    cli("analyze", "--design-step-feedback", TMP / "gains_truncated.json", timeout=30)
    cli("analyze", "--design-step-feedback", TMP / "gdir.json", timeout=30)
    # replay files
    for label, body in {"empty": b"", "text": b"hello", "zip_garbage": b"PK\x03\x04garbage"}.items():
        path = TMP / f"replay_{label}.npz"
        path.write_bytes(body)
        cli("view", "--replay", path, "--screenshot", TMP / "x.png", timeout=30)
    cli("view", "--replay", TMP, "--screenshot", TMP / "x.png", timeout=30)
    import numpy as np

    np.savez(TMP / "replay_wrong.npz", a=np.zeros(3))
    cli("view", "--replay", TMP / "replay_wrong.npz", "--screenshot", TMP / "x.png", timeout=30)
    # run folders, damaged
    if run is None:
        return
    damages = {
        "journal_empty": ("journal.sqlite", b""), "journal_text": ("journal.sqlite", b"not a database at all" * 10),
        "journal_truncated": ("journal.sqlite", None), "best_empty": ("best.json", b""),
        "best_truncated": ("best.json", None), "best_list": ("best.json", b"[]"), "run_empty": ("run.json", b""),
        "run_truncated": ("run.json", None), "run_list": ("run.json", b"[1]"), "config_empty": ("config.toml", b""),
        "config_bad": ("config.toml", b"[robot\n"), "config_gone": ("config.toml", "delete"),
        "journal_gone": ("journal.sqlite", "delete"), "best_gone": ("best.json", "delete"),
        "run_gone": ("run.json", "delete"), "journal_dir": ("journal.sqlite", "dir"), "best_dir": ("best.json", "dir"),
    }
    for label, (name, body) in damages.items():
        folder = TMP / f"run_{label}"
        shutil.copytree(run, folder)
        target = folder / name
        if body is None:
            data = target.read_bytes()
            target.write_bytes(data[: len(data) // 2])
        elif body == "delete":
            target.unlink()
        elif body == "dir":
            target.unlink()
            target.mkdir()
        else:
            target.write_bytes(body)
        before = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
        cli("report", folder, expect="any", timeout=60)
        cli("learn", "--resume", folder, "--max-evals", "3", "--executor", "serial", "--quiet", "--no-render",
            expect="any", timeout=60)
        after = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
        lost = sorted(n for n in before if n in ("journal.sqlite", "best.json") and n not in after)
        if lost:
            _emit(dict(kind="files", probe=f"resume {label}", verdict="lost", last=f"lost {lost}"))
        cli("figure", "fig3", "--from", folder, "--out", TMP / f"fig_{label}.png", expect="any", timeout=60)
        cli("walk", "--gains", folder / "best.json", "--duration", "0.1", expect="any", timeout=30)
    # the other commands' output folders, damaged, read back by report, figure and view
    outs = {"analyze": (["analyze", "--duration", "6", "--out", TMP / "an"], TMP / "an", "analysis.json"),
            "robustness": (["robustness", "--slopes", "1", *[f"{a}=none" for a in ROB_AXES if a != "--slopes"],
                            "--executor", "serial", "--duration", "1", "--out", TMP / "rb"], TMP / "rb", "robustness.json"),
            "walk": (["walk", "--duration", "1", "--no-animation", "--out", TMP / "wk"], TMP / "wk", "trajectory.npz")}
    for label, (args, folder, name) in outs.items():
        if cli(*args, expect="ok", timeout=120)["rc"] != 0:
            continue
        good = (folder / name).read_bytes()
        for damage, body in (("empty", b""), ("truncated", good[: len(good) // 2]), ("garbage", b"\x00\xff" * 50),
                             ("json_list", b"[]"), ("json_nan", b'{"a": NaN}')):
            (folder / name).write_bytes(body)
            cli("report", folder, expect="any", timeout=60)
            if label == "walk":
                cli("view", "--replay", folder / name, "--screenshot", TMP / "r.png", expect="error", timeout=60)
        (folder / name).write_bytes(good)
    cli("learn", "--resume", TMP / "missing_run", timeout=30)
    cli("learn", "--resume", TMP / "gains_empty.json", timeout=30)
    cli("report", TMP / "gains_empty.json", timeout=30)


# --- learning: every optimizer's every option at extreme values, two evaluations each ---------------------


def probe_learn() -> None:
    """``biped learn`` on each method's option at -1, 0, 1e6, 1e308 (and the [learn] scalars): a refusal must
    come before the run folder; an accepted value must learn without a NaN, a warning or a second line."""
    from biped.optimize import methods

    cases = [("", f"{key} = {value}") for key in ("scale", "max_evals", "seed") for value in ("1e6", "1e308", "0")]
    for name, method in methods.METHODS.items():
        if name.startswith("optuna"):
            try:
                import optuna  # noqa: F401
            except ImportError:
                continue
        for f in dataclasses.fields(method.params):
            for value in ("-1", "0", "1e6", "1e308", "0.5"):
                cases.append((name, f"options = {{{f.name} = {value}}}"))
    for n, (name, line) in enumerate(cases):
        config = TMP / f"learn{n}.toml"
        config.write_text("[episode]\nduration = 0.5\n[learn]\n" + (f'optimizer = "{name}"\n' if name else "") + line + "\n")
        out = TMP / f"learn_run{n}"
        record = cli("learn", "--config", config, "--max-evals", "2", "--executor", "serial", "--quiet", "--no-render",
                     "--out", out, expect="any", timeout=120)
        if record["rc"] == 2 and out.exists() and _evaluations(out / "journal.sqlite") == 0:
            _emit(dict(kind="cli", probe=record["probe"] + " (an empty run folder made before the error)", verdict="accepted",
                       last=record["last"]))


def _evaluations(journal: Path) -> int:
    """How many evaluations a run's journal keeps (an error after the start's evaluation keeps it: not a failure)."""
    import sqlite3

    if not journal.is_file():
        return 0
    with contextlib.closing(sqlite3.connect(f"file:{journal}?mode=ro", uri=True)) as db:
        return db.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]


# --- the Python API --------------------------------------------------------------------------------------


def _finite_traj(traj) -> bool:
    s = traj.summary
    return all(math.isfinite(v) for v in s.values() if isinstance(v, float))


def probe_api() -> None:
    import numpy as np

    import biped
    from biped.control.config import ControllerConfig
    from biped.control.gains import Gains, load_gains
    from biped.robot.spec import RobotSpec
    from biped.sim.initial import InitialCondition

    p0 = load_gains("p0")
    values = p0.to_dict()
    nan = float("nan")
    for bad in (nan, float("inf"), "1.0", None, True, [1.0], np.float64("nan"), 1e308, -1e308):
        api(f"Gains(kp1={bad!r})", lambda bad=bad: Gains(**{**values, "kp1": bad}),
            expect="any" if isinstance(bad, float) and math.isfinite(bad) else "error")
        api(f"p0.replace(kp1={bad!r})", lambda bad=bad: p0.replace(kp1=bad),
            expect="any" if isinstance(bad, float) and math.isfinite(bad) else "error")
    api("Gains() missing", lambda: Gains(kp1=1.0), allow=TypeError)  # Python's own signature errors: left as they are
    api("Gains(**values, nope=1)", lambda: Gains(**values, nope=1), allow=TypeError)
    for bad in (None, 3, 3.5, [1], {"kp1": 1}, "", "nope", Path("/nonexistent.json"), Path("/")):
        api(f"load_gains({bad!r})", lambda bad=bad: load_gains(bad))
    for field in ("control_period", "speed_rate"):
        for bad in (nan, float("inf"), "x", None, True, [1], -1.0, 0.0):
            api(f"ControllerConfig({field}={bad!r})", lambda field=field, bad=bad: ControllerConfig(**{field: bad}))
    for field in ("foot_mass", "timestep", "torso_mass", "friction"):
        for bad in (nan, float("inf"), "x", None, True, -1.0, 0.0):
            api(f"RobotSpec({field}={bad!r})", lambda field=field, bad=bad: RobotSpec(**{field: bad}))
    for field in [f.name for f in dataclasses.fields(InitialCondition)]:
        for bad in (nan, "x", None, True, 1e6):
            api(f"InitialCondition({field}={bad!r})", lambda field=field, bad=bad: InitialCondition(**{field: bad}))
    sim_bad = [("duration", nan), ("duration", -1.0), ("duration", 0.0), ("duration", "5"), ("duration", None),
               ("duration", True), ("slope_deg", nan), ("slope_deg", "1"), ("slope_deg", None), ("slope_deg", 90.0),
               ("push", (nan, 1.0)), ("push", (1.0, nan)), ("push", (1.0,)), ("push", "1,1"), ("push", (-1.0, 1.0)),
               ("push", (1.0, 1e12)), ("push", [1.0, 2.0, 3.0]), ("record", "nope"), ("record", None),
               ("stop_after_steps", -1), ("stop_after_steps", 0), ("stop_after_steps", 1.5), ("stop_after_steps", "2"),
               ("stop_after_steps", nan), ("spec", "robot"), ("controller", {}), ("initial", 3), ("terrain", "flat"),
               ("start", "state"), ("modulators", 5)]
    for key, bad in sim_bad:
        api(f"simulate(p0, {key}={bad!r})", lambda key=key, bad=bad: biped.simulate(p0, **{"duration": 0.3, key: bad}),
            check=_finite_traj)
    api("simulate('nope')", lambda: biped.simulate("nope", duration=0.1))
    api("simulate(None)", lambda: biped.simulate(None, duration=0.1))
    api("simulate(3)", lambda: biped.simulate(3, duration=0.1))
    api("simulate(dict)", lambda: biped.simulate(values, duration=0.1))
    api("fitness(None)", lambda: biped.fitness(None))
    api("fitness('x')", lambda: biped.fitness("x"))
    # robustness
    from biped.experiments.robustness import Grid

    for key, bad in (("slopes", (nan,)), ("slopes", "1"), ("frictions", (-1.0,)), ("frictions", (0.0,)),
                     ("start_speeds", (1e6,)), ("push_phases", (1.0,)), ("push_phases", (-0.5,)), ("mass_changes", (-100.0,)),
                     ("push_impulses", (nan,)), ("rough_heights", (-1.0,)), ("push_step", 1.5),
                     ("push_step", "5"), ("rough_seeds", (-1,)), ("rough_seeds", (1.5,)), ("slopes", None),
                     ("commanded_speeds", (nan,)), ("floor_steps", (5.0,))):
        api(f"Grid({key}={bad!r})", lambda key=key, bad=bad: Grid(**{key: bad}))
    for key, bad in (("duration", nan), ("duration", -1.0), ("duration", "5"), ("executor", "nope"), ("workers", 0),
                     ("workers", -1), ("workers", 1.5), ("grid", "x"), ("sim", "x"), ("mfpt", "x")):
        api(f"robustness(p0, {key}={bad!r})",
            lambda key=key, bad=bad: biped.robustness(p0, **{"grid": Grid(**{k: () for k in _grid_axes()}), "executor": "serial",
                                                              "duration": 0.3, key: bad}), timeout=60)
    api("robustness('nope')", lambda: biped.robustness("nope", executor="serial"))
    # analyze
    for key, bad in (("duration", nan), ("duration", -1.0), ("duration", 1e9)):
        api(f"analyze(walker, {key}={bad!r})", lambda key=key, bad=bad: biped.analyze("walker", **{key: bad}))
    # learn
    for key, bad in (("max_evals", 0), ("max_evals", nan), ("max_evals", "3"), ("seed", nan), ("seed", "0"),
                     ("optimizer", "nope"), ("weights", (nan, 1, 1, 1)), ("weights", (0, 0, 0, 0)), ("weights", (1, 1))):
        api(f"LearnConfig({key}={bad!r})", lambda key=key, bad=bad: biped.LearnConfig(**{key: bad}))
    # learning, the objective, the files a researcher loads
    from biped.evaluate.objective import GaitObjective
    from biped.experiments.learn import learn_in_folder, run_learning
    from biped.robot.mjcf import build_model, mjcf
    from biped.sim.trajectory import Trajectory

    short = biped.LearnConfig(max_evals=1, executor="serial")
    api("run_learning('x')", lambda: run_learning("x"))
    api("run_learning(config, sim='x')", lambda: run_learning(short, sim="x"))
    api("run_learning(config, start='p0')", lambda: run_learning(short, start="p0"))
    (TMP / "a_file").write_text("x")
    api("learn_in_folder(file)", lambda: learn_in_folder(TMP / "a_file", short))
    api("GaitObjective(weights=(nan,1,1,1))", lambda: GaitObjective(weights=(nan, 1, 1, 1)))
    api("GaitObjective().score([nan]*13)", lambda: GaitObjective().score([nan] * 13))
    api("GaitObjective().score([1]*3)", lambda: GaitObjective().score([1.0] * 3))
    api("GaitObjective().score('x')", lambda: GaitObjective().score("x"))
    api("Trajectory.load(missing)", lambda: Trajectory.load(TMP / "missing.npz"))
    (TMP / "bad.npz").write_bytes(b"garbage")
    api("Trajectory.load(garbage)", lambda: Trajectory.load(TMP / "bad.npz"))
    api("build_model('x')", lambda: build_model("x"))
    api("mjcf(3)", lambda: mjcf(3))
    api("analyze('walker', duration='5')", lambda: biped.analyze("walker", duration="5"))
    api("analyze('walker', fd_points=0)", lambda: biped.analyze("walker", duration=5, fd_points=0))
    api("analyze('walker', tolerance=nan)", lambda: biped.analyze("walker", duration=5, tolerance=nan))
    api("analyze('walker', fd_step=-1)", lambda: biped.analyze("walker", duration=5, fd_step=-1.0))
    api("analyze('walker', sim='x')", lambda: biped.analyze("walker", sim="x"))
    api("FitnessConfig(nope=1)", lambda: biped.FitnessConfig(nope=1), allow=TypeError)
    api("Scaling.around(start='x', 0.25)", lambda: biped.Scaling.around("x", 0.25))
    api("Scaling.around(p0, nan)", lambda: biped.Scaling.around(p0, nan))
    # the Gymnasium environments
    try:
        import gymnasium  # noqa: F401

        import biped.envs as envs
    except ImportError:
        return
    api("PassiveBipedResidualEnv(gains='nope')", lambda: envs.PassiveBipedResidualEnv(gains="nope"))
    api("PassiveBipedResidualEnv(gains=3)", lambda: envs.PassiveBipedResidualEnv(gains=3))
    api("PassiveBipedResidualEnv(residual_fraction=nan)", lambda: envs.PassiveBipedResidualEnv(residual_fraction=nan))
    api("PassiveBipedGainsEnv(weights=(nan, 1, 1, 1))", lambda: envs.PassiveBipedGainsEnv(weights=(nan, 1, 1, 1)))
    api("PassiveBipedGainsEnv(weights=(0, 0, 0, 0))", lambda: envs.PassiveBipedGainsEnv(weights=(0, 0, 0, 0)))
    api("PassiveBipedGainsEnv(sim='x')", lambda: envs.PassiveBipedGainsEnv(sim="x"))
    for cls in (envs.PassiveBipedEnv, envs.PassiveBipedResidualEnv, envs.PassiveBipedGainsEnv):
        api(f"{cls.__name__}(sim={{}})", lambda cls=cls: cls(sim={}))
        keys = [("render_mode", "nope"), ("dtype", "int8"), ("normalize_action", "yes")]
        if cls is not envs.PassiveBipedGainsEnv:
            keys += [("max_episode_duration", nan), ("max_episode_duration", -1.0), ("max_episode_duration", 0.0),
                     ("max_episode_duration", "5"), ("reset_noise_scale", -1.0), ("ctrl_cost_weight", nan),
                     ("width", 0), ("height", 10**6)]
        for key, bad in keys:
            api(f"{cls.__name__}({key}={bad!r})", lambda cls=cls, key=key, bad=bad: cls(**{key: bad}))
        try:
            env = cls()
            env.reset(seed=0)
        except Exception as exc:  # the constructor itself
            _emit(dict(kind="api", probe=f"{cls.__name__}()", verdict="traceback", last=repr(exc)[:300]))
            continue
        shape = env.action_space.shape
        for label, action in (("nan", np.full(shape, nan)), ("inf", np.full(shape, np.inf)),
                              ("wrong_shape", np.zeros(tuple(s + 1 for s in shape) or (2,))), ("string", "x"),
                              ("None", None), ("huge", np.full(shape, 1e30)), ("list", [0.0] * int(np.prod(shape)))):
            def step(env=env, action=action):
                env.reset(seed=0)
                obs, reward, terminated, truncated, info = env.step(action)
                return obs, reward
            expect = "any" if label in ("huge", "list") else "error"
            api(f"{cls.__name__}.step({label})", step, expect=expect,
                check=lambda r: bool(np.all(np.isfinite(r[0]))) and math.isfinite(float(r[1])))
        # reset(seed=-1 / 1.5 / 'a') raise Gymnasium's own error.Error (its reset's contract): not probed
        api(f"{cls.__name__}.reset(options=nope)", lambda env=env: env.reset(options={"nope": 1}))
        api(f"{cls.__name__}.reset(options=list)", lambda env=env: env.reset(options=[1]))


def _grid_axes():
    from biped.experiments.robustness import Grid

    return [f.name for f in dataclasses.fields(Grid) if "tuple" in str(f.type) or "Sequence" in str(f.type)]


# --- round 4 (s13): the newest controller laws, terrain flags, hand-edited files, journals, envs, referee flags ---

#: Each opt-in law's mode lines, as a research config over a gain set writes them (``[controller]``).
LAW_ON = {
    "loading_brake": 'loading_brake = "stance-rate"',
    "swing_timing": 'swing_timing = "stance-rate"',
    "swing_timing_energy": 'swing_timing = "stance-energy"',
    "push_off_timing": 'push_off_timing = "stance-rate"',
    "loading_ankle": 'loading_ankle = "stance-rate"',
    "mirror_step": 'mirror_step = "stance-lean"',
    "knee_hold": 'knee_hold = "support"',
    "push_off_step": 'push_off_step = "duration"',
    "start_phase": 'start_phase = "speed"',
    "fast_start": 'fast_start = "speed"',
    "retraction": 'retraction = "release"',
    "clearance": 'push_off_end = "toe-off"',
}
#: The numbers each law reads (the clearance's pitch included), walked with the law on.
LAW_NUMBERS = {
    "loading_brake": ("loading_brake_gain", "loading_brake_ref", "loading_brake_from"),
    "swing_timing": ("swing_timing_gain", "swing_timing_gain_below", "swing_timing_ref"),
    "swing_timing_energy": ("swing_timing_gain", "swing_timing_gain_below", "swing_timing_ref"),
    "push_off_timing": ("push_off_timing_gain", "push_off_timing_ref"),
    "loading_ankle": ("loading_ankle_gain", "loading_ankle_ref"),
    "mirror_step": ("mirror_step_gain", "mirror_step_offset", "mirror_step_ref"),
    "knee_hold": ("knee_hold_gain", "knee_hold_threshold"),
    "push_off_step": ("push_off_step_gain", "push_off_step_ref", "push_off_step_limit"),
    "start_phase": ("start_phase_ref", "start_phase_duration", "start_phase_torso", "start_phase_gait",
                    "start_phase_kw2", "start_phase_kp2"),
    "fast_start": ("fast_start_ref", "fast_start_duration", "fast_start_omega", "fast_start_gait", "fast_start_kp3"),
    "retraction": ("retraction_rate", "retraction_delay"),
    "clearance": ("swing_foot_pitch",),
}
#: Mode values no law knows: case, spaces, a near miss, types that are not a string.
BAD_MODES = ['"Stance-Rate"', '" stance-rate"', '"on"', '""', '"off "', "1", "0", "true", '["stance-rate"]',
             "{a = 1}", "1.5"]
#: Values of the wrong kind for a number of the laws (TOML), each to be refused.
BAD_LAW_NUMBERS = ['"1.0"', '""', "nan", "-nan", "inf", "-inf", "true", "false", "[1.0]", "[]", "{a = 1}", "1e999",
                   "1979-05-27"]
#: Values walked for each number with its law on (accepted or refused, never a traceback or a NaN).
WALKED_LAW_NUMBERS = ["-1", "0", "1e-300", "1e6", "-1e6", "1e308", "-1e308", "1.5", "1180591620717411303424"]


def _walk_ok(text: str) -> bool:
    """A walk's JSON summary whose every number is finite (a probe of a walk that printed one)."""
    return not _nonfinite(text)


def probe_laws() -> None:
    """The controller's newest settings: every law's mode and numbers at wrong kinds (``model --json --config``, no
    walk), walked with the law on over ``robust`` at extremes, in a gain file's controller table, and through the API."""
    from biped.control.gains import load_gains

    for law, mode_line in LAW_ON.items():
        mode_key = mode_line.split(" = ")[0]
        for bad in BAD_MODES:
            cli("model", "--json", "--config", _config(f"[controller]\n{mode_key} = {bad}\n"), timeout=30)
        for key in LAW_NUMBERS[law]:
            for bad in BAD_LAW_NUMBERS:
                cli("model", "--json", "--config", _config(f"[controller]\n{mode_line}\n{key} = {bad}\n"), timeout=30)
            for value in WALKED_LAW_NUMBERS:
                cli("walk", "--gains", "robust", "--duration", "2.5", "--json",
                    "--config", _config(f"[controller]\n{mode_line}\n{key} = {value}\n"), expect="any", timeout=60)
    # each law's first number at the float range's ends through the other commands that take --config
    for law, mode_line in LAW_ON.items():
        for value in ("1e308", "-1e308"):
            key = LAW_NUMBERS[law][0]
            config = _config(f"[episode]\nduration = 0.5\n[controller]\n{mode_line}\n{key} = {value}\n")
            cli("analyze", "--gains", "robust", "--duration", "3", "--json", "--config", config, expect="any", timeout=120,
                check_output=_walk_ok)
            rob("--gains", "robust", "--duration", "2", "--slopes", "1", "--config", config, expect="any", timeout=120)
            cli("learn", "--config", config, "--max-evals", "2", "--executor", "serial", "--quiet", "--no-render",
                "--out", TMP / f"ll{len(RESULTS)}", expect="any", timeout=120)
            gains_file = TMP / f"law_extreme_{len(RESULTS)}.json"
            gains_file.write_text(json.dumps({"gains": load_gains("robust").to_dict(),
                                              "controller": {mode_line.split(" = ")[0]: json.loads(mode_line.split(" = ")[1]),
                                                             key: float(value)}}))
            cli("walk", "--gains", gains_file, "--duration", "2.5", "--json", expect="any", timeout=60)
    # the whole-number count: every kind but a whole number >= 0 refused with its own message
    for value in ("1.5", "-1", "-0.0", "2.000001", "1e308", "9223372036854775808", "true", '"2"', "nan"):
        cli("model", "--json", "--config", _config(f"[controller]\nloading_brake_from = {value}\n"),
            expect="any" if value in ("1e308", "9223372036854775808", "-0.0") else "error", timeout=30)
    # the step feedback table, of every wrong shape
    for body in ("step_feedback = 1", 'step_feedback = "on"', "step_feedback = []", "step_feedback = {}",
                 'step_feedback = {params = ["kpo"]}', 'step_feedback = {params = "kpo", coordinates = ["pitch"], '
                 'fixed_point = [0.0], gain = [[1.0]], limit = [1.0]}',
                 'step_feedback = {params = ["kpo"], coordinates = ["pitch"], fixed_point = [nan], gain = [[1.0]], limit = [1.0]}',
                 'step_feedback = {params = ["kpo"], coordinates = ["pitch"], fixed_point = [0.0], gain = [[1.0, 2.0]], limit = [1.0]}',
                 'step_feedback = {params = ["kpo"], coordinates = ["pitch"], fixed_point = [0.0], gain = [[1.0]], limit = [-1.0]}',
                 'step_feedback = {params = ["nope"], coordinates = ["pitch"], fixed_point = [0.0], gain = [[1.0]], limit = [1.0]}',
                 'step_feedback = {params = ["kpo"], coordinates = ["nope"], fixed_point = [0.0], gain = [[1.0]], limit = [1.0]}',
                 'step_feedback = {params = ["kpo", "kpo"], coordinates = ["pitch"], fixed_point = [0.0], gain = [[1.0], [1.0]], limit = [1.0, 1.0]}',
                 'step_feedback = {params = ["kpo"], coordinates = ["pitch"], fixed_point = [0.0], gain = [[1e308]], limit = [1e308]}'):
        expect = "any" if "1e308" in body else "error"
        cli("walk", "--gains", "robust", "--duration", "2.5", "--json", "--config", _config(f"[controller]\n{body}\n"),
            expect=expect, timeout=60)
    # [learn] variables naming the new laws' constants: learnable ones learn, the rest are refused
    for variables in ('["loading_brake_from"]', '["loading_brake_ref"]', '["loading_brake_gain", "loading_brake_gain"]',
                      '"loading_brake_gain"', '[1]', '["loading_brake_gain"]'):
        expect = "ok" if variables == '["loading_brake_gain"]' else "error"
        cli("learn", "--config", _config(f"[episode]\nduration = 0.5\n[controller]\n{LAW_ON['loading_brake']}\n"
                                         f"[learn]\nvariables = {variables}\n"),
            "--max-evals", "2", "--executor", "serial", "--quiet", "--no-render", "--out", TMP / f"lv{len(RESULTS)}",
            expect=expect, timeout=120)
    # a learnable constant whose law is off: no walk reads it, refused before the run folder
    for variable in ("loading_brake_gain", "balance_cd", "swing_timing_gain_below", "knee_hold_gain", "push_off_step_gain"):
        cli("learn", "--config", _config(f"[episode]\nduration = 0.5\n[learn]\nvariables = [\"{variable}\"]\n"),
            "--max-evals", "2", "--executor", "serial", "--quiet", "--no-render", "--out", TMP / f"lo{len(RESULTS)}",
            timeout=120)
    for command in (["compare", "--optimizers", "powell", "--seeds", "1"], ["sweep", "--weights-list", "1,1,1,1", "--no-render"]):
        out = TMP / f"lc{len(RESULTS)}"
        record = cli(*command, "--config", _config("[episode]\nduration = 0.5\n[learn]\nvariables = [\"loading_brake_gain\"]\n"),
                     "--max-evals", "1", "--executor", "serial", "--quiet", "--out", out, timeout=120)
        if record["rc"] == 2 and out.exists():
            _emit(dict(kind="cli", probe=record["probe"] + " (a folder made before the error)", verdict="accepted",
                       last=record["last"]))
    # the same settings in a gain file's controller table, given to every command that takes --gains
    robust = json.loads(json.dumps(load_gains("robust").to_dict()))
    for key, value in (("loading_brake", "on"), ("loading_brake", 1), ("loading_brake_gain", "100"),
                       ("loading_brake_gain", None), ("loading_brake_gain", [1.0]), ("loading_brake_gain", {"a": 1}),
                       ("loading_brake_gain", True), ("loading_brake_from", 1.5), ("loading_brake_from", -1),
                       ("loading_brake_from", "2"), ("swing_timing", "stance"), ("swing_timing_ref", "1.2"),
                       ("push_off_step_ref", 0), ("push_off_step_limit", -1), ("start_phase_duration", 0),
                       ("fast_start", True), ("swing_foot_pitch", 2.0), ("push_off_end", "toe"), ("nope", 1)):
        path = TMP / f"law_gains_{len(RESULTS)}.json"
        table = {"loading_brake": "stance-rate", key: value} if key != "loading_brake" else {key: value}
        path.write_text(json.dumps({"gains": robust, "controller": table}))
        for command in (["walk", "--duration", "0.1", "--json"], ["analyze", "--duration", "1"],
                        ["robustness", "--duration", "0.3", "--executor", "serial", *[f"{a}=none" for a in ROB_AXES]]):
            cli(command[0], "--gains", path, *command[1:], timeout=60)
        cli("learn", "--start", path, "--max-evals", "1", "--executor", "serial", "--quiet", "--no-render",
            "--out", TMP / f"lg{len(RESULTS)}", timeout=60)
        cli("view", "--gains", path, "--screenshot", TMP / "x.png", timeout=60)
    # the Python API: the constructor, dataclasses.replace, a config simulated
    import numpy as np

    import biped
    from biped.control.config import ControllerConfig

    nan = float("nan")
    base = ControllerConfig(loading_brake="stance-rate")
    for law, numbers in LAW_NUMBERS.items():
        for key in numbers:
            for bad in (nan, float("inf"), -float("inf"), "1.0", None, True, [1.0], {"a": 1}, np.float32("nan"),
                        np.array([1.0]), complex(1, 1), 10**400):
                api(f"ControllerConfig({key}={bad!r})", lambda key=key, bad=bad: ControllerConfig(**{key: bad}))
                api(f"replace(ControllerConfig(), {key}={bad!r})",
                    lambda key=key, bad=bad: dataclasses.replace(base, **{key: bad}))
            for ok in (np.float64(0.5), np.int64(1), 1):
                api(f"ControllerConfig({key}={ok!r})", lambda key=key, ok=ok: ControllerConfig(**{key: ok}),
                    expect="any" if not (key.endswith(("_ref", "_duration", "_limit")) and ok == 0) else "error")
    for mode_key in ("loading_brake", "swing_timing", "push_off_timing", "loading_ankle", "mirror_step", "knee_hold",
                     "push_off_step", "start_phase", "fast_start", "retraction", "push_off_end"):
        for bad in ("on", "", None, 1, True, ["off"], ("off",), b"off", "OFF"):
            api(f"ControllerConfig({mode_key}={bad!r})", lambda k=mode_key, bad=bad: ControllerConfig(**{k: bad}))
    for bad in (2.5, np.float64(1.5), -1, np.int64(-1), True, "2", nan, float("inf"), None, 10**400):
        api(f"ControllerConfig(loading_brake_from={bad!r})", lambda bad=bad: ControllerConfig(loading_brake_from=bad))
    for ok in (np.int64(3), np.float32(2.0), 0, 10**20):
        api(f"ControllerConfig(loading_brake_from={ok!r})", lambda ok=ok: ControllerConfig(loading_brake_from=ok),
            expect="any")
    robust_gains = load_gains("robust")
    for key, value in (("loading_brake_gain", 1e308), ("loading_brake_gain", -1e308), ("loading_brake_ref", -1e308),
                       ("loading_brake_ref", 1e308), ("loading_brake_from", 1e308), ("loading_brake_gain", 5e-324)):
        api(f"simulate(robust, controller=ControllerConfig(loading_brake='stance-rate', {key}={value!r}))",
            lambda key=key, value=value: biped.simulate(
                robust_gains, duration=3.0, controller=ControllerConfig(loading_brake="stance-rate", **{key: value})),
            expect="any", check=_finite_traj)


def probe_terrain() -> None:
    """``--floor-step X,DZ`` and ``--rough H[,SEED]`` in every malformed form, with ``--slope``, and ``[terrain]``."""
    floor_bad = ["", ",", "1", "1,", ",0.01", "1,0.01,2", "1,0.01,2,", "nan,0.01", "1,nan", "inf,0.01", "1,inf",
                 "1e308,0.01", "1,1e308", "-1,0.01", "0.1,0.01", "1,0.3", "1,-0.3", "a,b", "1;0.01", "1 0.01",
                 "0x1,0.01", "1,0.01,1,0.01," + ",".join(["2,0.2"] * 3), "1e999,0.01", "1,0.01" + ",2,0.01" * 250]
    rough_bad = ["", ",", "nan", "inf", "-inf", "1e308", "-0.01", "0.2", "0.01,", ",1", "0.01,1,2", "0.01,-1",
                 "0.01,1.5", "0.01,1e3", "0.01,abc", "0.01,nan", "0.01,0x10", "a", "0.01;1", "1e999"]
    # a seed of 2**70 is taken: NumPy seeds PCG64 with any integer >= 0
    rough_ok = ["0", "0.01", "0.01,0", "0.01,7", f"0.01,{2 ** 70}", f"0.01,{2 ** 64}", "0.1", "0.01, 1"]
    for command in ("walk", "view"):
        extra = ["--duration", "0.3", "--json"] if command == "walk" else ["--screenshot", TMP / "x.png"]
        for bad in floor_bad:
            cli(command, f"--floor-step={bad}", *extra, timeout=60)
        for bad in rough_bad:
            cli(command, f"--rough={bad}", *extra, timeout=60)
    for ok in rough_ok:
        cli("walk", "--rough", ok, "--duration", "1", "--json", expect="ok", timeout=60)
    for args in (["--floor-step", "1,0.02", "--slope", "nan"], ["--floor-step", "1,0.02", "--slope", "45"],
                 ["--rough", "0.01", "--slope", "-30"], ["--rough", "0.01", "--slope", "1e308"],
                 ["--floor-step", "1,0.2", "--floor-step", "1.1,0.2"],  # 0.4 m up: past the terrain's reach
                 ["--floor-step", "1,0.1", "--rough", "0.1"], ["--floor-step", "1,0.2", "--rough", "0.1", "--slope", "5"]):
        cli("walk", *args, "--duration", "1", "--json", expect="any", timeout=60)
    for args in (["--floor-step", "1,0.02", "--slope", "3"], ["--rough", "0.01,3", "--slope", "-3"],
                 ["--floor-step", "1,-0.02", "--rough", "0.005,1", "--slope", "2"]):
        cli("walk", *args, "--duration", "1", "--json", expect="ok", timeout=60)
    # the same through [terrain] and a config's [episode] slope
    for body in ("floor_steps = 1", "floor_steps = [1, 2]", "floor_steps = [[1]]", "floor_steps = [[1, 0.01, 2]]",
                 "floor_steps = [[nan, 0.01]]", "floor_steps = [[1, inf]]", 'floor_steps = [["1", 0.01]]',
                 "floor_steps = [[true, 0.01]]", "floor_steps = [[1e308, 0.01]]", "floor_steps = [[1, 0.01], 3]",
                 "floor_steps = [{x = 1, dz = 0.01}]", "rough_height = -0.01", "rough_height = 1e308",
                 'rough_height = "0.01"', "rough_seed = -1", "rough_seed = 1.5", "rough_seed = 1e3", 'rough_seed = "1"',
                 "rough_seed = true", "rough_seed = nan", "rough_length = 0", "rough_length = 1e-300",
                 "rough_length = 1e308", "rough_start = 0", "rough_start = 1e308", "rough_extent = -1",
                 "rough_extent = 1e308", "rough_extent = 0", "rough_length = 0.01\nrough_extent = 1000\nrough_height = 0.01"):
        expect = "any" if body.endswith("rough_extent = 0") else "error"
        cli("walk", "--duration", "0.3", "--json", "--config", _config(f"[terrain]\n{body}\n"), expect=expect, timeout=60)
    for body in (f"rough_seed = {2 ** 63 - 1}\nrough_height = 0.01", f"rough_seed = {2 ** 70}\nrough_height = 0.01"):
        cli("walk", "--duration", "0.3", "--json", "--config", _config(f"[terrain]\n{body}\n"), expect="ok", timeout=60)
    cli("walk", "--duration", "0.3", "--json", "--config", _config("[episode]\nslope_deg = 3\n[terrain]\nrough_height = 0.01\n"),
        "--floor-step", "1,0.01", "--slope", "-2", expect="ok", timeout=60)


def _hand_edits(good: dict, key: str) -> dict[str, bytes]:
    """A JSON document edited by hand every way (``key`` a table it holds): the bytes of each damaged copy."""
    text = json.dumps(good, indent=2)
    body = {k: v for k, v in good.items()}
    edits = {
        "key_removed": json.dumps({k: v for k, v in good.items() if k != key}),
        "gains_removed": json.dumps({k: v for k, v in good.items() if k != "gains"}),
        "gain_removed": json.dumps({**body, "gains": {k: v for k, v in good["gains"].items() if k != "kpo"}}),
        "wrong_type": json.dumps({**body, key: 3}),
        "wrong_type_list": json.dumps({**body, key: [1, 2]}),
        "wrong_type_value": json.dumps({**body, key: {**good.get(key, {}), next(iter(good.get(key, {"x": 0}))): "x"}}),
        "unknown_key": json.dumps({**body, key: {**good.get(key, {}), "nope": 1}}),
        "unknown_top": json.dumps({**body, "nope": {"a": 1}}),
        "truncated": text[: len(text) // 2],
        "empty": "",
        "binary": None,
        "utf16": None,
        "duplicate": text.rstrip().rstrip("}") + ', "gains": {}}',
        "nan_value": json.dumps({**body, key: {**good.get(key, {}), next(iter(good.get(key, {"x": 0}))): float("nan")}}),
    }
    out = {}
    for label, value in edits.items():
        if label == "binary":
            out[label] = bytes(range(256)) * 40
        elif label == "utf16":
            out[label] = text.encode("utf-16")
        else:
            out[label] = value.encode()
    out["huge"] = b"{" + b" " * (50 << 20) + text[1:].encode()  # 50 MB: past the gains file's 1 MiB bound
    return out


def probe_inputs() -> None:
    """``inputs.json`` and gain files edited by hand, walked back and reported; then journals: ``learn --resume`` on a
    corrupt or foreign sqlite file and on another experiment's journal, and ``report`` on folders of missing JSON."""
    import sqlite3

    folder = TMP / "in_walk"
    if cli("walk", "--gains", "robust-brake", "--duration", "1", "--no-animation", "--out", folder, expect="ok",
           timeout=120)["rc"] != 0:
        return
    good = json.loads((folder / "inputs.json").read_text())
    cli("walk", "--gains", folder / "inputs.json", "--duration", "1", "--json", expect="ok", timeout=60)
    for key in ("controller", "robot", "initial", "episode", "terrain"):
        if key not in good:
            continue
        for label, body in _hand_edits(good, key).items():
            path = TMP / f"inputs_{key}_{label}.json"
            path.write_bytes(body)
            # a key removed (episode, terrain, the command) is only the record: walked as the rest says
            lenient = label in ("unknown_top",) or (label in ("key_removed", "wrong_type", "wrong_type_list",
                                                              "wrong_type_value", "unknown_key", "nan_value")
                                                    and key in ("episode", "terrain"))
            if label == "key_removed":
                lenient = True
            cli("walk", "--gains", path, "--duration", "0.3", "--json", expect="any" if lenient else "error", timeout=60)
            damaged = TMP / f"in_walk_{key}_{label}"
            if not damaged.exists():
                shutil.copytree(folder, damaged)
            (damaged / "inputs.json").write_bytes(body)
            cli("report", damaged, expect="any", timeout=60)
    (TMP / "inputs_dir").mkdir()
    (TMP / "inputs_dir" / "inputs.json").mkdir()
    cli("walk", "--gains", TMP / "inputs_dir" / "inputs.json", timeout=30)
    # a robustness folder whose inputs.json is damaged or a folder
    rb = TMP / "in_rob"
    if cli("robustness", "--slopes", "1", *[f"{a}=none" for a in ROB_AXES if a != "--slopes"], "--executor", "serial",
           "--duration", "0.5", "--out", rb, expect="ok", timeout=120)["rc"] == 0:
        for label, body in (("list", b"[1]"), ("command_number", b'{"command": 5}'), ("truncated", b'{"comm'),
                            ("utf16", '{"command": "x"}'.encode("utf-16")), ("nan", b'{"command": NaN}'),
                            ("dir", None), ("gone", None), ("binary", bytes(range(256)))):
            target = rb / "inputs.json"
            if target.is_dir():
                target.rmdir()
            elif target.exists():
                target.unlink()
            if label == "dir":
                target.mkdir()
            elif body is not None:
                target.write_bytes(body)
            cli("report", rb, expect="any", timeout=60)
        for name in ("robustness.json",):
            saved = (rb / name).read_bytes()
            for body in (b"", b"{}", b'{"nominal": 1}', b'{"nominal": {}, "cases": 5}', b'{"nominal": {}, "ranges": [1]}',
                         b'{"nominal": {"survived": "yes"}, "largest_push_Ns": {"overall": 5}}', b'{"nominal": {}, "duration_s": "x"}',
                         b'{"nominal": {}, "cases": [{"kind": "slope", "value": NaN}]}',
                         b'{"nominal": {}, "ranges": {"slope": {"lower": "a"}}, "cases": [1, null, "x"]}'):
                (rb / name).write_bytes(body)
                cli("report", rb, expect="any", timeout=60)
            (rb / name).write_bytes(saved)
    # journals: a corrupt, a foreign and another experiment's sqlite under a run folder
    run = TMP / "jrun"
    if cli("learn", "--max-evals", "2", "--executor", "serial", "--no-render", "--quiet", "--out", run, expect="ok",
           timeout=120)["rc"] != 0:
        return
    other = TMP / "jrun_other"
    cli("learn", "--config", _config(f"[episode]\nduration = 0.5\n[controller]\n{LAW_ON['loading_brake']}\n"),
        "--max-evals", "2", "--executor", "serial", "--no-render", "--quiet", "--out", other, expect="ok", timeout=120)
    cases = {}
    foreign = TMP / "foreign.sqlite"
    with contextlib.closing(sqlite3.connect(foreign)) as db:
        db.execute("CREATE TABLE people (name TEXT)")
        db.execute("INSERT INTO people VALUES ('x')")
        db.commit()
    cases["foreign_sqlite"] = foreign.read_bytes()
    evals = TMP / "evals.sqlite"
    with contextlib.closing(sqlite3.connect(evals)) as db:
        db.execute("CREATE TABLE evaluations (x TEXT)")
        db.execute("INSERT INTO evaluations VALUES ('garbage')")
        db.commit()
    cases["evaluations_wrong_columns"] = evals.read_bytes()
    if (other / "journal.sqlite").is_file():
        cases["other_experiment"] = (other / "journal.sqlite").read_bytes()
    data = (run / "journal.sqlite").read_bytes()
    cases["header_only"] = data[:100]
    cases["flipped_bytes"] = data[:2048] + bytes(b ^ 0xFF for b in data[2048:4096]) + data[4096:]
    cases["zeros"] = b"\x00" * len(data)
    for label, body in cases.items():
        target = TMP / f"jrun_{label}"
        shutil.copytree(run, target)
        (target / "journal.sqlite").write_bytes(body)
        before = (target / "journal.sqlite").read_bytes()
        record = cli("learn", "--resume", target, "--max-evals", "3", "--executor", "serial", "--quiet", "--no-render",
                     expect="error", timeout=60)
        if (target / "journal.sqlite").read_bytes() != before and record["rc"] != 0:
            _emit(dict(kind="files", probe=f"resume {label}", verdict="lost", last="the journal changed by a refused resume"))
        cli("report", target, expect="any", timeout=60)
        cli("figure", "fig3", "--from", target, "--out", TMP / f"jfig_{label}.png", expect="any", timeout=60)
    # another experiment's journal beside its own config.toml swapped in: the identity check
    if (other / "config.toml").is_file():
        swapped = TMP / "jrun_swapped_config"
        shutil.copytree(run, swapped)
        shutil.copy(other / "config.toml", swapped / "config.toml")
        cli("learn", "--resume", swapped, "--max-evals", "3", "--executor", "serial", "--quiet", "--no-render",
            expect="error", timeout=60)
    # report on folders with a best.json or run.json missing or corrupt (the journal kept)
    for name, body in (("best.json", b'{"gains": 5}'), ("best.json", b'{"gains": {}, "fitness": "x"}'),
                       ("run.json", b'{"started_utc": 5, "evaluations": "x"}'), ("run.json", '{"a": 1}'.encode("utf-16")),
                       ("summary.json", b"[NaN]"), ("best.json", b'{"gains": {"kp1": NaN}}')):
        target = TMP / f"jrep_{name}_{len(RESULTS)}"
        shutil.copytree(run, target)
        (target / name).write_bytes(body)
        cli("report", target, expect="any", timeout=60)
        cli("walk", "--gains", target, "--duration", "0.1", expect="any", timeout=30)


def probe_envs() -> None:
    """The Gymnasium environments: reset/step with hostile actions, step after the end, bad constructor arguments."""
    try:
        import gymnasium
        from gymnasium.error import ResetNeeded

        import biped.envs as envs
    except ImportError:
        return
    import numpy as np

    nan = float("nan")
    for cls in (envs.PassiveBipedEnv, envs.PassiveBipedResidualEnv, envs.PassiveBipedGainsEnv):
        name = cls.__name__
        env = cls()
        env.reset(seed=0)
        shape = env.action_space.shape
        n = int(np.prod(shape))
        actions = {
            "int64": np.zeros(shape, dtype=np.int64), "bool": np.zeros(shape, dtype=bool),
            "float32": np.zeros(shape, dtype=np.float32), "float16_inf": np.full(shape, 70000, dtype=np.float16),
            "complex": np.zeros(shape, dtype=complex), "object": np.array([None] * n, dtype=object),
            "strings": np.array(["1"] * n), "0d": np.float64(0.0), "2d": np.zeros((1, n)), "empty": np.zeros(0),
            "nested_list": [[0.0] * n], "dict": {"a": 1}, "tuple": tuple([0.0] * n), "bytes": b"\x00" * (8 * n),
            "one_nan": np.array([0.0] * (n - 1) + [nan]), "neg_inf": np.full(shape, -np.inf),
            "tiny": np.full(shape, 5e-324), "huge_neg": np.full(shape, -1e308), "masked": np.ma.masked_all(shape),
            "matrix_of_lists": [[0.0]] * n, "generator": (0.0 for _ in range(n)),
        }
        for label, action in actions.items():
            def step(env=env, action=action):
                env.reset(seed=0)
                obs, reward, terminated, truncated, info = env.step(action)
                return obs, reward
            ok = label in ("int64", "float32", "0d" if n == 1 else "", "tuple", "tiny", "huge_neg", "2d" if n == 1 else "")
            api(f"{name}.step({label})", step, expect="any" if ok else "error",
                check=lambda r: bool(np.all(np.isfinite(r[0]))) and math.isfinite(float(r[1])))
        # step after the episode ends, and before any reset
        def after_end(env=env, shape=shape):
            env.reset(seed=0)
            for _ in range(200000):
                obs, reward, terminated, truncated, info = env.step(np.zeros(shape))
                if terminated or truncated:
                    break
            return env.step(np.zeros(shape))
        api(f"{name}.step after the end", after_end, allow=ResetNeeded, timeout=120)
        api(f"{name}().step before reset", lambda cls=cls, shape=shape: cls().step(np.zeros(shape)), allow=ResetNeeded)
        for seed in (-1, 1.5, "a", 2 ** 70, np.int64(3)):
            api(f"{name}.reset(seed={seed!r})", lambda env=env, seed=seed: env.reset(seed=seed),
                expect="any", allow=gymnasium.error.Error)
        api(f"{name}.render() without a render mode", lambda env=env: env.render(), expect="any")
        env.close()
        api(f"{name}: step after close", lambda env=env, shape=shape: env.step(np.zeros(shape)), expect="any",
            allow=ResetNeeded)
    # constructor arguments, also through gymnasium.make
    ctor = [("forward_reward_weight", 1e308), ("healthy_reward", 1e308), ("ctrl_cost_weight", -1e308),
            ("forward_reward_weight", "1"), ("healthy_reward", None), ("max_episode_duration", 1e308),
            ("max_episode_duration", 5e-324), ("reset_noise_scale", 1e308), ("reset_noise_scale", 10.0),
            ("max_episode_duration", 2e16), ("reset_noise_scale", 1.0), ("ctrl_cost_weight", 1e6),
            ("width", 1.5), ("width", np.int64(64)), ("dtype", "float16"), ("dtype", np.float32), ("render_mode", "human")]
    for key, value in ctor:
        expect = "any" if (key, value) in (("width", np.int64(64)), ("dtype", np.float32), ("max_episode_duration", 5e-324),
                                           ("max_episode_duration", 2e16), ("reset_noise_scale", 1.0),
                                           ("ctrl_cost_weight", 1e6)) else "error"
        def build_and_step(key=key, value=value):
            env = envs.PassiveBipedEnv(**{key: value})
            env.reset(seed=0)
            obs, reward, *_ = env.step(np.zeros(env.action_space.shape))
            return obs, reward
        api(f"PassiveBipedEnv({key}={value!r}) and a step", build_and_step, expect=expect,
            check=lambda r: bool(np.all(np.isfinite(r[0]))) and math.isfinite(float(r[1])))
    for env_id in ("biped/PassiveBiped-v0", "biped/PassiveBipedResidual-v0", "biped/PassiveBipedGains-v0"):
        # an unknown keyword is Python's own TypeError (as Gains(nope=1)); max_episode_steps is Gymnasium's TimeLimit's
        for kwargs in ({"nope": 1}, {"sim": "x"}, {"render_mode": "nope"}):
            api(f"gymnasium.make({env_id!r}, **{kwargs!r})", lambda env_id=env_id, kwargs=kwargs: gymnasium.make(env_id, **kwargs),
                allow=TypeError if "nope" in kwargs else gymnasium.error.Error)
    for key, bad in (("gains", "robust-brake"), ("gains", {"kp1": 1}), ("residual_fraction", -1.0), ("residual_fraction", 1e308),
                     ("residual_fraction", "0.1")):
        expect = "any" if bad == "robust-brake" else "error"
        api(f"PassiveBipedResidualEnv({key}={bad!r})", lambda key=key, bad=bad: envs.PassiveBipedResidualEnv(**{key: bad}),
            expect=expect)
    # the gains env: an action of gains whose walk diverges must be a fall, with finite reward
    env = envs.PassiveBipedGainsEnv()
    env.reset(seed=0)
    for label, action in (("high", env.action_space.high), ("low", env.action_space.low),
                          ("1e300", np.full(env.action_space.shape, 1e300))):
        def gains_step(env=env, action=action):
            env.reset(seed=0)
            obs, reward, *_ = env.step(action)
            return obs, reward
        api(f"PassiveBipedGainsEnv.step({label})", gains_step, expect="any", timeout=120,
            check=lambda r: bool(np.all(np.isfinite(r[0]))) and math.isfinite(float(r[1])))


def probe_outputs() -> None:
    """The viewer's and the export commands' file arguments: a folder, a device, a missing parent, a read-only place,
    a name without a known extension."""
    ro = TMP / "readonly"
    ro.mkdir()
    (TMP / "afile").write_text("x")
    root = os.geteuid() == 0  # a read-only folder does not stop root: those probes may succeed
    for target in (TMP, "/dev/null", TMP / "missing" / "deep" / "x.png", TMP / "x.txt", TMP / "afile" / "x.png",
                   "/proc/self/x.png", TMP / ("x" * 300 + ".png"), TMP / "x.png\n"):
        cli("view", "--screenshot", target, timeout=120)
    os.chmod(ro, 0o500)
    try:
        for args in (["walk", "--duration", "0.3", "--no-animation", "--out", ro / "w"], ["walk", "--out", TMP / "afile"],
                     ["walk", "--out", TMP / "afile" / "sub"], ["walk", "--duration", "0.3", "--video", "--out", ro],
                     ["analyze", "--duration", "1", "--out", TMP / "afile"], ["figure", "fig3", "--out", ro / "f.png"],
                     ["figure", "fig3", "--out", "/dev/full"], ["model", "--json", "--config", "/dev/zero"],
                     ["walk", "--config", "/dev/stdin"], ["report", "/proc/self"],
                     ["robustness", "--duration", "0.3", "--executor", "serial", *[f"{a}=none" for a in ROB_AXES],
                      "--out", TMP / "afile"]):
            cli(*args, expect="any" if root and any(str(a).startswith(str(ro)) for a in args) else "error", timeout=60)
    finally:
        os.chmod(ro, 0o700)
    cli("walk", "--duration", "0.3", "--video", "--json", expect="error", timeout=60)  # --video without --out


def probe_robustness_flags() -> None:
    """``biped robustness``'s lists (empty, duplicates), --sample, --workers and --push-phases at their edges."""
    for option in ("--slopes", "--start-speeds", "--frictions", "--push-impulses", "--push-phases", "--rough-heights",
                   "--rough-seeds", "--floor-steps", "--commanded-speeds", "--speeds"):
        for value in ("", ",", " ", ",,", "none,1", "1,none"):
            rob(f"{option}={value}", expect="any" if value in ("", " ", ",", ",,") else "error", timeout=60)
    for option, value in (("--slopes", "1,1"), ("--frictions", "0.8,0.8"), ("--push-impulses", "2,2"),
                          ("--push-phases", "0.5,0.5"), ("--rough-seeds", "1,1"), ("--speeds", "0.5,0.5"),
                          ("--start-speeds", "0.5,0.50")):
        extra = ["--push-impulses", "1"] if option == "--push-phases" else []
        extra += ["--rough-heights", "0.01"] if option == "--rough-seeds" else []
        rob(f"{option}={value}", *extra, expect="any", timeout=120)
    for value in ("0", "-1", "-0", "1.5", "1e3", "10001", "1000000", str(2 ** 70), "nan", ""):
        rob(f"--sample={value}", timeout=60)
    for value in ("0", "-1", "1.5", "100000", str(2 ** 70), "", "nan"):
        rob(f"--workers={value}", expect="error" if value != "100000" else "any", timeout=60)
    for value in ("1", "1.0", "-0.1", "-1e-12", "0.9999999999999999", "1e308", "nan", "0,1", "0.5,-0.5", "1e-320"):
        ok = value in ("0.9999999999999999", "1e-320")
        rob("--push-phases", value, "--push-impulses", "1", expect="any" if ok else "error", timeout=120)
    for value in ("-1", "0", "1.5", "100", str(2 ** 70), "nan"):  # 0: the first exchange; past the walk: a note, no pushes
        rob("--push-step", value, "--push-impulses", "1", "--push-phases", "0.5",
            expect="any" if value in ("0", "100", str(2 ** 70)) else "error", timeout=120)
    for value in ("0", "1", "1.5", "-1", "1e3", str(2 ** 70)):
        rob("--sample", "1", f"--sample-seed={value}", expect="any" if value in ("0", "1", str(2 ** 70)) else "error",
            timeout=120)


def probe_api2() -> None:
    """Python entry points the earlier rounds left out: Controller, the terrain, the ground of build_model/mjcf,
    fitness's weights and config, biped.learn, Grid's counts."""
    import biped
    from biped.control.config import ControllerConfig
    from biped.control.gains import load_gains
    from biped.experiments.robustness import Grid
    from biped.sim.terrain import Terrain

    nan = float("nan")
    p0 = load_gains("p0")
    for label, fn in (("Controller('p0')", lambda: biped.Controller("p0")), ("Controller(None)", lambda: biped.Controller(None)),
                      ("Controller(p0, config={})", lambda: biped.Controller(p0, config={})),
                      ("Controller(p0, config='x')", lambda: biped.Controller(p0, config="x")),
                      ("Controller(p0, spec='x')", lambda: biped.Controller(p0, spec="x")),
                      ("Controller(p0.to_dict())", lambda: biped.Controller(p0.to_dict()))):
        api(label, fn)
    api("Controller(p0, config=loading brake on)", lambda: biped.Controller(p0, config=ControllerConfig(loading_brake="stance-rate")),
        expect="any")
    terrain_bad = [("Terrain(floor_steps=((1.0, 0.01, 3.0),))", lambda: Terrain(floor_steps=((1.0, 0.01, 3.0),))),
                   ("Terrain(floor_steps=((nan, 0.01),))", lambda: Terrain(floor_steps=((nan, 0.01),))),
                   ("Terrain(floor_steps=[[1.0, 0.01]] * 201)", lambda: Terrain(floor_steps=[[1.0 + i, 0.001] for i in range(201)])),
                   ("Terrain(rough_height=0.01, rough_seed=-1)", lambda: Terrain(rough_height=0.01, rough_seed=-1)),
                   ("Terrain(rough_height=0.01, rough_seed=1.5)", lambda: Terrain(rough_height=0.01, rough_seed=1.5)),
                   ("Terrain(rough_height=0.01, rough_seed=True)", lambda: Terrain(rough_height=0.01, rough_seed=True)),
                   ("Terrain(rough_height=0.01, rough_seed='1')", lambda: Terrain(rough_height=0.01, rough_seed="1")),
                   ("Terrain(rough_height=nan)", lambda: Terrain(rough_height=nan)),
                   ("Terrain(rough_length=1e-300, rough_height=0.01)", lambda: Terrain(rough_length=1e-300, rough_height=0.01)),
                   ("Terrain().with_step(nan, 0.01)", lambda: Terrain().with_step(nan, 0.01)),
                   ("Terrain().with_step(1.0, 1e308)", lambda: Terrain().with_step(1.0, 1e308)),
                   ("Terrain().with_step('1', 0.01)", lambda: Terrain().with_step("1", 0.01)),
                   ("Terrain().with_step(1.0, 0.2).with_step(1.5, 0.2)", lambda: Terrain().with_step(1.0, 0.2).with_step(1.5, 0.2))]
    if hasattr(Terrain, "rough"):
        terrain_bad += [("Terrain.rough(nan)", lambda: Terrain.rough(nan)), ("Terrain.rough(0.01, seed=-1)", lambda: Terrain.rough(0.01, seed=-1)),
                        ("Terrain.rough(0.01, seed=1.5)", lambda: Terrain.rough(0.01, seed=1.5))]
    for label, fn in terrain_bad:
        api(label, fn)
    api("Terrain(rough_height=0.01, rough_seed=2**70)", lambda: Terrain(rough_height=0.01, rough_seed=2**70), expect="any")
    api("simulate(p0, terrain=rough 0.1, slope 5)", lambda: biped.simulate(p0, duration=2.0, slope_deg=5.0,
                                                                          terrain=Terrain(rough_height=0.1, rough_seed=3)),
        expect="any", check=_finite_traj)
    for label, ground in (("'x'", "x"), ("5", 5), ("{}", {}), ("Terrain()", Terrain())):
        api(f"build_model(ground={label})", lambda ground=ground: biped.build_model(ground=ground),
            expect="any" if label == "Terrain()" else "error")
        api(f"mjcf(ground={label})", lambda ground=ground: biped.mjcf(ground=ground), expect="any" if label == "Terrain()" else "error")
    traj = biped.simulate(p0, duration=0.5)
    for label, kwargs in (("weights=(nan, 1, 1, 1)", dict(weights=(nan, 1, 1, 1))), ("weights=(1, 2)", dict(weights=(1, 2))),
                          ("weights='3,2,1,1'", dict(weights="3,2,1,1")), ("weights=(0, 0, 0, 0)", dict(weights=(0, 0, 0, 0))),
                          ("config='x'", dict(config="x")), ("config={}", dict(config={})),
                          ("weights=(1e308,)*4", dict(weights=(1e308,) * 4))):
        api(f"fitness(traj, {label})", lambda kwargs=kwargs: biped.fitness(traj, **kwargs),
            expect="any" if "1e308" in label else "error", check=lambda f: all(math.isfinite(v) for v in f.to_dict().values())
            if hasattr(f, "to_dict") else True)
    for label, fn in (("learn('x')", lambda: biped.learn("x")),
                      ("learn(LearnConfig(), sim='x')", lambda: biped.learn(biped.LearnConfig(max_evals=1, executor="serial"), sim="x")),
                      ("learn(variables of a law that is off)", lambda: biped.learn(biped.LearnConfig(
                          max_evals=1, executor="serial", variables=("loading_brake_gain",)))),
                      ("Grid(push_step=10**400)", lambda: Grid(push_step=10**400)), ("Grid(push_step=True)", lambda: Grid(push_step=True)),
                      ("Grid(rough_seeds=(10**400,))", lambda: Grid(rough_seeds=(10**400,))),
                      ("Grid(push_phases=(0.5, 0.5))", lambda: Grid(push_phases=(0.5, 0.5))),
                      ("Grid(slopes=[1.0, 'x'])", lambda: Grid(slopes=[1.0, "x"]))):
        # a push step past any walk places no push (the result's note says so); NumPy seeds with any integer >= 0
        api(label, fn, expect="any" if "(0.5, 0.5)" in label or "10**400" in label else "error")


# --- round 5 (s14): signals at random moments, the whole public API, the rarer flags ---------------------

#: A learning run short enough to be interrupted many times (about 3 s of 2-worker learning here).
INT_CONFIG = "[episode]\nduration = 1.5\n"
INT_EVALS = 40
INT_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _check_outputs(folder: Path) -> list[str]:
    """Every file under ``folder`` that does not read back whole: JSON, PNG, GIF, NPZ, sqlite, HTML, CSV, TOML."""
    import sqlite3

    import numpy as np

    bad = []
    for path in sorted(p for p in folder.rglob("*") if p.is_file()) if folder.is_dir() else []:
        name, suffix = path.name, path.suffix
        try:
            if suffix == ".json":
                json.loads(path.read_text())
            elif suffix in (".png", ".gif"):
                from PIL import Image

                with Image.open(path) as image:
                    image.verify()
                with Image.open(path) as image:  # verify() reads no pixels: decode every frame too
                    for frame in range(getattr(image, "n_frames", 1)):
                        image.seek(frame)
                        image.load()
            elif suffix == ".npz":
                with np.load(path) as data:
                    for key in data.files:
                        data[key]
            elif suffix == ".sqlite":
                with contextlib.closing(sqlite3.connect(f"file:{path}?mode=ro", uri=True)) as db:
                    ok = db.execute("PRAGMA integrity_check").fetchone()[0]
                    if ok != "ok":
                        raise ValueError(ok)
            elif suffix == ".html":
                if "</html>" not in path.read_text()[-200:].lower():
                    raise ValueError("no </html> at its end")
            elif suffix == ".toml":
                import tomllib

                tomllib.loads(path.read_text())
            elif suffix == ".csv":
                text = path.read_text()
                if text and not text.endswith("\n"):
                    raise ValueError("no newline at its end")
            elif suffix in (".mp4",) or name.startswith("."):
                pass
            elif suffix in (".tmp", ".part") or "tmp" in name:
                raise ValueError("a temporary file left behind")
        except Exception as exc:  # noqa: BLE001: any failure to read back is the verdict
            bad.append(f"{path.relative_to(folder)}: {type(exc).__name__}: {str(exc)[:80]}")
    return bad


def _spawn(args, stderr: Path, stdout: Path | None = None):
    import subprocess

    env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
    with open(stderr, "w") as err, open(stdout or os.devnull, "w") as out:
        return subprocess.Popen([sys.executable, "-m", "biped", *map(str, args)], stdout=out, stderr=err, env=env,
                                start_new_session=True, cwd=TMP / "cwd")


def _run(args, timeout: float = 300) -> tuple[int, str, str]:
    """Runs ``biped ARGS`` in a process of its own; (exit status, stdout, stderr)."""
    import subprocess

    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "biped", *map(str, args)], capture_output=True, text=True, env=env,
                          timeout=timeout, cwd=TMP / "cwd")
    return proc.returncode, proc.stdout, proc.stderr


def _same_best(folder: Path, reference: dict) -> str:
    """'' when best.json of ``folder`` has the reference's gains and fitness bit for bit, else what differs."""
    try:
        best = json.loads((folder / "best.json").read_text())
    except (OSError, ValueError) as exc:
        return f"best.json unreadable: {exc}"
    if best.get("gains") != reference.get("gains"):
        return "other gains than the uninterrupted run"
    if best.get("fitness") != reference.get("fitness"):
        return f"another fitness: {best.get('fitness')} vs {reference.get('fitness')}"
    return ""


def _signal_record(label: str, proc, stderr: Path, folder: Path | None, started: float, delay: float,
                   signum: int) -> dict:
    """The verdict of one interrupted command: its status, its stderr, the files it left."""
    import time

    try:
        rc = proc.wait(timeout=60)
    except Exception:  # noqa: BLE001: a command that does not stop is the verdict
        os.killpg(proc.pid, signal.SIGKILL)
        rc = proc.wait()
        return dict(kind="interrupt", probe=label, rc="hung", verdict="timeout", last=f"still running 60 s after the signal")
    text = stderr.read_text()
    lines = [line for line in text.strip().splitlines() if line.strip()]
    stopped = {signal.SIGINT: 130, signal.SIGTERM: 143}[signum]
    bad = _check_outputs(folder) if folder is not None else []
    if ("Traceback" in text and "/biped/" not in text or isinstance(rc, int) and rc < 0) and delay < 1.0:
        verdict = "startup"  # the interpreter's own start-up, before biped's handler (tests/test_cli_signals.py)
    elif "Traceback" in text:
        verdict = "traceback"
    elif rc not in (0, stopped):
        verdict = "rc"
    elif rc == stopped and len(lines) != 1:
        verdict = "lines"
    elif bad:
        verdict = "corrupt"
    else:
        verdict = "ok"
    record = dict(kind="interrupt", probe=f"{label} {signal.Signals(signum).name} at {delay:.2f} s", rc=rc,
                  traceback="Traceback" in text, lines=len(lines),
                  last=(bad[0] if bad else (lines[-1] if lines else ""))[:300].replace(str(TMP), "$TMP"), verdict=verdict,
                  wall=round(time.monotonic() - started, 2))
    return record


def _interrupt(label: str, args, folder: Path | None, delay: float, signum: int) -> dict:
    """Starts ``biped ARGS``, sends ``signum`` after ``delay`` s, and judges what it left."""
    import time

    stderr = TMP / f"int_{len(RESULTS)}.err"
    started = time.monotonic()
    proc = _spawn(args, stderr)
    while time.monotonic() - started < delay and proc.poll() is None:
        time.sleep(0.01)
    if proc.poll() is None:
        proc.send_signal(signum)  # to the command alone, as `kill PID` and `timeout` do
    return _signal_record(label, proc, stderr, folder, started, delay, signum)


def probe_interrupt() -> None:
    """SIGINT and SIGTERM at seeded random moments to learn (2 and 1 workers, with and without rendering), robustness,
    compare, sweep and walk --out; then each interrupted learning folder resumed to the uninterrupted run's best, bit
    for bit; and two learning runs into one folder at once."""
    import random
    import time

    rng = random.Random(5)
    config = TMP / "int_short.toml"
    config.write_text(INT_CONFIG)
    learn_args = ["learn", "--config", config, "--max-evals", INT_EVALS, "--executor", "process", "--quiet"]
    references: dict[str, tuple[dict, float]] = {}
    for workers, render in ((2, False), (1, False), (2, True)):
        key = f"w{workers}{'r' if render else ''}"
        out = TMP / f"int_ref_{key}"
        args = [*learn_args, "--workers", workers, *([] if render else ["--no-render"]), "--out", out]
        started = time.monotonic()
        rc, _, err = _run(args)
        wall = time.monotonic() - started
        if rc != 0:
            _emit(dict(kind="interrupt", probe=f"reference learn {key}", rc=rc, verdict="rc", last=err.strip()[-300:]))
            continue
        references[key] = (json.loads((out / "best.json").read_text()), wall)
        _emit(dict(kind="interrupt", probe=f"reference learn {key} ({wall:.1f} s)", rc=rc, verdict="ok",
                   last=f"F_t {references[key][0].get('fitness', {}).get('F_t')}"))
    for key, (reference, wall) in references.items():
        workers, render = int(key[1]), key.endswith("r")
        for trial in range(6):
            signum = INT_SIGNALS[trial % 2]
            delay = rng.uniform(0.0, wall * 1.05)
            out = TMP / f"int_{key}_{trial}"
            args = [*learn_args, "--workers", workers, *([] if render else ["--no-render"]), "--out", out]
            record = _interrupt(f"learn --workers {workers}{'' if render else ' --no-render'}", args, out, delay, signum)
            if record["verdict"] == "ok" and record["rc"] != 0 and not (out / "journal.sqlite").is_file() \
                    and out.is_dir() and any(not p.name.startswith(".") for p in out.iterdir()):
                # (a hidden .lock or .journal.sqlite.part of a journal not yet made is no run: nothing was computed)
                record.update(verdict="lost", last="the journal is gone, other files are left")
            _emit(record)
            if record["verdict"] != "ok":
                continue
            if record["rc"] != 0 and (out / "best.json").exists() and not render:
                # best.json is written after the last evaluation: a learning stopped before has none
                pass
            rc, _, err = _run(["learn", "--resume", out, "--quiet", *([] if render else ["--no-render"])])
            if not (out / "config.toml").exists() and rc == 2:  # stopped before the folder held a run: nothing to resume
                _emit(dict(kind="interrupt", probe=f"resume {record['probe']}", rc=rc, verdict="ok",
                           last=err.strip().splitlines()[-1][:300].replace(str(TMP), "$TMP") if err.strip() else ""))
                continue
            if rc == 2 and "holds no learning run to resume" in err and _evaluations(out / "journal.sqlite") == 0:
                # stopped before its first evaluation was journaled: the message's fix is to start it again there
                rc, _, err = _run(args)
            differs = _same_best(out, reference) if rc == 0 else f"exit {rc}: {err.strip()[-200:]}"
            bad = _check_outputs(out)
            _emit(dict(kind="interrupt", probe=f"resume {record['probe']}", rc=rc,
                       verdict="ok" if not differs and not bad else ("corrupt" if bad else "differs"),
                       last=(differs or (bad[0] if bad else ""))[:300].replace(str(TMP), "$TMP")))
    # the other commands that write a folder
    base = [f"{a}=none" for a in ROB_AXES if a != "--slopes"]
    others = {
        "robustness --out": (["robustness", "--slopes", "0,1,2,3", *base, "--duration", "2", "--executor", "process",
                              "--workers", "2"], 6.0),
        "compare --out": (["compare", "--optimizers", "powell,random", "--seeds", "1", "--max-evals", "20", "--config", config,
                           "--executor", "serial", "--quiet"], 8.0),
        "sweep --out": (["sweep", "--weights-list", "3,2,1,1;1,1,1,1", "--max-evals", "12", "--config", config,
                         "--executor", "serial", "--quiet", "--no-render"], 8.0),
        "walk --out": (["walk", "--duration", "3"], 8.0),
        "analyze --out": (["analyze", "--duration", "6"], 8.0),
    }
    for label, (args, wall) in others.items():
        reference_out = TMP / f"int_ref_{label.split()[0]}"
        rc, ref_stdout, err = _run([*args, "--out", reference_out, *(["--json"] if label.split()[0] in ("compare", "sweep")
                                                                      else [])])
        if rc != 0:
            _emit(dict(kind="interrupt", probe=f"reference {label}", rc=rc, verdict="rc", last=err.strip()[-300:]))
            continue
        for trial in range(4):
            signum = INT_SIGNALS[trial % 2]
            out = TMP / f"int_{label.split()[0]}_{trial}"
            record = _interrupt(label, [*args, "--out", out], out, rng.uniform(0.0, wall), signum)
            _emit(record)
            if record["verdict"] != "ok" or label.split()[0] not in ("compare", "sweep"):
                continue
            # run again into the same folder: the finished runs are skipped, the stopped one resumed
            rc, stdout, err = _run([*args, "--out", out, "--json"])
            same = rc == 0 and _table_equal(stdout, ref_stdout)
            _emit(dict(kind="interrupt", probe=f"again {record['probe']}", rc=rc, verdict="ok" if same else "differs",
                       last="" if same else (err.strip()[-200:] or "another table than the uninterrupted run")))
    # two learning runs into one folder at once, and a resume of a folder another run is writing
    if "w1" in references:
        reference, wall = references["w1"]
        for second in ("out", "resume"):
            out = TMP / f"int_twice_{second}"
            first = _spawn([*learn_args, "--workers", 1, "--no-render", "--out", out], TMP / f"int_twice_{second}.err")
            deadline = time.monotonic() + 120
            while _evaluations(out / "journal.sqlite") < 3 and first.poll() is None and time.monotonic() < deadline:
                time.sleep(0.02)
            args = ([*learn_args, "--workers", 1, "--no-render", "--out", out] if second == "out"
                    else ["learn", "--resume", out, "--quiet", "--no-render"])
            rc, _, err = _run(args)
            first_rc = first.wait(timeout=120)
            lines = [line for line in err.strip().splitlines() if line.strip()]
            differs = _same_best(out, reference) if first_rc == 0 else f"the first run ended with {first_rc}"
            bad = _check_outputs(out)
            verdict = ("traceback" if "Traceback" in err else "corrupt" if bad else "differs" if differs
                       else "ok" if rc == 2 and len(lines) == 1 else "accepted" if rc == 0 else "lines" if rc == 2 else "rc")
            _emit(dict(kind="interrupt", probe=f"a second learn --{second} into a folder a learn is writing", rc=rc,
                       verdict=verdict, last=(differs or (bad[0] if bad else lines[-1] if lines else ""))[:300]
                       .replace(str(TMP), "$TMP")))


def _table_equal(a: str, b: str) -> bool:
    """Two --json tables of compare or sweep equal but for their timings (wall_s, sim_s: seconds this run took)."""
    def strip(value):
        if isinstance(value, dict):
            return {k: (Path(v).name if k == "folder" and isinstance(v, str) else strip(v)) for k, v in value.items()
                    if "wall" not in k and k not in ("sim_s", "elapsed_s")}  # a run's folder: its name, not where
        if isinstance(value, list):
            return [strip(v) for v in value]
        return value

    try:
        return strip(json.loads(a)) == strip(json.loads(b))
    except ValueError:
        return False


def _hostile_values():
    """The hostile arguments of round 5's api3, by label."""
    import numpy as np

    return [("None", None), ("str", "x"), ("dict", {}), ("nan", float("nan")), ("inf", float("inf")), ("-1", -1),
            ("0", 0), ("1e308", 1e308), ("wrong_shape", np.zeros((2, 3))), ("wrong_dtype", np.array(["a", "b"])),
            ("np_scalar", np.float64(0.5)), ("bool", True), ("huge_int", 10**400)]


_CONTAINERS = ("Sequence", "tuple", "ndarray", "list", "Mapping", "dict", "Iterable")


def _expectation(annotation, default, label: str) -> str:
    """'error' where a hostile value must be refused for a parameter of this annotation, else 'any'."""
    import inspect

    ann = "" if annotation is inspect.Parameter.empty else str(annotation)
    if label == "None" and (default is None or "None" in ann):
        return "any"
    if not ann or ann in ("Any", "object"):
        return "any"
    head = ann.replace("'", "").split("|")[0].strip()
    if any(w in head for w in _CONTAINERS):  # an array or a sequence: a scalar, a string or a dict is not one
        if label in ("None", "str", "nan", "inf", "-1", "0", "1e308", "np_scalar", "bool", "huge_int"):
            return "error"
        if label == "dict" and not any(w in head for w in ("Mapping", "dict")):
            return "error"
        if label == "wrong_dtype":
            return "error"
        if label == "wrong_shape" and "ndarray" in head or "Sequence[float]" in head:
            return "error"
        return "any"
    if head in ("float", "int"):
        if label in ("None", "str", "dict", "wrong_shape", "wrong_dtype", "nan", "inf"):
            return "error"
        if label == "bool":
            return "error"
        if label == "huge_int" and head == "float":
            return "error"  # 10**400 is no float
        return "any"
    if head == "bool":
        return "error" if label in ("str", "dict", "wrong_shape", "wrong_dtype", "nan", "inf", "1e308", "huge_int", "None") else "any"
    if head == "str":
        return "error"
    if head in ("Path", "str | Path") or "Path" in ann:
        return "error"
    if "Callable" in head:
        return "error"
    if head[:1].isupper():  # a class of ours (Gains, SimConfig, Grid, Trajectory ...)
        return "error"
    return "any"


def _finite_result(value, depth: int = 0) -> bool:
    """No NaN or inf anywhere in a returned value (floats, arrays, dicts, lists, dataclasses; four levels down)."""
    import numpy as np

    if depth > 4:
        return True
    if isinstance(value, bool) or value is None:
        return True
    if isinstance(value, (float, np.floating)):
        return math.isfinite(float(value))
    if isinstance(value, np.ndarray):
        return value.dtype.kind not in "fc" or bool(np.all(np.isfinite(value)))
    if isinstance(value, dict):
        return all(_finite_result(v, depth + 1) for v in value.values())
    if isinstance(value, (list, tuple)):
        return all(_finite_result(v, depth + 1) for v in value[:200])
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return all(_finite_result(getattr(value, f.name), depth + 1) for f in dataclasses.fields(value))
    return True


def api3(name: str, fn, *, expect: str, param: str, timeout: int = 60) -> dict:
    """Calls ``fn()``: a refusal is a ValueError or TypeError (BipedError is one) naming ``param``."""
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(timeout)
    result, exc_type, message = None, None, ""
    try:
        result = fn()
    except ProbeTimeout:
        exc_type = "timeout"
    except BaseException as exc:  # noqa: BLE001: every escape is judged
        exc_type, message = type(exc).__name__, str(exc)
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    from biped.errors import BipedError

    refused = exc_type is not None and exc_type != "timeout"
    clear = refused and exc_type in ("BipedError", "ValueError", "TypeError") or exc_type in {
        c.__name__ for c in BipedError.__subclasses__()}
    named = param.lower() in message.lower() or param.replace("_", " ").lower() in message.lower()
    if exc_type == "timeout":
        verdict = "timeout"
    elif refused and not clear:
        verdict = "traceback"
    elif refused and "\n" in message.strip():
        verdict = "lines"
    elif refused and not named and exc_type not in ("BipedError",):
        verdict = "bare"  # Python's or NumPy's own words ("'NoneType' object is not iterable"): no argument, no fix
    elif not refused and expect == "error":
        verdict = "accepted"
    elif not refused and not _finite_result(result):
        verdict = "nonfinite"
    else:
        verdict = "ok"
    for left in (TMP / "cwd").iterdir():  # a path argument of "x" writes there: gone before the next probe reads "x"
        shutil.rmtree(left) if left.is_dir() else left.unlink()
    record = dict(kind="api3", probe=name, expect=expect, error=exc_type, last=message[:300].replace(str(TMP), "$TMP"),
                  verdict=verdict)
    _emit(record)
    return record


def _fuzz(label: str, fn, base: dict, *, skip: tuple[str, ...] = (), only: tuple[str, ...] | None = None,
          values=None, timeout: int = 60, expect: dict[str, str] | None = None) -> None:
    """Every parameter of ``fn`` (keyword-callable; ``base`` holds valid values of the required ones) at every hostile
    value, the others as in ``base``."""
    import inspect

    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return
    for pname, param in params.items():
        if param.kind in (param.VAR_POSITIONAL, param.VAR_KEYWORD) or pname in skip or pname == "self":
            continue
        if only is not None and pname not in only:
            continue
        for vlabel, value in values or _hostile_values():
            how = (expect or {}).get(pname) or _expectation(param.annotation, param.default, vlabel)
            if param.kind is param.POSITIONAL_ONLY:
                continue
            api3(f"{label}({pname}={vlabel})", lambda pname=pname, value=value: fn(**{**base, pname: value}),
                 expect=how, param=pname, timeout=timeout)


def probe_api3() -> None:
    """Every public name of ``biped.__all__`` and the subpackages' ``__all__`` that rounds 3-4 left out (README's lists),
    each parameter at None, a string, a dict, NaN, inf, -1, 0, 1e308, an array of the wrong shape and dtype, a NumPy
    scalar, a bool and a 400-digit integer."""
    import threading

    import numpy as np

    import biped
    import biped.evaluate as evaluate
    import biped.optimize as optimize
    import biped.report as report
    import biped.viewer as viewer
    from biped.control.gains import load_gains
    from biped.experiments.robustness import Grid
    from biped.sim.config import SimConfig

    p0 = load_gains("p0")
    vector = p0.to_vector()
    # the value classes' constructors, every field (round 3 probed a few fields each)
    for cls in (biped.FitnessConfig, biped.LearnConfig, biped.InitialCondition, biped.RobotSpec, biped.ControllerConfig,
                Grid):
        law_numbers = {k for keys in LAW_NUMBERS.values() for k in keys}
        skip = tuple(law_numbers) if cls is biped.ControllerConfig else ()
        _fuzz(cls.__name__, cls, {}, skip=skip, timeout=30)
    _fuzz("Gains.from_vector", biped.Gains.from_vector, {"vector": vector})
    _fuzz("Gains.from_mapping", biped.Gains.from_mapping, {"mapping": p0.to_dict()})
    _fuzz("Gains.save", p0.save, {"path": TMP / "g3.json"})
    for cls in (biped.ControllerConfig, biped.FitnessConfig, biped.InitialCondition, biped.LearnConfig, biped.RobotSpec):
        _fuzz(f"{cls.__name__}.from_mapping", cls.from_mapping, {"mapping": {}})
    _fuzz("FitnessConfig().x_max", biped.FitnessConfig().x_max, {"duration": 5.5})
    _fuzz("FitnessConfig().e_max", biped.FitnessConfig().e_max, {"duration": 5.5})
    scaling = biped.Scaling.around(p0, 0.25)
    _fuzz("Scaling", biped.Scaling, {"unit": np.ones(13)})
    _fuzz("Scaling.around", biped.Scaling.around, {"start": p0, "scale": 0.25}, only=("names",))
    _fuzz("Scaling.to_scaled", scaling.to_scaled, {"x": vector})
    _fuzz("Scaling.to_gains_vector", scaling.to_gains_vector, {"z": np.zeros(13)})
    from biped.sim.config import EpisodeConfig

    short = SimConfig(episode=EpisodeConfig(duration=0.5))
    objective = biped.GaitObjective(sim=short)
    _fuzz("GaitObjective", biped.GaitObjective, {"sim": short}, skip=("weights",))
    _fuzz("GaitObjective().configure", objective.configure, {"vector": vector})
    _fuzz("GaitObjective().episode", objective.episode, {"vector": vector, "index": 0})
    _fuzz("GaitObjective().combine", objective.combine, {"results": [objective.episode(vector, 0)]})
    # simulate, analyze, robustness, learn: every keyword (round 3 probed one or two values of each)
    _fuzz("simulate", biped.simulate, {"gains": p0, "duration": 0.3}, timeout=30)
    traj = biped.simulate(p0, duration=1.0)
    _fuzz("fitness", biped.fitness, {"traj": traj})
    _fuzz("Trajectory.save", traj.save, {"path": TMP / "t3.npz"})
    traj.save(TMP / "t3.npz")
    _fuzz("Trajectory.load", biped.Trajectory.load, {"path": TMP / "t3.npz"})
    fields = {f.name: getattr(traj, f.name) for f in dataclasses.fields(traj) if f.init}
    _fuzz("Trajectory", biped.Trajectory, fields, only=("time", "torso_pitch", "thigh", "support", "summary"))
    state = traj.final_state
    if isinstance(state, biped.SimState):
        _fuzz("SimState.replace", state.replace, {}, skip=("changes",))
        for key in ("time", "qpos", "qvel"):
            for vlabel, value in _hostile_values():
                api3(f"SimState.replace({key}={vlabel})", lambda key=key, value=value: state.replace(**{key: value}),
                     expect="any" if vlabel in ("np_scalar", "0", "-1") and key == "time" else "error", param=key)
            for vlabel, value in _hostile_values():
                api3(f"simulate(p0, start=final_state.replace({key}={vlabel}))",
                     lambda key=key, value=value: biped.simulate(p0, duration=0.3, start=state.replace(**{key: value})),
                     expect="any" if vlabel in ("np_scalar", "0", "-1") and key == "time" else "error", param=key)
        model = biped.build_model()
        import mujoco

        _fuzz("SimState.apply", state.apply, {"model": model, "data": mujoco.MjData(model)})
    for key in ("spec",):
        _fuzz("build_model", biped.build_model, {}, only=(key,))
        _fuzz("mjcf", biped.mjcf, {}, only=(key,))
    controller = biped.Controller(p0)
    _fuzz("Controller.reset", controller.reset, {})
    _fuzz("Controller.restore", controller.restore, {"snapshot": controller.snapshot()})
    _fuzz("Controller.step", controller.step, {"m": None}, only=("m",))
    _fuzz("analyze", biped.analyze, {"gains": "walker", "duration": 3.0}, timeout=60)
    analysis = biped.analyze("walker", duration=5.0)
    _fuzz("CycleAnalysis.cycle_mean", analysis.cycle_mean, {"per_step": [0.5, 0.5, 0.5]})
    empty = {k: () for k in _grid_axes()}
    small = Grid(**{**empty, "slopes": (0.0, 1.0)})
    _fuzz("robustness", biped.robustness, {"gains": p0, "duration": 0.5, "grid": small, "executor": "serial"}, timeout=60)
    result = biped.robustness(p0, duration=0.5, grid=small, executor="serial")
    _fuzz("RobustnessResult.survived", result.survived, {"kind": "slope"})
    learn_config = biped.LearnConfig(max_evals=2, executor="serial")
    _fuzz("learn", biped.learn, {"config": learn_config, "sim": short}, timeout=60)
    folders = iter(range(10**6))
    _fuzz("learn_in_folder", lambda **kw: biped.learn_in_folder(**{"out": TMP / f"lf{next(folders)}", **kw}),
          {"config": learn_config, "sim": short, "render": False}, timeout=60)
    for pname in ("out", "resume", "render", "progress", "on_start", "start"):
        for vlabel, value in _hostile_values():
            sig = __import__("inspect").signature(biped.learn_in_folder).parameters[pname]
            api3(f"learn_in_folder({pname}={vlabel})",
                 lambda pname=pname, value=value: biped.learn_in_folder(
                     **{"out": TMP / f"lf{next(folders)}", "config": learn_config, "sim": short, "render": False,
                        pname: value}), expect=_expectation(sig.annotation, sig.default, vlabel), param=pname, timeout=60)
    # the evaluators
    _fuzz("make_evaluator", evaluate.make_evaluator, {"kind": "serial", "fn": abs}, skip=("address",))
    _fuzz("SerialEvaluator", evaluate.SerialEvaluator, {"fn": abs})
    _fuzz("ProcessEvaluator", lambda **kw: _closed(evaluate.ProcessEvaluator(**kw)), {"fn": abs}, timeout=60)
    with evaluate.SerialEvaluator(abs) as serial:
        _fuzz("SerialEvaluator(abs).map", serial.map, {"items": [1.0]})
    with evaluate.ProcessEvaluator(abs, workers=1) as pool:
        _fuzz("ProcessEvaluator(abs).map", pool.map, {"items": [1.0]}, timeout=60)
    # the optimizers' public front
    x0 = np.zeros(3)
    _fuzz("make_optimizer", optimize.make_optimizer, {"method": "powell", "x0": x0, "max_evals": 10})
    _fuzz("minimize", optimize.minimize, {"fun": lambda x: float(np.sum(np.square(x - 1))), "x0": x0, "method": "powell",
                                          "max_evals": 20}, timeout=60)
    _fuzz("best_so_far", optimize.best_so_far, {"history": [1.0, 0.5]})
    _fuzz("register", optimize.register, {"method": optimize.METHODS["powell"]}, only=("method",))
    def tell(**kw):  # a fresh optimiser each time: CMA-ES takes one tell per ask
        opt = optimize.make_optimizer("cma", x0, max_evals=20, seed=0)
        points = opt.ask()
        return opt.tell(**{"points": points, "values": [1.0] * len(points), **kw})

    for pname in ("points", "values", "records"):
        for vlabel, value in _hostile_values():
            api3(f"Optimizer.tell({pname}={vlabel})", lambda pname=pname, value=value: tell(**{pname: value}),
                 expect="any" if pname == "records" and vlabel == "None" else "error", param=pname)
    _fuzz("run", lambda **kw: optimize.run(**{"optimizer": optimize.make_optimizer("random", x0, max_evals=5), **kw}),
          {"evaluate": lambda xs: [float(np.sum(x ** 2)) for x in xs], "max_evals": 5})
    # the report
    run = TMP / "api3_run"
    biped.learn_in_folder(run, learn_config, sim=short, render=False)
    _fuzz("read_folder", report.read_folder, {"folder": run})
    _fuzz("write_report", report.write_report, {"folder": run})
    _fuzz("render", report.render, {"run": report.read_folder(run)})
    # the viewer: a refusal comes before the browser or the server (a set stop event ends an accepted view at once)
    stop = threading.Event()
    stop.set()
    few = [v for v in _hostile_values() if v[0] in ("None", "str", "dict", "nan", "inf", "-1", "wrong_shape", "bool")]
    _fuzz("view", viewer.view, {"stop": stop}, skip=("stop", "on_ready", "connected", "verbose"), values=few, timeout=60)
    # a screenshot that is taken costs a browser (a minute on a loaded machine): only what must be refused first
    _fuzz("screenshot", viewer.screenshot, {"png": TMP / "api3.png"}, only=("sim", "size"),
          values=[v for v in few if v[0] != "None"], timeout=120)


def _closed(evaluator):
    with evaluator:
        evaluator.map([1.0])
    return evaluator


#: Round 5's values of every flag: empty, wrong-typed, negative, NaN, huge (a float and a 20-digit integer).
RARE_VALUES = ("", "abc", "-1", "nan", "1e308", "99999999999999999999")


def _rare_args(command: str, option: str) -> list:
    """:func:`_rare_base` without ``option`` (and its value): argparse keeps an option's last value."""
    base, out, skip = _rare_base(command), [], False
    for arg in base:
        if skip:
            skip = False
            continue
        if str(arg).startswith(option + "="):
            continue
        if str(arg) == option:
            skip = str(arg) not in ("--json", "--quiet", "--no-render")
            continue
        out.append(arg)
    return out


def _rare_base(command: str) -> list:
    """Arguments that make ``command`` cheap (about a second) when a probed value is taken."""
    config = TMP / "rare_short.toml"
    if not config.exists():
        config.write_text("[episode]\nduration = 0.5\n")
    fresh = TMP / f"rare_out{len(RESULTS)}"
    return {"model": ["--json"], "walk": ["--duration", "0.3", "--json"],
            "learn": ["--config", config, "--max-evals", "1", "--executor", "serial", "--quiet", "--no-render", "--out", fresh],
            "sweep": ["--config", config, "--weights-list", "1,1,1,1", "--max-evals", "1", "--executor", "serial", "--quiet",
                      "--no-render", "--out", fresh],
            "compare": ["--config", config, "--optimizers", "powell", "--seeds", "1", "--max-evals", "1", "--executor", "serial",
                        "--quiet", "--out", fresh],
            "figure": ["fig3", "--out", TMP / f"rare{len(RESULTS)}.png"], "analyze": ["--duration", "3", "--json"],
            "robustness": [*[f"{a}=none" for a in ROB_AXES], "--executor", "serial", "--duration", "0.3"],
            "report": [], "view": ["--screenshot", TMP / "rare.png"]}[command]


def _rare_expect(command: str, option: str, kind: str, value: str) -> str:
    """'error' where the value must be refused, 'any' where it may be taken (then it must run cleanly)."""
    if value == "" and kind == "list":
        return "any"  # the empty list, as "none" (round 4: judged fine)
    if value in ("", "abc", "nan"):
        if kind == "path_out":
            return "error" if value == "" else "any"
        if kind == "text" and value == "nan":
            return "any"
        if option in ("--host",) and value == "abc":
            return "any"
        return "error"
    if kind in ("int", "positive_int") and value == "1e308":
        return "error"
    if kind == "positive_int" and value == "-1":
        return "error"
    return "any"


def _rare_kind(action) -> str:
    name = getattr(action.type, "__name__", "")
    if action.nargs == 0:
        return "flag"
    if name in ("int",):
        return "int"
    if name == "_positive_int":
        return "positive_int"
    if name.endswith("_list"):
        return "list"
    if name:
        return "number"
    if action.dest in ("out",) or action.option_strings[-1:] == ["--screenshot"]:
        return "path_out"
    return "text"


def probe_rare() -> None:
    """Every flag of every command, the least probed first (at s14: sweep 24, compare 25, figure 31, analyze 66, view 100,
    report 132, learn 268, robustness 311, walk 638, model 2219 probes)
    at empty, wrong-typed, negative, NaN and huge values, given twice, and flags that contradict each other."""
    import argparse

    from biped.cli import build_parser

    sub = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)][0]

    def cli(*args, **kwargs):  # the working folder emptied after each probe: --out=abc writes abc/ there, and
        record = globals()["cli"](*args, **kwargs)  # --gains=abc then read abc/best.json (accepted, rightly)
        for left in (TMP / "cwd").iterdir():
            shutil.rmtree(left) if left.is_dir() else left.unlink()
        return record

    run = TMP / "rare_run"
    cli("learn", "--max-evals", "2", "--executor", "serial", "--no-render", "--quiet", "--out", run, expect="ok", timeout=120)
    order = ("sweep", "compare", "figure", "analyze", "view", "report", "learn", "robustness", "walk", "model")  # s14: fewest first
    for command in order:
        parser = sub.choices[command]
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction) or not action.option_strings:
                continue
            option, kind = action.option_strings[-1], _rare_kind(action)
            positional = [run] if command == "report" else []
            if command == "view" and option in ("--screenshot", "--host", "--verbose"):
                continue  # view's file arguments: round 4's outputs section; --host: round 3 (a screenshot serves on none)
            if kind == "flag":
                cli(command, *positional, f"{option}=1", *_rare_args(command, option), timeout=60)  # a switch takes no value
                if command != "view":  # a view taken is a browser's screenshot: a minute or two on this machine
                    cli(command, *positional, option, option, *_rare_args(command, option), expect="any", timeout=120)
                continue
            values = RARE_VALUES if command != "view" else ("", "abc", "nan", "1e308")
            for value in values:
                if action.choices is not None and value not in action.choices:
                    expect = "error"
                else:
                    expect = _rare_expect(command, option, kind, value)
                if command == "view" and expect != "error":
                    continue  # only what must be refused before the browser (see above)
                if kind == "path_out" and value == "nan":
                    continue  # a folder named nan: "wrote nan/" reads as a NaN to the probe's check
                cli(command, *positional, f"{option}={value}", *_rare_args(command, option), expect=expect, timeout=120)
            # the flag twice: argparse keeps the last (an append flag keeps both)
            twice = {"int": ("1", "2"), "positive_int": ("1", "2"), "number": ("1", "2")}.get(kind)
            if twice is not None and command not in ("view",):
                cli(command, *positional, option, twice[0], option, twice[1], *_rare_args(command, option), expect="any", timeout=120)
    # flags that contradict each other, or that only mean something with another one
    config = TMP / "rare_short.toml"
    contradictions = [
        (["walk", "--no-animation", "--duration", "0.3"], "error"), (["walk", "--video", "--duration", "0.3"], "error"),
        (["walk", "--video", "--no-animation", "--duration", "0.3", "--out", TMP / "rare_w1"], "any"),
        (["walk", "--speed", "0.6", "--push", "1,5", "--duration", "2", "--json"], "any"),
        (["walk", "--mjcf"], "error"),
        (["model", "--mjcf", "--json"], "error"), (["model", "--config", config, "--mjcf"], "any"),
        (["learn", "--resume", run, "--out", TMP / "rare_other"], "error"),
        (["learn", "--resume", run, "--experiment", "robust", "--quiet", "--no-render"], "error"),
        (["learn", "--resume", run, "--config", config, "--quiet", "--no-render"], "error"),
        (["learn", "--resume", run, "--seed", "3", "--quiet", "--no-render"], "error"),
        (["learn", "--resume", run, "--weights", "1,1,1,1", "--quiet", "--no-render"], "error"),
        (["learn", "--resume", run, "--optimizer", "cma", "--quiet", "--no-render"], "error"),
        (["learn", "--resume", run, "--start", "walker", "--quiet", "--no-render"], "error"),
        (["learn", "--address", "127.0.0.1:1", "--executor", "serial", "--max-evals", "1", "--quiet", "--no-render",
          "--config", config, "--out", TMP / "rare_l1"], "error"),
        (["learn", "--experiment", "robust", "--config", config, "--max-evals", "1", "--executor", "serial", "--quiet",
          "--no-render", "--out", TMP / "rare_l2"], "any"),
        (["sweep", "--address", "127.0.0.1:1", "--executor", "serial", *_rare_base("sweep")[2:]], "error"),
        (["sweep", "--weights-list", "1,1,1,1;1,1,1,1", *_rare_base("sweep")[4:], "--config", config], "any"),
        (["compare", "--address", "127.0.0.1:1", *_rare_base("compare")], "error"),
        (["analyze", "--design-step-feedback", run / "best.json", "--step-feedback-params", "none", "--duration", "3"], "error"),
        (["analyze", "--gains", "p0", "--speed", "0.6", "--duration", "3"], "error"),
        (["analyze", "--tolerance", "0", "--duration", "3"], "error"), (["analyze", "--tolerance", "-1", "--duration", "3"], "error"),
        (["view", "--replay", TMP / "rare_w1" / "trajectory.npz", "--gains", "robust", "--screenshot", TMP / "rare_v.png"], "error"),
        (["view", "--replay", TMP / "rare_w1" / "trajectory.npz", "--speed", "0.6", "--screenshot", TMP / "rare_v.png"], "error"),
        (["view", "--replay", TMP / "rare_w1" / "trajectory.npz", "--rough", "0.01", "--screenshot", TMP / "rare_v.png"], "error"),
        (["report", run, "--top", "1000000000"], "any"),
        (["figure", "fig3", "--from", run, "--out", TMP / "rare_f3.png"], "any"),
    ]
    for args, expect in contradictions:
        cli(*args, expect=expect, timeout=120)
    for args, expect in (
            (["--mfpt-only", "--sample", "5"], "error"), (["--sample", "2", "--slopes", "1"], "error"),
            (["--speed", "0.6", "--speeds", "0.5,0.7"], "error"), (["--mfpt-seeds", "3"], "error"),
            (["--mfpt-duration", "5"], "error"), (["--mfpt-warmup", "3"], "error"), (["--push-step", "3"], "error"),
            (["--rough-seeds", "1,2"], "error"), (["--sample-seed", "3"], "error"), (["--push-phases", "0.5"], "error"),
            (["--mfpt", "0.01", "--mfpt-warmup", "1000"], "error"), (["--workers", "4"], "any")):
        rob(*args, expect=expect, timeout=120)


#: Round 4's sections (s13), by their --only name.
NEW_SECTIONS = {"laws": probe_laws, "terrain": probe_terrain, "inputs": probe_inputs, "envs": probe_envs,
                "outputs": probe_outputs, "robustness": probe_robustness_flags, "api2": probe_api2,
                # round 5 (s14)
                "interrupt": probe_interrupt, "api3": probe_api3, "rare": probe_rare}
SECTIONS = ("cli", "config", "files", "api", "learn", *NEW_SECTIONS)


def main() -> None:
    global SHOW_ALL
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=SECTIONS, action="append")
    parser.add_argument("--failures", action="store_true", help="print only the probes that failed")
    parser.add_argument("--walk-ranges", action="store_true", help="also walk every sim key at -1, 0, 1e6, -1e6, 1e308")
    args = parser.parse_args()
    SHOW_ALL = not args.failures
    os.environ.setdefault("MPLBACKEND", "Agg")
    only = set(args.only or SECTIONS)
    cwd = TMP / "cwd"  # a probe that writes into the working folder (--out "") writes here, and is seen
    cwd.mkdir()
    os.chdir(cwd)
    try:
        if "cli" in only:
            probe_cli()
        if "config" in only:
            probe_config(args.walk_ranges)
        if "files" in only:
            run = TMP / "run"
            cli("learn", "--max-evals", "2", "--executor", "serial", "--no-render", "--quiet", "--out", run, expect="ok",
                timeout=120)
            probe_files(run if (run / "journal.sqlite").exists() else None)
        if "api" in only:
            probe_api()
        if "learn" in only:
            probe_learn()
        for name, section in NEW_SECTIONS.items():
            if name in only:
                section()
    finally:
        counts: dict[str, int] = {}
        for r in RESULTS:
            counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
        print(json.dumps({"summary": True, "probes": len(RESULTS), "verdicts": counts}), flush=True)
        shutil.rmtree(TMP, ignore_errors=True)


if __name__ == "__main__":
    main()
