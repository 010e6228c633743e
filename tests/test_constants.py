"""The default constants, each pinned against the paper or the reason its docstring gives.

A test that reads a limit back from the config cannot see that limit change:
these name the value.  Each row is (where, field, value, why); a failure
names the constant.  To change a default on purpose, change it here too,
with its new reason.
"""

from __future__ import annotations

import pytest

from biped.control.config import ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, Phase
from biped.control.gains import load_gains
from biped.criteria import FitnessConfig
from biped.robot.physics import LegState, Measurement
from biped.robot.spec import RobotSpec
from biped.sim.config import EpisodeConfig, Perturbations
from biped.sim.initial import InitialCondition

PINNED = [
    # the paper, section II
    (ControllerConfig, "control_period", 0.003, "the paper's sample time Ts = 3 ms"),
    (EpisodeConfig, "duration", 5.5, "the paper's total simulation time Te = 5.5 s"),
    (InitialCondition, "speed", 0.75, "the paper's initial torso velocity of 0.75 m/s"),
    # Table I is pinned in tests/test_spec.py; the rest of RobotSpec, as documented there
    (RobotSpec, "timestep", 0.001, "the physics step: three per control period"),
    (RobotSpec, "heel_offset", 0.050, "the ankle 50 mm in front of the heel, as in a human foot"),
    (RobotSpec, "ankle_height", 0.050, "the ankle axis 50 mm above the sole"),
    (RobotSpec, "ankle_stiffness", 10.0, "3 N m at a 0.3 rad deflection, a quarter of the tipping torque"),
    (RobotSpec, "hip_stiffness", 5.0, "soft enough that the controller sets the posture"),
    (RobotSpec, "knee_damping", 2.0, "what lets a bent knee land without buckling"),
    (RobotSpec, "ankle_damping", 2.0, "benchmarks/variants.py: 90 of 300 walked with 2.0, 5 with 0.2"),
    (RobotSpec, "hip_torque_limit", 40.0, "hip motors"),
    (RobotSpec, "ankle_torque_limit", 20.0, "ankle motors"),
    (RobotSpec, "contact_timeconst", 0.005, "five physics steps, the stiffest stable contact"),
    # ControllerConfig, as documented there
    (ControllerConfig, "force_filter_tau", 0.015, "smooths a 5-10 ms heel strike spike"),
    (ControllerConfig, "support_ankle_dorsi_limit", 5.5, "93 % of the 5.9 N m heel tipping torque"),
    (ControllerConfig, "support_ankle_plantar_limit", 11.5, "93 % of the 12.4 N m toe tipping torque"),
    (ControllerConfig, "support_ankle_bound", "load", "benchmarks/variants.py: 90 walked with load, 24 constant"),
    (ControllerConfig, "cop_margin", 0.8, "the centre of pressure within 80 % of the sole's levers"),
    (ControllerConfig, "contact_threshold", 1.0, "well above solver noise, well below a foot's load"),
    (ControllerConfig, "ready_lean_tolerance", 0.05, "Support Ready: the leg within 0.05 rad of vertical"),
    (ControllerConfig, "knee_stretched_tolerance", 0.02, "Knee Stretched: within 0.02 rad of the kneecap"),
    (ControllerConfig, "fall_height_fraction", 0.7, "Robot Falling: torso COM below 70 % of standing"),
    (ControllerConfig, "max_airborne_time", 0.03, "Robot Falling: no flight phase; 30 ms for a bouncing heel"),
    # FitnessConfig's measured normalisers (benchmarks/fitness_constants.py)
    (FitnessConfig, "max_speed", 1.1, "the fastest 5.5 s walk of 300 random gain sets: 1.112 m/s"),
    (FitnessConfig, "e_max_step", 18.2, "the median work of a falling step in that sample"),
    (FitnessConfig, "max_step_rate", 15 / 5.5, "the most steps in that sample: 15 in 5.5 s"),
    # Perturbations: what a [perturbations] table that does not name a key asks for (and journals)
    (Perturbations, "push_step", 4, "phase pushes after exchange 4, past the start (the referee's 5 held out)"),
    (Perturbations, "push_horizon", 6.0, "a phase-pushed episode walks 6 s on from its exchange, scored over them"),
    (Perturbations, "combine", "mean", "the paper's one episode generalised: the mean over the episodes"),
    (Perturbations, "combined", "all", "every criterion combined over the episodes"),
    (Perturbations, "cvar_alpha", 0.25, "cvar averages the worst quarter of the episodes"),
    (Perturbations, "early_stop", False, "every candidate walks every episode unless a config asks"),
    # ControllerConfig's opt-in laws: what a config that switches a law on without naming a key gets (each field's doc)
    (ControllerConfig, "retraction_delay", 0.0, "retraction starts at once: the whole of RELEASE retracts"),
    (ControllerConfig, "speed_start", 0.65, "cruise from 0.9 m/s fell at 4.5 s; from 0.65 m/s it walked 30 s"),
    (ControllerConfig, "speed_self", 0.0, "the gain set's own gains are no anchor of the schedule"),
    (ControllerConfig, "swing_timing_gain", 0.0, "swing timing does nothing until learned"),
    (ControllerConfig, "push_off_timing_ref", 1.2, "as swing_timing_ref: robust-floor-start's mid-stance rate"),
    (ControllerConfig, "loading_ankle_gain", 0.0, "the loading ankle does nothing until learned"),
    (ControllerConfig, "loading_ankle_ref", 1.0, "the rate at and above which the ankle stays passive in LOADING"),
    (ControllerConfig, "loading_brake_from", 2.0, "braked from the first step, robust falls from a 1.2 m/s start"),
    (ControllerConfig, "mirror_step_gain", 1.0, "1: the swing leg mirrors the support leg"),
    (ControllerConfig, "mirror_step_ref", 0.8, "the cap never binds in robust-floor-start's unpushed walk after 3 s"),
    (ControllerConfig, "knee_hold_threshold", 0.02, "below it the kneecap holds the knee"),
    (ControllerConfig, "start_phase_gait", 1.4, "a longer first step to brake, per m/s above start_phase_ref"),
    (ControllerConfig, "start_phase_kp2", 67.0, "holds the longer step's gait angle"),
]


