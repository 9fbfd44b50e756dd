"""Scenario files: one YAML document describes one station and one episode.

Loaded into the typed dataclasses below with :func:`load_scenario`; an unknown key or a bad value is a
:class:`~wrt_drake.typed_yaml.ConfigError` naming the file and the key. Units are SI except where a key says
otherwise (``theta_deg``). Every random draw of an episode flows from ``seed``.

Every number is checked where it enters: finite (``typed_yaml`` refuses NaN and infinities), positive or
non-negative where the field says so, angles within one turn either way, seeds in ``[0, 2^63 - 1]``, grid
counts ``>= 1``. A scenario file's poses are checked too (:func:`pose_problems`): the nominal and the true
pose on the table top, and the true pose inside the initial belief's grid (``belief.num_sigma`` standard
deviations of ``belief.uncertainty`` about the nominal pose), where the belief can hold it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Optional

import numpy as np

from wrt_drake import poses
from wrt_drake.typed_yaml import ConfigError, load_dataclass, load_yaml_file, non_negative, positive, within

ROBOTS = ("floating", "wam")
CONTACT_MODELS = ("point", "hydroelastic_with_fallback", "hydroelastic")
#: ``execution.motion_profile``: ``fast`` moves at the robot's full speed where the belief says nothing can be
#: touched; ``baseline`` times every motion as before (the committed campaign records ran with it).
FAST_MOTION, BASELINE_MOTION = "fast", "baseline"
MOTION_PROFILES = (FAST_MOTION, BASELINE_MOTION)
#: ``decision.search_model``: the model of the lookahead search's simulated updates (:mod:`wrt_drake.planning.search`):
#: ``estimator`` (default) the estimator's likelihood and transition, ``noise_free`` the paper's noise-free clusters.
ESTIMATOR_SEARCH, NOISE_FREE_SEARCH = "estimator", "noise_free"
SEARCH_MODELS = (ESTIMATOR_SEARCH, NOISE_FREE_SEARCH)
#: Seeds fit a signed 64-bit integer (the trial tables store them as int64).
MAX_SEED = 2 ** 63 - 1

#: The table (a box in the world frame W, its top face at z = 0): its size x, y, thickness (m) and the centre
#: of its top face (m). The simulated station builds it from these; an object's origin must lie on its top.
TABLE_SIZE_M = (1.2, 1.2, 0.05)
TABLE_CENTRE_XY_M = (0.05, 0.0)

#: A count of grid cells.
CellCount = Annotated[int, positive]
#: An angle in degrees, within one turn either way.
AngleDeg = Annotated[float, within(-360.0, 360.0)]


def _seed_range(value: int) -> str | None:
    """Field check: a seed ``0 <= seed <= MAX_SEED``."""
    return None if 0 <= value <= MAX_SEED else "must be within [0, 2^63 - 1]"


@dataclass
class PlanarPose:
    """A planar object pose on the table: x, y in metres, theta in degrees about the world z axis."""

    x_m: float = 0.0
    y_m: float = 0.0
    theta_deg: AngleDeg = 0.0

    def as_vector(self) -> np.ndarray:
        """(x, y, theta) with theta in radians."""
        return np.array([self.x_m, self.y_m, np.deg2rad(self.theta_deg)])

    @staticmethod
    def from_vector(w) -> "PlanarPose":
        return PlanarPose(x_m=float(w[0]), y_m=float(w[1]), theta_deg=float(np.rad2deg(w[2])))


@dataclass
class PlantConfig:
    """Drake MultibodyPlant settings: discrete time step (s) and contact model."""

    time_step: float = field(default=0.004, metadata={"check": positive})
    contact_model: str = field(default="point", metadata={"choices": CONTACT_MODELS})
    discrete_contact_approximation: str = field(default="sap", metadata={"choices": ("sap", "lagged", "similar")})


@dataclass
class SensorConfig:
    """Tactile sensor model of the simulated hand.

    ``fingertip_location_sigma_m`` and ``fingertip_normal_sigma_deg``: the noise added to the contact
    location and normal that each fingertip's 6-axis sensor reports; ``*_threshold_n``: the force (N) above
    which a fingertip sensor or a pad reports a contact.
    """

    fingertip_location_sigma_m: float = field(default=0.002, metadata={"check": non_negative})
    fingertip_normal_sigma_deg: float = field(default=5.0, metadata={"check": non_negative})
    fingertip_threshold_n: float = field(default=0.3, metadata={"check": non_negative})
    pad_threshold_n: float = field(default=0.3, metadata={"check": non_negative})
    period_s: float = field(default=0.004, metadata={"check": positive})


@dataclass
class ExecutionConfig:
    """Speeds and timings of WRT execution.

    ``approach_speed_m_s``: Cartesian hand speed of the guarded move; ``transit_speed_m_s``: speed from the
    common start configuration to the first waypoint; ``finger_speed_rad_s``: inner-joint closing speed;
    ``squeeze_rad``: how far past first contact the fingers are commanded for a final grasp (grip force);
    ``squeeze_time_s``: how long the squeeze is held before lifting; ``lift_height_m`` and ``lift_speed_m_s``:
    how high and how fast a final grasp lifts the object; ``hold_time_s``: how long it is held up before
    judging; ``control_period_s``: executor update period; ``settle_time_s``: pause after the trajectory
    completes before the fingers close.

    ``motion_profile``: ``baseline`` (default) or ``fast``. ``baseline``: the transit to a WRT's first waypoint
    and the retreats at ``transit_speed_m_s``, the rest of the WRT at ``approach_speed_m_s``. ``fast``: the same,
    except that every segment of a transit, a WRT or a retreat along which the hand stays more than
    ``free_motion_margin_m`` clear of the table and of the object's region under the current belief (the most
    probable cells holding ``free_motion_belief_mass`` of it; :mod:`wrt_drake.task.free_motion`) runs at the
    robot's full speed: ``free_motion_speed_m_s`` and ``free_motion_rotation_speed_rad_s`` for the hand, the
    arm's free joint speeds (``v_free``) for the joints. Without a belief (a single WRT run outside the closed
    loop) ``fast`` times motions as ``baseline`` does.
    """

    approach_speed_m_s: float = field(default=0.1, metadata={"check": positive})
    transit_speed_m_s: float = field(default=1.5, metadata={"check": positive})
    rotation_speed_rad_s: float = field(default=6.0, metadata={"check": positive})
    finger_speed_rad_s: float = field(default=3.0, metadata={"check": positive})
    squeeze_rad: float = field(default=0.08, metadata={"check": non_negative})
    squeeze_time_s: float = field(default=0.2, metadata={"check": non_negative})
    lift_height_m: float = field(default=0.10, metadata={"check": positive})
    lift_speed_m_s: float = field(default=0.5, metadata={"check": positive})
    hold_time_s: float = field(default=0.2, metadata={"check": non_negative})
    control_period_s: float = field(default=0.008, metadata={"check": positive})
    settle_time_s: float = field(default=0.05, metadata={"check": non_negative})
    timeout_s: float = field(default=30.0, metadata={"check": positive})
    motion_profile: str = field(default=BASELINE_MOTION, metadata={"choices": MOTION_PROFILES})
    free_motion_speed_m_s: float = field(default=2.0, metadata={"check": positive})
    free_motion_rotation_speed_rad_s: float = field(default=6.0, metadata={"check": positive})
    free_motion_margin_m: float = field(default=0.03, metadata={"check": non_negative})
    free_motion_belief_mass: float = field(default=0.999, metadata={"check": within(1e-6, 1.0)})


@dataclass
class DecisionConfig:
    """Options of the decision procedures (:mod:`wrt_drake.planning.procedures`).

    ``lift_held_grasp``: after a goal probe that closed every finger on the object, lift that grasp in place
    when its risk under the updated belief is below the threshold (the paper's "if the hand is not already
    grasping at the new w_hat(b)"), instead of letting go and grasping again at the MAP pose. Off by
    default: the campaigns of docs/results.md ran without it.

    ``search_model``: how RRG-Info's lookahead search simulates an update (:mod:`wrt_drake.planning.search`):
    ``estimator`` (default) with the estimator's observation noise and contact transition, so that its values
    predict the risk the estimator will report; ``noise_free`` with the paper's noise-free observation clusters
    and no transition (the campaigns of docs/results.md before issue 16 ran with it).

    ``goal_set``: what the risk counts as success (:func:`wrt_drake.task.object_goal.goal_offset_region`):
    ``map`` (default) the object's measured success map ``P_s`` where it has one (``models/goal_maps/``), else its
    inscribed ``offset_tolerance`` region; ``inscribed`` always that region.
    """

    lift_held_grasp: bool = False
    search_model: str = field(default=ESTIMATOR_SEARCH, metadata={"choices": SEARCH_MODELS})
    goal_set: str = field(default="map", metadata={"choices": ("map", "inscribed")})


@dataclass
class LcmInterfaceConfig:
    """The LCM hardware interface (``hardware: true``; see ``wrt_drake/hardware``).

    ``command_period_s``: how often the arm and hand commands are published (and the safety filter runs);
    ``stale_after_s``: a status channel with no new message for this long (controller time) stops commanding
    motion and raises; ``first_message_timeout_s``: how long (wall clock) to wait for the first message on
    every status channel before giving up with an error naming the silent ones; ``hand_velocity_limit_rad_s``:
    also rate-limit the hand set-points (default: none, the BarrettHand's own controller limits its speed).
    """

    command_period_s: float = field(default=0.004, metadata={"check": positive})
    stale_after_s: float = field(default=0.1, metadata={"check": positive})
    first_message_timeout_s: float = field(default=5.0, metadata={"check": positive})
    hand_velocity_limit_rad_s: Optional[float] = field(default=None, metadata={"check": positive})


#: The paper's initial uncertainty levels, standard deviations in x (m), y (m), theta (deg).
UNCERTAINTY_LEVELS = {"low": (0.01, 0.01, 3.0), "high": (0.05, 0.05, 30.0), "none": (0.001, 0.001, 0.1)}


@dataclass
class BeliefConfig:
    """The estimator's pose grid and initial belief.

    ``uncertainty``: the paper's initial Gaussian, ``low`` (1 cm, 1 cm, 3 deg) or ``high`` (5 cm, 5 cm,
    30 deg), centred on the nominal pose, or ``none`` (the pose is known: 1 mm, 1 mm, 0.1 deg); ``shape``:
    grid cells in x, y, theta; ``num_sigma``: the grid spans this many standard deviations each way (theta
    capped at the full circle, where it wraps).

    ``refined_grid``: the adaptive grid (:mod:`wrt_drake.belief.refinement`). ``low`` (default): once 99 % of
    the belief fits in a window about its MAP pose with the low level's cells (2 mm, 2 mm, 0.72 deg), it
    moves there, and that window follows the MAP pose (a belief that starts on those cells, the low level's,
    keeps its own grid, which follows the MAP pose the same way); ``off``: the belief stays on its initial
    grid, as in the paper. The window is the low level's grid in x and y (+-3 cm, 31 cells) and twice as long in theta
    (+-17.6 deg, 49 cells): the high level's theta cells are 7.2 deg wide, so a +-9 deg window held little
    more than the MAP pose's own cell, and its neighbours' mass (any spread above ~3 deg) kept the belief
    from ever refining.
    """

    uncertainty: str = field(default="low", metadata={"choices": tuple(UNCERTAINTY_LEVELS)})
    shape: tuple[CellCount, CellCount, CellCount] = (31, 31, 25)
    num_sigma: float = field(default=3.0, metadata={"check": positive})
    refined_grid: str = field(default="low", metadata={"choices": ("low", "off")})

    def sigma(self, level: str | None = None) -> tuple[float, float, float]:
        """Standard deviations (m, m, rad) of ``level`` (default: this belief's uncertainty)."""
        sx, sy, st = UNCERTAINTY_LEVELS[level or self.uncertainty]
        return sx, sy, float(np.deg2rad(st))

    def refined_sigma(self) -> tuple[float, float, float] | None:
        """The standard deviations whose grid is the refined one, or None without an adaptive grid."""
        return None if self.refined_grid == "off" else self.sigma(self.refined_grid)


#: The WAM's mount (m): its base bolted on a 2 cm riser (z = 0.02) beside the table's -x edge, 0.65 m
#: from the nominal pose toward -x and 0.2 m toward -y (the riser brings the cooler's lift at the far cells
#: within reach). Chosen with ``wrt-drake reach`` (docs/design.md, "The
#: WAM's mount"): the side grasps approach horizontally 6-17 cm above the table, which the WAM reaches with its
#: forearm pointing down only 0.53-0.85 m from its shoulder axis, and the top-down grasps need the object within
#: ~0.8 m; 0.2 m to the side keeps the grasps from straight ahead (the approach pointing away from the base,
#: the arm folded) out of the elbow's reach limit. The floating hand's start pose does not depend on it.
DEFAULT_WAM_BASE = (-0.65, -0.2, 0.02)


@dataclass
class Scenario:
    """One station and one episode.

    ``robot``: ``floating`` (the BarrettHand on six gantry joints, fast) or ``wam`` (the 7-DOF WAM with the
    hand on its flange). ``object``: an object name from ``models/objects`` (see ``wrt-drake objects``), or
    ``object_file``: a path to a user's object YAML. ``nominal_pose``: the initial pose estimate (where the
    WRTs are instantiated); ``true_pose``: where the object really is (defaults to the nominal pose).
    ``belief``: the estimator's grid and initial uncertainty; ``decision``: options of the decision procedures.
    ``wam_base``: the WAM base position in world (m), default :data:`DEFAULT_WAM_BASE`.
    ``hardware``/``lcm_url``: run against the LCM hardware interface on that bus (a real robot, or
    ``wrt-drake sim-driver``) instead of the simulated station; ``lcm_interface``: its rates, time-outs and limits.
    """

    robot: str = field(default="floating", metadata={"choices": ROBOTS})
    object: str = "can"
    object_file: Optional[Path] = None
    nominal_pose: PlanarPose = field(default_factory=PlanarPose)
    true_pose: Optional[PlanarPose] = None
    seed: int = field(default=0, metadata={"check": _seed_range})
    plant: PlantConfig = field(default_factory=PlantConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    execution: ExecutionConfig = field(default_factory=ExecutionConfig)
    belief: BeliefConfig = field(default_factory=BeliefConfig)
    decision: DecisionConfig = field(default_factory=DecisionConfig)
    wam_base: tuple[float, float, float] = DEFAULT_WAM_BASE
    hardware: bool = False
    lcm_url: str = "memq://"
    lcm_interface: LcmInterfaceConfig = field(default_factory=LcmInterfaceConfig)
    source: str = field(default="<defaults>", init=False, compare=False)

    def true_planar_pose(self) -> np.ndarray:
        """The true object pose (x, y, theta[rad]); the nominal pose when none is given."""
        return (self.true_pose or self.nominal_pose).as_vector()

    def with_changes(self, **changes) -> "Scenario":
        return dataclasses.replace(self, **changes)


def grid_half_extent(belief: BeliefConfig) -> tuple[float, float, float]:
    """The initial belief grid's half extent ``(m, m, rad)``: ``num_sigma`` standard deviations of the belief's
    uncertainty each way, theta capped at pi (the full circle), as ``PoseGrid.around`` spans it."""
    sx, sy, st = belief.sigma()
    n = belief.num_sigma
    return n * sx, n * sy, min(n * st, float(np.pi))


#: Slack on the grid's edge (relative), so that an offset of exactly ``num_sigma`` sigma is inside.
_EDGE_SLACK = 1e-9
OFFSET_AXES = (("x", "m", 1.0), ("y", "m", 1.0), ("theta", "deg", 180.0 / np.pi))


def offset_problems(offset, belief: BeliefConfig) -> list[tuple[int, str]]:
    """``(axis, problem)`` for each component of ``offset = (dx m, dy m, dtheta rad)`` (true pose minus nominal
    pose) that lies outside the initial belief's grid: ``|d| <= half extent`` (:func:`grid_half_extent`; any
    theta when the grid covers the full circle). A true pose outside the grid is one the belief gives no
    mass, so no observation can ever lead the estimator to it."""
    half = grid_half_extent(belief)
    problems = []
    for axis, (value, h, (name, unit, scale)) in enumerate(zip(offset, half, OFFSET_AXES)):
        if axis == 2 and h >= np.pi - 1e-12:
            continue
        if not abs(value) <= h * (1 + _EDGE_SLACK):
            problems.append((axis, f"{name} offset {value * scale:g} {unit} is outside the initial belief's grid, "
                                   f"+-{h * scale:g} {unit} about the nominal pose (belief.num_sigma "
                                   f"{belief.num_sigma:g} x the sigma of uncertainty {belief.uncertainty!r})"))
    return problems


def table_problems(x_m: float, y_m: float) -> list[tuple[int, str]]:
    """``(axis, problem)`` for each coordinate of an object origin ``(x_m, y_m)`` (world, m) off the table top."""
    problems = []
    for axis, (value, centre, size, name) in enumerate(zip((x_m, y_m), TABLE_CENTRE_XY_M, TABLE_SIZE_M, "xy")):
        low, high = centre - size / 2, centre + size / 2
        if not low <= value <= high:
            problems.append((axis, f"{name} = {value:g} m is off the table top ({low:g} to {high:g} m)"))
    return problems


def pose_problems(scenario: Scenario) -> list[tuple[str, str]]:
    """``(key, problem)`` for the scenario's poses: the nominal and the true pose must have their origin on the
    table top (:func:`table_problems`), and the true pose must lie inside the initial belief's grid
    (:func:`offset_problems`, theta compared modulo a full turn)."""
    keys = ("x_m", "y_m", "theta_deg")
    problems = []
    for name, pose in (("nominal_pose", scenario.nominal_pose), ("true_pose", scenario.true_pose)):
        if pose is not None:
            problems += [(f"{name}.{keys[axis]}", text) for axis, text in table_problems(pose.x_m, pose.y_m)]
    if scenario.true_pose is not None:
        true, nominal = scenario.true_pose.as_vector(), scenario.nominal_pose.as_vector()
        offset = true - nominal
        offset[2] = poses.wrap_angle(offset[2])
        problems += [(f"true_pose.{keys[axis]}", text) for axis, text in offset_problems(offset, scenario.belief)]
    return problems


def check_poses(scenario: Scenario, where: str = "") -> Scenario:
    """``scenario`` if :func:`pose_problems` finds nothing, else a :class:`ConfigError` naming ``where`` and
    the key."""
    problems = pose_problems(scenario)
    if problems:
        key, text = problems[0]
        raise ConfigError(f"{where + ': ' if where else ''}{key}: {text}")
    return scenario


def load_scenario(path: Path | str) -> Scenario:
    """Load a scenario YAML file; errors name the file and the key. Its poses are checked
    (:func:`check_poses`)."""
    scenario = check_poses(load_yaml_file(Scenario, path), Path(path).name)
    scenario.source = str(path)
    if scenario.object_file is not None and not scenario.object_file.is_absolute():
        scenario.object_file = (Path(path).parent / scenario.object_file).resolve()
    return scenario


def scenario_from_dict(data: dict, where: str = "scenario") -> Scenario:
    """Build a scenario from an already-parsed mapping (e.g. in tests and notebooks). Its values are checked
    as a file's are; its poses are not (a program may put the object anywhere on purpose, e.g. the goal
    calibration's displacements and the symmetry checks beyond the belief's grid): :func:`check_poses` does."""
    return load_dataclass(Scenario, data, where=where)
