import json
from pathlib import Path
import sqlite3

import numpy as np
import pytest

from _cli import assert_one_line_error, run_cli, run_main
from _images import assert_drawn, png_pixels
from biped.control.gains import NAMES, PAPER_ORDER, load_gains
from biped.errors import BipedError
from biped.experiments.journal import Journal
from biped.experiments.learn import LearnConfig, Scaling, learn_in_folder, run_learning
from biped.sim.gait import verdict
from biped.sim.config import EpisodeConfig, SimConfig
from _journals import journal_rows, learn_killed_after

SHORT = SimConfig(episode=EpisodeConfig(duration=2.0))  # a short episode keeps the tests quick
SHORT_TOML = "[episode]\nduration = 2.0\n[learn]\nexecutor = 'serial'\n"


def test_scaling_is_a_quarter_of_each_start_value():
    p0 = load_gains("p0")
    s = Scaling.around(p0, 0.25)
    assert s.unit[NAMES.index("ka1")] == pytest.approx(0.25 * p0.ka1)
    assert s.unit[NAMES.index("theta_sp3")] == pytest.approx(0.25 * 0.1)  # 0.07 rad is floored at 0.1
    z = s.to_scaled(p0.to_vector())
    assert np.allclose(s.to_gains_vector(z), p0.to_vector())


@pytest.mark.slow
def test_learning_improves_on_p0_and_journals_every_evaluation(tmp_path):
    config = LearnConfig(max_evals=30, executor="serial")
    result = learn_in_folder(tmp_path, config, sim=SHORT, render=False)
    assert result.nfev == 30 and result.simulated == 30
    assert result.best_record["fitness"]["F_t"] > result.start_record["fitness"]["F_t"]
    best = json.loads((tmp_path / "best.json").read_text())
    assert set(best) >= {"gains", "fitness", "summary", "verdict", "start", "evaluations"}
    assert load_gains(tmp_path / "best.json") == result.best
    with Journal(tmp_path / "journal.sqlite") as journal:
        rows = list(journal.rows())
    assert len(rows) == 30
    assert rows[0]["gains"] == pytest.approx(load_gains("p0").to_dict())  # the start is evaluated first
    assert max(r["fitness"]["F_t"] for r in rows) == best["fitness"]["F_t"]
    assert_drawn(png_pixels(tmp_path / "learning_curve.png"))
    assert "[learn]" in (tmp_path / "config.toml").read_text()


@pytest.mark.slow
def test_the_paper_order_is_followed():
    seen = []

    def objective(x):
        seen.append(np.asarray(x))
        return {"fitness": dict(F_l=0, F_b=0, F_e=0, F_c=0, F_t=-float(np.sum((x - 1) ** 2))),
                "summary": dict(steps=0, fell=True, distance_m=0.0, balance_time_s=0.0)}

    run_learning(LearnConfig(max_evals=6, executor="serial"), objective=objective)
    start = load_gains("p0").to_vector()
    moved = {NAMES[i] for x in seen[1:5] for i in np.flatnonzero(~np.isclose(x, start))}
    assert moved == {"kp1"}  # the first line search is along kp1, the paper's first variable


@pytest.mark.slow
def test_same_result_from_every_optimizer_seed():
    config = LearnConfig(max_evals=12, executor="serial", optimizer="random", seed=3)
    a = run_learning(config, sim=SHORT)
    b = run_learning(config, sim=SHORT)
    assert a.best == b.best and a.best_record["fitness"] == b.best_record["fitness"]


def test_verdicts():
    assert verdict(dict(fell=True, steps=5, distance_m=2.0)) == "falls"
    assert verdict(dict(fell=False, steps=10, distance_m=4.0)) == "walks"
    assert verdict(dict(fell=False, steps=0, distance_m=0.05)) == "stands"


