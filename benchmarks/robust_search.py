"""A prototype robust objective and search, and the held-out grid that referees it (issue 9 research).

Four subcommands, each printing JSON (docs/research/robust_gaits.md has the results):

``search``: CMA-ES with IPOP restarts (pycma's ask/tell; a restart when pycma
stops or ``--stall`` generations bring no better candidate, from the best so far
with a doubled population) over the 13 gains, and with
``--feedback`` also the balance feedback's two gains (controller.balance_cd,
balance_cv), on a fixed set of perturbed episodes:

* the nominal walk (``--nominal`` s from the initial condition);
* torso pushes at phases of a chosen step: the nominal walk's SimState at
  support exchange ``--push-step`` (``traj.exchange_states[k]``) is the start
  of ``--after`` s more, pushed at ``t_k + phase T_k`` (T_k the nominal
  walk's k-th step period), one episode per (phase, impulse) of ``--pushes``;
* slopes (``--slopes``), start speeds (``--speeds``), all link masses and
  inertias scaled (``--masses``), ground friction (``--frictions``): one
  episode of ``--episode`` s from the initial condition each.

Each episode scores its survived fraction: balance time over duration, halved
if the robot no longer steps in the episode's last quarter (standing is not
walking).  The scores are combined by ``--combine``: ``mean``, ``min`` (the
worst case) or ``cvar`` (the mean of the worst ``--alpha`` fraction, at least
one episode).  Added to that (all off unless given): ``--speed-target`` with
weight ``--w-speed`` times -|v - v*| / v* of the nominal walk's mean speed,
``--w-cot`` times -(cost of transport) of the nominal walk, and ``-0.5``
when the nominal walk puts a joint out of range, ``-(0.5 - flat)`` when its
support foot is flat less than half of stance.  CMA-ES minimises the
negative.  **Early stop**: a candidate whose nominal walk falls is not given
its perturbed episodes; they count as survived fraction 0 (a result that
does not fall is unchanged).  Every evaluation is cached in
``--out/evaluations.jsonl`` (key: the exact variable vector), so an
interrupted search resumes by replaying the same deterministic CMA-ES
against the cache.  Variables are scaled as in ``biped learn``: each divided
by ``--scale`` (0.25) times the magnitude of its start value, floored at 0.1
rad for the angle setpoints, 2 for the feedback gains (``--feedback-floor``)
and 1 for the rest; ``--sigma`` is CMA-ES's step size in those units.
``--seed 0`` is pinned to a fixed pycma seed (pycma itself takes 0 as "from
the clock").  Runs at ``--timestep`` (default 1 ms: on the 0.3 N m s/rad robot a 1.5 ms
step changes a fifth of the held-out verdicts, see the findings).

``grid``: the held-out referee at the default 1 ms step (or ``--timestep``):
a ``--long`` s walk (falls? speed, cost of transport, foot flat, joints out
of range, energy audit); pushes at the phases and impulses of the grid (not
the training set's) at support exchange ``--push-step`` of the long walk,
each followed ``--after`` s (``--shift`` moves every push by that many seconds, to see
how sensitive the verdicts are); slopes, start speeds, link masses and
frictions, ``--duration`` s walks each.  Reports the largest push survived at
every phase in each direction (contiguous from 0) and the survived range of
every axis (contiguous around the nominal value); ``--floquet`` adds ``biped analyze``'s
largest Floquet multiplier (30 s walk).

``compare A.json B.json``: how many verdicts two ``grid`` reports disagree on (a step
size's or a push shift's effect).

``time``: the wall time of one robust evaluation (the search's episode set)
at each of ``--timesteps``, serial, in this process.

Usage:
  nice -n 15 python benchmarks/robust_search.py search --start FILE|NAME --config C.toml [--feedback]
      [--combine mean|min|cvar] [--alpha 0.3] [--budget 1500] [--popsize 12] [--sigma 0.5] [--seed 0]
      [--stall 12] [--timestep 0.001] [--speed-target 0.65] [--w-speed 0.3] [--w-cot 0.4] --out runs/robust/NAME
  nice -n 15 python benchmarks/robust_search.py grid --gains FILE [--timestep 0.001] [--workers 2] [--floquet]
  nice -n 15 python benchmarks/robust_search.py time --start FILE [--timesteps 0.001,0.0015]
  python benchmarks/robust_search.py compare GRID_A.json GRID_B.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from biped.control.config import ControllerConfig
from biped.control.gains import NAMES, Gains, load_gains
from biped.experiments.config import read_toml, sim_config_from_mapping
from biped.robot.spec import RobotSpec
from biped.sim.config import scaled_masses
from biped.sim.initial import InitialCondition
from biped.sim.simulate import simulate

FEEDBACK_NAMES = ("balance_cd", "balance_cv")
ANGLES = ("theta_sp2", "theta_sp3")
PYCMA_SEED_FOR_ZERO = 424242  # pycma takes seed 0 as "seed from the clock"; --seed 0 means this one
FEEDBACK_FLOOR = 2.0  # rad/m and rad s/m: the magnitude the feedback gains' unit is computed from, at least


# --- what a walk is worth ---------------------------------------------------------------
def walking_at_end(traj, duration: float) -> bool:
    """At least one support exchange in the last quarter of the episode (as biped robustness)."""
    t0 = traj.time[0] if len(traj.time) else 0.0  # a restarted episode counts from its start
    return any(st.time >= t0 + 0.75 * duration for st in traj.exchange_states)


def survived_fraction(traj) -> float:
    """Balance time over duration, halved if the robot no longer steps in the last quarter."""
    s = traj.summary
    fraction = min(1.0, s["balance_time_s"] / s["duration_s"])
    if not s["fell"] and not walking_at_end(traj, s["duration_s"]):
        fraction *= 0.5
    return fraction


def combine(scores: Sequence[float], rule: str, alpha: float) -> float:
    """The combination rule: mean, min (worst case) or CVaR at level alpha (mean of the worst alpha fraction)."""
    values = np.sort(np.asarray(scores, dtype=float))
    if rule == "mean":
        return float(values.mean())
    if rule == "min":
        return float(values[0])
    if rule == "cvar":
        k = max(1, int(math.ceil(alpha * len(values))))
        return float(values[:k].mean())
    raise ValueError(f"unknown combination rule {rule!r}; choose mean, min or cvar")


# --- the episode set ------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Episode:
    """One perturbed episode: ``kind`` in push, slope, speed, mass, friction."""

    kind: str
    value: float
    phase: float | None = None

    @property
    def label(self) -> str:
        return f"{self.kind} {self.value:+g}" + ("" if self.phase is None else f" at phase {self.phase:g}")


@dataclasses.dataclass(frozen=True)
class Setup:
    """Everything a robust evaluation needs apart from the variables."""

    robot: RobotSpec
    controller: ControllerConfig
    initial: InitialCondition
    feedback: bool
    nominal: float = 20.0  # s
    episode: float = 8.0  # s, a slope, speed, mass or friction episode
    after: float = 6.0  # s, a push episode (from the start of the push's step)
    push_step: int = 4
    pushes: tuple[tuple[float, float], ...] = tuple((ph, j) for ph in (0.1, 0.4, 0.7) for j in (2.5, -2.5, 4.5, -4.5))
    slopes: tuple[float, ...] = (3.5, -3.5)
    speeds: tuple[float, ...] = (0.5, 1.0)
    masses: tuple[float, ...] = (0.9, 1.1)
    frictions: tuple[float, ...] = (0.35,)
    rule: str = "cvar"
    alpha: float = 0.3
    speed_target: float | None = None
    w_speed: float = 0.0
    w_cot: float = 0.0

    def episodes(self) -> list[Episode]:
        out = [Episode("push", j, phase=ph) for ph, j in self.pushes]
        out += [Episode("slope", v) for v in self.slopes]
        out += [Episode("speed", v) for v in self.speeds]
        out += [Episode("mass", v) for v in self.masses]
        out += [Episode("friction", v) for v in self.frictions]
        return out


def variables(setup: Setup) -> tuple[str, ...]:
    return NAMES + (FEEDBACK_NAMES if setup.feedback else ())


def units(start: dict[str, float], names: Sequence[str], scale: float, feedback_floor: float = 2.0) -> np.ndarray:
    """A search unit per variable: ``scale`` times its start value's magnitude, floored (as biped learn's
    scaling: 0.1 rad for the angle setpoints, 1 for the gains; 2 for the feedback gains, so that from
    zero their unit is 0.5 rad/m and rad s/m at the default scale)."""
    floors = [0.1 if n in ANGLES else feedback_floor if n in FEEDBACK_NAMES else 1.0 for n in names]
    return np.array([scale * max(abs(start[n]), f) for n, f in zip(names, floors)])


def encode(values: dict[str, float], names: Sequence[str], unit: np.ndarray) -> np.ndarray:
    return np.array([values[n] for n in names]) / unit


def decode(z: Sequence[float], names: Sequence[str], unit: np.ndarray) -> dict[str, float]:
    return {n: float(v) for n, v in zip(names, np.asarray(z, dtype=float) * unit)}


def candidate(values: dict[str, float], setup: Setup) -> tuple[Gains, ControllerConfig]:
    gains = Gains.from_mapping({n: values[n] for n in NAMES})
    controller = setup.controller
    if setup.feedback:
        controller = dataclasses.replace(
            controller, balance_feedback="swing-hip", balance_cd=values["balance_cd"], balance_cv=values["balance_cv"]
        )
    return gains, controller


def _episode_kwargs(setup: Setup, episode: Episode) -> dict[str, Any]:
    spec, initial, slope = setup.robot, setup.initial, 0.0
    if episode.kind == "slope":
        slope = episode.value
    elif episode.kind == "speed":
        initial = dataclasses.replace(initial, speed=episode.value)
    elif episode.kind == "mass":
        spec = scaled_masses(spec, episode.value)
    elif episode.kind == "friction":
        spec = dataclasses.replace(spec, friction=episode.value)
    return dict(spec=spec, initial=initial, slope_deg=slope)


def _run_nominal(task) -> dict[str, Any]:
    values, setup = task
    gains, controller = candidate(values, setup)
    traj = simulate(gains, duration=setup.nominal, spec=setup.robot, controller=controller, initial=setup.initial, record="fitness")
    s = traj.summary
    times = [st.time for st in traj.exchange_states]
    k = setup.push_step
    start = traj.exchange_states[k] if len(times) > k + 1 else None
    return {
        "score": survived_fraction(traj),
        "fell": s["fell"],
        "balance_time_s": s["balance_time_s"],
        "speed": s["mean_speed_mps"],
        "cot": s["cost_of_transport"],
        "flat": s["foot_flat_fraction"],
        "out_of_range": bool(s["joints_out_of_range"]),
        "steps": s["steps"],
        "start": start,
        "period": (times[k + 1] - times[k]) if start is not None else None,
    }


def _run_episode(task) -> float:
    values, setup, episode, start, period = task
    gains, controller = candidate(values, setup)
    if episode.kind == "push":
        if start is None:
            return 0.0  # the nominal walk never reached the push's step
        push = (start.time + episode.phase * period, episode.value)
        traj = simulate(gains, duration=setup.after, spec=setup.robot, controller=controller, start=start, push=push, record="fitness")
    else:
        traj = simulate(gains, duration=setup.episode, controller=controller, record="fitness", **_episode_kwargs(setup, episode))
    return survived_fraction(traj)


def score(nominal: dict[str, Any], perturbed: list[float], setup: Setup) -> dict[str, Any]:
    scores = [nominal["score"]] + list(perturbed)
    robust = combine(scores, setup.rule, setup.alpha)
    terms = {"robust": robust}
    if setup.speed_target and setup.w_speed:
        terms["speed"] = -setup.w_speed * min(1.0, abs(nominal["speed"] - setup.speed_target) / setup.speed_target)
    if setup.w_cot:
        cot = nominal["cot"] if (nominal["cot"] is not None and not nominal["fell"]) else 2.0
        terms["cot"] = -setup.w_cot * min(cot, 2.0)
    if nominal["out_of_range"]:
        terms["range"] = -0.5
    if nominal["flat"] < 0.5:
        terms["flat"] = -(0.5 - nominal["flat"])
    return {"R": float(sum(terms.values())), "terms": terms, "scores": scores}


def evaluate_population(zs: Sequence[np.ndarray], setup: Setup, pool, names: Sequence[str], unit: np.ndarray) -> list[dict[str, Any]]:
    """Every candidate's result; the nominal walks first (they give the push starts), then every
    other episode of the candidates whose nominal walk did not fall, spread over the workers."""
    values = [decode(z, names, unit) for z in zs]
    nominals = list(pool.map(_run_nominal, [(v, setup) for v in values], chunksize=1))
    episodes = setup.episodes()
    tasks, owners = [], []
    for i, (v, nom) in enumerate(zip(values, nominals)):
        if nom["fell"]:
            continue  # early stop: its perturbed episodes count as 0
        for ep in episodes:
            tasks.append((v, setup, ep, nom["start"], nom["period"]))
            owners.append(i)
    results = list(pool.map(_run_episode, tasks, chunksize=1)) if tasks else []
    per = [[0.0] * len(episodes) for _ in values]
    counters = [0] * len(values)
    for owner, r in zip(owners, results):
        per[owner][counters[owner]] = r
        counters[owner] += 1
    out = []
    for v, nom, p in zip(values, nominals, per):
        nom = {k: val for k, val in nom.items() if k not in ("start",)}
        out.append({"values": v, "nominal": nom, **score(nom, p, setup)})
    return out


# --- the search -----------------------------------------------------------------------------
def _setup_from_args(args) -> Setup:
    data = read_toml(args.config) if args.config else {}
    sim = sim_config_from_mapping(data, source=args.config or "defaults")
    robot = dataclasses.replace(sim.robot, timestep=args.timestep)
    return Setup(
        robot=robot, controller=sim.controller, initial=sim.initial, feedback=args.feedback,
        nominal=args.nominal, episode=args.episode, after=args.after, push_step=args.push_step,
        pushes=tuple(tuple(float(x) for x in p.split(":")) for p in args.pushes.split(",")) if args.pushes else (),
        slopes=_floats(args.slopes), speeds=_floats(args.speeds), masses=_floats(args.masses),
        frictions=_floats(args.frictions), rule=args.combine, alpha=args.alpha,
        speed_target=args.speed_target, w_speed=args.w_speed, w_cot=args.w_cot,
    )  # fmt: skip


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split(",")) if text else ()


def _start_values(path: str, setup: Setup) -> dict[str, float]:
    values = load_gains(path).to_dict()
    if setup.feedback:
        extra = {}
        p = Path(path)
        if p.exists():
            data = json.loads(p.read_text())
            extra = data.get("controller", {}) if isinstance(data, dict) else {}
        for name in FEEDBACK_NAMES:
            values[name] = float(extra.get(name, 0.0))
    return values


def _key(z: np.ndarray) -> str:
    return np.asarray(z, dtype=float).tobytes().hex()


def gait_json(values: dict[str, float], setup: Setup, extra: dict[str, Any]) -> dict[str, Any]:
    """The gains file of a found gait: the 13 gains and the robot and controller settings it needs."""
    gains, controller = candidate(values, setup)
    robot = dataclasses.replace(setup.robot, timestep=RobotSpec().timestep)
    default_robot, default_controller = RobotSpec().to_dict(), ControllerConfig().to_dict()
    return {
        "gains": gains.to_dict(),
        "robot": {k: v for k, v in robot.to_dict().items() if v != default_robot[k]},
        "controller": {k: v for k, v in controller.to_dict().items() if v != default_controller[k]},
        "initial": {k: v for k, v in dataclasses.asdict(setup.initial).items() if v != dataclasses.asdict(InitialCondition())[k]},
        **extra,
    }


def gait_toml(gait: dict[str, Any]) -> str:
    lines = []
    for table in ("robot", "controller", "initial"):
        if gait.get(table):
            lines.append(f"[{table}]")
            for k, v in gait[table].items():
                lines.append(f"{k} = {json.dumps(v)}")
            lines.append("")
    return "\n".join(lines)


def search(args) -> dict[str, Any]:
    import cma

    setup = _setup_from_args(args)
    names = variables(setup)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cache_path = out / "evaluations.jsonl"
    cache: dict[str, dict[str, Any]] = {}
    if cache_path.exists():
        for line in cache_path.read_text().splitlines():
            if line.strip():
                row = json.loads(line)
                cache[row["key"]] = row["result"]
    start_values = _start_values(args.start, setup)
    unit = units(start_values, names, args.scale, args.feedback_floor)
    z0 = encode(start_values, names, unit)
    best = {"f": math.inf}
    evaluations = 0
    popsize = args.popsize
    restarts = 0
    x_start = z0
    history = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool, cache_path.open("a") as journal:
        while evaluations < args.budget:
            es = cma.CMAEvolutionStrategy(
                x_start, args.sigma,
                # pycma seeds from the clock when given 0, so seed 0's first run takes PYCMA_SEED_FOR_ZERO instead
                {"popsize": popsize, "seed": args.seed + 1000 * restarts or PYCMA_SEED_FOR_ZERO, "verbose": -9,
                 "tolfun": 1e-4, "tolx": 1e-3},
            )  # fmt: skip
            restart_best, stalled = math.inf, 0
            while not es.stop() and evaluations < args.budget and (args.stall == 0 or stalled < args.stall):
                zs = es.ask()
                todo = [z for z in zs if _key(z) not in cache]
                if todo:
                    for z, r in zip(todo, evaluate_population(todo, setup, pool, names, unit)):
                        cache[_key(z)] = r
                        journal.write(json.dumps({"key": _key(z), "result": r}) + "\n")
                    journal.flush()
                results = [cache[_key(z)] for z in zs]
                fs = [-r["R"] for r in results]
                es.tell(zs, fs)
                evaluations += len(zs)
                i = int(np.argmin(fs))
                stalled = 0 if fs[i] < restart_best - 1e-6 else stalled + 1
                restart_best = min(restart_best, fs[i])
                if fs[i] < best["f"]:
                    best = {"f": fs[i], "z": np.asarray(zs[i]).tolist(), "result": results[i], "evaluations": evaluations}
                history.append({"evaluations": evaluations, "best_R": -best["f"], "population_best_R": -fs[i], "restart": restarts, "popsize": popsize})
                if not args.quiet:
                    print(f"{evaluations:5d} R {-fs[i]:.4f} best {-best['f']:.4f} (restart {restarts}, pop {popsize}, {time.perf_counter() - t0:.0f} s)", file=sys.stderr)
            restarts += 1
            popsize *= 2  # IPOP
            x_start = np.asarray(best["z"])
    wall = time.perf_counter() - t0
    values = best["result"]["values"]
    gait = gait_json(values, setup, {"search": {"R": -best["f"], "terms": best["result"]["terms"], "evaluations": evaluations,
                                                   "best_at": best["evaluations"], "restarts": restarts, "wall_s": wall,
                                                   "timestep_s": setup.robot.timestep, "rule": setup.rule, "alpha": setup.alpha}})  # fmt: skip
    (out / "best.json").write_text(json.dumps(gait, indent=2) + "\n")
    (out / "config.toml").write_text(gait_toml(gait))
    (out / "history.json").write_text(json.dumps(history))
    return {"best": gait, "nominal": best["result"]["nominal"], "scores": best["result"]["scores"],
            "labels": ["nominal"] + [e.label for e in setup.episodes()], "wall_s": wall, "evaluations": evaluations}  # fmt: skip


# --- the held-out grid -----------------------------------------------------------------------
GRID_PHASES = (0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875)
GRID_IMPULSES = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0)  # N s, both signs
GRID_SLOPES = (-5.0, -4.0, -3.0, -2.5, -2.0, -1.5, -1.0, -0.5, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0)
GRID_SPEEDS = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2)
GRID_MASSES = (0.8, 0.85, 0.9, 0.95, 1.05, 1.1, 1.15, 1.2)
GRID_FRICTIONS = (0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7)


def load_gait(path: str) -> tuple[Gains, RobotSpec, ControllerConfig, InitialCondition]:
    data = json.loads(Path(path).read_text()) if Path(path).exists() else {}
    gains = load_gains(path)
    robot = RobotSpec.from_mapping(data.get("robot", {}), source=path)
    controller = ControllerConfig.from_mapping(data.get("controller", {}), source=path)
    initial = InitialCondition.from_mapping(data.get("initial", {}), source=path)
    return gains, robot, controller, initial


def _grid_case(task) -> dict[str, Any]:
    gains, robot, controller, initial, kind, value, extra, duration = task
    kwargs = dict(spec=robot, controller=controller, initial=initial, record="fitness")
    if kind == "push":
        start, t, _ = extra
        traj = simulate(gains, duration=duration, spec=robot, controller=controller, start=start, push=(t, value), record="fitness")
    else:
        if kind == "slope":
            kwargs["slope_deg"] = value
        elif kind == "speed":
            kwargs["initial"] = dataclasses.replace(initial, speed=value)
        elif kind == "mass":
            kwargs["spec"] = scaled_masses(robot, value)
        elif kind == "friction":
            kwargs["spec"] = dataclasses.replace(robot, friction=value)
        traj = simulate(gains, duration=duration, **kwargs)
    s = traj.summary
    ok = (not s["fell"]) and walking_at_end(traj, duration)
    return {"kind": kind, "value": value, "phase": None if kind != "push" else extra[2], "survived": bool(ok),
            "balance_time_s": s["balance_time_s"]}  # fmt: skip


def _largest(values_ok: list[tuple[float, bool]], sign: float) -> float:
    best = 0.0
    for magnitude, ok in sorted((abs(v), ok) for v, ok in values_ok if v * sign > 0):
        if not ok:
            break
        best = magnitude
    return sign * best + 0.0


def _range(values_ok: list[tuple[float, bool]], nominal: float) -> list[float]:
    pairs = sorted(values_ok + [(nominal, True)])
    values = [v for v, _ in pairs]
    i = values.index(nominal)
    lo = hi = i
    while lo > 0 and pairs[lo - 1][1]:
        lo -= 1
    while hi < len(pairs) - 1 and pairs[hi + 1][1]:
        hi += 1
    return [values[lo], values[hi]]


def grid(args) -> dict[str, Any]:
    gains, robot, controller, initial = load_gait(args.gains)
    robot = dataclasses.replace(robot, timestep=args.timestep)
    t0 = time.perf_counter()
    long = simulate(gains, duration=args.long, spec=robot, controller=controller, initial=initial, record="fitness")
    s = long.summary
    report: dict[str, Any] = {
        "gains": args.gains,
        "timestep_s": args.timestep,
        "long_walk": {k: s[k] for k in ("fell", "balance_time_s", "steps", "distance_m", "mean_speed_mps", "cost_of_transport",
                                        "foot_flat_fraction", "joints_out_of_range", "saturated_fraction", "energy_audit")},  # fmt: skip
    }
    report["long_walk"]["torso_pitch_rad"] = {"mean": float(np.mean(long.torso_pitch)), "min": float(np.min(long.torso_pitch)),
                                              "max": float(np.max(long.torso_pitch))}  # fmt: skip
    cases = []
    k = args.push_step
    if len(long.exchange_states) > k + 1:
        start = long.exchange_states[k]
        period = long.exchange_states[k + 1].time - start.time
        report["push_step"] = {"index": k, "time_s": start.time, "period_s": period}
        for phase in GRID_PHASES:
            for j in GRID_IMPULSES:
                for sign in (1.0, -1.0):
                    t = start.time + phase * period + args.shift
                    cases.append((gains, robot, controller, initial, "push", sign * j, (start, t, phase), args.after))
    cases += [(gains, robot, controller, initial, "slope", v, None, args.duration) for v in GRID_SLOPES]
    cases += [(gains, robot, controller, initial, "speed", v, None, args.duration) for v in GRID_SPEEDS]
    cases += [(gains, robot, controller, initial, "mass", v, None, args.duration) for v in GRID_MASSES]
    cases += [(gains, robot, controller, initial, "friction", v, None, args.duration) for v in GRID_FRICTIONS if v != robot.friction]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        results = list(pool.map(_grid_case, cases, chunksize=2))
    pushes = {}
    for phase in GRID_PHASES:
        vo = [(r["value"], r["survived"]) for r in results if r["kind"] == "push" and r["phase"] == phase]
        if vo:
            pushes[f"{phase:g}"] = {"forward": _largest(vo, 1.0), "backward": _largest(vo, -1.0)}
    if pushes:
        pushes["every phase"] = {"forward": min(p["forward"] for p in pushes.values()),
                                 "backward": max(p["backward"] for p in pushes.values())}  # fmt: skip
    report["largest_push_Ns"] = pushes
    within = [r for r in results if r["kind"] == "push" and abs(r["value"]) <= 4.0]
    report["pushes_within_4Ns"] = {
        direction: {"survived": sum(r["survived"] for r in within if r["value"] * sign > 0),
                    "of": sum(1 for r in within if r["value"] * sign > 0)}
        for direction, sign in (("forward", 1.0), ("backward", -1.0))
    }  # fmt: skip
    nominal = {"slope": 0.0, "speed": initial.speed, "mass": 1.0, "friction": robot.friction}
    report["ranges"] = {
        kind: _range([(r["value"], r["survived"]) for r in results if r["kind"] == kind], nominal[kind])
        for kind in nominal
    }
    report["failed"] = [f"{r['kind']} {r['value']:+g}" + (f" @{r['phase']:g}" if r["phase"] is not None else "")
                        + f" ({r['balance_time_s']:.2f} s)" for r in results if not r["survived"]]  # fmt: skip
    report["cases"] = len(results)
    if args.floquet:
        try:  # the module's name on main since the lead's refactor
            from biped.experiments.cycle import analyze
        except ImportError:
            from biped.experiments.limit_cycle import analyze
        from biped.sim.config import SimConfig

        # biped analyze's 30 s walk; biped.experiments.limit_cycle._energy fails (a shape mismatch) when the
        # last cycle ends on the walk's last tick, so a second try walks 31 s
        for duration in (30.0, 31.0):
            try:
                cycle = analyze(gains, duration=duration, sim=SimConfig(robot=robot, controller=controller, initial=initial))
            except ValueError as error:
                report["floquet"] = {"error": f"{duration:g} s: {error}"}
                continue
            report["floquet"] = {"duration_s": duration, "max_floquet": cycle.max_floquet,
                                 "max_floquet_interval": cycle.max_floquet_interval, "converged": cycle.converged,
                                 "reason": cycle.reason, "band": cycle.band}  # fmt: skip
            break
    report["wall_s"] = time.perf_counter() - t0
    return report


def compare(args) -> dict[str, Any]:
    """How many verdicts two grid reports (``grid``'s JSON output) disagree on."""
    def failed(path):
        report = json.loads(Path(path).read_text())
        return {f.rsplit(" (", 1)[0] for f in report["failed"]}, report["cases"]

    (a, n), (b, m) = failed(args.a), failed(args.b)
    differ = sorted(a ^ b)
    return {"a": args.a, "b": args.b, "cases": [n, m], "failed": [len(a), len(b)], "differ": len(differ),
            "differ_pushes": sum(1 for f in differ if f.startswith("push")), "cases_that_differ": differ}  # fmt: skip


# --- the cost of one evaluation --------------------------------------------------------------
def timing(args) -> dict[str, Any]:
    out = {}
    for ts in _floats(args.timesteps):
        args.timestep = ts
        setup = _setup_from_args(args)
        values = _start_values(args.start, setup)
        t = time.perf_counter()
        nom = _run_nominal((values, setup))
        scores = [_run_episode((values, setup, ep, nom["start"], nom["period"])) for ep in setup.episodes()]
        wall = time.perf_counter() - t
        simulated = setup.nominal + sum(setup.after if e.kind == "push" else setup.episode for e in setup.episodes())
        out[f"{ts:g}"] = {"wall_s": wall, "episodes": 1 + len(setup.episodes()), "simulated_s": simulated,
                          "nominal_fell": nom["fell"], "scores": scores}  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in ("search", "time"):
        p = sub.add_parser(name)
        p.add_argument("--start", required=True)
        p.add_argument("--config")
        p.add_argument("--feedback", action="store_true")
        p.add_argument("--nominal", type=float, default=20.0)
        p.add_argument("--episode", type=float, default=8.0)
        p.add_argument("--after", type=float, default=6.0)
        p.add_argument("--push-step", type=int, default=4)
        p.add_argument("--pushes", default=",".join(f"{ph}:{j}" for ph, j in Setup.pushes), help="phase:impulse,...")
        p.add_argument("--slopes", default="3.5,-3.5")
        p.add_argument("--speeds", default="0.5,1.0")
        p.add_argument("--masses", default="0.9,1.1")
        p.add_argument("--frictions", default="0.35")
        p.add_argument("--combine", default="cvar", choices=("mean", "min", "cvar"))
        p.add_argument("--alpha", type=float, default=0.3)
        p.add_argument("--speed-target", type=float)
        p.add_argument("--w-speed", type=float, default=0.0)
        p.add_argument("--w-cot", type=float, default=0.0)
        p.add_argument("--timestep", type=float, default=0.001)
        if name == "search":
            p.add_argument("--budget", type=int, default=1500)
            p.add_argument("--popsize", type=int, default=12)
            p.add_argument("--sigma", type=float, default=0.5, help="CMA-ES step size in search units")
            p.add_argument("--scale", type=float, default=0.25, help="a search unit, as a fraction of each start value")
            p.add_argument("--seed", type=int, default=0)
            p.add_argument("--stall", type=int, default=12, help="restart after this many generations without a better best (0: never)")
            p.add_argument("--feedback-floor", type=float, default=FEEDBACK_FLOOR, help="the feedback gains' unit floor (rad/m, rad s/m)")
            p.add_argument("--workers", type=int, default=2)
            p.add_argument("--out", required=True)
            p.add_argument("--quiet", action="store_true")
        else:
            p.add_argument("--timesteps", default="0.001,0.0015")
    p = sub.add_parser("grid")
    p.add_argument("--gains", required=True)
    p.add_argument("--timestep", type=float, default=0.001)
    p.add_argument("--long", type=float, default=60.0)
    p.add_argument("--push-step", type=int, default=10)
    p.add_argument("--after", type=float, default=15.0)
    p.add_argument("--shift", type=float, default=0.0, help="s added to every push time (a sensitivity check)")
    p.add_argument("--floquet", action="store_true", help="also biped analyze's Floquet multipliers (30 s walk)")
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--workers", type=int, default=2)
    p = sub.add_parser("compare")
    p.add_argument("a")
    p.add_argument("b")
    args = parser.parse_args()
    result = {"search": search, "grid": grid, "time": timing, "compare": compare}[args.command](args)
    print(json.dumps(result, indent=1, default=str))


if __name__ == "__main__":
    main()
