"""The ``biped`` command line: thin wrappers over the Python API.

Every user error (bad option, bad file, bad value) ends with one line on
stderr, ``biped <command>: error: <what and how to fix>``, and exit code 2;
never a traceback.

Exit codes: 0 done, 2 a user error, 130 Ctrl-C (SIGINT), 143 ``kill``
(SIGTERM, what ``timeout``, systemd, docker and Slurm send).  Both signals
stop the command the same way: whatever was already written is flushed to
disk, worker processes are stopped, and one line on stderr says so.  That
holds from the first line :func:`main` runs (``import biped.cli`` loads
neither MuJoCo nor numba, so only the interpreter's own start-up comes
before) to the process's end: once a command has its exit status, a signal
ends the process with that status (:func:`_exit_process`).
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import os
import re
import signal
import sys
import time
from pathlib import Path
from typing import Any, NoReturn, Sequence

from biped.errors import BipedError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors, and values that start with a negative number."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse takes "-3" and "-0.5" for values but "-3,3" and "-0.03,0.015" (a list of slopes, of floor
        # steps) for an unknown option, and said "--slopes: expected one argument".  No option of ours starts
        # with "-" and a digit, so a token that does is a value.
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message: str):  # noqa: D401 - argparse's signature
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")

    def parse_args(self, args=None, namespace=None):  # noqa: D401 - argparse's signature
        """argparse's, but an unknown option is the subcommand's error, with the nearest known ones."""
        namespace, extras = self.parse_known_args(args, namespace)
        if extras:
            parser = self
            actions = [a for a in self._actions if isinstance(a, argparse._SubParsersAction)]
            command = getattr(namespace, "command", None)
            if actions and command in actions[0].choices:
                parser = actions[0].choices[command]
            known = [o[2:] for a in parser._actions for o in a.option_strings if o.startswith("--")]
            hints = []
            for extra in extras:
                if extra.startswith("--"):  # compared without the dashes, which every option shares
                    hints += difflib.get_close_matches(extra[2:].split("=", 1)[0], known, n=2, cutoff=0.7)
            hint = f"; did you mean {' or '.join('--' + h for h in dict.fromkeys(hints))}?" if hints else ""
            parser.error(f"unrecognized arguments: {' '.join(extras)}{hint}")
        return namespace


def _floats(text: str, n: int, what: str) -> tuple[float, ...]:
    parts = [p for p in text.replace(" ", "").split(",") if p]
    if len(parts) != n:
        raise argparse.ArgumentTypeError(f"{what} needs {n} comma-separated numbers, got {text!r}")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} needs numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{what} needs finite numbers, got {text!r}")
    return values


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def _float_list(text: str) -> tuple[float, ...]:
    """A comma-separated list of finite numbers; "none" (or nothing) is the empty list."""
    if text.strip().lower() in ("", "none"):
        return ()
    values = []
    for part in text.replace(" ", "").split(","):
        if not part:
            continue
        try:
            value = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(f"needs comma-separated numbers, got {part!r} in {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"needs finite numbers, got {part!r}")
        values.append(value)
    return tuple(values)


def _weights(text: str) -> tuple[float, ...]:
    weights = _floats(text, 4, "--weights")
    if not any(weights):  # F_t would be 0 for every gait: the optimizer "converges" at once, on nothing
        raise argparse.ArgumentTypeError(
            f"--weights {text!r} are all zero, so every gait scores F_t = 0; give at least one non-zero weight"
        )
    return weights


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid integer {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def _push(text: str) -> tuple[float, float]:
    return _floats(text, 2, "--push T,IMPULSE")


def _floor_steps(text: str) -> tuple[tuple[float, float], ...]:
    """``X,DZ`` pairs, comma-separated (``1.5,-0.03`` or ``1.5,-0.03,3,0.015``)."""
    values = _float_list(text)
    if not values or len(values) % 2 or not all(text.replace(" ", "").split(",")):  # "1,,0.01": a number left out
        raise argparse.ArgumentTypeError(f"--floor-step needs X,DZ pairs in m (from X on the floor is DZ higher), got {text!r}")
    return tuple(zip(values[::2], values[1::2]))


def _rough(text: str) -> tuple[float, int]:
    """``H`` or ``H,SEED``: rough ground of heights uniform in +-H m, seed SEED (default 0)."""
    parts = text.replace(" ", "").split(",")
    if len(parts) not in (1, 2) or not all(parts):  # "0.01," or ",3": a part left out is not a default
        raise argparse.ArgumentTypeError(f"--rough needs H or H,SEED (m, an integer >= 0), got {text!r}")
    height = _finite_float(parts[0])
    try:
        seed = int(parts[1]) if len(parts) == 2 else 0
    except ValueError:
        raise argparse.ArgumentTypeError(f"--rough's SEED must be an integer >= 0, got {parts[1]!r}") from None
    return height, seed


def _int_list(text: str) -> tuple[int, ...]:
    """A comma-separated list of integers; "none" (or nothing) is the empty list."""
    if text.strip().lower() in ("", "none"):
        return ()
    try:
        return tuple(int(part) for part in text.replace(" ", "").split(",") if part)
    except ValueError:
        raise argparse.ArgumentTypeError(f"needs comma-separated integers, got {text!r}") from None


_FLOOR_STEP_HELP = ("a floor step: from X m on the floor is DZ m higher (negative: down; X >= 0.15 m, DZ within +-0.2 m); "
                    "X,DZ pairs, comma-separated or the flag repeated, over the config's [terrain]")
_ROUGH_HELP = "rough ground from 0.2 m on: heights uniform in +-H m (<= 0.1), changing every 0.1 m, seed SEED (default 0)"


def _with_terrain(sim, floor_steps, rough):
    """``sim`` with the command line's --floor-step edges added to its [terrain] and --rough set (None: as it is)."""
    import dataclasses

    if not floor_steps and rough is None:
        return sim
    terrain = sim.terrain
    try:
        for steps in floor_steps or ():
            for x, dz in steps:
                terrain = terrain.with_step(x, dz)
        if rough is not None:
            terrain = dataclasses.replace(terrain, rough_height=rough[0], rough_seed=rough[1])
    except BipedError as exc:
        flag = "--rough" if rough is not None and "rough" in str(exc) else "--floor-step"
        raise BipedError(f"{flag}: {exc}") from None
    return dataclasses.replace(sim, terrain=terrain)


def _speed(text: str) -> str:
    """A commanded speed or schedule (biped.control.command.parse_speed), kept as its text."""
    from biped.control.command import parse_speed

    try:
        parse_speed(text)
    except BipedError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def _speed_value(text: str) -> str:
    """One commanded speed (m/s), no schedule."""
    text = _speed(text)
    if "," in text or "@" in text:
        raise argparse.ArgumentTypeError(f"takes one speed in m/s (the limit cycle of one gait), got the schedule {text!r}")
    return text


def _speed_list(text: str) -> tuple[float, ...]:
    """Commanded speeds, comma-separated (m/s), each as parse_speed checks it."""
    from biped.control.command import parse_speed

    speeds = []
    for part in (p.strip() for p in text.split(",")):
        try:
            speeds.append(parse_speed(part)[0][1])
        except BipedError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return tuple(speeds)


#: analyze --speed: the command starts at its value (no launch ramp).
_MAX_START = 1.5  # m/s, biped.control.command.MAX_SPEED
_SPEED_ANALYSIS = ("the limit cycle of the gait the gain schedule ([controller] speed_anchors, e.g. cruise's) gives at "
                   "this commanded speed (m/s), with the speed "
                   "tracking off: a return map's state has no room for the tracking's integral, which trims kpo by a "
                   "constant in a steady walk")
_SPEED_HELP = ('commanded speed in m/s, or a schedule "V1@T1,V2@T2,..." (V m/s from T s on), e.g. 0.5,0.8@15; '
               "the gain set's speed schedule and tracking follow it ([controller] speed)")


def _with_speed(sim, speed: str | None):
    """``sim`` with ``[controller] speed`` set to ``speed`` (None: as it is)."""
    import dataclasses

    if speed is None:
        return sim
    return dataclasses.replace(sim, controller=dataclasses.replace(sim.controller, speed=speed))


def format_speed_segments(summary: dict[str, Any]) -> str:
    """The commanded speed's segments of a walk summary, measured after settling against their command."""
    lines = [f"  commanded speed   {summary['speed_command']} m/s (each segment from 5 s after its start):"]
    for seg in summary["speed_segments"]:
        span = f"{seg['from_s']:.4g}-{seg['to_s']:.4g} s"
        if seg["measured_mps"] is None:
            lines.append(f"    {span:<12} command {seg['command_mps']:.3f} m/s  measured n/a (under 1 s after settling)")
        else:
            lines.append(f"    {span:<12} command {seg['command_mps']:.3f} m/s  measured {seg['measured_mps']:.3f} m/s"
                         f"  ({100 * seg['error']:+.1f} %)")  # fmt: skip
    return "\n".join(lines)


def _print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


def format_summary(summary: dict[str, Any], *, title: str | None = None) -> str:
    """A readable multi-line rendering of a walk summary."""
    cot = summary.get("cost_of_transport")
    lines = [title] if title else []
    fell = summary["fell"]
    status = f"fell at {summary['balance_time_s']:.3f} s ({summary['fall_reason']})" if fell else "walked the whole episode"
    rows = [
        ("result", status),
        ("steps", f"{summary['steps']}"),
        ("distance", f"{summary['distance_m']:.3f} m"),
        ("balance time T_b", f"{summary['balance_time_s']:.3f} s of {summary['duration_s']:.3f} s"),
        ("energy (eq. 9)", f"{summary['energy_J']:.1f} J"),
        ("cost of transport", "n/a (no distance)" if cot is None else f"{cot:.3f}"),
        ("mean speed", f"{summary['mean_speed_mps']:.3f} m/s"),
    ]
    if "mean_abs_torso_pitch_rad" in summary:
        rows.append(("torso pitch", f"{summary['mean_abs_torso_pitch_rad']:.3f} rad mean |lean| from upright"))
    for key, label, of in (
        ("foot_flat_fraction", "support foot flat", "of stance"),
        ("saturated_fraction", "torque clipped", "of the time (motor limit or tipping bound)"),
    ):
        if key in summary:
            rows.append((label, f"{100 * summary[key]:.0f} % {of}"))
    if "joints_out_of_range" in summary:
        out = summary["joints_out_of_range"]
        rows.append(("joints out of range", ", ".join(out) if out else "none"))
    width = max(len(r[0]) for r in rows)
    lines += [f"  {label:<{width}}  {value}" for label, value in rows]
    return "\n".join(lines)