@pytest.mark.slow
def test_killed_run_resumes_to_the_same_result(tmp_path):
    cfg = tmp_path / "short.toml"
    cfg.write_text(SHORT_TOML)
    args = ["learn", "--config", cfg, "--max-evals", "40", "--no-render", "--quiet"]
    # the reference: one uninterrupted run
    ref = run_cli(*args, "--out", tmp_path / "ref")
    assert ref.returncode == 0, ref.stderr
    # the same run, killed with SIGKILL part-way
    run_dir = tmp_path / "killed"
    done_before = learn_killed_after(args, run_dir, 12, within=120)
    assert 12 <= done_before < 40
    assert not (run_dir / "best.json").exists()
    resumed = run_cli("learn", "--resume", run_dir, "--no-render", "--quiet")
    assert resumed.returncode == 0, resumed.stderr
    assert f"({40 - done_before} simulated now" in resumed.stdout  # nothing repeated
    ref_best = json.loads((tmp_path / "ref" / "best.json").read_text())
    got_best = json.loads((run_dir / "best.json").read_text())
    assert got_best["gains"] == ref_best["gains"] and got_best["fitness"] == ref_best["fitness"]
    assert journal_rows(run_dir / "journal.sqlite") == 40  # nothing lost, nothing twice


@pytest.mark.slow
def test_a_folder_is_not_overwritten_and_resume_needs_a_run(tmp_path):
    learn_in_folder(tmp_path, LearnConfig(max_evals=3, executor="serial"), sim=SHORT, render=False)
    with pytest.raises(BipedError, match="already holds a learning run"):
        learn_in_folder(tmp_path, LearnConfig(max_evals=3, executor="serial"), sim=SHORT, render=False)
    with pytest.raises(BipedError, match=r"other inputs than these \(\[learn\] seed: 0 in the run, 1 now\)"):
        learn_in_folder(tmp_path, LearnConfig(max_evals=3, executor="serial", seed=1), sim=SHORT, render=False, resume=True)
    with pytest.raises(BipedError, match="no learning run to resume"):
        learn_in_folder(tmp_path / "empty", LearnConfig(), resume=True)


@pytest.mark.slow
@pytest.mark.parametrize(
    "toml, fragment",
    [
        ("[learn]\nmax_evalz = 3\n", "unknown learn parameter 'max_evalz'"),
        ("[learn]\nmax_evals = 'many'\n", "learn.max_evals must be an integer"),
        ("[learn]\nmax_evals = -5\n", "learn.max_evals must be >= 1"),
        ("[learn]\nweights = [3, 2, 1]\n", "weights must be four numbers"),
        ("[learn]\noptimizer = 'adam'\n", "unknown optimizer 'adam'"),
        ("[learn]\noptions = {dd = 0.2}\n", "unknown option 'dd' for optimizer powell"),
        ("[fitness]\nmax_speed = -1.0\n", "fitness.max_speed must be > 0"),
        ("[episode]\nduration = 0\n", "episode.duration must be > 0"),
    ],
)
def test_bad_learn_config_is_one_line_exit_2(tmp_path, toml, fragment, capfd):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(toml)
    assert_one_line_error(run_main(capfd, "learn", "--config", cfg, "--out", tmp_path / "run"), fragment)
    assert not (tmp_path / "run" / "journal.sqlite").exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--weights", "3,2,1"], "--weights needs 4"),
        (["--max-evals", "0"], "must be >= 1"),
        (["--max-evals", "-3"], "must be >= 1"),
        (["--optimizer", "sgd"], "unknown optimizer 'sgd'"),
        (["--start", "nowhere.json"], "no gains named 'nowhere.json'"),
        (["--resume", "x", "--seed", "2"], "drop --seed"),
    ],
)
def test_bad_learn_options(tmp_path, args, fragment, capfd):
    assert_one_line_error(run_main(capfd, "learn", *args, "--out", tmp_path / "r", "--quiet"), fragment)


