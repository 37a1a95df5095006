"""Parameters of the guidance node (schema: unit, range, meaning; ROS-free)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from vtvl_common.params import spec

from .trajectory import TrajectoryConfig

__all__ = ["AscentConfig", "PhaseConfig", "TrajectorySection", "IgnitionSection", "GuidanceConfig"]

DEG = math.pi / 180.0


@dataclass(frozen=True)
class AscentConfig:
    """Ascent guidance (§5.2, last paragraph): a horizontal position loop -> acceleration -> attitude."""

    position_gain_1_s2: float = spec(0.25, "1/s^2", 0.0, 100.0, "horizontal acceleration per m of position error")
    velocity_gain_1_s: float = spec(1.0, "1/s", 0.0, 100.0, "horizontal acceleration per m/s of velocity error")
    max_tilt_rad: float = spec(
        4.0 * DEG, "rad", 0.0, 0.5, "largest commanded tilt (an angle of attack the gimbal holds with margin)"
    )
    energy_management: bool = spec(
        True, "-", doc="cap the apogee against a hot ascent motor by coning in the boost (vtvl_guidance.energy)"
    )
    apogee_cap_scale: float = spec(
        0.99,
        "-",
        0.5,
        1.5,
        "the apogee cap: what an ascent motor of this impulse (times nominal) reaches flown upright (0.99: a nominal"
        " motor cones a little too, and the fall meets the landing motor nearer the middle of its window)",
    )
    max_cone_tilt_rad: float = spec(
        20.0 * DEG, "rad", 0.0, 0.8, "largest cone tilt the energy management flies in the boost"
    )
    upright_before_burnout_s: float = spec(
        0.5, "s", 0.0, 5.0, "the energy management's cone ends this long before the ascent motor's burnout"
    )
    target_x_m: float = spec(0.0, "m", -1000.0, 1000.0, "horizontal position to climb over (east)")
    target_y_m: float = spec(0.0, "m", -1000.0, 1000.0, "horizontal position to climb over (north)")


@dataclass(frozen=True)
class PhaseConfig:
    """Flight-phase detection from the estimate and the accelerometer (not from truth or the sim's events)."""

    liftoff_accel_g: float = spec(
        1.3, "-", 1.01, 5.0, "specific force (g) that means the ascent motor lifts the vehicle"
    )
    burnout_accel_g: float = spec(0.6, "-", 0.05, 1.0, "specific force (g) below which the ascent motor is out")
    samples: int = spec(4, "-", 1, 100, "consecutive IMU samples a phase change needs")
    min_ascent_s: float = spec(0.5, "s", 0.0, 10.0, "no burnout is declared earlier than this after liftoff")
    touchdown_speed_m_s: float = spec(0.5, "m/s", 0.0, 10.0, "after the landing burn: at rest below this speed")
    touchdown_accel_g: float = spec(3.0, "-", 1.5, 100.0, "after the landing burn: an impact above this (g)")
    abort_invalid_s: float = spec(0.5, "s", 0.0, 10.0, "estimate invalid or degraded this long -> ABORT")
    ignition_timeout_s: float = spec(
        0.5,
        "s",
        0.05,
        5.0,
        "landing motor fired, no thrust onset this long after the nominal one -> ABORT (it did not ignite)",
    )


@dataclass(frozen=True)
class TrajectorySection:
    """Landing trajectory optimisation (§5.2; :mod:`vtvl_guidance.trajectory`)."""

    nodes: int = spec(20, "-", 4, 200, "node intervals over the rest of the burn")
    max_tilt_rad: float = spec(30.0 * DEG, "rad", 0.0, 1.2, "largest tilt of the thrust (coning included)")
    rescue_tilt_rad: float = spec(
        0.0,
        "rad",
        0.0,
        1.2,
        "a replan whose planned touchdown is faster than rescue_speed_m_s is solved again with this tilt bound, and"
        " flown if it lands softer (a failed landing predicted within max_tilt_rad; 0 or not above max_tilt_rad: off)",
    )
    rescue_speed_m_s: float = spec(
        1.5, "m/s", 0.0, 10.0, "planned touchdown speed above which a replan tries rescue_tilt_rad (the legs: 1.5 m/s)"
    )
    max_turn_rate_rad_s: float = spec(
        2.0, "rad/s", 0.01, 20.0, "largest turn rate of the mean thrust direction (eq. 56)"
    )
    max_tilt_rate_rad_s: float = spec(
        0.5,
        "rad/s",
        0.01,
        20.0,
        "largest rate of change of the realised tilt (the attitude loop's slew, ~0.45 s for 20 deg)",
    )
    upright_s: float = spec(0.6, "s", 0.0, 3.0, "the thrust points straight up over the last part of the burn (eq. 55)")
    taper_s: float = spec(
        0.0,
        "s",
        0.0,
        3.0,
        "the tilt bound ramps from max_tilt_rad down to upright over this time before the upright end (0: a step)",
    )
    upright_tilt_rad: float = spec(
        0.5 * DEG,
        "rad",
        0.0,
        0.17,
        "largest tilt over the upright end of the burn (more leaves it authority over the horizontal velocity)",
    )
    aim_height_m: float = spec(
        0.03, "m", 0.0, 2.0, "feet above the ground at burnout (the fall after it: 0.77 m/s from 3 cm)"
    )
    pad_weight_1_s2: float = spec(
        0.035,
        "1/s^2",
        0.0,
        100.0,
        "cost of the miss distance, (m/s)^2 per m^2 (0.035: 245 of 300 dispersed runs land against 235 at 0.05;"
        " docs/guidance.md)",
    )
    speed_limit_m_s: float = spec(
        1.4, "m/s", 0.0, 10.0, "planned touchdown speed above which the speed-limit weight applies (legs: 1.5 m/s)"
    )
    speed_limit_weight: float = spec(
        10.0, "-", 0.0, 1e4, "extra cost per (m/s)^2 of planned touchdown speed squared above speed_limit_m_s"
    )
    smooth_weight_s2: float = spec(0.01, "s^2", 0.0, 100.0, "cost of changes of the mean thrust acceleration")
    ground_penalty_m_s2: float = spec(2000.0, "m/s^2", 0.0, 1e7, "cost per m of the CG below the ground before burnout")
    end_window_s: float = spec(0.8, "s", 0.05, 5.0, "half the nodes cover this last part of the burn")
    floor_margin_m: float = spec(
        0.04, "m", 0.0, 2.0, "the CG's path stays this far above the feet-on-the-ground height before burnout"
    )
    shed_weight_s3: float = spec(1.0, "s^3", 0.0, 100.0, "cost of the vertical thrust given up (squared, per second)")
    cone_rate_rad_s: float = spec(2.0, "rad/s", 0.1, 20.0, "azimuth rate of the coning that realises a relaxed thrust")
    lead_s: float = spec(0.1, "s", 0.0, 1.0, "the coning azimuth is commanded this far ahead (actuator and loop lag)")
    cone_hold_ticks: int = spec(
        3,
        "-",
        0,
        50,
        "a running cone goes on (its azimuth sweeping toward the mean's) through up to this many ticks of a tight"
        " plan before it turns into a plain tilt (0: at once, and a plan alternating between the two flips the"
        " command; 3: 259 of 300 dispersed runs land against 245, docs/guidance.md)",
    )
    return_rate_rad_s: float = spec(
        0.0,
        "rad/s",
        0.0,
        20.0,
        "the realised tilt returns toward upright no faster than this (a step back saturates the gimbal and costs"
        " axial thrust the plans cannot make up; 0: at once)",
    )
    cone_feedforward: bool = spec(
        True, "-", doc="the plans see the cone's predicted swing (and tilt slew) per interval, not only its mean"
    )
    slew_model: bool = spec(
        True,
        "-",
        doc="the plans and the fire decision see the attitude loop turn the axis from where it points (rate and"
        " gimbal authority) instead of pointing the thrust at will",
    )
    slew_fire: bool = spec(
        True,
        "-",
        doc="the fire decision lights the burn in the attitude the tumbling coast predicts, righted by the slew model,"
        " and waits while that attitude is beyond max_fire_tilt_rad",
    )
    max_fire_tilt_rad: float = spec(
        60.0 * DEG,
        "rad",
        0.0,
        math.pi,
        "with slew_fire: no fire while the axis would light farther than this from upright, until waiting no longer"
        " improves an upright burn",
    )
    righted_tilt_rad: float = spec(
        3.0 * DEG,
        "rad",
        0.0,
        0.5,
        "with slew_model: once the axis has come within this of the command after ignition the plans drop the slew"
        " model (0: keep it through the burn)",
    )
    gimbal_loss: bool = spec(
        True,
        "-",
        doc="with slew_model: the plans see the thrust the gimbal turns off the body axis to turn it (the follower's"
        " angular acceleration gives the deflection: T cos δ along the axis, T sin δ across it), the follower kept"
        " through the burn (a return to upright costs vertical thrust)",
    )
    thrust_read: str = spec(
        "axial",
        "",
        doc="what the thrust estimator reads from the accelerometer: the thrust along the body axis (T cos δ), its"
        " magnitude (T), or the axial read with the turns the plans predict divided out (axial_net: the follower's"
        " deflection counted once, in the plans)",
        choices=("axial", "magnitude", "axial_net"),
    )
    upright_read: str = spec(
        "axial",
        "",
        doc="the motor the plans take over the upright end of the burn (upright_s): the thrust_read's, or its magnitude"
        " read (magnitude: upright, the gimbal has no turn to make, so the whole thrust is along the axis)",
        choices=("axial", "magnitude"),
    )
    slew_natural_frequency_rad_s: float = spec(
        11.0, "rad/s", 0.5, 100.0, "the attitude loop as the slew model sees it: natural frequency"
    )
    slew_damping: float = spec(1.0, "-", 0.05, 5.0, "the attitude loop as the slew model sees it: damping ratio")
    slew_authority_factor: float = spec(
        2.0,
        "-",
        0.1,
        10.0,
        "the slew model's angular acceleration bound over the gimbal's alone (the tail-first fall's weathervane moment"
        " helps the gimbal right the axis; 2 matches the closed loop's righting after a rocking ignition)",
    )
    return_natural_frequency_rad_s: float = spec(
        11.0,
        "rad/s",
        0.5,
        100.0,
        "the slew model once the axis has been righted after ignition (the cone and its returns to upright, which the"
        " gimbal's loss is predicted over): natural frequency (scripts/slew_calibration.py fits it)",
    )
    return_damping: float = spec(1.0, "-", 0.05, 5.0, "the slew model once righted: damping ratio")
    return_authority_factor: float = spec(
        2.0, "-", 0.1, 10.0, "the slew model once righted: angular acceleration bound over the gimbal's alone"
    )
    thrust_margin: float = spec(
        0.0,
        "-",
        0.0,
        0.1,
        "the replans take the motor this much weaker than estimated over the first thrust_margin_s of the burn: a"
        " reserve of vertical thrust that the realisation's over-shedding there (a tumbling ignition, the attitude"
        " loop overshooting the first cone) can spend, and that the later plans shed if it is left (0: off)",
    )
    thrust_margin_s: float = spec(1.5, "s", 0.0, 5.0, "how long after ignition thrust_margin applies")
    disturbance_time_s: float = spec(
        0.0, "s", 0.0, 10.0, "time constant of the measured vertical-acceleration error fed to the plans (0: off)"
    )
    lag_s: float = spec(
        0.0,
        "s",
        0.0,
        1.0,
        "the attitude loop's lag as the plans see it once the axis is righted (first order on the thrust's tilt; 0:"
        " off, the plans fly plan_lead_s ahead instead)",
    )
    rate_feedforward: bool = spec(
        False,
        "-",
        doc="a plain tilt is flown along the plan's path between its intervals with the path's turn rate fed to the"
        " attitude loop (off: the interval's direction, no rate)",
    )
    plan_lead_s: float = spec(0.1, "s", 0.0, 1.0, "the thrust direction flown is the plan's this far ahead (loop lag)")
    replan_ticks: int = spec(1, "-", 1, 50, "replan every this many ticks during the burn (1 = 50 Hz)")
    fire_candidates: int = spec(4, "-", 1, 20, "fire instants tried inside the coming tick")
    lookahead_ticks: int = spec(2, "-", 1, 20, "later ticks the fire-now candidate must beat")
    expected_cost_window: float = spec(
        200.0, "m^2/s^2", 0.0, 1e9, "below this nominal cost the fire decision compares expected costs over the scatter"
    )
    expected_cost_cap: float = spec(
        5.0,
        "m^2/s^2",
        0.1,
        1e9,
        "each motor outcome's cost saturates at this in the expected cost, cap (1 - exp(-J/cap)) (5: about the cost"
        " of a 1.5 m/s touchdown, the legs' limit, with the speed-limit weight: a failed landing however hard)",
    )
    expected_cost_tie: float = spec(
        0.05,
        "m^2/s^2",
        0.0,
        1e9,
        "expected costs this close are a tie, decided by the nominal motor's cost: near its minimum the saturated"
        " expected cost is flat to a few hundredths over several ticks, and the first of them is not the best of them",
    )
    motor_scatter_sigma: float = spec(
        0.02, "-", 0.0, 0.2, "std of the landing motor's impulse (for the expected cost of a fire instant)"
    )
    fire_motor_scale: float = spec(
        1.0,
        "-",
        0.8,
        1.2,
        "the motor the fire decision's expected cost is centred on, over the nominal (below 1: a hedge toward a weak"
        " motor, fired earlier; the burn's plans read the motor itself)",
    )
    ignition_delay_scatter_s: float = spec(
        0.0, "s", 0.0, 0.5, "half-range of the landing motor's ignition delay about nominal (expected cost; 0: off)"
    )

    def to_trajectory_config(self) -> TrajectoryConfig:
        return TrajectoryConfig(
            nodes=self.nodes,
            max_tilt_rad=self.max_tilt_rad,
            max_turn_rate_rad_s=self.max_turn_rate_rad_s,
            max_tilt_rate_rad_s=self.max_tilt_rate_rad_s,
            upright_s=self.upright_s,
            upright_tilt_rad=self.upright_tilt_rad,
            aim_height_m=self.aim_height_m,
            pad_weight_1_s2=self.pad_weight_1_s2,
            speed_limit_m_s=self.speed_limit_m_s,
            speed_limit_weight=self.speed_limit_weight,
            smooth_weight_s2=self.smooth_weight_s2,
            ground_penalty_m_s2=self.ground_penalty_m_s2,
            shed_weight_s3=self.shed_weight_s3,
            end_window_s=self.end_window_s,
            floor_margin_m=self.floor_margin_m,
            cone_rate_rad_s=self.cone_rate_rad_s,
            lead_s=self.lead_s,
            lag_s=self.lag_s,
            taper_s=self.taper_s,
        )


@dataclass(frozen=True)
class IgnitionSection:
    """Optimal ignition time (§5.1; :mod:`vtvl_guidance.ignition`)."""

    interpolant: str = spec(
        "linear",
        "",
        doc="gamma table interpolant: the paper's nearest neighbour or linear",
        choices=("nearest", "linear"),
    )
    height_max_m: float = spec(120.0, "m", 5.0, 5000.0, "table range: height of the CG above the pad")
    speed_max_m_s: float = spec(45.0, "m/s", 1.0, 500.0, "table range: descent speed")
    height_points: int = spec(61, "-", 5, 1000, "table points in height")
    speed_points: int = spec(46, "-", 5, 1000, "table points in speed")


@dataclass(frozen=True)
class GuidanceConfig:
    """Parameters of node ``vtvl_guidance``."""

    scheme: str = spec(
        "trajectory",
        "",
        doc="landing guidance: §5.1 optimal ignition time with a vertical burn, or §5.2 trajectory optimisation",
        choices=("ignition", "trajectory"),
    )
    config_dir: str = spec("", "", doc="folder the vehicle's motor paths are relative to ('' = working dir)")
    ascent: AscentConfig = field(default_factory=AscentConfig)
    phases: PhaseConfig = field(default_factory=PhaseConfig)
    trajectory: TrajectorySection = field(default_factory=TrajectorySection)
    ignition: IgnitionSection = field(default_factory=IgnitionSection)