def format_terrain(terrain: dict[str, Any]) -> str:
    """The walk's ground, one line (a Trajectory's ``info["terrain"]``)."""
    parts = [f"floor steps {', '.join(f'{dz:+g} m at {x:g} m' for x, dz in terrain['floor_steps'])}"] if terrain["floor_steps"] else []
    if terrain["rough_height"]:
        parts.append(f"rough +-{terrain['rough_height']:g} m (seed {terrain['rough_seed']}, {terrain['rough_length']:g} m pieces "
                     f"from {terrain['rough_start']:g} m)")  # fmt: skip
    return f"  {'ground':<19}  {'; '.join(parts)}"  # aligned with format_summary's rows


# --- commands -----------------------------------------------------------------


def _config(path: str | None, *, experiment: str | None = None, gains: str | None = None):
    """The :class:`~biped.experiments.config.ExperimentConfig` of ``--config`` (or ``--experiment``), every table validated.

    With ``gains``, a gain set carrying settings (its robot, controller,
    initial condition) sets them first, and the config changes only the keys it names.
    """
    from biped.control.gains import load_gain_set
    from biped.experiments.config import ExperimentConfig

    gain_set = load_gain_set(gains) if gains is not None and gains != "auto" else None
    base = gain_set.settings if gain_set is not None else None
    if experiment is not None:
        if path is not None:
            raise BipedError("give either --experiment or --config, not both (an experiment is a shipped config)")
        from biped.experiments.registry import experiment as shipped

        path = shipped(experiment).path()
    config = ExperimentConfig.load(path, base=base, base_source=gain_set.source if gain_set is not None else None)
    config.learn_config(source=f"[learn] of {config.source}")  # a bad [learn] key is an error for every command
    return config


def _with_start_settings(experiment, learn_config, path: str | None, *, name: str | None = None):
    """The config again with the start gain set's settings under it, if the start carries any."""
    from biped.control.gains import load_gain_set

    if learn_config.start == "auto" or not load_gain_set(learn_config.start).settings:
        return experiment
    changed = _start_settings_changed(None if experiment.source == "defaults" else experiment.source, learn_config.start)
    if changed:
        print(f"biped learn: note: the config changes settings of the start {learn_config.start}: {'; '.join(changed)} "
              "(delete a key from the config to learn from the start's value)", file=sys.stderr)  # fmt: skip
    return _config(path, experiment=name, gains=learn_config.start)


def _start_settings_changed(path: str | None, start: str) -> list[str]:
    """``[table] key: start's -> config's`` for each setting the config file writes over a different value of the start.

    A learning that continues from a learned gain set usually means to keep its learned
    constants (a law's gain, the balance feedback's); a copy of the experiment that learned
    it still holds the values that run started from, which would quietly replace them.
    """
    from biped.control.gains import load_gain_set
    from biped.experiments.config import read_toml

    if path is None:
        return []
    written, settings = read_toml(path), load_gain_set(start).settings
    return [f"[{table}] {key} {settings[table][key]!r} -> {value!r}"
            for table, values in written.items() if table in settings and isinstance(values, dict)
            for key, value in values.items() if key in settings[table] and settings[table][key] != value]  # fmt: skip


def cmd_model(args: argparse.Namespace) -> int:
    from biped.robot.mjcf import mjcf

    sim = _config(args.config).sim
    if args.json:
        print(sim.robot.to_json())
    else:
        print(mjcf(sim.robot), end="")
    return 0


def cmd_walk(args: argparse.Namespace) -> int:
    import dataclasses

    from biped.control.gains import load_gains
    from biped.sim.limits import check_episode
    from biped.sim.simulate import simulate

    sim = _config(args.config, gains=args.gains).sim
    gains = load_gains(args.gains)
    episode = sim.episode
    changes = {}
    if args.duration is not None:
        check_episode(args.duration, control_period=sim.controller.control_period, timestep=sim.robot.timestep,
                      name="--duration")
        changes["duration"] = args.duration
    if args.slope is not None:
        changes["slope_deg"] = args.slope
    if args.push is not None:
        changes["push"] = args.push
    if changes:
        episode = dataclasses.replace(episode, **changes)
    sim = _with_speed(dataclasses.replace(sim, episode=episode), args.speed)  # checks the push and the robot too
    sim = _with_terrain(sim, args.floor_step, args.rough)
    _note_friction_cone("biped walk", sim.robot)
    if args.out is not None and not args.no_animation:
        from biped.viz.animation import check_gif_length  # matplotlib: only imported when drawing

        check_gif_length(sim.episode.duration, what="walk.gif")
    if args.video:
        if args.out is None:
            raise BipedError("--video writes walk.mp4 into the --out folder; give --out DIR")
        from biped.robot import gl

        gl.backend()  # where no offscreen OpenGL works: one line and exit 2 before anything is simulated
    out = _out_folder(args.out)
    _write_inputs(out, args, gains, sim)
    traj = simulate(gains, **sim.simulate_kwargs())
    if out is not None:
        from biped.experiments.artifacts import write_walk

        try:
            write_walk(traj, out, spec=sim.robot, gif=not args.no_animation)
        except OSError as exc:  # a full disk, a read-only folder
            raise BipedError(
                f"cannot write the walk into {out}/: {exc.strerror or exc}; free space or give another --out"
            ) from None
    if args.json:
        _print_json(traj.summary)
    else:
        print(format_summary(traj.summary, title=f"biped walk --gains {args.gains}"))
        if "speed_segments" in traj.summary:
            print(format_speed_segments(traj.summary))
        if traj.info.get("terrain"):
            print(format_terrain(traj.info["terrain"]))
        print(_ticks_note(sim.episode.duration, sim.controller.control_period), end="")
        if out is not None:
            last = print if args.video else _finish  # the video comes after: not done yet
            last(f"  wrote {out}/ (trajectory.npz, summary.json, filmstrip.png" + ("" if args.no_animation else ", walk.gif")
                 + ", inputs.json)")
    if args.video:  # last: the walk's files and summary are kept if the rendering fails
        from biped.viz.animation import render_mujoco

        try:
            render_mujoco(traj, out / "walk.mp4", spec=sim.robot)
        except OSError as exc:
            raise BipedError(f"cannot write {out}/walk.mp4: {exc.strerror or exc}; free space or give another --out") from None
        if not args.json:
            _finish(f"  wrote {out}/walk.mp4 (MuJoCo's rendering, {gl.backend()})")
    _refuse_divergence(traj.summary, traj.info, gains, sim, kept=out, gains_source=args.gains)
    return 0


class _LearnProgress:
    """Progress of one learning on stderr: evaluations, best F_t and its criteria.

    On a terminal, a live bar (rich); elsewhere (a pipe, a log file, a CI job)
    whole plain lines, one per tenth of the budget and one at the end, never
    cut to a width.  Nothing is shown before the first evaluation, so a run
    refused at its start prints its one error line and no bar.
    """

    #: Lines printed on a non-terminal: one per this fraction of the budget.
    LINE_EVERY = 0.1

    def __init__(self, total: int, label: str, *, enabled: bool = True, stream=None):
        self.enabled = enabled
        self._total, self._label = total, label
        self._stream = stream if stream is not None else sys.stderr
        self._live = enabled and _is_terminal(self._stream)
        self._progress = None  # the rich bar, once the first evaluation is in
        self._task = None
        self._started = time.monotonic()
        self._next_line = 1  # the next tenth of the budget that prints a line
        self._pending: str | None = None  # the last status not yet printed as a line

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        if self._progress is not None:
            self._progress.stop()
        elif self._pending is not None and exc_type is None:  # the run's last state, as a whole line
            self._print(self._pending)

    def _bar(self):
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(bar_width=24),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("{task.fields[status]}"),
            console=Console(file=self._stream),
            transient=False,
        )
        self._task = progress.add_task(self._label, total=self._total, status="")
        progress.start()
        return progress

    def _print(self, line: str) -> None:
        print(line, file=self._stream, flush=True)
        self._pending = None

    def __call__(self, run) -> None:
        if not self.enabled:
            return
        f, s = run.record["fitness"], run.record["summary"]
        status = (
            f"best F_t {f['F_t']:.3f} (F_l {f['F_l']:.2f} F_b {f['F_b']:.2f} F_e {f['F_e']:.2f} F_c {f['F_c']:.2f}; "
            f"{s['steps']} steps, {'fell' if s['fell'] else 'walks'})"
        )
        if self._live:
            if self._progress is None:
                self._progress = self._bar()
            self._progress.update(self._task, completed=run.nfev, status=status)
            return
        line = f"{self._label} {run.nfev}/{self._total} ({time.monotonic() - self._started:.1f} s): {status}"
        tenth = math.floor(run.nfev / max(self._total * self.LINE_EVERY, 1e-12))
        if tenth >= self._next_line:
            self._next_line = tenth + 1
            self._print(line)
        else:
            self._pending = line