@pytest.mark.slow
def test_shipped_experiments_and_their_errors(tmp_path, capfd):
    assert_one_line_error(run_main(capfd, "learn", "--experiment", "moonwalk", "--out", tmp_path / "r"), "unknown experiment 'moonwalk'")
    cfg = tmp_path / "c.toml"
    cfg.write_text("[episode]\nduration = 1.0\n")
    assert_one_line_error(
        run_main(capfd, "learn", "--experiment", "limit-cycle", "--config", cfg, "--out", tmp_path / "r"), "either --experiment or --config"
    )
    from biped.experiments.registry import experiment
    from biped.experiments.config import read_toml, sim_config_from_mapping, fitness_config_from_mapping

    data = read_toml(experiment("limit-cycle").path())
    sim, fit = sim_config_from_mapping(data), fitness_config_from_mapping(data)
    assert len(sim.perturbations) == 5 and fit.extra_horizon > 0 and fit.flat_weight > 0
    # what the file says, value by value (limit-cycle.toml): 20 s scored plus 10 s, under 5 perturbations
    p = sim.perturbations
    assert (p.pushes, p.slopes, p.mass_changes, p.combine) == (((8.0, 4.0), (8.0, -4.0)), (2.0, -2.0), (10.0,), "mean")
    assert (sim.episode.duration, fit.extra_horizon, fit.flat_weight, fit.periodic_weight, fit.setpoint_floor) == (
        20.0, 10.0, 1.0, 1.0, 0.1)
    assert len(sim.episodes()) == 6  # the nominal walk and the five perturbed ones
    LearnConfig.from_mapping(data["learn"])  # the experiment's [learn] table is valid


@pytest.mark.slow
def test_a_config_that_changes_its_starts_learned_settings_says_so_and_one_that_keeps_them_is_quiet(tmp_path, capfd):
    """A copy of robust.toml that continues from robust would replace robust's learned law gains with 20."""
    from biped.control.gains import load_gain_set

    learned = load_gain_set("robust").settings["controller"]
    cfg = tmp_path / "c.toml"
    cfg.write_text(SHORT_TOML + "start = 'robust'\nmax_evals = 1\n[controller]\nloading_ankle_gain = 20.0\n"
                   f"knee_hold_gain = {learned['knee_hold_gain']!r}\n[perturbations]\n")
    proc = run_main(capfd, "learn", "--config", cfg, "--out", tmp_path / "r", "--quiet", "--no-render")
    assert proc.returncode == 0, proc.stderr
    # one line, naming the one value the config changes (knee_hold_gain is written as learned: not named)
    assert proc.stderr.splitlines() == [
        f"biped learn: note: the config changes settings of the start robust: [controller] loading_ankle_gain "
        f"{learned['loading_ankle_gain']!r} -> 20.0 (delete a key from the config to learn from the start's value)"]
    best = json.loads((tmp_path / "r" / "best.json").read_text())
    assert best["controller"]["loading_ankle_gain"] == 20.0  # the config's value is the one learned from, as said
    assert best["controller"]["knee_hold_gain"] == learned["knee_hold_gain"]
    cfg.write_text(SHORT_TOML + "start = 'robust'\nmax_evals = 1\n[perturbations]\n")  # the start's values
    proc = run_main(capfd, "learn", "--config", cfg, "--out", tmp_path / "r2", "--quiet", "--no-render")
    assert proc.returncode == 0 and proc.stderr == ""


def test_a_journal_from_another_version_is_a_one_line_error(tmp_path):
    path = tmp_path / "journal.sqlite"
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE evaluations (seq INTEGER PRIMARY KEY, key BLOB, F_t REAL)")
    with pytest.raises(BipedError, match="written by another version of biped"):
        Journal(path)