@pytest.mark.parametrize("owner, field, value, why", PINNED, ids=[f"{o.__name__}.{f}" for o, f, _, _ in PINNED])
def test_default(owner, field, value, why):
    assert getattr(owner(), field) == value, f"{owner.__name__}.{field} is no longer {value!r} ({why})"


def test_robot_falling_fires_after_30_ms_in_the_air():
    """The airborne limit at work, counted in ticks rather than read back from the config."""
    controller = Controller(load_gains("p0"))
    controller.reset(FsmState(support="right", phase=Phase.BALANCE))
    no_contact = dict.fromkeys(LegState._fields, 0.0)
    ticks = 0
    while controller.state.phase != Phase.FALLEN:
        ticks += 1
        assert ticks < 1000, "never fell"
        controller.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, LegState(**no_contact), LegState(**no_contact)))
    assert ticks == 11  # 10 x 3 ms is not more than 30 ms; 11 x 3 ms = 33 ms is


def test_the_learnable_controller_constants_and_their_floors():
    """Each floor (biped.control.config.LEARNABLE's comment gives its reason) is the unit CMA-ES's sigma0 scales."""
    from biped.control.config import LEARNABLE

    assert LEARNABLE == {
        "balance_cd": 2.0, "balance_cv": 2.0, "torso_damping": 2.0,  # they start at 0: a unit of a quarter of 2
        "swing_timing_gain": 40.0, "swing_timing_gain_below": 40.0,  # a unit of 10: sigma0 0.03 steps them by 0.3
        "push_off_timing_gain": 4.0,  # a stalled leg is 1 rad/s short: 1 s/rad doubles its push-off
        "loading_ankle_gain": 8.0,  # a few N m/(rad/s) use the flat foot's 3 N m of dorsiflexion
        "loading_brake_gain": 100.0,  # 0.1 rad/s above the reference already reaches the sole's 8 N m
        "mirror_step_gain": 2.0, "mirror_step_offset": 1.0,  # the cap moves 0.01 rad at the stall per sigma0 step
        "knee_hold_gain": 20.0,  # its measured working value
        "push_off_step_gain": 40.0,  # working values -60 to -90 N m/rad per s
    }  # fmt: skip
