"""ControllerConfig: every constant of the controller that the paper leaves open.

These are not learned (the 13 learned variables are :class:`biped.Gains`);
they are the controller's fixed design choices, each with its unit and the
reason for its value.  Override any of them with
``ControllerConfig(force_filter_tau=0.02)`` or a ``[controller]`` table in a
TOML config.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any, Mapping

from biped.control.command import DEFAULT_RATE
from biped.errors import BipedError, check_finite_number, check_texts, dataclass_from_mapping
from biped.settings import setting
from biped.control.step_feedback import StepFeedbackConfig

#: The longest control period accepted (s).  A step takes about a second; a
#: controller must act many times within one (the paper's acts every 3 ms).
MAX_CONTROL_PERIOD = 0.1  # s
#: rad, the largest swing_foot_pitch either way: 1 rad (57 degrees) is far past any use; a foot pitched
#: further than its ankle's reporting range (+-0.7 rad, RobotSpec.ankle_range) leaves it.
MAX_FOOT_PITCH = 1.0  # rad


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """Fixed controller constants."""

    control_period: float = setting(
        0.003, unit="s",
        doc="The paper's sample time Ts: the controller reads the robot and sets the torques every 3 ms, "
        "holding them in between.",
    )
    force_filter_tau: float = setting(
        0.015, unit="s",
        doc="Time constant of the first-order filter on each foot's contact force (Support Exchange). A heel "
        "strike is a 5-10 ms spike; 15 ms smooths it while a real weight transfer (about 100 ms) still crosses "
        "over within a few ticks.",
    )
    support_ankle_dorsi_limit: float = setting(
        5.5, unit="N m",
        doc="Support-ankle torque bound toe-up (leg pushed forward), eq. (1). Past about m g x lever the foot "
        "rolls onto its heel; this is about 93 % of the default robot's static tipping torque (5.9 N m, "
        "RobotSpec.heel_tipping_torque), the most the ankle may ever ask for.",
    )
    support_ankle_plantar_limit: float = setting(
        11.5, unit="N m",
        doc="Support-ankle torque bound toe-down (leg pushed back), eq. (1): about 93 % of the default robot's "
        "toe tipping torque (12.4 N m, RobotSpec.toe_tipping_torque).",
    )
    support_ankle_bound: str = setting(
        "load", unit="",
        doc='How the support ankle\'s bounds follow the foot\'s load: "load" (below the constant limits, the '
        "motor torque is also bounded so that the total torque on the foot, motor, spring and damper, keeps "
        "the centre of pressure within cop_margin of the sole's levers at the foot's measured load) or "
        '"constant" (the constant limits alone). `python benchmarks/variants.py --field '
        "controller.support_ankle_bound --values constant,load` (300 random gains around `walker`, 20 s "
        'walks): with "constant" 24 walked, their support foot flat for a median 22 % of stance; with "load" '
        "90 walked, flat for a median 73 %.",
    )
    cop_margin: float = setting(
        0.8, unit="-", doc="Fraction of the heel and toe levers the centre of pressure may use (\"load\" bound), in (0, 1]."
    )
    contact_threshold: float = setting(
        1.0, unit="N",
        doc="A heel or toe point touches above this normal force (Support Ready: foot flat means both touch). "
        "Well above the solver's noise (about 1e-6 N) and well below a foot's share of the weight (about 130 N).",
    )
    ready_lean_tolerance: float = setting(
        0.05, unit="rad",
        doc='Support Ready: "the leg is near a vertical position" once its lean is within this of vertical '
        "(or past it).",
    )
    knee_stretched_tolerance: float = setting(
        0.02, unit="rad",
        doc='Knee Stretched: "the knee angle for the swing leg reached zero", within this of the kneecap.',
    )
    fall_height_fraction: float = setting(
        0.7, unit="-",
        doc="Robot Falling, first test: the torso COM below this fraction of its standing height (0.66 m for "
        "the default robot, so 0.46 m), lower than any knee bend seen in walking; in (0, 1).",
    )
    max_airborne_time: float = setting(
        0.03, unit="s",
        doc='Robot Falling, second test: both feet off the ground longer than this ("the robot jumps off the '
        'ground"). Walking has no flight phase; 30 ms tolerates a foot bouncing at heel strike. On uneven '
        'ground every episode adds the free-fall time over the terrain\'s tallest edge, sqrt(2 h / g) '
        '(biped.sim.terrain.flight_allowance: 64 ms on +-1 cm rough ground).',
    )
    # --- beyond the paper: balance feedback (off by default and in the paper's run) ---
    balance_feedback: str = setting(
        "off", unit="",
        doc='"swing-hip": the swing hip\'s gait angle becomes theta_sp2 + balance_cd d + balance_cv v, d the '
        "hip's distance ahead of the support ankle and v its forward speed (SIMBICON's foot placement, Yin et "
        "al. 2007; biped.control.laws.balance_feedback). In the paper's law (4) the gait angle is a constant, "
        'so where the next foot lands does not depend on how far ahead or how fast the robot is. "off": the '
        "paper's laws as they are.",
    )
    balance_cd: float = setting(
        0.0, unit="rad/m",
        doc="Balance feedback: gait angle per m the hip is ahead of the support ankle. Meant to be learned with "
        "the 13 gains (`[learn] variables`).",
    )
    balance_cv: float = setting(
        0.0, unit="rad s/m",
        doc="Balance feedback: gait angle per m/s of the hip's forward speed. Meant to be learned with the 13 "
        "gains (`[learn] variables`).",
    )
    # --- beyond the paper: swing-leg retraction (off by default and in the paper's run) ---
    retraction: str = setting(
        "off", unit="",
        doc='"release": swing-leg retraction (Wisse, Atkeson and Kloimwieder 2005; Seyfarth et al. 2003). Once '
        "the swing leg is ready, at the gait angle with its knee stretched (the FSM's RELEASE, when the swing hip "
        "has passed its setpoint), and retraction_delay s later, the swing hip's setpoint moves back at "
        "retraction_rate until the foot lands, tracked by law (4)'s gains with the setpoint's own rate as the "
        "speed setpoint (biped.control.laws.retraction). A floor lower than expected is met later, with a "
        'steeper leg and a shorter step. "off": the paper\'s law (4) as it is. Ablation: '
        "docs/explanation/retraction.md.",
    )
    retraction_rate: float = setting(
        2.0, unit="rad/s",
        doc="Retraction: how fast the swing hip's setpoint moves back (>= 0). 2 rad/s is the ablation's best on "
        "robust-v1 (docs/explanation/retraction.md: floor steps of -3 to +2 cm survived at every phase, 1 rad/s "
        "loses the +2 cm step up); the swing leg is ready about 0.15 s before the support exchange there, so "
        "the setpoint moves back about 0.3 rad. upright falls at 1 rad/s or more.",
    )
    retraction_delay: float = setting(
        0.0, unit="s",
        doc="Retraction: how long after the swing leg is ready the setpoint starts moving (>= 0); 0 starts at "
        "once, so the whole of RELEASE retracts.",
    )
    # --- beyond the paper: a commanded walking speed (biped.control.speed; off by default and in the paper's run) ---
    speed: float | str = setting(
        "", unit="m/s",
        doc='The commanded walking speed: a number of m/s, or a schedule "V1@T1,V2@T2,..." (V m/s from T s on; '
        'the first T is 0 or left out), at most biped.control.command.MAX_SPEED (1.5 m/s). It moves the gain '
        "schedule (speed_anchors) and the step-level speed tracking (speed_kp, speed_ki) through a modulator. "
        '"" (the default): no command, the gains as they are.',
    )
    speed_rate: float = setting(
        DEFAULT_RATE, unit="m/s per s",
        doc="The commanded speed's rate limit: the command the laws see moves toward a schedule's new speed at "
        "this rate, so no setpoint jumps (0.05 m/s per s is 0.03 m/s over a 0.6 s step; 0.2 m/s takes 4 s).",
    )
    speed_anchors: tuple = setting(
        (), unit="",
        doc="The gain schedule: gaits learned at a few speeds, each a table of speed (m/s), the 13 gains and "
        "balance_cd, balance_cv (or those 16 numbers in that order, or {speed = V, gains = NAME}: a gain set's "
        "15, refused in one line when its balance_feedback or torso_integral is not this controller's); at a "
        "commanded speed the 15 parameters are "
        "interpolated linearly between the two anchors around it (the end anchor's beyond them). Empty: the gain "
        "set's own parameters at every speed.",
    )
    speed_start: float = setting(
        0.65, unit="m/s",
        doc="The command the laws see starts at the lower of this and the first commanded speed, then ramps at "
        "speed_rate: the fastest gaits do not launch from the initial condition (cruise at 0.9 m/s from 0.9 m/s "
        "fell at 4.5 s; from 0.65 m/s it walked 30 s).",
    )
    speed_self: float = setting(
        0.0, unit="m/s",
        doc="Above 0: the gain set's own 13 gains and balance_cd, balance_cv are one more anchor of the gain "
        "schedule, at this speed (what `biped learn --experiment cruise` learns: the fastest anchor, trained in the "
        "schedule it belongs to). 0: they are no anchor; with speed_anchors given they matter only without a speed.",
    )
    speed_kp: float = setting(
        0.0, unit="N m/rad per m/s",
        doc="Speed tracking, proportional: the push-off gain kpo moves by this per m/s the last step was slower "
        "than the command, at every support exchange from the fourth on.",
    )
    speed_ki: float = setting(
        5.0, unit="N m/rad per m/s stride",
        doc="Speed tracking, integral: kpo moves by this per m/s of speed error summed over the strides. Around "
        "the shipped gaits a stride's speed moves by about 0.02 m/s per N m/rad of kpo, so 5 closes a tenth of "
        "the error per stride: on robust-v1 with no schedule it holds 0.55-0.75 m/s within 6 % (30 s walks).",
    )
    speed_limit: float = setting(
        8.0, unit="N m/rad",
        doc="The most the speed tracking moves kpo either way (kpo itself never goes below 0).",
    )

    torso_integral: str = setting(
        "step", unit="",
        doc='How long the support hip\'s integral of the torso error (law (5), ki3) runs: "step" (the paper\'s: '
        'it restarts at 0 at every Support Exchange, with the hips\' roles) or "walk" (beyond the paper: it '
        "belongs to the torso, one body whichever hip holds it, and runs over the whole walk). Reset every "
        "step, a negative ki3 is a torque ramp within each step rather than an integral, and every learned "
        "gait of the robust family has one (-40.5 in robust-v1), which leans the torso 0.5 rad past its "
        'setpoint; with "walk" a negative ki3 runs away and a positive one removes the steady error, so the '
        "torso's mean pitch is theta_sp3 (docs/explanation/research/upright.md).",
    )
    torso_damping: float = setting(
        0.0, unit="N m s/rad",
        doc="Beyond the paper: a torso-rate damping term in the support hip's law (5), tau = kp3 e + ki3 I - "
        "torso_damping x the torso pitch's rate (biped.control.laws.support_hip_damped). The paper's law has no "
        "rate term; the torso's only damping is then the hips' passive damper (0.3 N m s/rad in the robust "
        "family). Meant to be learned with the 13 gains (`[learn] variables`), so, like the gains, any finite "
        "value is taken (a negative one feeds the rate back); 0 (the default): the paper's law, bit-identical.",
    )
    # --- beyond the paper: a swing timing tied to the support leg's rotation (off by default) ---
    swing_timing: str = setting(
        "off", unit="",
        doc='"stance-rate": law (4)\'s swing-speed setpoint becomes omega_sp2 + swing_timing_gain (r - '
        "swing_timing_ref) while r >= swing_timing_ref and omega_sp2 + swing_timing_gain_below (r - "
        "swing_timing_ref) below it, r the support leg's lean rate: with positive gains a robot tipping forward "
        "faster (pushed forward) swings its leg faster and one that rotates slower (pushed back) slower "
        '(biped.control.laws.swing_timing). "stance-energy": the same with r the rate the support leg would have '
        "at vertical as an inverted pendulum (its orbital energy, biped.control.laws.stance_rate), negative when "
        "the leg would stall before vertical. It moves how fast the swing leg gets to the gait angle, where "
        "balance_feedback moves where it goes. \"off\": the paper's law (4) as it is "
        "(docs/explanation/research/swing_timing.md).",
    )
    swing_timing_gain: float = setting(
        0.0, unit="(rad/s)/(rad/s)",
        doc="Swing timing: swing-speed setpoint per rad/s of the support leg's rate while it is at or above "
        "swing_timing_ref. Meant to be learned with the 13 gains (`[learn] variables`); any finite value is taken.",
    )
    swing_timing_gain_below: float = setting(
        0.0, unit="(rad/s)/(rad/s)",
        doc="Swing timing: the same while the support leg's rate is below swing_timing_ref (a stalling robot); "
        "equal to swing_timing_gain, the law is linear. Learnable as swing_timing_gain.",
    )
    swing_timing_ref: float = setting(
        1.2, unit="rad/s",
        doc="Swing timing: the support leg's rate at which the setpoint is omega_sp2 itself. Not learnable (with "
        "equal gains, learned with omega_sp2, it is redundant: omega_sp2 - gain x ref is one constant); 1.2 rad/s "
        "is robust-floor-start's support-leg rate in mid-stance (1.03-1.22 rad/s over BALANCE, mean 1.34 over a "
        "step, 0.5-2.2 within it).",
    )
    # --- beyond the paper: a push-off tied to the support leg's rotation (off by default) ---
    push_off_timing: str = setting(
        "off", unit="",
        doc='"stance-rate": law (3)\'s gain becomes kpo (1 + push_off_timing_gain max(push_off_timing_ref - r, 0)), '
        "r the new support leg's lean rate, never below 0 (biped.control.laws.push_off_gain): a support leg that "
        "rotates slower than the reference (a stall in LOADING after a backward push) gets a stronger push-off, one "
        'at or above it the paper\'s. "off": the paper\'s law (3) as it is (docs/explanation/research/swing_timing.md '
        "section 6).",
    )
    push_off_timing_gain: float = setting(
        0.0, unit="s/rad",
        doc="Push-off timing: the fraction of kpo added per rad/s of the support leg's rate below "
        "push_off_timing_ref (1: a leg 0.5 rad/s short pushes 1.5 times as hard). A factor on kpo rather than a "
        "torque, so one value means the same across gain sets whose kpo differ. Learnable ([learn] variables); any "
        "finite value is taken (the factor is held at 0 or more: law (3) never pulls).",
    )
    push_off_timing_ref: float = setting(
        1.2, unit="rad/s",
        doc="Push-off timing: the support leg's rate at and above which law (3) is the paper's; 1.2 rad/s as "
        "swing_timing_ref (robust-floor-start's support-leg rate in mid-stance). Not learnable.",
    )
    # --- beyond the paper: the new support ankle active in LOADING (off by default) ---
    loading_ankle: str = setting(
        "off", unit="",
        doc='"stance-rate": in LOADING, while the new support foot is flat (heel and toe above contact_threshold), '
        "its ankle pushes the leg forward by loading_ankle_gain max(loading_ankle_ref - r, 0) N m of "
        "dorsiflexion, r the support leg's lean rate, bounded as eq. (1)'s (support_ankle_dorsi_limit and, with "
        'support_ankle_bound "load", the centre of pressure kept on the sole; biped.control.laws.loading_ankle). '
        "After a backward push the leg stalls behind vertical in LOADING with its foot flat and loaded while the "
        'trailing foot is already in the air. "off": the paper\'s passive ankle until Support Ready '
        "(docs/explanation/research/swing_timing.md section 7).",
    )
    loading_ankle_gain: float = setting(
        0.0, unit="N m/(rad/s)",
        doc="Loading ankle: dorsiflexion torque per rad/s of the support leg's rate below loading_ankle_ref. "
        "Learnable ([learn] variables); any finite value is taken, a negative one acting as 0 (the ankle pushes a "
        "stalled leg forward, never back).",
    )
    loading_ankle_ref: float = setting(
        1.0, unit="rad/s",
        doc="Loading ankle: the support leg's rate at and above which the ankle stays passive in LOADING. Not "
        "learnable (it and the gain trade against each other).",
    )
    # --- beyond the paper: the new support ankle braking a fast leg in LOADING (off by default) ---
    loading_brake: str = setting(
        "off", unit="",
        doc='"stance-rate": in LOADING, while the new support foot is flat (heel and toe above contact_threshold), '
        "its ankle brakes the leg by loading_brake_gain max(r - loading_brake_ref, 0) N m of plantarflexion, r the "
        "support leg's lean rate, bounded as eq. (1)'s (support_ankle_plantar_limit and, with support_ankle_bound "
        '"load", the centre of pressure kept on the sole; biped.control.laws.loading_brake); with loading_ankle on '
        "too the two torques add (they act on opposite sides of their references). After a forward push early in "
        "the step the support leg rotates fast while the paper's ankle is passive in LOADING, and the swing foot "
        'strikes before its passive knee has stretched. "off": the paper\'s passive ankle until Support Ready '
        "(docs/explanation/research/loading_brake.md).",
    )
    loading_brake_gain: float = setting(
        100.0, unit="N m/(rad/s)",
        doc="Loading brake: plantarflexion torque per rad/s of the support leg's rate above loading_brake_ref; "
        "100 reaches the sole's bound (about 8 N m on the default robot) within 0.1 rad/s of the reference. "
        "Learnable ([learn] variables); any finite value is taken, a negative one acting as 0 (it brakes a fast "
        "leg, never pushes it forward).",
    )
    loading_brake_ref: float = setting(
        1.4, unit="rad/s",
        doc="Loading brake: the support leg's rate at and below which the ankle stays passive in LOADING. 1.4 rad/s "
        "is near the 95th percentile of `robust`'s unpushed rates there (0.74-1.46 rad/s, 5th-95th, max 1.63); a "
        "+3 N s push early in the step takes it to 2.5-2.9. Not learnable (it and the gain trade against each other).",
    )
    loading_brake_from: float = setting(
        2.0, unit="support exchanges",
        doc="Loading brake: the support exchanges of the walk before the brake acts (a whole number >= 0; 0: from "
        "the first step). The first steps launch the robot from its initial condition, and a fast start's first "
        "LOADING rotates fast by design: braked from the first step (0 or 1), `robust` falls from a 1.2 m/s start "
        "it walks without the brake; from 2 on it walks it. Not learnable.",
    )
    # --- beyond the paper: the swing leg's target tied to the support leg's lean (off by default) ---
    mirror_step: str = setting(
        "off", unit="",
        doc='"stance-lean": while the support leg turns slower than mirror_step_ref, the swing hip\'s gait angle '
        "(after the balance feedback) is capped at mirror_step_gain |lean| + mirror_step_offset, lean the support "
        "leg's (biped.control.laws.mirror_step): after a stall the swing foot lands about as far ahead as the hip "
        "is past the rear foot, and while the hip is still behind its foot a straight swing leg stays clear of the "
        'ground (its angle above |lean|). "off": the gait angle as it is '
        "(docs/explanation/research/swing_timing.md section 8).",
    )
    mirror_step_gain: float = setting(
        1.0, unit="rad/rad",
        doc="Mirror step: the cap's rise per rad of the support leg's |lean| (1: the swing leg mirrors the support "
        "leg). Learnable ([learn] variables); any finite value.",
    )
    mirror_step_offset: float = setting(
        0.25, unit="rad",
        doc="Mirror step: the cap with the support leg vertical (0.25 rad lifts a straight 0.55 m swing leg's foot "
        "0.017 m over the support foot's level). Learnable ([learn] variables); any finite value.",
    )
    mirror_step_ref: float = setting(
        0.8, unit="rad/s",
        doc="Mirror step: the support leg's lean rate at and above which the gait angle is not capped (with the "
        "defaults the cap never binds in robust-floor-start's unpushed walk after its first 3 s: "
        "research/mirror/unpushed_use.py). Not learnable.",
    )
    # --- beyond the paper: the support hip holding the stance knee straight in LOADING (off by default) ---
    knee_hold: str = setting(
        "off", unit="",
        doc='"loading": in LOADING, while the support knee is bent more than knee_hold_threshold, the support hip\'s '
        "torque (eq. (5)) is lowered by knee_hold_gain x the knee's flexion (biped.control.laws.knee_hold): the "
        "hip's reaction turns the thigh back over the shank and stretches the passive knee. After a backward push "
        "the support leg stalls behind vertical in LOADING and its knee folds (0.02 -> 1.07 rad before the swing "
        'foot lands). "support": the same in every support phase (LOADING, BALANCE, RELEASE). "off": eq. (5) alone '
        "(docs/explanation/research/swing_timing.md sections 8-9).",
    )
    knee_hold_gain: float = setting(
        20.0, unit="N m/rad",
        doc="Knee hold: the support hip's torque taken off per rad of support knee flexion. Learnable ([learn] "
        "variables); any finite value is taken, a negative one acting as 0 (it stretches the knee, never bends it).",
    )
    knee_hold_threshold: float = setting(
        0.02, unit="rad",
        doc="Knee hold: the support knee flexion above which the hold acts (below it the kneecap holds the knee). "
        "Not learnable; any finite value.",
    )
    # --- beyond the paper: the push-off set by the previous step's duration (off by default) ---
    push_off_step: str = setting(
        "off", unit="",
        doc='"duration": at every support exchange, law (3)\'s gain kpo is moved for the step that follows by '
        "clip(push_off_step_gain (T - push_off_step_ref), -push_off_step_limit, push_off_step_limit), T the "
        "duration of the step that just ended, kpo held at 0 or more (biped.control.push_off_step, a modulator: "
        "the compiled tick is unchanged). With a negative gain a slowed step on rough ground is followed by a "
        "softer push-off. \"off\": kpo as it is (docs/explanation/research/rough.md section 7).",
    )
    push_off_step_gain: float = setting(
        0.0, unit="N m/rad per s",
        doc="Push-off step: kpo's offset per s the previous step lasted beyond push_off_step_ref (-60: a step "
        "0.1 s slow takes 6 N m/rad off the next push-off). Any finite value.",
    )
    push_off_step_ref: float = setting(
        0.66, unit="s",
        doc="Push-off step: the step duration after which kpo is unchanged (> 0); 0.66 s is robust-floor-start's "
        "mean step on +-1 cm rough ground with the swing-foot clearance (0.662 s without a toe stub).",
    )
    push_off_step_limit: float = setting(
        8.0, unit="N m/rad",
        doc="Push-off step: the largest offset either way (> 0); 8 N m/rad is 57 % of robust-floor-start's kpo.",
    )
    # --- beyond the paper: the swing foot's clearance on uneven ground (off by default) ---
    push_off_end: str = setting(
        "ready", unit="",
        doc='When the push-off ankle\'s law (3) ends: "ready" (the paper\'s: at Support Ready, so it pushes the toe '
        "down all through LOADING, also once the foot is in the air, where the toe then hangs a few mm above the "
        'ground) or "toe-off" (beyond the paper: only while its foot touches the ground, heel or toe above '
        "contact_threshold; in the air its ankle runs law (2), with swing_foot_pitch, which lifts the toe). On "
        "+-1 cm rough ground robust-floor-start's lifted push-off toe hit the riser of a higher patch in 113 of "
        "468 steps, slowing them by 0.09 s, and 15 of its 20 falls began with such a step "
        "(docs/explanation/research/rough.md).",
    )
    swing_foot_pitch: float = setting(
        0.0, unit="rad",
        doc="Law (2)'s setpoint for the swing foot's pitch against the ground (toe down positive, as the foot "
        "angle): 0 (the paper's) keeps the foot parallel to the ground; a negative one lifts the toe "
        f"(biped.control.laws.swing_ankle_pitched). Within +-{MAX_FOOT_PITCH:g} rad.",
    )
    # --- beyond the paper: step-to-step feedback from the limit cycle (off by default) ---
    step_feedback: StepFeedbackConfig | None = setting(
        None, unit="",
        doc="A table (params, coordinates, fixed_point, gain, limit) that moves a few parameters at every support "
        "exchange by clip(-gain (x - x*), -limit, limit), x the Poincaré-section point "
        "(biped.control.step_feedback). Designed from the gain set's own limit cycle by `biped analyze "
        "--design-step-feedback FILE.json`, which writes it into a gain set. Absent (or \"off\", which takes a gain "
        "set's out): the parameters stay as they are.",
    )
    # --- beyond the paper: a start phase for starts at any speed (biped.control.start_phase; off by default) ---
    start_phase: str = setting(
        "off", unit="",
        doc='"speed": for the walk\'s first start_phase_duration s, theta_sp3 moves by start_phase_torso (v0 - '
        "start_phase_ref) and theta_sp2, kw2, kp2 by start_phase_gait, start_phase_kw2, start_phase_kp2 times "
        "max(0, v0 - start_phase_ref), v0 the hip's forward speed at the first tick (biped.control.start_phase; "
        "a walk restarted from a saved state has none). \"off\": the parameters stay as they are.",
    )
    start_phase_ref: float = setting(
        0.75, unit="m/s",
        doc="Start phase: the start speed that needs no change (the paper's initial 0.75 m/s, where the gaits "
        "were learned); > 0.",
    )
    start_phase_duration: float = setting(
        0.8, unit="s",
        doc="Start phase: how long the offsets hold (> 0); 0.8 s is the first two steps of a fast start.",
    )
    start_phase_torso: float = setting(
        0.8, unit="rad s/m",
        doc="Start phase: torso lean setpoint theta_sp3 per m/s of start speed above start_phase_ref (below: "
        "leaned back). 0.8 starts robust-v1 from 0.3 m/s (docs/explanation/research/starts.md).",
    )
    start_phase_gait: float = setting(
        1.4, unit="rad s/m",
        doc="Start phase: gait angle theta_sp2 per m/s of start speed above start_phase_ref (a longer first step "
        "to brake).",
    )
    start_phase_kw2: float = setting(
        8.5, unit="N m s/rad per m/s",
        doc="Start phase: swing-hip rate gain kw2 per m/s of start speed above start_phase_ref (a faster swing, "
        "so the swing leg gets ahead of the support leg in time).",
    )
    start_phase_kp2: float = setting(
        67.0, unit="N m/rad per m/s",
        doc="Start phase: swing-hip angle gain kp2 per m/s of start speed above start_phase_ref (holds the longer "
        "step's gait angle).",
    )
    # --- beyond the paper: a fast start's first swing (biped.control.start_phase; off by default) ---
    fast_start: str = setting(
        "off", unit="",
        doc='"speed": for the walk\'s first fast_start_duration s, the swing hip\'s speed setpoint omega_sp2, its '
        "gait angle theta_sp2 and the torso's angle gain kp3 move by fast_start_omega, fast_start_gait and "
        "fast_start_kp3 times max(0, v0 - fast_start_ref), v0 the hip's forward speed at the first tick: a fast "
        "start swings its first leg faster and further while the support hip lets the torso pitch "
        "(biped.control.start_phase; a walk restarted from a saved state has none; independent of start_phase). "
        '"off": the parameters stay as they are.',
    )
    fast_start_ref: float = setting(
        0.75, unit="m/s",
        doc="Fast start: the start speed above which the offsets act (the paper's initial 0.75 m/s); > 0.",
    )
    fast_start_duration: float = setting(
        0.3, unit="s",
        doc="Fast start: how long the offsets hold (> 0); 0.3 s is about the first swing of a 1.2 m/s start.",
    )
    fast_start_omega: float = setting(
        30.0, unit="rad/s per m/s",
        doc="Fast start: the swing hip's speed setpoint omega_sp2 per m/s of start speed above fast_start_ref "
        "(30 starts upright-f from 0.8-1.2 m/s, docs/explanation/research/upright.md section 6).",
    )
    fast_start_gait: float = setting(
        0.8, unit="rad s/m",
        doc="Fast start: the gait angle theta_sp2 per m/s of start speed above fast_start_ref (a longer first step).",
    )
    fast_start_kp3: float = setting(
        -60.0, unit="N m/rad per m/s",
        doc="Fast start: the support hip's torso angle gain kp3 per m/s of start speed above fast_start_ref "
        "(negative: a softer torso, which pitches forward instead of holding the support leg back).",
    )

    def __post_init__(self):
        check_texts(self, "controller")  # an array for a mode text
        if self.torso_integral not in ("step", "walk"):
            raise BipedError(f"controller.torso_integral must be 'step' or 'walk', got {self.torso_integral!r}")
        if self.support_ankle_bound not in ("load", "constant"):
            raise BipedError(
                f"controller.support_ankle_bound must be 'load' or 'constant', got {self.support_ankle_bound!r}"
            )
        if self.balance_feedback not in ("off", "swing-hip"):
            raise BipedError(
                f"controller.balance_feedback must be 'off' or 'swing-hip', got {self.balance_feedback!r}"
            )
        for name in ("balance_cd", "balance_cv", "torso_damping"):  # signed gains: any finite value
            object.__setattr__(self, name, check_finite_number(getattr(self, name), f"controller.{name}"))
        _check_retraction(self)
        _check_brake_from(self)  # before the modal laws' check of every number: a count has its own message
        for modes, fields in MODAL_LAWS:  # swing_timing, push_off_timing, loading_ankle, loading_brake, ...
            _check_modal_law(self, modes, fields)
        _check_foot_fields(self)
        _check_push_off_step(self)
        for fields in (START_FIELDS, FAST_START_FIELDS):
            _check_first_tick_law(self, fields)
        if isinstance(self.step_feedback, str) and self.step_feedback == "off":  # a config's way to take a gain set's step feedback out
            object.__setattr__(self, "step_feedback", None)
        if self.step_feedback is not None and not isinstance(self.step_feedback, StepFeedbackConfig):
            object.__setattr__(self, "step_feedback", StepFeedbackConfig.from_mapping(self.step_feedback))
        _check_speed_fields(self)
        for field in dataclasses.fields(self):
            if field.name in _CHECKED_APART:
                continue
            value = check_finite_number(getattr(self, field.name), f"controller.{field.name}")
            if value <= 0:
                raise BipedError(f"controller.{field.name} must be > 0, got {value}")
            object.__setattr__(self, field.name, value)
        if self.cop_margin > 1:
            raise BipedError(f"controller.cop_margin is the fraction of the sole's heel and toe levers the centre of "
                             f"pressure may use, in (0, 1], got {self.cop_margin:g}; 1 lets it reach the sole's edge")
        if self.fall_height_fraction >= 1:
            raise BipedError(f"controller.fall_height_fraction is a fraction of the torso COM's standing height, in "
                             f"(0, 1), got {self.fall_height_fraction:g}; at 1 or more a robot standing up counts as fallen")
        if self.control_period > MAX_CONTROL_PERIOD:
            raise BipedError(
                f"controller.control_period must be at most {MAX_CONTROL_PERIOD:g} s (the paper's is 0.003 s), "
                f"got {self.control_period:g}"
            )

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, source: str = "controller") -> "ControllerConfig":
        """Builds the config from a ``[controller]`` table; an unknown key or bad value is a BipedError naming ``source``."""
        return dataclass_from_mapping(cls, mapping, what="controller parameter", source=source)

    def to_dict(self) -> dict[str, float | str]:
        """Every field by name (s, N m, ... as each field's comment says), as ``[controller]`` takes them
        (``step_feedback`` only when there is one, as a table)."""
        off = {name for fields in OPT_IN_FIELDS if getattr(self, fields[0]) == "off" for name in fields}
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "step_feedback"
               and f.name not in off
               and (f.name not in FOOT_FIELDS or getattr(self, f.name) != FOOT_FIELDS[f.name])}  # fmt: skip
        if self.step_feedback is not None:
            out["step_feedback"] = self.step_feedback.to_dict()
        return out


#: The push-off step law's fields, checked by :func:`_check_push_off_step`; :meth:`ControllerConfig.to_dict`
#: leaves them out while it is off (added after runs were journalled: an older run's identity is unchanged).
PUSH_OFF_STEP_FIELDS = ("push_off_step", "push_off_step_gain", "push_off_step_ref", "push_off_step_limit")


def _check_push_off_step(config: ControllerConfig) -> None:
    """Checks (and canonicalises, in place) the push-off step law's fields of ``config``."""
    if config.push_off_step not in ("off", "duration"):
        raise BipedError(f"controller.push_off_step must be 'off' or 'duration', got {config.push_off_step!r}")
    for name in PUSH_OFF_STEP_FIELDS[1:]:
        value = check_finite_number(getattr(config, name), f"controller.{name}")
        if name != "push_off_step_gain" and value <= 0:
            raise BipedError(f"controller.{name} must be > 0, got {value:g}")
        object.__setattr__(config, name, value)


#: Retraction's fields, checked by :func:`_check_retraction`; :meth:`ControllerConfig.to_dict` leaves them
#: out while retraction is off (added after runs were journalled: an older run's identity is unchanged).
RETRACTION_FIELDS = ("retraction", "retraction_rate", "retraction_delay")


def _check_retraction(config: ControllerConfig) -> None:
    """Checks (and canonicalises, in place) the retraction fields of ``config``."""
    if config.retraction not in ("off", "release"):
        raise BipedError(f"controller.retraction must be 'off' or 'release', got {config.retraction!r}")
    for name, fix in (("retraction_rate", "the setpoint moves back, never forward"),
                      ("retraction_delay", "a time after the swing leg is ready")):  # fmt: skip
        value = check_finite_number(getattr(config, name), f"controller.{name}")
        if value < 0:
            raise BipedError(f"controller.{name} must be >= 0 ({fix}), got {value:g}")
        object.__setattr__(config, name, value)


#: The modal laws' modes, in the order of the compiled controller's code (0 off), and their fields, the mode's
#: own first (:data:`MODAL_LAWS`; :meth:`ControllerConfig.to_dict` leaves a law's fields out while it is off).
SWING_TIMING_MODES = ("off", "stance-rate", "stance-energy")
SWING_TIMING_FIELDS = ("swing_timing", "swing_timing_gain", "swing_timing_gain_below", "swing_timing_ref")
PUSH_OFF_TIMING_MODES = ("off", "stance-rate")
PUSH_OFF_TIMING_FIELDS = ("push_off_timing", "push_off_timing_gain", "push_off_timing_ref")
LOADING_ANKLE_MODES = ("off", "stance-rate")
LOADING_ANKLE_FIELDS = ("loading_ankle", "loading_ankle_gain", "loading_ankle_ref")
LOADING_BRAKE_MODES = ("off", "stance-rate")
LOADING_BRAKE_FIELDS = ("loading_brake", "loading_brake_gain", "loading_brake_ref", "loading_brake_from")
MIRROR_STEP_MODES = ("off", "stance-lean")
MIRROR_STEP_FIELDS = ("mirror_step", "mirror_step_gain", "mirror_step_offset", "mirror_step_ref")
KNEE_HOLD_MODES = ("off", "loading", "support")
KNEE_HOLD_FIELDS = ("knee_hold", "knee_hold_gain", "knee_hold_threshold")

#: The opt-in laws that are a mode ("off" first, then the modes in the order of the compiled controller's code) and
#: numbers that may take any finite value, as (modes, fields) with the mode's own field first.
MODAL_LAWS = ((SWING_TIMING_MODES, SWING_TIMING_FIELDS), (PUSH_OFF_TIMING_MODES, PUSH_OFF_TIMING_FIELDS),
              (LOADING_ANKLE_MODES, LOADING_ANKLE_FIELDS), (LOADING_BRAKE_MODES, LOADING_BRAKE_FIELDS),
              (MIRROR_STEP_MODES, MIRROR_STEP_FIELDS), (KNEE_HOLD_MODES, KNEE_HOLD_FIELDS))  # fmt: skip


def _check_brake_from(config: ControllerConfig) -> None:
    """Checks (and canonicalises to a float, in place) loading_brake_from: a whole number of support exchanges."""
    value, shown = config.loading_brake_from, repr(config.loading_brake_from)
    whole = isinstance(value, numbers.Real) and not isinstance(value, bool)
    try:
        whole = whole and math.isfinite(value) and value >= 0 and value == int(value)
    except OverflowError:  # an integer beyond the float range (a TOML integer may have any length)
        whole, shown = False, "an integer beyond the float range (1.8e308)"
    if not whole:
        raise BipedError(f"controller.loading_brake_from must be a whole number of support exchanges >= 0, got "
                         f"{shown}; e.g. 2 lets the first two steps launch unbraked")
    object.__setattr__(config, "loading_brake_from", float(value))


def _check_modal_law(config: ControllerConfig, modes: tuple[str, ...], fields: tuple[str, ...]) -> None:
    """Checks (and canonicalises, in place) one opt-in law of :data:`MODAL_LAWS`: its mode is one of ``modes``,
    its other ``fields`` finite numbers."""
    mode = fields[0]
    if getattr(config, mode) not in modes:
        raise BipedError(f"controller.{mode} must be one of {', '.join(map(repr, modes))}, "
                         f"got {getattr(config, mode)!r}")  # fmt: skip
    for name in fields[1:]:
        object.__setattr__(config, name, check_finite_number(getattr(config, name), f"controller.{name}"))


#: The swing foot's clearance fields with their defaults, checked by :func:`_check_foot_fields`;
#: :meth:`ControllerConfig.to_dict` leaves each out while it holds its default (added after runs were
#: journalled: an older run's identity is unchanged).
FOOT_FIELDS = {"push_off_end": "ready", "swing_foot_pitch": 0.0}
PUSH_OFF_ENDS = ("ready", "toe-off")


def _check_foot_fields(config: ControllerConfig) -> None:
    """Checks (and canonicalises, in place) push_off_end and swing_foot_pitch of ``config``."""
    if config.push_off_end not in PUSH_OFF_ENDS:
        raise BipedError(f"controller.push_off_end must be one of {', '.join(map(repr, PUSH_OFF_ENDS))}, "
                         f"got {config.push_off_end!r}")  # fmt: skip
    pitch = check_finite_number(config.swing_foot_pitch, "controller.swing_foot_pitch")
    if abs(pitch) > MAX_FOOT_PITCH:
        raise BipedError(f"controller.swing_foot_pitch must be within +-{MAX_FOOT_PITCH:g} rad (toe down positive), "
                         f"got {pitch:g}; e.g. -0.1 lifts the toe by 0.1 rad")  # fmt: skip
    object.__setattr__(config, "swing_foot_pitch", pitch)


#: The start phase's fields, checked by :func:`_check_first_tick_law`; :meth:`ControllerConfig.to_dict` leaves them
#: out while the start phase is off (added after runs were journalled: an older run's identity is unchanged).
START_FIELDS = ("start_phase", "start_phase_ref", "start_phase_duration", "start_phase_torso", "start_phase_gait",
                "start_phase_kw2", "start_phase_kp2")

#: The fast start's fields, checked by :func:`_check_first_tick_law`; :meth:`ControllerConfig.to_dict` leaves them
#: out while the fast start is off (added after runs were journalled: an older run's identity is unchanged).
FAST_START_FIELDS = ("fast_start", "fast_start_ref", "fast_start_duration", "fast_start_omega", "fast_start_gait",
                     "fast_start_kp3")


def _check_first_tick_law(config: ControllerConfig, fields: tuple[str, ...]) -> None:
    """Checks (and canonicalises, in place) the fields of a law read at the walk's first tick (the start phase,
    the fast start): its mode ``fields[0]`` is "off" or "speed", then its reference speed and duration (> 0) and
    its coefficients (finite numbers)."""
    mode = fields[0]
    if getattr(config, mode) not in ("off", "speed"):
        raise BipedError(f"controller.{mode} must be 'off' or 'speed', got {getattr(config, mode)!r}")
    for name in fields[1:]:
        value = check_finite_number(getattr(config, name), f"controller.{name}")
        if name in (f"{mode}_ref", f"{mode}_duration") and value <= 0:
            raise BipedError(f"controller.{name} must be > 0, got {value:g}")
        object.__setattr__(config, name, value)


#: The commanded speed's fields, checked by :func:`_check_speed_fields`.
SPEED_FIELDS = ("speed", "speed_rate", "speed_start", "speed_anchors", "speed_self", "speed_kp", "speed_ki",
                "speed_limit")

#: The opt-in laws' fields, each group's mode field first: :meth:`ControllerConfig.to_dict` leaves a group out
#: while its mode is "off" (each was added after runs were journalled: an older run's identity is unchanged).
OPT_IN_FIELDS = (RETRACTION_FIELDS, START_FIELDS, FAST_START_FIELDS, *(fields for _, fields in MODAL_LAWS),
                 PUSH_OFF_STEP_FIELDS)  # fmt: skip
#: The fields ControllerConfig's own checks handle (the rest must be numbers > 0).
_CHECKED_APART = frozenset(
    [name for fields in OPT_IN_FIELDS for name in fields] + list(SPEED_FIELDS) + list(FOOT_FIELDS)
    + ["support_ankle_bound", "balance_feedback", "balance_cd", "balance_cv", "torso_integral", "step_feedback",
       "torso_damping"]
)  # fmt: skip


def _check_speed_fields(config: ControllerConfig) -> None:
    """Checks (and canonicalises, in place) the commanded speed's fields of ``config``."""
    from biped.control.command import parse_speed  # light; speed (gains, layout) only when anchors are given

    if config.speed != "":
        parse_speed(config.speed)  # a one-line BipedError naming the bad token
        if not isinstance(config.speed, str):
            object.__setattr__(config, "speed", float(config.speed))
    for name in ("speed_rate", "speed_start", "speed_limit"):
        value = check_finite_number(getattr(config, name), f"controller.{name}")
        if value <= 0:
            raise BipedError(f"controller.{name} must be > 0, got {value}")
        object.__setattr__(config, name, value)
    for name in ("speed_kp", "speed_ki", "speed_self"):
        value = check_finite_number(getattr(config, name), f"controller.{name}")
        if value < 0:
            raise BipedError(f"controller.{name} must be >= 0 (a faster push-off walks faster), got {value}")
        object.__setattr__(config, name, value)
    from biped.control.command import check_speed

    if config.speed_self:
        check_speed(config.speed_self, "controller.speed_self")
    if not isinstance(config.speed_anchors, (tuple, list, type(None))) and not (
            isinstance(config.speed_anchors, Mapping) and not config.speed_anchors):  # fmt: skip
        # an array's truth value was NumPy's "ambiguous" ValueError (research/hostile api3, s14)
        raise BipedError(f"controller.speed_anchors must be a list of anchor tables (as a gain schedule file writes "
                         f"them), got {type(config.speed_anchors).__name__} {config.speed_anchors!r:.40}")  # fmt: skip
    if config.speed_anchors:
        from biped.control.speed import STRUCTURE, check_anchors

        structure = {k: getattr(config, k) for k in STRUCTURE if hasattr(config, k)}
        object.__setattr__(config, "speed_anchors", check_anchors(config.speed_anchors, structure=structure))
        if config.speed_self in (a[0] for a in config.speed_anchors):
            raise BipedError(f"controller.speed_self ({config.speed_self:g} m/s) is the speed of an anchor of "
                             "speed_anchors; give the gain set's own anchor a speed of its own")  # fmt: skip
    else:
        object.__setattr__(config, "speed_anchors", ())


#: Controller constants that may be learned together with the 13 gains
#: (``[learn] variables``), each with the smallest magnitude its optimiser unit
#: is computed from (as the gains' floors in biped.experiments.learn): the
#: balance feedback's gains start at 0, so their unit is a quarter of 2 rad/m
#: (2 rad s/m): a gait angle moved by 0.05 rad per 0.1 m of the hip ahead of
#: the ankle (per 0.1 m/s of its speed).  The swing timing's gains have a floor of
#: 40 (rad/s)/(rad/s), a unit of 10: a push of 3 N s moves the support leg's rate by a
#: few tenths of a rad/s and law (4)'s kw2 is small in the robust family (0.53 N m s/rad
#: in robust-floor-start), so gains of a few (rad/s)/(rad/s) are what moves the swing
#: (+-3 moves the pushes survived at single phases by 1 N s,
#: docs/explanation/research/swing_timing.md); with sigma0 0.03 CMA-ES then steps
#: them by 0.3, where the gains move by 0.75 % of their values.
#: The push-off timing's gain has a floor of 4 s/rad (a unit of 1): a stalled support leg is about 1 rad/s short
#: of the reference, so 1 s/rad doubles its push-off; sigma0 0.03 then steps it by 0.03.
#: The loading ankle's gain has a floor of 8 N m/(rad/s) (a unit of 2): a stalled leg is 0.5-1 rad/s short of the
#: reference and the flat foot has about 3 N m of dorsiflexion to give, so gains of a few N m/(rad/s) use it.
#: The loading brake's gain has a floor of 100 N m/(rad/s) (a unit of 25, its default): 0.1 rad/s above the
#: reference already reaches the sole's bound of about 8 N m, so sigma0 0.03 steps it by 0.75.
#: The mirror step's gain and offset have floors of 2 rad/rad and 1 rad (units of 0.5 rad/rad and 0.25 rad): sigma0
#: 0.03 then moves the cap by about 0.01 rad at the stall (|lean| 0-0.4 rad), 2 % of the gait angle.
#: The knee hold's gain has a floor of 20 N m/rad (its measured working value): sigma0 0.03 then steps it by 0.6.
#: The push-off step's gain has a floor of 40 N m/rad per s: its working values are -60 to -90 (rough.md sections 7
#: and 12; a quarter of -90 is 22.5), so sigma0 0.03 steps it by 1.2, 0.12 N m/rad of kpo for a step 0.1 s slow.
LEARNABLE: dict[str, float] = {"balance_cd": 2.0, "balance_cv": 2.0, "torso_damping": 2.0, "swing_timing_gain": 40.0,
                             "swing_timing_gain_below": 40.0, "push_off_timing_gain": 4.0, "loading_ankle_gain": 8.0,
                             "loading_brake_gain": 100.0,
                             "mirror_step_gain": 2.0, "mirror_step_offset": 1.0, "knee_hold_gain": 20.0,
                             "push_off_step_gain": 40.0}