@pytest.mark.slow
def test_the_papers_learning_ends_in_the_shipped_paper_gains(tmp_path):
    """`biped learn` with its defaults (on two workers, evaluating ahead) gives the shipped `paper` set.

    Bit for bit on one machine; the shipped set was made on another, where
    results agree to ~1e-11 (MuJoCo's and numba's floating point), hence rtol.
    """
    with Journal(tmp_path / "journal.sqlite") as journal:
        result = run_learning(LearnConfig(workers=2), journal=journal)
    assert result.nfev == 172 and result.success and result.message.startswith("converged")
    np.testing.assert_allclose(result.best.to_vector(), load_gains("paper").to_vector(), rtol=1e-9, atol=0)
    assert result.best_record["summary"]["steps"] == 13
    assert result.best_record["fitness"]["F_t"] == pytest.approx(2.3628780, abs=1e-6)


@pytest.mark.slow
def test_the_after_walk_and_fig6_use_the_best_learned_controller_constants(tmp_path, monkeypatch):
    """With [learn] variables, the best's balance_cd/cv are part of its gains: the after filmstrip,
    animation and trajectory (and biped figure fig6) walk them, not the start's."""
    from biped.experiments import figures
    from biped.sim.trajectory import Trajectory
    from biped.viz import filmstrip

    cfg = tmp_path / "feedback.toml"
    cfg.write_text('[controller]\nbalance_feedback = "swing-hip"\n\n[episode]\nduration = 2.0\n\n'
                   '[learn]\nstart = "walker"\nvariables = ["balance_cd", "balance_cv"]\noptimizer = "random"\n'
                   'max_evals = 6\nseed = 3\n')  # fmt: skip
    run = tmp_path / "run"
    proc = run_cli("learn", "--config", cfg, "--out", run, "--quiet")
    assert proc.returncode == 0, proc.stderr
    best = json.loads((run / "best.json").read_text())
    assert best["controller"]["balance_cd"] != 0.0  # the best's own constants, not the start's 0
    after = Trajectory.load(run / "after_trajectory.npz")
    for key in ("steps", "distance_m", "balance_time_s", "energy_J"):
        assert after.summary[key] == best["summary"][key], key

    drawn = []
    monkeypatch.setattr(filmstrip, "before_after_filmstrip", lambda b, a, path, **kw: drawn.append((b, a)) or Path(path))
    figures.fig6(run, tmp_path / "fig6.png")
    (before_traj, after_traj), = drawn
    assert after_traj.summary["distance_m"] == best["summary"]["distance_m"]
    assert before_traj.summary["distance_m"] == best["start"]["summary"]["distance_m"]


def test_powell_with_learned_controller_constants_takes_an_order_over_all_of_them():
    """The pre-flight check builds the optimiser at the run's size (13 gains + [learn] variables): Powell's
    order naming all 15 is taken (it was checked against 13 and refused), and one naming 14 is refused."""
    from biped.experiments.learn import check_optimizer_settings

    order = ("theta_sp3",) + tuple(n for n in PAPER_ORDER if n != "theta_sp3") + ("balance_cv", "balance_cd")
    config = LearnConfig(optimizer="powell", variables=("balance_cd", "balance_cv"), order=order, max_evals=3)
    assert config.optimizer_options()["order"][-2:] == [14, 13]
    check_optimizer_settings(config, load_gains("walker"), SimConfig())  # no error
    check_optimizer_settings(config, None)  # an automatic start: the scaled ones, at the same size
    with pytest.raises(BipedError, match="learn.order must name each learned variable once"):
        LearnConfig(optimizer="powell", variables=("balance_cd", "balance_cv"), order=order[:-1])


# --------------------------------------------------------------------------- optimizers from the registry


def test_learning_options_restate_no_params_default():
    """Every optimizer constant lives once: the learning layer names only what it changes."""
    from biped.experiments.config import LEARNING_OPTIONS
    from biped.optimize.methods import METHODS

    assert set(LEARNING_OPTIONS) <= set(METHODS)
    for method, options in LEARNING_OPTIONS.items():
        defaults = METHODS[method].options
        assert set(options) <= set(defaults), method
        assert all(value != defaults[name] for name, value in options.items()), method
    config = LearnConfig(optimizer="powell")
    assert "d" not in config.optimizer_options()  # the paper's d = 0.1 is PowellParams' own default
    from biped.optimize.methods import params

    assert params(METHODS["powell"], config.optimizer_options()).d == 0.1