def _is_terminal(stream) -> bool:
    """True if ``stream`` is a terminal (a live bar can redraw there)."""
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def cmd_learn(args: argparse.Namespace) -> int:
    from biped.experiments.learn import learn_in_folder
    from biped.experiments.runfolder import CONFIG_NAME

    where = {"executor": args.executor, "workers": args.workers, "address": args.address}  # may change on resume
    if args.resume:
        clash = [opt for opt, value in (("--config", args.config), ("--experiment", args.experiment), ("--weights", args.weights), ("--start", args.start),
                                         ("--optimizer", args.optimizer), ("--max-evals", args.max_evals),
                                         ("--seed", args.seed), ("--out", args.out)) if value is not None]
        if clash:
            raise BipedError(f"--resume takes the run's own settings; drop {clash[0]} (only --executor, --workers, --address may change)")
        out = Path(args.resume)
        _check_folder(out, "--resume", must_exist=True, fix="give the folder of a learning run (biped learn --out DIR)")
        from biped.experiments.runfolder import RunFolder

        with RunFolder(out).lock():  # a folder in use says so, with its pid, rather than "holds no run" while it starts
            pass
        config_path = out / CONFIG_NAME
        if not config_path.is_file():
            raise BipedError(f"{out} holds no learning run to resume (no {CONFIG_NAME}); start one with --out {out}")
        experiment = _config(str(config_path))
        config = experiment.learn_config(source="the learn settings", **where)
    else:
        experiment = _config(args.config, experiment=args.experiment)
        flags = dict(weights=args.weights, start=args.start, optimizer=args.optimizer, max_evals=args.max_evals,
                     seed=args.seed, **where)  # fmt: skip
        config = experiment.learn_config(source="the learn settings", **flags)
        experiment = _with_start_settings(experiment, config, args.config, name=args.experiment)
        config = experiment.learn_config(source="the learn settings", **flags)
        out = Path(args.out or "runs/learn")
        _check_folder(out, "--out", must_exist=False, fix="give a folder (it is created if missing)")
    sim, fitness_config = experiment.sim, experiment.fitness
    _note_friction_cone("biped learn", sim.robot, sim.perturbations.frictions)

    def on_start(report) -> None:
        if not args.quiet:
            print(f"auto start: {report.describe()}", file=sys.stderr)

    label = f"learn {config.optimizer}"
    with _LearnProgress(config.max_evals, label, enabled=not args.quiet) as progress:
        result = learn_in_folder(
            out, config, sim=sim, fitness_config=fitness_config, resume=bool(args.resume), progress=progress,
            render=not args.no_render, on_start=on_start,
        )
    from biped.sim.gait import verdict

    f = result.best_record["fitness"]
    print(format_summary(result.best_record["summary"], title=f"best gains after {result.nfev} evaluations ({result.simulated} simulated now, {result.wall_s:.1f} s): F_t = {f['F_t']:.3f}"))
    from biped.criteria import PAPER_CRITERIA, weighted

    shown = dict.fromkeys([*PAPER_CRITERIA, *weighted(config.weights, fitness_config)])  # the paper's four, then any weighted
    print("  criteria           " + "".join(f" {key} {f[key]:.3f} " for key in shown).rstrip())
    print(f"  optimizer           {result.message}")
    what = verdict(result.best_record["summary"])
    if what == "stands":
        print("  warning: the best gait stands still instead of walking (F_b = 1 but hardly any distance); "
              "try another --start or weights that favour F_l")
    _finish(f"  wrote {out}/best.json (walk it: biped walk --gains {out}/best.json) and {_report(out)}")
    summary = result.best_record["summary"]
    if summary.get("fall_reason") == "diverged":  # after the run folder is complete: nothing is lost
        raise BipedError(f"the best candidate's simulation diverged at {summary['balance_time_s']:.3f} s, so the run learned "
                         f"no gait (it is kept in {out}/); biped walk --gains {out}/best.json says what diverged and "
                         "what to change")  # fmt: skip
    return 0


def _ticks_note(duration: float, period: float) -> str:
    """A line saying what was simulated when that differs from ``duration`` by more than 0.1 %, else "".

    (The paper's 5.5 s at 3 ms simulates 5.499 s: no line; 0.0075 s simulates 3 ticks, 0.009 s.)
    """
    from biped.sim.limits import episode_ticks, simulated_duration

    simulated = simulated_duration(duration, period)
    if abs(simulated - duration) <= 1e-3 * duration + 1e-12:
        return ""
    return (f"  simulated            {episode_ticks(duration, period)} control ticks of {period:g} s = {simulated:.6g} s "
            f"({duration:g} s is {duration / period:.4g} periods; the nearest whole number, halves up)\n")  # fmt: skip


def _write_inputs(out: Path | None, args: argparse.Namespace, gains, sim) -> None:
    """Writes ``out/inputs.json`` (:func:`biped.experiments.artifacts.inputs_document`): the command, the
    gains and every setting walked, before the walk, so a folder says what made it even if the walk fails."""
    if out is None:
        return
    import shlex

    from biped.experiments.artifacts import write_inputs

    try:
        write_inputs(out, command=shlex.join(["biped", *getattr(args, "argv", [args.command])]), gains=gains,
                     gains_source=str(args.gains), sim=sim)  # fmt: skip
    except OSError as exc:  # a full disk, a read-only folder: before anything is simulated
        raise BipedError(f"cannot write {out}/inputs.json: {exc.strerror or exc}; free space or give another --out") from None


def _report(out: Path) -> Path:
    """Writes ``out/report.html`` (biped report) and returns its path."""
    from biped.report import write_report

    return write_report(out)


def _refuse_divergence(summary: dict[str, Any], info: dict[str, Any], gains, sim, *, kept: Path | None = None,
                       gains_source: str | None = None) -> None:
    """A walk whose simulation diverged is an error (one line, exit 2), raised after its results are printed and written.

    A divergence is not a fall the robot took: the numbers stopped being numbers, so the
    walk says nothing about the gait.  Learning and the robustness grid still score such a
    candidate or case as a fall (``fall_reason == "diverged"``); a command that walks once
    says what diverged and what to change.  The line names the largest gain when the torques
    were not finite and that gain is beyond any the controller meant (|value| >= 1e6); when the
    state diverged, the ``[robot]`` values that differ from the robot of ``gains_source`` (the
    ``--gains`` the walk started from), since a config's robot value is the usual cause.
    """
    if summary.get("fall_reason") != "diverged":
        return
    what = info.get("divergence") or "MuJoCo warned of an unstable state"
    if info.get("divergence_kind") == "torques":
        name, value = max(gains.to_dict().items(), key=lambda item: abs(item[1]))
        culprit = f" (the largest gain is {name} = {value:g})" if abs(value) >= 1e6 else ""
        fix = f"a gain or [controller] value is too large for the arithmetic{culprit}; give values of a sane size"
    else:
        changed = _changed_robot_values(sim.robot, gains_source)
        values = f"the [robot] values you changed ({', '.join(changed)})" if changed else "a start, push or terrain value"
        fix = (f"{values} may be beyond what MuJoCo integrates at the {sim.robot.timestep:g} s step; check them, "
               "or take a smaller [robot] timestep")  # fmt: skip
    where = f"; what it simulated is in {kept}/" if kept is not None else ""
    raise BipedError(f"the simulation diverged: {what}{where}; {fix}")


def _note_friction_cone(prog: str, robot, frictions=None) -> None:
    """One ``note:`` line on stderr when a friction the command walks passes FRICTION_NOTE under the pyramidal cone."""
    from biped.robot.spec import FRICTION_NOTE

    top = max((robot.friction, *(frictions or ())))  # a [sampling] range switched off ("none") is None
    if robot.friction_cone == "pyramidal" and top > FRICTION_NOTE:
        print(f"{prog}: note: a friction of {top:g} under MuJoCo's pyramidal friction cone also softens the contact, "
              f"which changes the walk beyond about {FRICTION_NOTE:g}; [robot] friction_cone = \"elliptic\" changes the "
              "friction alone", file=sys.stderr)  # fmt: skip


def _changed_robot_values(robot, gains_source: str | None) -> list[str]:
    """``name = value`` of each field of ``robot`` that differs from the robot ``--gains`` (with no config) walks,
    or else from the default robot (a learned ``best.json`` carries the robot it was learned on)."""
    import dataclasses

    from biped.robot.spec import RobotSpec

    for base in (_config(None, gains=gains_source).sim.robot, RobotSpec()):  # a best.json carries its robot: then the default's
        changed = [f"{f.name} = {getattr(robot, f.name)!r}" for f in dataclasses.fields(robot)
                   if getattr(robot, f.name) != getattr(base, f.name)]  # fmt: skip
        if changed:
            return changed
    return []


def _out_folder(text: str | None) -> Path | None:
    """The ``--out`` folder, created if missing; None without ``--out``."""
    if text is None:
        return None
    out = Path(text)
    _prepare_out(out)
    return out


def _episode_duration(value: float | None, default: float, sim) -> float:
    """``--duration``, or ``default`` without it; one-line error for an episode biped.sim.limits refuses."""
    from biped.sim.limits import check_episode

    duration = default if value is None else value
    check_episode(duration, control_period=sim.controller.control_period, timestep=sim.robot.timestep, name="--duration")
    return duration


def _not_a_folder(path: Path) -> str | None:
    """What ``path`` is when it is not a folder, as the end of a message; None for a folder (or a link to one).

    "does not exist", "is a file, not a folder", "is a device, not a folder"
    (``/dev/null``), "is a named pipe ...", "is a socket ...", "is a symbolic
    link to nothing", "lies inside a file ...".
    """
    import stat

    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "is a symbolic link to nothing" if os.path.islink(path) else "does not exist"
    except NotADirectoryError:
        return "lies inside a file (a part of the path before its last name is not a folder)"
    except OSError as exc:
        return f"cannot be examined ({exc.strerror or exc})"
    if stat.S_ISDIR(mode):
        return None
    for test, what in ((stat.S_ISREG, "a file"), (stat.S_ISCHR, "a device"), (stat.S_ISBLK, "a device"),
                       (stat.S_ISFIFO, "a named pipe"), (stat.S_ISSOCK, "a socket")):  # fmt: skip
        if test(mode):
            return f"is {what}, not a folder"
    return "is not a folder"