def test_a_registered_optimizer_is_in_learn_help_and_learns_with_optimizer(tmp_path, capsys):
    """Registering a method is the one declaration: `biped learn --help` lists it, --optimizer runs it."""
    import dataclasses

    from biped.cli import main
    from biped.optimize.base import Optimizer
    from biped.optimize.methods import METHODS, Method, register
    from biped.settings import setting

    @dataclasses.dataclass(frozen=True)
    class NudgeParams:
        step: float = setting(0.5, unit="units of x", doc="How far the second point is from x0 in every coordinate.")

    class Nudge(Optimizer):
        """x0, then x0 + step: the smallest method that asks twice."""

        def __init__(self, x0, params):
            super().__init__()
            self._points = [[np.array(x0)], [np.array(x0) + params.step]]

        def ask(self):
            return self._points[0]

        def tell(self, points, values, records=None):
            self._count_new(points)
            self._points.pop(0)
            self.nit += 1
            if not self._points:
                self.success, self.message = True, "nudged once"

        def stop(self):
            return not self._points

    register(Method("nudge", "x0 and x0 + step, for the registry test", NudgeParams,
                    lambda x0, rng, p, max_evals: Nudge(x0, p), True))  # fmt: skip
    try:
        with pytest.raises(SystemExit) as done:
            main(["learn", "--help"])
        assert done.value.code == 0
        help_text = capsys.readouterr().out
        names = list(METHODS)  # registration order, the new one last (optional methods such as optuna-gp too)
        assert names[0] == "powell" and names[-1] == "nudge" and {"scipy-powell", "nelder-mead", "cma", "random"} <= set(names)
        assert "powell (default), " + ", ".join(names[1:]) in " ".join(help_text.split())
        assert "nudge x0 and x0 + step, for the registry test" in " ".join(help_text.split())

        cfg = tmp_path / "short.toml"
        cfg.write_text(SHORT_TOML)
        out = tmp_path / "run"
        code = main(["learn", "--config", str(cfg), "--optimizer", "nudge", "--max-evals", "5", "--no-render",
                     "--quiet", "--out", str(out)])  # fmt: skip
        assert code == 0, capsys.readouterr().err
        assert "nudged once" in capsys.readouterr().out
        assert journal_rows(out / "journal.sqlite") == 2
        assert 'optimizer = "nudge"' in (out / "config.toml").read_text()
    finally:
        METHODS.pop("nudge", None)
    with pytest.raises(SystemExit) as refused:  # unregistered again: one line, exit 2
        main(["learn", "--optimizer", "nudge", "--out", str(tmp_path / "gone")])
    assert refused.value.code == 2 and "unknown optimizer 'nudge'" in capsys.readouterr().err


@pytest.mark.parametrize("args, fragment", [
    ((load_gains("p0"), float("nan")), "the scaling's scale must be finite, got nan"),  # was: every unit NaN, silently
    ((load_gains("p0"), -0.25), "the scaling's scale must be > 0"),
    (("p0", 0.25), "Scaling.around needs biped.Gains or a vector of numbers as its start, got 'p0'"),
    (([1.0, 2.0], 0.25), "Scaling.around's start must be 13 finite numbers (kp1, "),
    (([float("nan")] * 13, 0.25), "Scaling.around's start must be 13 finite numbers"),
])  # fmt: skip
def test_scaling_refuses_a_bad_scale_or_start_in_one_line(args, fragment):
    with pytest.raises(BipedError) as err:
        Scaling.around(*args)
    assert fragment in str(err.value)


@pytest.mark.parametrize("args, kwargs, fragment", [
    (("powell",), {}, "the learning's config must be a biped LearnConfig, got str 'powell'"),  # an AttributeError
    ((LearnConfig(max_evals=1),), dict(sim={}), "the learning's sim must be a biped SimConfig, got dict"),
    ((LearnConfig(max_evals=1),), dict(start="p0"), "start must be a biped Gains (a name or file: load_gains(...)"),
    ((LearnConfig(max_evals=1),), dict(fitness_config="x"), "fitness_config must be a biped FitnessConfig"),
])  # fmt: skip
def test_run_learning_arguments_of_the_wrong_type_are_one_line(args, kwargs, fragment):
    with pytest.raises(BipedError) as err:
        run_learning(*args, **kwargs)
    assert fragment in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("scale", [10.01, 1e6, 1e308])
def test_a_learn_scale_beyond_10_is_refused_before_the_run_folder(scale, tmp_path, capfd):
    """1e308 overflowed every unit: the run folder was made, then 'gain kp1 must be finite, got nan' and two
    numpy warnings (five lines); 1e6 learned with steps of 1e5 times each gain."""
    config = tmp_path / "c.toml"
    config.write_text(f"[learn]\nscale = {scale!r}\n")
    proc = run_main(capfd, "learn", "--config", config, "--max-evals", "2", "--executor", "serial", "--quiet",
                    "--no-render", "--out", tmp_path / "run")  # fmt: skip
    assert_one_line_error(proc, f"learn.scale must be at most 10, got {scale:g}; at 10 Powell's first step")
    assert not (tmp_path / "run").exists()
    assert LearnConfig(scale=10.0).scale == 10.0


def test_scaling_units_beyond_the_float_range_are_one_line():
    with pytest.raises(BipedError, match="the scaling's units overflow the float range"):
        Scaling.around(load_gains("p0"), 1e308)


@pytest.mark.parametrize("optimizer, options", [("powell", "{min_step = 1e308}"), ("nelder-mead", "{initial_step = 1e308}")])
def test_an_optimiser_step_beyond_the_float_range_is_one_line_and_keeps_the_journal(optimizer, options, tmp_path, capfd):
    """Was: a NumPy overflow warning, then 'gain kp1 must be finite, got inf' (two or three lines)."""
    config = tmp_path / "c.toml"
    config.write_text(f'[episode]\nduration = 0.5\n[learn]\noptimizer = "{optimizer}"\noptions = {options}\n')
    proc = run_main(capfd, "learn", "--config", config, "--max-evals", "2", "--executor", "serial", "--quiet",
                    "--no-render", "--out", tmp_path / "run")  # fmt: skip
    assert_one_line_error(proc, "the optimiser stepped to kp1 = ")
    assert "beyond the float range; give [learn] options with smaller steps" in proc.stderr
    assert journal_rows(tmp_path / "run" / "journal.sqlite") == 1  # the start's evaluation is kept


@pytest.mark.parametrize("variable, mode, on", [
    ("loading_brake_gain", "loading_brake", "stance-rate"), ("balance_cd", "balance_feedback", "swing-hip"),
    ("push_off_step_gain", "push_off_step", "duration"), ("mirror_step_offset", "mirror_step", "stance-lean"),
])  # fmt: skip
def test_a_learned_constant_whose_law_is_off_is_refused_before_the_run_folder(variable, mode, on, tmp_path, capfd):
    """[learn] variables naming a constant no walk reads (its law off) was learned without a word: the budget spent
    on nothing and the run's best reporting it as learned (research/hostile/probe.py, s13)."""
    import dataclasses

    from biped.control.config import ControllerConfig

    config = tmp_path / "off.toml"
    config.write_text(f"[episode]\nduration = 0.5\n[learn]\nvariables = ['{variable}']\nexecutor = 'serial'\n")
    proc = run_main(capfd, "learn", "--config", config, "--max-evals", "1", "--quiet", "--no-render", "--out", tmp_path / "run")
    assert_one_line_error(proc, f"learn.variables names {variable}, but controller.{mode} is 'off', so no walk reads "
                                f"it; turn its law on ([controller] {mode} = ...) or leave {variable} out of learn.variables")
    assert not (tmp_path / "run").exists()
    learn = LearnConfig(max_evals=1, executor="serial", variables=(variable,))
    with pytest.raises(BipedError, match=f"controller.{mode} is 'off'"):
        run_learning(learn, sim=SHORT)
    on_sim = dataclasses.replace(SHORT, controller=ControllerConfig(**{mode: on}))
    from biped.experiments.learn import check_variables_act

    check_variables_act(learn, on_sim)  # with its law on, the same constant is learned