def _check_folder(path: Path, label: str, *, must_exist: bool, fix: str) -> None:
    """One line if ``path`` (the user's ``label`` value) is not a folder (or, unless ``must_exist``, missing)."""
    problem = _not_a_folder(path)
    if problem is None or (problem == "does not exist" and not must_exist):
        return
    raise BipedError(f"{label} {path} {problem}; {fix}".lstrip())


def _prepare_out(out: Path, label: str = "--out") -> None:
    """Creates the output folder ``out``, or one line saying why it cannot be one."""
    _check_folder(out, label, must_exist=False, fix="give a folder (it is created if missing)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BipedError(f"cannot create folder {out}: {exc.strerror}") from None


def cmd_sweep(args: argparse.Namespace) -> int:
    from biped.experiments.sweep import (DEFAULT_WEIGHTS, MD_NAME, format_markdown, parse_weights_list, run_folder_name,
                                         run_sweep, weights_label)
    from biped.experiments.learn import check_variables_act

    experiment = _config(args.config)
    sim, fitness_config = experiment.sim, experiment.fitness
    weights_list = DEFAULT_WEIGHTS if args.weights_list is None else parse_weights_list(args.weights_list)
    flags = dict(start=args.start, optimizer=args.optimizer, max_evals=args.max_evals, seed=args.seed,
                 executor=args.executor, workers=args.workers, address=args.address)  # fmt: skip
    config = experiment.learn_config(source="the sweep settings", drop=("weights",), **flags)  # each run has its own W
    experiment = _with_start_settings(experiment, config, args.config)
    sim, fitness_config = experiment.sim, experiment.fitness
    check_variables_act(config, sim)  # before the folder is made
    out = Path(args.out or "runs/sweep")
    _prepare_out(out)

    def progress(index: int, total: int, weights, state: str):
        label = f"sweep {index}/{total} W={weights_label(weights)}"
        if state == "done":
            if not args.quiet:
                print(f"{label}: already learned in {out / run_folder_name(weights)}, skipped", file=sys.stderr)
            return None
        return _LearnProgress(config.max_evals, label + (" resumed" if state == "resume" else ""), enabled=not args.quiet)

    rows = run_sweep(out, weights_list, config, sim=sim, fitness_config=fitness_config, progress=progress,
                     render=not args.no_render)
    if args.json:
        _print_json(rows)
    else:
        print(format_markdown(rows, title=None), end="")
        print(f"wrote {out}/ (sweep.csv, {MD_NAME}, sweep.png, fig4.png, fig5.png as their W are present; a run folder per W) "
              f"and {_report(out)}")
    return 0


def cmd_figure(args: argparse.Namespace) -> int:
    from biped.experiments.figures import make_figure

    if args.source is not None:
        _check_folder(Path(args.source), "--from", must_exist=True, fix="give the folder a biped command wrote with --out")
    path = make_figure(args.name, source=args.source, out=args.out)
    print(f"wrote {path}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from biped.experiments.compare import DEFAULT_MAX_EVALS, DEFAULT_OPTIMIZERS, DEFAULT_SEEDS, parse_optimizers, run_compare
    from biped.experiments.comparison import MD_NAME, format_markdown
    from biped.experiments.learn import check_variables_act

    experiment = _config(args.config)
    sim, fitness_config = experiment.sim, experiment.fitness
    optimizers = DEFAULT_OPTIMIZERS if args.optimizers is None else parse_optimizers(args.optimizers)
    if experiment.learn.get("options"):
        raise BipedError(f"compare runs every optimizer with its default options; remove options from [learn] in {args.config}")
    config_max_evals = experiment.learn.get("max_evals", DEFAULT_MAX_EVALS)
    max_evals = args.max_evals if args.max_evals is not None else config_max_evals
    from biped.experiments.config import check_budget

    check_budget(max_evals, "--max-evals" if args.max_evals is not None else f"[learn] max_evals of {args.config}")
    flags = dict(start=args.start, weights=args.weights, executor=args.executor, workers=args.workers,
                 address=args.address)  # fmt: skip
    drop = ("optimizer", "seed", "options", "max_evals")  # the comparison sets these per run
    config = experiment.learn_config(source="the compare settings", drop=drop, **flags)
    experiment = _with_start_settings(experiment, config, args.config)
    sim, fitness_config = experiment.sim, experiment.fitness
    check_variables_act(config, sim)  # before the folder is made
    out = Path(args.out or "runs/compare")
    _prepare_out(out)

    def progress(index: int, total: int, optimizer: str, seed: int, state: str):
        label = f"compare {index}/{total} {optimizer} seed {seed}"
        if state == "done":
            if not args.quiet:
                print(f"{label}: already learned in {out / optimizer / f'seed_{seed}'}, skipped", file=sys.stderr)
            return None
        return _LearnProgress(max_evals, label + (" resumed" if state == "resume" else ""), enabled=not args.quiet)

    def on_start(seed: int, report) -> None:
        if not args.quiet:
            print(f"auto start seed {seed}: {report.describe()}", file=sys.stderr)

    comparison = run_compare(out, optimizers, seeds=args.seeds or DEFAULT_SEEDS, max_evals=max_evals, base_config=config,
                             sim=sim, fitness_config=fitness_config, progress=progress, on_start=on_start)
    if args.json:
        _print_json(comparison.table)
    else:
        print(format_markdown(comparison, title=None, duration=sim.episode.duration), end="")
        print(f"wrote {out}/ (compare.csv, {MD_NAME}, compare.json, compare.png, runs.csv; a run folder per optimizer and seed) "
              f"and {_report(out)}")
    return 0


def cmd_analyze(args: argparse.Namespace) -> int:
    from biped.experiments.cycle import ANALYSIS_NAME, FIGURE_NAMES, analyze, format_analysis, write_analysis
    from biped.experiments.cycle import DURATION as ANALYSIS_DURATION

    from biped.control.gains import load_gains

    sim = _config(args.config, gains=args.gains).sim
    if args.speed is not None:  # the gain schedule's gait at that speed: the tracking off (see _SPEED_ANALYSIS)
        import dataclasses

        if not sim.controller.speed_anchors:  # was analysed as it is, the command unread (research/hostile rare, s14)
            raise BipedError(f"--speed analyses a gain schedule's gait at that speed, with the tracking off; "
                             f"{args.gains} has no schedule ([controller] speed_anchors), so its cycle is the same at "
                             "every command: drop --speed, or walk the command with biped walk --speed")  # fmt: skip
        sim = dataclasses.replace(sim, controller=dataclasses.replace(sim.controller, speed=args.speed, speed_kp=0.0,
                                                                      speed_ki=0.0, speed_start=_MAX_START))  # fmt: skip
    gains = load_gains(args.gains)  # bad input fails before anything is written or simulated
    _note_friction_cone("biped analyze", sim.robot)
    duration = _episode_duration(args.duration, ANALYSIS_DURATION, sim)
    if args.design_step_feedback is not None:
        return _design_step_feedback(args, gains, sim, duration)
    if args.step_feedback_params is not None:
        raise BipedError("--step-feedback-params chooses what --design-step-feedback moves; give that too")
    out = _out_folder(args.out)
    _write_inputs(out, args, gains, sim)
    analysis = analyze(gains, duration=duration, sim=sim, **_tolerance(args))
    title = f"biped analyze --gains {args.gains}{'' if args.speed is None else f' --speed {args.speed}'} ({duration:g} s)"
    if out is not None:
        write_analysis(analysis, out, title=title)
    if args.json:
        _print_json(analysis.to_dict())
    else:
        print(format_analysis(analysis, title=title))
        if out is not None:
            _finish(f"  wrote {out}/ ({ANALYSIS_NAME}, {', '.join(FIGURE_NAMES)}, inputs.json)")
    if analysis.trajectory is not None:
        _refuse_divergence(analysis.summary, analysis.trajectory.info, gains, sim, kept=out, gains_source=args.gains)
    return 0


def _tolerance(args: argparse.Namespace) -> dict:
    """``biped analyze --tolerance T`` as the keyword analyze and the design take ({} without it: their default)."""
    if args.tolerance is None:
        return {}
    if args.tolerance <= 0:
        raise BipedError(f"--tolerance is a distance in scaled RMS units and must be > 0, got {args.tolerance:g}; the default is 1")
    return {"tolerance": args.tolerance}


def _design_step_feedback(args: argparse.Namespace, gains, sim, duration: float) -> int:
    """``biped analyze --design-step-feedback FILE.json``: the design's report, and the gain set with it."""
    from biped.experiments.step_feedback import PARAMS_DEFAULT, design_step_feedback, format_design, write_gain_set

    from biped.outputs import check_target

    from biped.inputs import check_examinable

    path = check_examinable(args.design_step_feedback, "--design-step-feedback")
    if path.suffix != ".json" or path.is_dir():
        raise BipedError(f"--design-step-feedback takes the gain set file to write, FILE.json, got {str(path)!r}")
    check_target(path)  # a symbolic link is refused before the design runs
    folder = path.parent
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() or any(p.is_file() for p in folder.parents) else "does not exist"
        raise BipedError(f"--design-step-feedback {path}: {folder} {what}; write the gain set into an existing folder")
    params = PARAMS_DEFAULT if args.step_feedback_params is None else tuple(
        name.strip() for name in args.step_feedback_params.split(",") if name.strip())  # fmt: skip
    design = design_step_feedback(gains, sim=sim, duration=duration, params=params, **_tolerance(args))
    write_gain_set(path, gains, design, source=str(args.gains), sim=sim, config_source=args.config)
    if args.json:
        _print_json(design.to_dict())
    else:
        print(format_design(design, title=f"biped analyze --gains {args.gains} --design-step-feedback ({duration:g} s)"))
        print(f"  wrote {path} (the gain set with controller.step_feedback)")
    return 0


def cmd_robustness(args: argparse.Namespace) -> int:
    from biped.experiments.robustness import DURATION, FIGURE_NAME, RESULT_NAME, format_report, robustness, write_robustness

    from biped.control.gains import load_gains

    config = _config(args.config, gains=args.gains)
    sim = _with_speed(config.sim, args.speed)
    gains = load_gains(args.gains)
    given = _given_tables(args.config)
    duration = _episode_duration(args.duration, given.get("episode", {}).get("duration", DURATION), sim)
    grid = _robustness_grid(args, given.get("perturbations", {}), sim)
    mfpt = _mfpt_config(args, config.metastability)
    if args.mfpt_only:
        grid = _without_axes(args, grid)
    sampling = _sampling_config(args, config.sampling)
    _note_friction_cone("biped robustness", sim.robot, grid.frictions if sampling is None else sampling.frictions)
    if sampling is not None:
        return _robustness_sampled(args, gains, sim, sampling, duration, mfpt)
    if args.speeds:
        return _robustness_per_speed(args, gains, sim, grid, duration, mfpt)
    out = _out_folder(args.out)
    _write_inputs(out, args, gains, sim)
    result = robustness(gains, duration=duration, sim=sim, grid=grid, executor=args.executor or "process",
                        workers=args.workers, mfpt=mfpt)  # fmt: skip
    title = f"biped robustness --gains {args.gains} ({duration:g} s walks)"
    if mfpt is not None:
        title += f", MFPT on ±{mfpt.height:g} m rough ground ({mfpt.seeds} walks of up to {mfpt.duration:g} s)"
    if out is not None:
        write_robustness(result, out, title=title)
        _report(out)
    if args.json:
        _print_json(result.to_dict())
    else:
        print(format_report(result, title=title))
        if out is not None:
            _finish(f"  wrote {out}/ ({RESULT_NAME}, {FIGURE_NAME}, report.html, inputs.json)")
    if result.nominal.get("fall_reason") == "diverged":  # after the results: they are printed and kept
        raise BipedError(f"the nominal walk's simulation diverged at {result.nominal['balance_time_s']:.3f} s, so the "
                         f"grid's cases say nothing of the gait; biped walk --gains {args.gains} (with the same "
                         "--config) says what diverged and what to change")  # fmt: skip
    return 0


def _sampling_config(args: argparse.Namespace, table):
    """The random-scenario referee's settings: a config's [sampling] table (``table``, None without
    one) with --sample N and --sample-seed S over it; None (the grid) with neither."""
    import dataclasses

    from biped.experiments.sampling import SamplingConfig

    if args.sample is None and table is None:
        if args.sample_seed is not None:
            raise BipedError("--sample-seed seeds the random scenarios of --sample; give --sample N too, e.g. --sample 200")
        return None
    if args.sample is not None and args.sample < 1:
        raise BipedError(f"--sample is how many random scenarios to walk, an integer >= 1, got {args.sample}")
    if args.sample_seed is not None and args.sample_seed < 0:
        raise BipedError(f"--sample-seed must be an integer >= 0, got {args.sample_seed}")
    grid_flags = [a.flag for a in _refereed_axes() if getattr(args, a.key, None) is not None]
    grid_flags += [f for f, k in (("--push-phases", "push_phases"), ("--push-step", "push_step"),
                                  ("--rough-seeds", "rough_seeds")) if getattr(args, k, None) is not None]  # fmt: skip
    if grid_flags or args.speeds or args.mfpt_only:
        flag = grid_flags[0] if grid_flags else ("--speeds" if args.speeds else "--mfpt-only")
        raise BipedError(f"{flag} sets up the one-axis grid, which --sample does not walk; drop it, or set the "
                         "random scenarios' ranges in a config's [sampling] table")  # fmt: skip
    given = {key: value for key, value in (("samples", args.sample), ("seed", args.sample_seed)) if value is not None}
    return dataclasses.replace(table or SamplingConfig(), **given)


def _refereed_axes():
    from biped.sim.axes import AXES

    return [a for a in AXES.values() if a.refereed]


def _robustness_sampled(args: argparse.Namespace, gains, sim, sampling, duration: float, mfpt) -> int:
    """``biped robustness --sample N``: the random-scenario referee (biped.experiments.sampling)."""
    from biped.experiments.artifacts import write_json
    from biped.experiments.robustness import RESULT_NAME
    from biped.experiments.sampling import format_sampled, sampled

    out = _out_folder(args.out)
    _write_inputs(out, args, gains, sim)
    result = sampled(gains, sampling, duration=duration, sim=sim, executor=args.executor or "process",
                     workers=args.workers, mfpt=mfpt)  # fmt: skip
    title = (f"biped robustness --gains {args.gains} --sample {sampling.samples} --sample-seed {sampling.seed} "
             f"({duration:g} s walks)")  # fmt: skip
    if out is not None:
        write_json(out / RESULT_NAME, result.to_dict())
        _report(out)
    if args.json:
        _print_json(result.to_dict())
    else:
        print(format_sampled(result, title=title))
        if out is not None:
            _finish(f"  wrote {out}/ ({RESULT_NAME}, report.html, inputs.json)")
    return 0


def _robustness_per_speed(args: argparse.Namespace, gains, sim, grid, duration: float, mfpt) -> int:
    """``biped robustness --speeds LIST``: the referee's grid walked at each commanded speed."""
    from biped.experiments.robustness import MAX_CASES, RESULT_NAME, format_report, robustness, write_robustness

    if args.speed is not None:
        raise BipedError("--speeds walks the grid at each of its speeds; drop --speed")
    speeds = len(set(args.speeds))
    if speeds * (grid.size + 1) > MAX_CASES:  # 10,000 speeds were 4 million walks, started without a word
        raise BipedError(f"--speeds walks the grid's {grid.size + 1:,} cases (the nominal one too) at each of its {speeds:,} "
                         f"speeds, {speeds * (grid.size + 1):,} walks, more than {MAX_CASES:,}; give fewer speeds or grid values")
    out = _out_folder(args.out)
    results = {}
    for speed in args.speeds:
        at = _with_speed(sim, f"{speed!r}")
        folder = None if out is None else out / f"speed_{speed:g}"
        if folder is not None:
            folder.mkdir(exist_ok=True)
            _write_inputs(folder, args, gains, at)
        result = robustness(gains, duration=duration, sim=at, grid=grid, executor=args.executor or "process",
                            workers=args.workers, mfpt=mfpt)  # fmt: skip
        title = f"biped robustness --gains {args.gains} --speed {speed:g} ({duration:g} s walks)"
        if folder is not None:
            write_robustness(result, folder, title=title)
        results[f"{speed:g}"] = result
        if not args.json:
            print(format_report(result, title=title))
    if args.json:
        _print_json({speed: result.to_dict() for speed, result in results.items()})
    elif out is not None:
        print(f"  wrote {out}/speed_V/ ({RESULT_NAME} and the survival map) for V in {', '.join(results)}")
    return 0


def _mfpt_config(args: argparse.Namespace, table):
    """The MFPT's settings: a config's [metastability] table (``table``, None without one), with --mfpt H
    and the --mfpt-* flags over it key by key; None (no MFPT) with neither."""
    import dataclasses

    from biped.experiments.metastability import MFPTConfig

    flags = {"height": args.mfpt, "seeds": args.mfpt_seeds, "duration": args.mfpt_duration, "warmup": args.mfpt_warmup}
    given = {key: value for key, value in flags.items() if value is not None}
    if table is None and args.mfpt is None:
        named = [f"--mfpt-{key}" for key in given] + (["--mfpt-only"] if args.mfpt_only else [])
        if named:
            raise BipedError(f"{named[0]} sets up the MFPT on rough ground; give its height too, e.g. --mfpt 0.01 "
                             "(or a config's [metastability] table)")  # fmt: skip
        return None
    return dataclasses.replace(table or MFPTConfig(), **given)


def _without_axes(args: argparse.Namespace, grid):
    """--mfpt-only: the grid with no axis (the nominal walk alone); an axis flag beside it is an error."""
    import dataclasses

    from biped.sim.axes import AXES

    refereed = [a for a in AXES.values() if a.refereed]
    given = [a.flag for a in refereed if getattr(args, a.key, None) is not None]
    if given:
        raise BipedError(f"--mfpt-only runs no grid; drop {given[0]} or --mfpt-only")
    return dataclasses.replace(grid, **{a.key: () for a in refereed})


def _given_tables(path: str | None) -> dict:
    """The tables a config file writes itself (not the defaults it leaves), {} without one."""
    from biped.experiments.config import read_toml

    return read_toml(path) if path is not None else {}


def _add_axis_options(p: argparse.ArgumentParser) -> None:
    """One flag per axis of the referee's grid (biped.sim.axes.AXES), named after its key, with its unit."""
    from biped.sim.axes import AXES, PUSH_PHASES, PUSH_STEP, ROUGH_SEEDS

    for a in AXES.values():
        if not a.refereed:
            continue
        p.add_argument(a.flag, dest=a.key, type=_float_list, metavar="LIST",
                       help=f"{a.doc}, {a.unit}, comma-separated ('none': not run)".replace("%", "%%"))  # fmt: skip
    p.add_argument("--push-phases", type=_float_list, metavar="LIST",
                   help=f"push phases, fractions of the step (default {len(PUSH_PHASES)} equal parts)")  # fmt: skip
    p.add_argument("--push-step", type=int, metavar="K", help=f"the support exchange the phases count from (default {PUSH_STEP})")
    p.add_argument("--rough-seeds", type=_int_list, metavar="LIST",
                   help=f"the seeds every --rough-heights value is walked on (default {','.join(map(str, ROUGH_SEEDS))})")


def _robustness_grid(args: argparse.Namespace, perturbations: dict, sim):
    """The grid: the defaults, then the axes a config's [perturbations] names, then the command line's
    (every axis of biped.sim.axes.AXES, with the same keys everywhere)."""
    import dataclasses

    from biped.experiments.robustness import Grid

    keys = [f.name for f in dataclasses.fields(Grid)]
    grid = {key: getattr(sim.perturbations, key) for key in keys if key in perturbations}
    grid.update({key: getattr(args, key) for key in keys if getattr(args, key, None) is not None})
    return dataclasses.replace(Grid(), **grid)


def cmd_report(args: argparse.Namespace) -> int:
    from biped.report import write_report

    options = {} if args.top is None else {"top": args.top}
    _check_folder(Path(args.folder), "", must_exist=True, fix="give the folder a biped command wrote with --out")
    print(f"wrote {write_report(args.folder, **options)}")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    from biped.viewer import view

    if args.replay is not None and args.gains is not None:
        raise BipedError("--replay plays a saved walk with the gains it was recorded with; drop --gains")
    sim = _config(args.config, gains=None if args.replay else (args.gains or "walker")).sim
    if args.replay is not None and (args.floor_step or args.rough is not None):
        raise BipedError("--replay shows a saved walk on the ground it was walked on; drop --floor-step and --rough")
    if args.replay is not None and args.speed is not None:  # was ignored without a word (research/hostile rare, s14)
        raise BipedError("--replay shows a saved walk at the speed it was walked; drop --speed")
    sim = _with_speed(_with_terrain(sim, args.floor_step, args.rough), args.speed)
    gains = args.gains or "walker"
    if args.screenshot is not None:
        from biped.viewer.screenshot import Interrupted, screenshot

        try:
            path = screenshot(args.screenshot, gains, sim=sim, replay=args.replay, at=args.at or 0.0, verbose=args.verbose)
        except Interrupted as stopped:
            return _view_stopped(stopped.signal)
        print(f"wrote {path}")
        return 0
    caught = view(gains, sim=sim, replay=args.replay, port=args.port, host=args.host, at=args.at, verbose=args.verbose)
    return 0 if caught is None else _view_stopped(caught)


def _view_stopped(sig: signal.Signals) -> int:
    """The viewer stopped by Ctrl-C or SIGTERM: one line on stderr, and 130 or 143."""
    interrupted = sig == signal.SIGINT
    print(f"biped view: {'interrupted (Ctrl-C)' if interrupted else 'terminated (SIGTERM)'}; the viewer stopped", file=sys.stderr)
    return EXIT_INTERRUPTED if interrupted else EXIT_TERMINATED


def _seconds(text: str) -> float:
    """A simulated time: a finite number of seconds, 0 or more."""
    value = _finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be 0 s or later, got {text!r}")
    return value


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid port {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"must be from 0 to 65535, got {value}")
    return value


# --- parser ---------------------------------------------------------------------


def _add_executor_options(p: argparse.ArgumentParser, *, address: bool = True, what: str = "evaluations") -> None:
    """--executor, --workers (and --address): where the simulations run; the kinds are the evaluate registry's."""
    from biped.evaluate.registry import DEFAULT_KIND, ENGINES

    kinds = "; ".join(f"{name}: {engine.summary}" for name, engine in ENGINES.items())
    p.add_argument("--executor", choices=tuple(ENGINES), help=f"where {what} run (default {DEFAULT_KIND}; {kinds})")
    p.add_argument("--workers", type=_positive_int, metavar="N", help=f"parallel {what} (default: every core)")
    if address:
        takers = " or ".join(name for name, engine in ENGINES.items() if engine.takes_address)
        p.add_argument("--address", metavar="ADDR", help=f"with --executor {takers}: the cluster's address (default: start a local one)")


def _registered(registry: dict, what: str):
    """An argparse ``type`` that accepts a key of ``registry`` (read when the value is parsed), else one line naming them."""

    def check(text: str) -> str:
        if text not in registry:
            raise argparse.ArgumentTypeError(f"unknown {what} {text!r}; choose one of {', '.join(registry)}")
        return text

    check.__name__ = what  # argparse names the type in its own messages
    return check


class _NamesHelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Wraps option help between words only: a hyphenated name (robust-floor-start) is never split over two lines."""

    def _split_lines(self, text, width):
        import textwrap

        return textwrap.wrap(self._whitespace_matcher.sub(" ", text).strip(), width, break_on_hyphens=False)


def _listing(registry: dict, default: str | None = None) -> str:
    """``name (default), name, ...`` of a registry, for a flag's help."""
    return ", ".join(f"{name} (default)" if name == default else name for name in registry)


def _summaries(title: str, registry: dict) -> str:
    """An epilog paragraph: one ``name  summary`` line per registered entry."""
    import textwrap

    width = max(map(len, registry))
    return f"{title}:\n" + "\n".join(
        textwrap.fill(entry.summary, 100, initial_indent=f"  {name:<{width}}  ", subsequent_indent=" " * (width + 4),
                      break_on_hyphens=False)  # a hyphenated name (robust-floor-start) stays on one line
        for name, entry in registry.items()
    )


def _add_learning_options(p: argparse.ArgumentParser, *, budget_default: int) -> None:
    """--start, --optimizer, --max-evals, --seed: how each learning run learns; the optimizers are the registry's."""
    from biped.experiments.config import LearnConfig
    from biped.optimize.methods import METHODS

    p.add_argument("--start", metavar="NAME|FILE|auto", help="start gains (default p0; auto: an automatic start per seed)")
    p.add_argument("--optimizer", type=_registered(METHODS, "optimizer"), choices=tuple(METHODS), metavar="NAME",
                   help=_listing(METHODS, LearnConfig.optimizer))  # fmt: skip
    p.add_argument("--max-evals", type=_positive_int, metavar="N", help=f"evaluation budget per run (default {budget_default})")
    p.add_argument("--seed", type=int, metavar="K", help="random seed (default 0)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="biped", description="Learn the walking cycle of a passivity-based biped robot.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    p = sub.add_parser("model", help="print the robot's MJCF (default) or its spec as JSON")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--mjcf", action="store_true", help="print the MJCF text (default)")
    group.add_argument("--json", action="store_true", help="print the RobotSpec as JSON")
    p.add_argument("--config", metavar="FILE.toml", help="config whose [robot] table changes the robot")
    p.set_defaults(func=cmd_model)

    p = sub.add_parser("walk", help="simulate one walk and summarise it")
    p.add_argument("--gains", default="p0", metavar="NAME|FILE", help="a shipped gain set (p0, walker, ...) or a JSON file (default p0)")
    p.add_argument("--duration", type=_finite_float, metavar="S", help="simulated time in s (default 5.5)")
    p.add_argument("--push", type=_push, metavar="T,IMPULSE", help="push the torso at T s with IMPULSE N s (positive forward)")
    p.add_argument("--slope", type=_finite_float, metavar="DEG", help="ground slope in degrees, positive uphill")
    p.add_argument("--floor-step", type=_floor_steps, action="append", metavar="X,DZ", help=_FLOOR_STEP_HELP)
    p.add_argument("--rough", type=_rough, metavar="H[,SEED]", help=_ROUGH_HELP)
    p.add_argument("--speed", type=_speed, metavar="V|V1@T1,...", help=_SPEED_HELP)
    p.add_argument("--config", metavar="FILE.toml", help="config with [robot] [controller] [initial] [episode] [terrain] tables")
    p.add_argument("--out", metavar="DIR", help="write trajectory.npz, summary.json, filmstrip.png, walk.gif and inputs.json (the gains and settings walked) here")
    p.add_argument("--no-animation", action="store_true", help="with --out, skip the GIF")
    p.add_argument("--video", action="store_true",
                   help="with --out, also write walk.mp4 rendered by MuJoCo offscreen (EGL or OSMesa, found by itself)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=cmd_walk)

    from biped.experiments.registry import EXPERIMENTS
    from biped.optimize.methods import METHODS

    p = sub.add_parser("learn", help="learn the gains (default: the paper's experiment)",
                       epilog=_summaries("optimizers", METHODS) + "\n\n" + _summaries("experiments", EXPERIMENTS),
                       formatter_class=_NamesHelpFormatter)  # fmt: skip
    p.add_argument("--config", metavar="FILE.toml", help="config file ([robot] [controller] [initial] [episode] [perturbations] [fitness] [learn])")
    p.add_argument("--experiment", type=_registered(EXPERIMENTS, "experiment"), choices=tuple(EXPERIMENTS), metavar="NAME",
                   help=f"a shipped experiment: {_listing(EXPERIMENTS)}")  # fmt: skip
    p.add_argument("--weights", type=_weights, metavar="WL,WB,WE,WC", help="fitness weights (default 3,2,1,1)")
    _add_learning_options(p, budget_default=400)
    p.add_argument("--out", metavar="DIR", help="run folder (default runs/learn)")
    p.add_argument("--resume", metavar="DIR", help="resume the run in DIR with its own settings")
    _add_executor_options(p)
    p.add_argument("--no-render", action="store_true", help="skip the filmstrips and animations")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_learn)

    p = sub.add_parser("sweep", help="the weight study of section V: one learning per W, then Figs. 4 and 5")
    p.add_argument("--config", metavar="FILE.toml", help="config file (its [learn] weights are replaced by each W)")
    p.add_argument("--weights-list", metavar="W;W;...", help="weight vectors, e.g. '1,1,1,1;3,2,1,1' (default: the paper's eight)")
    _add_learning_options(p, budget_default=400)
    p.add_argument("--out", metavar="DIR", help="sweep folder, one run folder per W inside (default runs/sweep)")
    _add_executor_options(p)
    p.add_argument("--no-render", action="store_true", help="skip each run's filmstrips and animations")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("figure", help="regenerate one of the paper's figures from saved results")
    p.add_argument("name", choices=("fig3", "fig4", "fig5", "fig6"),
                   help="fig3 (from nothing), fig4/fig5 (from a sweep folder), fig6 (from a learn folder)")
    p.add_argument("--from", dest="source", metavar="DIR", help="the folder the figure is drawn from")
    p.add_argument("--out", metavar="FILE.png", help="image to write (default fig3.png, or DIR/<name>.png)")
    p.set_defaults(func=cmd_figure)

    p = sub.add_parser("compare", help="every optimizer from the same start on the same budget, over seeds")
    p.add_argument("--optimizers", metavar="LIST", help=f"comma-separated: {','.join(METHODS)} (default "
                   f"{','.join(n for n, m in METHODS.items() if m.extra is None)}: the base install's)")  # fmt: skip
    p.add_argument("--max-evals", type=_positive_int, metavar="N", help="evaluation budget per run (default 300)")
    p.add_argument("--seeds", type=_positive_int, metavar="K", help="seeds 0..K-1 (default 5; deterministic methods from a fixed start run once)")
    p.add_argument("--start", metavar="NAME|FILE|auto", help="start gains (default p0); auto: one automatic start per seed")
    p.add_argument("--weights", type=_weights, metavar="WL,WB,WE,WC", help="fitness weights (default 3,2,1,1)")
    p.add_argument("--config", metavar="FILE.toml", help="config file (its [learn] optimizer and seed are set per run)")
    p.add_argument("--out", metavar="DIR", help="comparison folder, a run folder per optimizer and seed inside (default runs/compare)")
    _add_executor_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="print the table as JSON, one object per optimizer")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("analyze", help="does the gait enter a limit cycle? Poincare map, fixed point, Floquet multipliers")
    p.add_argument("--gains", default="walker", metavar="NAME|FILE", help="a shipped gain set or a JSON file (default walker)")
    p.add_argument("--duration", type=_finite_float, metavar="S", help="seconds of walking (default 30)")
    p.add_argument("--config", metavar="FILE.toml", help="config with [robot] [controller] [initial] [episode] tables (its duration is not used)")
    p.add_argument("--speed", type=_speed_value, metavar="V", help=_SPEED_ANALYSIS)
    p.add_argument("--out", metavar="DIR", help="write analysis.json, phase_portraits.png, convergence.png, steps.png and inputs.json here")
    p.add_argument("--design-step-feedback", metavar="FILE.json",
                   help="instead: design the step-to-step feedback (a discrete LQR on the limit cycle's return map, moving "
                        "theta_sp2, kpo, theta_sp3 at every support exchange) and write the gain set with it here")  # fmt: skip
    p.add_argument("--step-feedback-params", metavar="LIST",
                   help="with --design-step-feedback: the parameters it moves, comma-separated, among theta_sp2, kpo, "
                        "theta_sp3, omega_sp2, balance_cd, balance_cv (default theta_sp2,kpo,theta_sp3)")  # fmt: skip
    p.add_argument("--tolerance", type=_finite_float, metavar="T",
                   help="how close every section point of the walk's tail must stay to the fixed point for a limit "
                        "cycle, scaled RMS units (default 1; with the swing-foot clearance robust's tail strays to "
                        "about 1.9 now and then, and --design-step-feedback needs 2)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the analysis (or the design) as one JSON object")
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser("robustness", help="survival of a long walk under pushes, slopes, start speeds, masses and friction")
    p.add_argument("--gains", default="walker", metavar="NAME|FILE", help="a shipped gain set or a JSON file (default walker)")
    p.add_argument("--duration", type=_finite_float, metavar="S", help="seconds of every walk (default: the config's [episode] duration, else 20)")
    p.add_argument("--config", metavar="FILE.toml",
                   help="config: its robot, controller, initial condition and slope make the nominal walk; the lists of "
                        "its [perturbations] become the grid's axes; its [metastability] table asks for the MFPT")  # fmt: skip
    p.add_argument("--speed", type=_speed, metavar="V|V1@T1,...", help=_SPEED_HELP)
    p.add_argument("--speeds", type=_speed_list, metavar="V1,V2,...",
                   help="the whole grid at each of these commanded speeds (m/s): a survival map per speed")
    _add_axis_options(p)
    p.add_argument("--mfpt", type=_finite_float, metavar="H",
                   help="also estimate the mean first-passage time (MFPT, in steps, with its 95%% interval) on rough "
                        "ground of heights uniform in +-H m, changing every 0.1 m, by Monte Carlo over seeds")  # fmt: skip
    p.add_argument("--mfpt-seeds", type=int, metavar="N", help="walks for the MFPT, on ground seeds 0..N-1 (default 20)")
    p.add_argument("--mfpt-duration", type=_finite_float, metavar="S", help="each MFPT walk's longest, s (default 120, at most 600)")
    p.add_argument("--mfpt-warmup", type=int, metavar="K",
                   help="steps of each MFPT walk not at risk, the start's transient (default 5)")  # fmt: skip
    p.add_argument("--mfpt-only", action="store_true", help="run the MFPT and the nominal walk only, no grid")
    p.add_argument("--sample", type=int, metavar="N",
                   help="instead of the grid, walk N random scenarios, each with every disturbance at once, drawn from "
                        "the ranges of a config's [sampling] table (default ranges: pushes 2.5-4 N s, slopes +-3 degrees, "
                        "starts 0.3-1.2 m/s, masses +-20 %%, ...): the survival fraction with its exact 95 %% interval "
                        "and which factors the failures had")  # fmt: skip
    p.add_argument("--sample-seed", type=int, metavar="S", help="the random scenarios' seed (default 0, or [sampling] seed)")
    p.add_argument("--out", metavar="DIR", help="write robustness.json, survival.png, report.html and inputs.json (the gains and settings walked) here")
    p.add_argument("--json", action="store_true", help="print the results as one JSON object")
    _add_executor_options(p, address=False, what="the walks")
    p.set_defaults(func=cmd_robustness)

    p = sub.add_parser("report", help="one self-contained HTML page of a run folder: did it walk, curves, filmstrips, journal")
    p.add_argument("folder", metavar="DIR", help="a folder biped learn, sweep, compare, robustness or analyze wrote")
    p.add_argument("--top", type=_positive_int, metavar="N", help="how many of the journal's best evaluations to list (default 25)")
    p.set_defaults(func=cmd_report)
    p = sub.add_parser("view", help="the robot in MuJoCo Studio's web viewer: walking live, or a saved walk replayed")
    p.add_argument("--gains", metavar="NAME|FILE", help="a shipped gain set or a JSON file (default walker)")
    p.add_argument("--config", metavar="FILE.toml", help="config with [robot] [controller] [initial] [episode] tables (its duration is not used)")
    p.add_argument("--replay", metavar="TRAJECTORY.npz", help="play back a walk saved by 'biped walk --out DIR' instead")
    p.add_argument("--speed", type=_speed, metavar="V|V1@T1,...", help=_SPEED_HELP + "; + and - change it live by 0.05 m/s")
    p.add_argument("--floor-step", type=_floor_steps, action="append", metavar="X,DZ", help=_FLOOR_STEP_HELP)
    p.add_argument("--rough", type=_rough, metavar="H[,SEED]", help=_ROUGH_HELP)
    p.add_argument("--port", type=_port, default=0, metavar="N", help="port to serve on (default 0: the first free one from 8080)")
    p.add_argument("--host", default="127.0.0.1", metavar="H", help="interface to listen on (default 127.0.0.1; any other prints a warning: the page has no authentication)")
    p.add_argument("--at", type=_seconds, metavar="SECONDS", help="start paused at this simulated time (a live walk is simulated up to it first)")
    p.add_argument("--screenshot", metavar="FILE.png", help="write a PNG of the page drawn by headless Chromium (at --at, default 0 s) and exit; no display needed")
    p.add_argument("--verbose", action="store_true", help="MuJoCo Studio's own output (banner, web server log) on stderr")
    p.set_defaults(func=cmd_view)
    return parser


#: Exit codes of a command stopped by a signal: 128 + the signal's number, the shells' convention.
EXIT_INTERRUPTED = 130  # Ctrl-C, SIGINT
EXIT_TERMINATED = 143  # kill, SIGTERM

#: The subcommands (build_parser's), known before the parser is built.
_COMMANDS = ("model", "walk", "learn", "sweep", "figure", "compare", "analyze", "robustness", "report", "view")

# Commands that journal every finished evaluation in their folder as they go.
_JOURNALED = ("learn", "sweep", "compare")


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread; a KeyboardInterrupt, so every clean-up
    path that Ctrl-C takes (workers stopped, journal closed) runs for it too."""


class _Signals:
    """SIGTERM and SIGINT for one :func:`main`: an exception while the command runs, an exit once it is done.

    Installed first thing in :func:`main`, before the parser (which imports the
    experiment registry) and before any command imports MuJoCo or numba, so a
    signal during start-up is one line and 143 or 130 too.  Once the command has
    an exit status (its work done and printed, or its error line printed), a
    signal interrupts nothing: the process flushes its output and exits with
    that status at once (the interpreter's shutdown can take a second).  For
    ``biped`` itself (``main()`` without arguments) these stay installed
    through the shutdown; a caller's ``main([...])`` gets its own handlers back.
    """

    #: The one of the running :func:`main`, for :func:`_finish`.
    current: "_Signals | None" = None

    def __init__(self, *, process: bool = True) -> None:
        self.status: int | None = None  # the command's exit status, once it has one
        self.done = False  # the command printed its last line (:func:`_finish`): nothing left to interrupt
        self.process = process  # main() of the biped process itself (not a caller's main([...]))
        self.received: int | None = None  # the first signal received while the command ran
        self._previous: dict[int, Any] = {}
        self._raised: BaseException | None = None  # the exception the handler raised last
        self._hook: Any = None  # sys.unraisablehook before install()

    def install(self) -> None:
        if not _in_main_thread():  # only the main thread may set handlers
            return
        self._previous[signal.SIGTERM] = signal.signal(signal.SIGTERM, self._on_signal)
        # Keep an inherited SIG_IGN: a shell starts background jobs with SIGINT ignored.
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._previous[signal.SIGINT] = signal.signal(signal.SIGINT, self._on_signal)
        self._hook, sys.unraisablehook = sys.unraisablehook, self._on_unraisable

    def restore(self) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
        if self._hook is not None:
            sys.unraisablehook, self._hook = self._hook, None

    def _on_unraisable(self, unraisable) -> None:
        """The signal's exception raised where Python drops exceptions: delivered again, outside.

        A handler runs wherever the main thread is, and that can be a weakref
        callback (importlib's module locks have one), a ``__del__`` or a ctypes
        callback: Python prints "Exception ignored in ..." there and goes on,
        and the command ran to its end and exited 0 after a Ctrl-C.  Here,
        instead, the signal is sent again once this hook has returned, so its
        exception comes up in the command's own code.
        """
        if self._raised is None or unraisable.exc_value is not self._raised or self.received is None:
            (self._hook or sys.__unraisablehook__)(unraisable)
            return
        self._raised = None
        if self.received == signal.SIGTERM:  # the handler ignores a second SIGTERM: take this one
            signal.signal(signal.SIGTERM, self._on_signal)
        _send_after_return(sys._getframe(), self.received)

    def _on_signal(self, signum, frame) -> None:
        if self.status is not None:  # finished: nothing left to interrupt
            _flush_streams()
            os._exit(self.status)
        if self.done:  # its last line printed, only returning is left: exit 0 (a caller's main([...]) goes on)
            if self.process:
                _flush_streams()
                os._exit(0)
            return
        from biped import _signals

        if _signals.defer(signum):  # a step that must not be cut in half: raised again at its end
            return
        if self.received is None:
            self.received = signum
        if signum == signal.SIGINT:
            self._raised = KeyboardInterrupt()
        else:
            signal.signal(signal.SIGTERM, signal.SIG_IGN)  # once: a second kill must not cut the clean-up short
            self._raised = Terminated()
        raise self._raised

    def stopped(self, prog: str, command: str | None) -> int:
        """Prints the one line of a command stopped by the signal received; returns its exit status."""
        if self.received == signal.SIGINT:
            print(_stopped_line(prog, command, "interrupted"), file=sys.stderr)
            return EXIT_INTERRUPTED
        print(_stopped_line(prog, command, "terminated (SIGTERM)"), file=sys.stderr)
        return EXIT_TERMINATED


def _send_after_return(frame, signum: int) -> None:
    """Sends ``signum`` to this process once the main thread has left ``frame`` (a thread polls for it).

    Sent while ``frame`` still runs, its handler could run there, and an
    exception from an unraisable hook is dropped too.
    """
    import threading

    main = threading.main_thread().ident

    def send() -> None:
        deadline = time.monotonic() + 5.0  # the hook returns in microseconds; never wait for ever
        while time.monotonic() < deadline:
            top = sys._current_frames().get(main)
            while top is not None and top is not frame:
                top = top.f_back
            if top is None:  # frame is no longer on the main thread's stack
                break
            time.sleep(0.001)
        os.kill(os.getpid(), signum)

    threading.Thread(target=send, name="biped-signal-again", daemon=True).start()


def _flush_streams() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing more to say
            pass


def _finish(*lines: str) -> None:
    """Prints a command's last lines and marks it done: a signal from then on (while it returns its status
    and the process ends) interrupts nothing and exits 0, as one after :func:`main` has the status does.
    A signal while the lines print waits for them (``biped._signals.hold``)."""
    from biped import _signals

    with _signals.hold():
        for line in lines:
            print(line)
        if _Signals.current is not None:
            _Signals.current.done = True


def _stopped_line(prog: str, command: str | None, how: str) -> str:
    """The one stderr line of a command stopped by Ctrl-C or SIGTERM."""
    if command is None:
        return f"{prog}: {how} while starting; nothing was written"
    if command in _JOURNALED:
        return f"{prog}: {how}; everything computed so far is saved"
    return f"{prog}: {how} before it finished; any output it wrote may be incomplete"


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the ``biped`` command line (``argv`` without the program name; default ``sys.argv[1:]``).

    Returns:
      The exit status: 0 done, 2 a user error (one line on stderr),
      130 Ctrl-C, 143 SIGTERM.
    """
    # What a signal during the parser's imports reports: the command as typed, if it is one.
    command = next((a for a in (sys.argv[1:] if argv is None else argv) if not str(a).startswith("-")), None)
    command = command if command in _COMMANDS else None
    prog = "biped" if command is None else f"biped {command}"
    signals = _Signals.current = _Signals(process=argv is None)
    try:
        signals.install()  # inside the try: a signal from the moment its handler is set is one line
        args = build_parser().parse_args(argv)
        args.argv = [str(a) for a in (sys.argv[1:] if argv is None else argv)]  # the command as typed, for inputs.json
        prog, command = f"biped {args.command}", args.command
        _check_paths(args)
        _check_bounds(args)
        status = args.func(args)
        if signals.received is not None:  # its exception was dropped and not raised again in time
            status = signals.stopped(prog, command)
    except KeyboardInterrupt as exc:  # Terminated included
        if signals.received is None:  # raised by a caller's own handler
            signals.received = signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT
        status = signals.stopped(prog, command)
    except BipedError as exc:
        if signals.received is not None:
            status = signals.stopped(prog, command)
        else:
            print(f"{prog}: error: {exc}", file=sys.stderr)
            status = 2
    except BrokenPipeError:
        status = 0
    except Exception as exc:
        # A signal's exception can come back as another: an extension module whose
        # initialisation it interrupted raises ImportError("initialization failed").
        if signals.received is None and not _disk_full(exc):
            raise
        if signals.received is None:  # a write the disk refused, wherever it happened: one line
            print(f"{prog}: error: cannot write {exc.filename or 'a file'} ({exc.strerror}); everything written "
                  "before is kept: free space, then run the command again (biped learn --resume DIR continues a run)",
                  file=sys.stderr)  # fmt: skip
            status = 2
        else:
            status = signals.stopped(prog, command)
    except SystemExit as exc:  # argparse: --help (0), a bad option (2, its one line printed)
        signals.status = exc.code if isinstance(exc.code, int) else 2
        if argv is None:
            _exit_process(signals.status)
        signals.restore()
        raise
    signals.status = status
    if argv is None:  # the biped process itself: it ends here, with this status
        _exit_process(status)
    signals.restore()  # a caller's main([...]): its own handlers back
    return status


def _disk_full(exc: BaseException) -> bool:
    """True for an OSError of a full disk, a quota or the file-size limit."""
    import errno

    return isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


def _exit_process(status: int) -> NoReturn:
    """Ends the ``biped`` process with ``status``, its command done (or stopped, its line printed).

    Threads are joined and ``atexit`` functions run (multiprocessing's among
    them), then the process exits without the interpreter's finalisation:
    that resets every signal to its default action and then takes up to
    seconds tearing down MuJoCo, numba and matplotlib, so a SIGTERM there
    killed a command that had already printed everything (``analyze --out``
    gave 143).  Until the exit a signal exits with ``status`` too
    (:class:`_Signals`).  It also keeps CPython from turning a handled Ctrl-C
    into death by SIGINT (it does when the Ctrl-C came while MuJoCo's own
    module initialisation ran Python code): Ctrl-C is always 130.
    """
    import atexit
    import threading

    def flush() -> None:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):  # a closed pipe (biped walk | head -1): nothing more to say
                pass

    flush()
    for thread in threading.enumerate():
        if thread is not threading.main_thread() and not thread.daemon:
            thread.join()
    atexit._run_exitfuncs()
    flush()
    os._exit(status)


#: The options that name a file or a folder (argparse dest -> flag).  An empty one (``--out ""``, an unset
#: shell variable) was read as the current folder or as no option at all: ``learn --resume ""`` started a
#: new 400-evaluation run in runs/learn, ``walk --out ""`` wrote its four files into the working folder.
_PATH_OPTIONS = {"out": "--out", "resume": "--resume", "config": "--config", "gains": "--gains", "start": "--start",
                 "source": "--from", "replay": "--replay", "screenshot": "--screenshot",
                 "design_step_feedback": "--design-step-feedback", "folder": "DIR"}


def _check_paths(args: argparse.Namespace) -> None:
    """One line for a path option given as empty text (or only spaces)."""
    for dest, flag in _PATH_OPTIONS.items():
        value = getattr(args, dest, None)
        if isinstance(value, str) and not value.strip():
            if flag == "DIR":
                raise BipedError(f"DIR is empty ({value!r}); give the folder a biped command wrote with --out")
            raise BipedError(f"{flag} is empty ({value!r}), as an unset shell variable gives; "
                             f"give a path (or a name), or drop {flag} for its default")


def _check_bounds(args: argparse.Namespace) -> None:
    """What a command may spawn, checked before it starts: at most 2 local workers per core."""
    workers = getattr(args, "workers", None)
    if workers is not None and not getattr(args, "address", None):  # a cluster's count is the cluster's business
        from biped.evaluate.base import check_local_workers

        check_local_workers(workers, kind=getattr(args, "executor", None) or "process")


def _in_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":
    sys.exit(main())