@pytest.mark.parametrize("kwargs, message", [
    (dict(journal="x"), "journal must be a biped Journal"), (dict(journal={}), "journal must be a biped Journal"),
    (dict(progress="x"), "progress must be a function"), (dict(objective=5), "objective must be a function"),
    (dict(evaluate_ahead="no"), "evaluate_ahead must be True or False"),
])
def test_run_learning_refuses_arguments_of_the_wrong_kind_before_it_evaluates(kwargs, message):
    # journal="x" was AttributeError: 'str' object has no attribute 'lookup', after the start (hostile api3, s14)
    from biped.experiments.learn import run_learning

    with pytest.raises(BipedError, match=message):
        run_learning(LearnConfig(max_evals=1, executor="serial"), **kwargs)


@pytest.mark.parametrize("kwargs, message", [
    (dict(start="p0"), "start must be a biped Gains"), (dict(start={}), "start must be a biped Gains"),
    (dict(render="no"), "render must be True or False"), (dict(resume=None), "resume must be True or False"),
    (dict(on_start=5), "on_start must be a function"), (dict(out=None), "folder must be a path"),
    (dict(out={}), "folder must be a path"),
])
def test_learn_in_folder_refuses_arguments_of_the_wrong_kind_before_the_folder(kwargs, message, tmp_path):
    # start="p0" was AttributeError: 'str' object has no attribute 'to_vector'; render="no" was taken as True
    from biped.experiments.learn import learn_in_folder

    args = dict(out=tmp_path / "run", config=LearnConfig(max_evals=1, executor="serial")) | kwargs
    with pytest.raises(BipedError, match=message):
        learn_in_folder(**args)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("value", [None, 0.5, "x", np.zeros(3), np.zeros((2, 13)), 10**400])
def test_scaling_of_no_vector_of_its_size_is_one_line(value):
    # None broadcast over every unit (to_scaled) or was an IndexError (to_gains_vector); 10**400 an OverflowError
    from biped.experiments.learn import Scaling

    scaling = Scaling.around(load_gains("p0"), 0.25)
    with pytest.raises(BipedError, match="the scaling's x must be 13 numbers"):
        scaling.to_scaled(value)
    with pytest.raises(BipedError, match="the scaling's z must be 13 numbers"):
        scaling.to_gains_vector(value)


@pytest.mark.parametrize("names", [None, "kp1", [1] * 13, ["nope"] * 13])
def test_scaling_around_of_names_that_are_not_the_variables_is_one_line(names):
    from biped.experiments.learn import Scaling

    with pytest.raises(BipedError, match="Scaling.around's names must be a sequence"):
        Scaling.around(load_gains("p0"), 0.25, names)


@pytest.mark.parametrize("unit", [None, "x", {}, float("nan"), 0.0, -1.0, 1.0, [1.0, 0.0], [1.0, float("inf")],
                                  np.ones((2, 13)), [], [10**400]])  # fmt: skip
def test_a_scaling_of_a_unit_that_is_no_unit_vector_is_one_line(unit):
    """Scaling(unit) took anything: None, a text, NaN, 0 or -1 made every optimiser step nonsense."""
    from biped.experiments.learn import Scaling

    with pytest.raises(BipedError, match="a Scaling's unit must be one vector of positive finite numbers"):
        Scaling(unit)
    scaling = Scaling([0.5, 2])  # a list of numbers is a unit vector
    assert isinstance(scaling.unit, np.ndarray) and scaling.unit.dtype == float and scaling.unit.tolist() == [0.5, 2.0]
