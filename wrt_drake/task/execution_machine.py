"""The WRT execution state machine: guarded move, finger closing, squeeze, lift (no pydrake).

The paper's action (section III-A): move to the common start configuration, execute ``tau(w)`` until it
completes or a contact is sensed anywhere on the hand, stop the arm, then close each finger until it feels a
contact or is fully closed. The four motions give the observation ``<phi, c, psi>`` per aspect
(:class:`~wrt_drake.task.observation.Observation`), recorded from proprioception and the tactile sensors.
A final grasp (``lift=True``) then squeezes and lifts; a re-orientation WRT squeezes, turns the object and
lets go.

:class:`ExecutionMachine` is a pure function of plain values, called once per control period ``h``
(``ExecutionConfig.control_period_s``): it takes the memory, the time ``t``, the measured arm joints
``q_arm``, the measured hand joints ``q_hand`` (:data:`~wrt_drake.robot.hand_layout.JOINT_NAMES` order), the
tactile frame and the current :class:`ActionRequest`, and returns a new :class:`ExecutorMemory` holding the
commands (``arm_cmd``: arm joints; ``hand_cmd``: ``[spread, f1, f2, f3]`` inner-joint angles) and, once the
request is done, its :class:`ExecutionResult`. The Drake system around it
(:class:`wrt_drake.systems.executor.WrtExecutor`) only reads its ports and writes this memory.

The motions:

* a joint path ``q_0..q_N`` through hand poses ``X_WH_k`` is timed by
  ``t_k = t_{k-1} + max(|p_k - p_{k-1}| / v, angle(R_{k-1}^T R_k) / omega, max_j |q_kj - q_(k-1)j| / vmax_j,
  MIN_SEGMENT_TIME_S)`` (:func:`time_path`) and commanded by piecewise-linear interpolation
  (:func:`interpolate_path`);
* a closing finger's inner-joint command rises by ``finger_speed_rad_s * h`` per period (the WRT's own
  ``finger_speed_rad_s`` where it has one, else the execution's; the fingers open again at the speed they
  closed at) up to :data:`~wrt_drake.robot.hand_layout.INNER_MAX`; the finger stops (its command set to where it is) when it
  feels a contact, lags its command by :data:`STALL_RAD`, or is within :data:`FULLY_CLOSED_MARGIN_RAD` of
  the joint limit with the command at the limit.

With ``motion_profile: fast`` (:class:`~wrt_drake.scenario.ExecutionConfig`) and the object's region under the
current belief given with the request (:meth:`ExecutionMachine.accept`), the transit, the WRT's path and the
retreat are timed segment by segment (:func:`~wrt_drake.task.free_motion.time_profiled_path`): at the robot's
full speed where the hand stays clear of the region by the margin, at the speeds above everywhere else.

Phases (:class:`Phase`, in order): ``idle``; ``open`` and ``retreat`` (only when the previous action left
the arm away from the start); ``preshape``; ``follow``; ``close``; then ``done`` for an information WRT, or
``squeeze``, ``lift``, ``hold``, ``done`` for a final grasp, or ``squeeze``, ``turn``, ``release``,
``withdraw``, ``done`` for a re-orientation WRT (without ``turn`` when the hand did not close on the top grasp
the WRT plans: it lets go and says so in the result's message). A request that is unreachable ends in
``done`` with status ``"unreachable"``.

The memory is never modified in place (arrays are replaced, the per-sample records are tuples that grow by
concatenation), so a shallow copy is a full copy.
"""

from __future__ import annotations

import copy
import enum
import functools
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

from wrt_drake import poses
from wrt_drake.geometry.hand_points import HAND_LINKS, hand_points_W
from wrt_drake.robot import hand_layout
from wrt_drake.scenario import FAST_MOTION, ExecutionConfig
from wrt_drake.task.free_motion import ObjectRegion, SpeedLimits, free_segments, time_profiled_path
from wrt_drake.task.observation import ARM_ASPECT, FINGER_ASPECTS, Aspect, Observation, TactileFrame
from wrt_drake.task.wrt import REORIENT, WorldRelativeTrajectory

# ------------------------------------------------------------------------------------------- constants
AT_START_TOLERANCE_RAD = 0.02
"""The arm counts as at the start configuration when every joint is within this of it (rad)."""

PATH_BACK_MATCH_RAD = 0.05
"""The way back out of the last action is used when it starts within this of the arm's joints (rad)."""

PRESHAPE_TOLERANCE_RAD = 0.05
"""The hand counts as preshaped when the spread and every inner joint are within this of the command (rad)."""

PRESHAPE_TIMEOUT_S = 1.0
"""Longest wait for the preshape (s); the guarded move starts anyway afterwards."""

CLOSE_TIMEOUT_S = 3.0
"""Longest the fingers close (s); fingers still moving then are stopped where they are. Fingers slower than the
execution's ``finger_speed_rad_s`` (a WRT's own speed) get proportionally longer
(:meth:`ExecutionMachine._finger_time`)."""

STALL_RAD = 0.25
"""A finger lagging its command by this much (rad) is blocked (e.g. by an unsensed surface)."""

FULLY_CLOSED_MARGIN_RAD = 0.02
"""A finger commanded to the joint limit and within this of it (rad) is fully closed."""

OPEN_TIMEOUT_S = 1.5
"""Longest wait for the fingers to open (s); a finger held by the object stays put. Proportionally longer for
fingers slower than the execution's ``finger_speed_rad_s``, as :data:`CLOSE_TIMEOUT_S`."""

OPEN_RAD = 0.1
"""Inner joints below this (rad) count as open."""

REORIENT_RAISE_M = 0.03
"""How high a re-orientation lifts the object before turning it (m). The WAM's joints, position-controlled with
gravity compensated for the arm alone, sag under the object's weight: commanded 15 mm up, the hand rose 6 mm
and the pitcher (1.1 kg) rose on one edge only, tilted 2-4 deg, and walked 2-3 cm on that edge while it turned;
commanded 30 mm, the pitcher and the drill rise 15-19 mm, clear of the table, and turn by their angle within
2 deg."""

REORIENT_TURN_SPEED_RAD_S = 1.0
"""Fastest the hand turns the grasped object (rad/s): a 45 deg turn takes 0.8 s, so the object, held by the
fingertips, is not swung by the hand's angular acceleration (the other rotations run at
``rotation_speed_rad_s``, 6 rad/s)."""

REORIENT_GRASP_TOLERANCE_M = 0.02
"""A re-orientation turns the object only if the guarded move stopped with the hand within this (m,
horizontally) of the WRT's last waypoint, where its top grasp over the centre of mass is, and at least
:data:`REORIENT_MIN_FINGERS` fingers stopped on a contact; otherwise the hand has closed on something else
(an arm's transit that met the object on the way closed the fingers on the pitcher's side, and turning that
grip knocked it over), and it lets go without turning."""

REORIENT_MIN_FINGERS = 2
"""Fingers that must have stopped on a contact for a re-orientation to turn the object."""

REORIENT_TURN_STEP_RAD = 0.1
"""Largest turn between two waypoints of a re-orientation (rad)."""

REORIENT_MIN_TURN_STEPS = 2
"""Fewest waypoints of the turn of a re-orientation."""

REORIENT_WITHDRAW_M = 0.08
"""How far the open hand backs off upward after a re-orientation at the guarded approach's speed (m); it goes on
up faster from there (:meth:`ExecutionMachine._withdraw_path`)."""

RETREAT_RISE_M = 0.08
"""A collision-checking arm's retreat (the WAM's, :meth:`ExecutionMachine._guarded_retreat`) rises straight up this
far at the guarded approach's speed after backing out of the WRT's guarded segment (m), then on at the transit
speed."""

RETREAT_OVER_START_M = 0.10
"""... and comes back to the start configuration straight down from this far above its hand pose (m)."""

RETREAT_RISE_TRIES = 5
"""Heights tried for the top of the retreat's rise, evenly from the highest down to :data:`RETREAT_RISE_M` (the
WAM beside the drill reached only 0.33 m of a rise to 0.50 m)."""

STRAIGHT_UP_TOLERANCE_M = 0.005
"""Farthest (m, horizontally) a sample of a straight-up path may put the hand from its vertical line."""

MIN_SEGMENT_TIME_S = 1e-4
"""Shortest time between two samples of a timed path (s), so that the times strictly increase."""

CLEARANCE_SPACING_M = 0.015
"""Spacing of the hand surface samples whose clearance decides where a motion may run at full speed (m)."""

CLEARANCE_GAP_M = 0.75 * CLEARANCE_SPACING_M
"""Added to the free-motion margin for the surface between the hand samples (m): a point of a face sampled on a
square lattice of spacing ``s`` is within ``s / sqrt(2)`` of a sample."""

STATUS_DONE = "done"
""":attr:`ExecutionResult.status` of a request that ran (whatever it felt)."""

STATUS_UNREACHABLE = "unreachable"
""":attr:`ExecutionResult.status` of a request whose WRT the arm cannot follow (nothing moved)."""


class Phase(enum.StrEnum):
    """The executor's phases. Each member equals its string value (``Phase.LIFT == "lift"``), and its
    ``repr`` is that string's, so messages and comparisons written with the plain strings are unchanged."""

    IDLE = "idle"
    OPEN = "open"
    RETREAT = "retreat"
    PRESHAPE = "preshape"
    FOLLOW = "follow"
    CLOSE = "close"
    SQUEEZE = "squeeze"
    LIFT = "lift"
    HOLD = "hold"
    TURN = "turn"
    RELEASE = "release"
    WITHDRAW = "withdraw"
    DONE = "done"

    def __repr__(self) -> str:
        return repr(self.value)


TACTILE_PHASES = frozenset({Phase.FOLLOW, Phase.CLOSE})
"""The phases that read the tactile frame (a frame is a pure function of the plant's state and the time,
so reading it only here changes nothing)."""

READY_PHASES = frozenset({Phase.IDLE, Phase.DONE})
"""The phases in which a new request is accepted."""


# ----------------------------------------------------------------------------------------- requests
@dataclass(frozen=True)
class ActionRequest:
    """Execute ``wrt`` instantiated at the assumed object pose ``X_WO``; ``lift`` makes it a final grasp.
    ``in_place`` (with ``lift``): the hand already holds this grasp (the goal probe just executed closed on
    the object): squeeze and lift it where it is, without letting go. Its result has no observation."""

    request_id: int
    wrt: WorldRelativeTrajectory
    X_WO: np.ndarray
    lift: bool = False
    in_place: bool = False


@dataclass(frozen=True)
class TransitScene:
    """What an unguarded move of the arm (a transit) must keep clear of: the object at its assumed pose
    ``X_WO`` (4x4), with the hand's joints held at ``hand_command`` (``[spread, f1, f2, f3]``, rad) during
    the move. A planner that cannot check collisions (the floating hand's gantry) ignores it."""

    X_WO: np.ndarray
    hand_command: np.ndarray


def turned_object_pose(X_WO: np.ndarray, angle: float, p_pivot: np.ndarray) -> np.ndarray:
    """The object pose after a re-orientation turns it by ``angle`` (rad) about the vertical through the
    point ``p_pivot`` (its x, y are used): ``X_WO' = T(p) Rz(angle) T(-p) X_WO``."""
    p = np.array([p_pivot[0], p_pivot[1], 0.0])
    R = poses.rotation_z(angle)
    X = np.asarray(X_WO, dtype=float).copy()
    X[:3, :3] = R @ X[:3, :3]
    X[:3, 3] = p + R @ (X[:3, 3] - p)
    return X


@dataclass(frozen=True)
class ExecutionResult:
    """The outcome of one request: ``status`` is ``"done"`` or ``"unreachable"``; ``lifted``: a final grasp
    lifted and held the object; ``turned``: a re-orientation turned the hand holding it (False when it let go
    without turning, ``message`` saying why); ``t_start``, ``t_end``: when the request was accepted and
    finished (s, simulated or hardware time)."""

    request_id: int
    status: str
    observation: Observation | None
    request: ActionRequest | None = None
    message: str = ""
    lifted: bool = False
    turned: bool = False
    t_start: float = 0.0
    t_end: float = 0.0


# -------------------------------------------------------------------------------------------- paths
def time_path(q_path: np.ndarray, X_WH_path: np.ndarray, linear_speed: float, angular_speed: float,
              v_max: np.ndarray) -> np.ndarray:
    """Times (s) at which to reach each sample of a dense path: from ``t_0 = 0``, each segment takes
    ``max(|dp| / linear_speed, |da| / angular_speed, max_j |dq_j| / v_max_j, MIN_SEGMENT_TIME_S)`` for the
    hand's translation ``dp`` (m), rotation angle ``da`` (rad) and the joint steps ``dq``."""
    times = [0.0]
    for k in range(1, len(q_path)):
        dp = np.linalg.norm(X_WH_path[k][:3, 3] - X_WH_path[k - 1][:3, 3])
        R = X_WH_path[k - 1][:3, :3].T @ X_WH_path[k][:3, :3]
        da = poses.rotation_angle(R)
        dq = np.max(np.abs(q_path[k] - q_path[k - 1]) / v_max)
        times.append(times[-1] + max(dp / linear_speed, da / angular_speed, dq, MIN_SEGMENT_TIME_S))
    return np.array(times)


def interpolate_path(times: np.ndarray, q_path: np.ndarray, t: float) -> np.ndarray:
    """Piecewise-linear joint command at time ``t`` along a timed path (clamped at both ends):
    ``(1 - s) q_k + s q_{k+1}`` with ``s = (t - t_k) / (t_{k+1} - t_k)``."""
    if t <= times[0]:
        return q_path[0].copy()
    if t >= times[-1]:
        return q_path[-1].copy()
    k = int(np.searchsorted(times, t)) - 1
    s = (t - times[k]) / (times[k + 1] - times[k])
    return (1.0 - s) * q_path[k] + s * q_path[k + 1]


@functools.lru_cache(maxsize=32)
def _hand_samples(hand_command: tuple) -> tuple[np.ndarray, ...]:
    q = np.array(hand_layout.expand_command(hand_command))
    groups = []
    for link in HAND_LINKS:
        points = hand_points_W(np.eye(4), q, links=link, spacing=CLEARANCE_SPACING_M)
        points.setflags(write=False)
        groups.append(points)
    return tuple(groups)


def hand_samples_H(hand_command) -> tuple[np.ndarray, ...]:
    """Surface samples of every hand link in the hand frame H with the hand at ``hand_command``
    (``[spread, f1, f2, f3]``), :data:`CLEARANCE_SPACING_M` apart: one (M_i, 3) array per link of
    :data:`~wrt_drake.geometry.hand_points.HAND_LINKS` (shared read-only arrays)."""
    return _hand_samples(tuple(float(v) for v in hand_command))


def transit_end_index(X_WH_path: np.ndarray, X_WH_first: np.ndarray) -> int:
    """The sample of a planned path nearest (in hand position) the WRT's first waypoint: where the transit
    from the start ends and the guarded approach begins."""
    distances = [np.linalg.norm(X[:3, 3] - X_WH_first[:3, 3]) for X in X_WH_path]
    return int(np.argmin(distances))


class ArmPlanner(Protocol):
    """What the machine needs of the arm's kinematics
    (:class:`wrt_drake.systems.kinematics.ArmKinematics` provides it).

    ``plan`` returns a dense joint path from ``q_from`` through the hand waypoints, or raises the exception
    given to :class:`ExecutionMachine` as ``unreachable``. With a ``scene``, a planner that can check
    collisions keeps the transit (``q_from`` to the first waypoint) clear of it; the straight Cartesian
    segments after the first waypoint are never changed."""

    q_start: np.ndarray
    v_max: np.ndarray
    # Optional: ``v_free``, the joint speeds of motions clear of everything (the robot's full speed; default v_max).

    def hand_pose(self, q: np.ndarray) -> np.ndarray: ...

    def plan(self, X_WH_waypoints: np.ndarray, q_from: np.ndarray, max_joint_jump: float = ...,
             names: list[str] | None = None, scene: TransitScene | None = None) -> np.ndarray: ...

    def transit_path(self, q_from: np.ndarray, q_to: np.ndarray, scene: TransitScene | None) -> np.ndarray: ...


# ------------------------------------------------------------------------------------------- memory
@dataclass
class ExecutorMemory:
    """Everything the executor remembers.

    No field is ever modified in place (arrays are replaced, the per-sample records are tuples that grow by
    concatenation), so a shallow copy is a full copy: ``copy.copy`` and ``copy.deepcopy`` (what Drake does
    to clone abstract state, twice per update) both make one.
    """

    phase: Phase = Phase.IDLE
    request: ActionRequest | None = None
    handled_id: int = -1
    arm_cmd: np.ndarray | None = None
    hand_cmd: np.ndarray = field(default_factory=lambda: np.zeros(4))
    phase_t0: float = 0.0
    t_start: float = 0.0
    path_q: np.ndarray | None = None
    path_t: np.ndarray | None = None
    executed_q: tuple = ()   # per sample of the follow phase: measured arm joints,
    arm_X_WH: tuple = ()     # the hand pose they give,
    arm_hand_q: tuple = ()   # and the measured hand joints
    arm_contacts: tuple = ()
    arm_by_contact: bool = False
    finger_active: tuple = (True, True, True)
    finger_by_contact: tuple = (False, False, False)
    finger_contacts: tuple = ((), (), ())
    finger_q: tuple = ((), (), ())
    stop_inner: np.ndarray | None = None
    path_back: np.ndarray | None = None
    path_back_guarded: int = 0   # path_back[:path_back_guarded]: from the stop back out to the WRT's first waypoint
    result: ExecutionResult | None = None
    note: str = ""         # why a re-orientation let go without turning (its result's message)
    turned: bool = False   # a re-orientation's turn was carried out
    completed: tuple = ()  # every result so far, oldest first (a runner may look past the current one)
    region: ObjectRegion | None = None   # the object's region under the belief when the request was accepted
    path_free: np.ndarray | None = None  # the follow path's segments timed at full speed (fast profile)
    finger_speed: float | None = None    # the speed the fingers last closed at, to open at (None: the execution's)

    def __copy__(self):
        clone = object.__new__(type(self))
        clone.__dict__.update(self.__dict__)
        return clone

    def __deepcopy__(self, memo):
        return self.__copy__()


# ------------------------------------------------------------------------------------------ machine
PhaseStep = Callable[[ExecutorMemory, float, np.ndarray, np.ndarray, "TactileFrame | None"], None]


class ExecutionMachine:
    """Guarded WRT execution for an arm (any :class:`ArmPlanner`) carrying the BarrettHand.

    ``unreachable``: the exception class ``kinematics.plan`` raises for a hand pose it cannot reach.
    :meth:`step` is the whole update; :meth:`accept` and :meth:`advance` are its two halves, for a caller
    that reads the tactile frame only when :meth:`reads_tactile` says the phase needs it.
    """

    def __init__(self, kinematics: ArmPlanner, config: ExecutionConfig, unreachable: type[Exception]):
        self._kin = kinematics
        self._config = config
        self._unreachable = unreachable
        self._fast = config.motion_profile == FAST_MOTION
        v_free = getattr(kinematics, "v_free", None)
        self._free_limits = SpeedLimits(config.free_motion_speed_m_s, config.free_motion_rotation_speed_rad_s,
                                        np.asarray(kinematics.v_max if v_free is None else v_free, dtype=float))
        self._phase_steps: dict[Phase, PhaseStep] = {
            Phase.IDLE: self._idle,
            Phase.OPEN: self._open,
            Phase.RETREAT: self._retreat,
            Phase.PRESHAPE: self._preshape,
            Phase.FOLLOW: self._follow,
            Phase.CLOSE: self._close,
            Phase.SQUEEZE: self._squeeze,
            Phase.LIFT: self._lift,
            Phase.HOLD: self._hold,
            Phase.TURN: self._turn,
            Phase.RELEASE: self._release,
            Phase.WITHDRAW: self._withdraw,
            Phase.DONE: self._done,
        }

    @property
    def phases(self) -> frozenset:
        """The phases this machine has a step for (every :class:`Phase`)."""
        return frozenset(self._phase_steps)

    def initial_memory(self) -> ExecutorMemory:
        """Idle, the arm commanded to the start configuration, the hand open."""
        return ExecutorMemory(arm_cmd=self._kin.q_start.copy())

    # ------------------------------------------------------------------------------------- the update
    def step(self, memory: ExecutorMemory, t: float, arm_q: np.ndarray, hand_q: np.ndarray,
             request: ActionRequest | None, tactile: TactileFrame | None,
             region: ObjectRegion | None = None) -> ExecutorMemory:
        """One control period: :meth:`accept` the request (with the object's ``region``), then :meth:`advance`
        the phase. ``memory`` is not modified; the new memory is returned."""
        memory = self.accept(memory, t, arm_q, hand_q, request, region)
        return self.advance(memory, t, arm_q, hand_q, tactile if self.reads_tactile(memory.phase) else None)

    @staticmethod
    def reads_tactile(phase: Phase) -> bool:
        """Whether :meth:`advance` in ``phase`` reads the tactile frame (:data:`TACTILE_PHASES`)."""
        return phase in TACTILE_PHASES

    @property
    def uses_region(self) -> bool:
        """Whether this machine times motions from the object's region (``motion_profile: fast``)."""
        return self._fast

    @staticmethod
    def would_accept(memory: ExecutorMemory, request: ActionRequest | None) -> bool:
        """Whether :meth:`accept` would start ``request`` now: it is new (its id not the last handled one) and
        the machine is ready (:data:`READY_PHASES`)."""
        return request is not None and request.request_id != memory.handled_id and memory.phase in READY_PHASES

    def accept(self, memory: ExecutorMemory, t: float, arm_q: np.ndarray, hand_q: np.ndarray,
               request: ActionRequest | None, region: ObjectRegion | None = None) -> ExecutorMemory:
        """Start ``request`` if :meth:`would_accept`; otherwise the memory is returned as it is. ``region``: the
        object's region under the current belief, which the request's motions keep clear of at full speed
        (ignored by the baseline profile; None: nothing is known, every motion as in the baseline). ``memory``
        is not modified."""
        if not self.would_accept(memory, request):
            return memory
        memory = copy.copy(memory)
        memory.region = region if self._fast else None
        self._start(memory, request, np.asarray(arm_q), np.asarray(hand_q), t)
        return memory

    def advance(self, memory: ExecutorMemory, t: float, arm_q: np.ndarray, hand_q: np.ndarray,
                tactile: TactileFrame | None) -> ExecutorMemory:
        """Run the current phase's step for one period (``tactile`` may be None outside
        :data:`TACTILE_PHASES`). ``memory`` is not modified; the new memory is returned."""
        memory = copy.copy(memory)
        self._phase_steps[memory.phase](memory, t, np.asarray(arm_q), np.asarray(hand_q), tactile)
        return memory

    # ------------------------------------------------------------------------------- starting, ending
    def _enter(self, memory: ExecutorMemory, phase: Phase, t: float):
        memory.phase = phase
        memory.phase_t0 = t

    def _start(self, memory: ExecutorMemory, request: ActionRequest, arm_q: np.ndarray, hand_q: np.ndarray,
               t: float):
        memory.request = request
        memory.handled_id = request.request_id
        memory.result = None
        memory.note, memory.turned = "", False
        memory.t_start = t
        if request.in_place:
            # The hand holds the grasp where the last request left it: squeeze past where the fingers
            # stopped, then lift (the arm command stays where it is).
            memory.stop_inner = hand_q[list(hand_layout.INNER_INDICES)].copy()
            squeeze = np.minimum(memory.stop_inner + self._config.squeeze_rad, hand_layout.INNER_MAX)
            memory.hand_cmd = np.concatenate([memory.hand_cmd[:1], squeeze])
            self._enter(memory, Phase.SQUEEZE, t)
            return
        memory.arm_X_WH, memory.arm_hand_q, memory.executed_q = (), (), ()
        memory.arm_contacts, memory.arm_by_contact = (), False
        memory.finger_active = (True, True, True)
        memory.finger_by_contact = (False, False, False)
        memory.finger_contacts, memory.finger_q = ((), (), ()), ((), (), ())
        if np.max(np.abs(arm_q - self._kin.q_start)) > AT_START_TOLERANCE_RAD:
            self._enter(memory, Phase.OPEN, t)
            memory.path_q, memory.path_t = self._timed_retreat(memory, arm_q)
        else:
            self._begin_preshape(memory, t)

    def _timed_retreat(self, memory: ExecutorMemory, arm_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The timed way back to the start: for an arm whose planner checks collisions (the WAM),
        :meth:`_guarded_retreat`; else :meth:`_retreat_path` at ``transit_speed_m_s`` (with the fast motion
        profile, faster where the open hand stays clear of the believed region)."""
        if getattr(self._kin, "transit_planner", None) is not None:
            return self._guarded_retreat(memory, arm_q)
        q_path = self._retreat_path(memory, arm_q)
        if memory.region is None:
            return self._timed(q_path, self._config.transit_speed_m_s)
        # the fingers open before the retreat: clear of the region with the hand open
        X_path = np.stack([self._kin.hand_pose(q) for q in q_path])
        open_hand = np.array([memory.hand_cmd[0], 0.0, 0.0, 0.0])
        transit = self._limits(self._config.transit_speed_m_s)
        times, _ = self._profiled(memory.region, q_path, X_path, open_hand, [transit] * (len(q_path) - 1))
        return q_path, times

    def _guarded_retreat(self, memory: ExecutorMemory, arm_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The WAM's way back to the start after a WRT, timed, in four legs (the first two only when the arm is
        where the last guarded move left it; after a re-orientation's withdraw it starts with the third):

        1. *back*: the executed guarded segment reversed, from where the arm stopped out to the sample nearest
           the WRT's first waypoint, at ``approach_speed_m_s`` (the corridor the hand swept at that speed
           without touching anything but what stopped it);
        2. *up*: straight up, the first :data:`RETREAT_RISE_M` at ``approach_speed_m_s``, then at
           ``transit_speed_m_s`` to ``z_up = max(z_out + RETREAT_RISE_M, z_start + RETREAT_OVER_START_M)``, or
           as high below it as the arm can follow (:data:`RETREAT_RISE_TRIES`);
        3. *over*: the planner's transit (kept clear of the object at the request's assumed pose, the fingers
           open) to the configuration :data:`RETREAT_OVER_START_M` straight above the start;
        4. *down*: straight down onto the start configuration (the rise from it, reversed), both at
           ``transit_speed_m_s``.

        Reversing the whole executed path at the transit speed (what the floating hand does) swept the WAM's
        open fingers through the object: its PD lags a fast command by up to 0.2 rad (10 cm at the hand), so
        the reversed path it tracked cut inside the one it came in on, and the open fingers of a hand at the
        start's height reach down to the top of a tall object (the pitcher's lid) standing off its assumed
        pose; after the pitcher's re-orientation, the transit from 0.58 m above its lid straight to the start
        dragged a fingertip across the lid. Legs that the arm cannot follow are left out (the next leg starts
        where the last ended); the start is always the end."""
        config, kin = self._config, self._kin
        slow, fast, rotation = config.approach_speed_m_s, config.transit_speed_m_s, config.rotation_speed_rad_s
        X_start = kin.hand_pose(kin.q_start)
        legs = [(np.asarray(arm_q, dtype=float)[None], slow)]
        q_out, rise = legs[0][0][0], None
        if (memory.path_back is not None and memory.path_back_guarded > 0
                and np.max(np.abs(memory.path_back[0] - arm_q)) < PATH_BACK_MATCH_RAD):
            back = memory.path_back[: memory.path_back_guarded].copy()
            back[0] = arm_q
            legs = [(back, slow)]
            q_out = back[-1]
            X_out = kin.hand_pose(q_out)
            z_up = max(X_out[2, 3] + RETREAT_RISE_M, X_start[2, 3] + RETREAT_OVER_START_M)
            for top in np.linspace(z_up, X_out[2, 3] + RETREAT_RISE_M, RETREAT_RISE_TRIES):  # as high as it can
                rise = self._straight_up(X_out, q_out, [X_out[2, 3] + RETREAT_RISE_M, top])
                if rise is not None:
                    break
        if rise is not None:
            X_rise = np.stack([kin.hand_pose(q) for q in rise])
            k = transit_end_index(X_rise, poses.transform(X_out[:3, :3], X_out[:3, 3] + [0.0, 0.0, RETREAT_RISE_M]))
            legs += [(rise[: k + 1], slow), (rise[k:], fast)]
            q_out = rise[-1]
        onto_start = self._straight_up(X_start, kin.q_start, [X_start[2, 3] + RETREAT_OVER_START_M])
        q_over = kin.q_start if onto_start is None else onto_start[-1]
        scene = TransitScene(memory.request.X_WO, np.array([memory.hand_cmd[0], 0.0, 0.0, 0.0]))
        try:
            over = kin.transit_path(q_out, q_over, scene)
        except self._unreachable:
            over = np.stack([q_out, q_over])
        if np.max(np.abs(over[-1] - q_over)) > 1e-9:   # the planner ended at another solution for that pose
            over = np.concatenate([over, [q_over]])
        legs.append((over, fast))
        if onto_start is not None:
            legs.append((onto_start[::-1], fast))
        q_all, t_all = [legs[0][0][:1]], [np.zeros(1)]
        t_end = 0.0
        for q_leg, speed in legs:
            X_leg = np.stack([kin.hand_pose(q) for q in q_leg])
            times = time_path(q_leg, X_leg, speed, rotation, kin.v_max)
            q_all.append(q_leg[1:])
            t_all.append(t_end + times[1:])
            t_end += times[-1]
        return np.concatenate(q_all), np.concatenate(t_all)

    def _straight_up(self, X_WH: np.ndarray, q_from: np.ndarray, heights: list[float]) -> np.ndarray | None:
        """The dense joint path raising the hand from ``X_WH`` (arm at ``q_from``) straight up through the
        given heights (m, increasing), its orientation held; None if the arm cannot follow it."""
        waypoints = [X_WH]
        for z in heights:
            if z > waypoints[-1][2, 3] + 1e-6:
                X = waypoints[-1].copy()
                X[2, 3] = z
                waypoints.append(X)
        if len(waypoints) == 1:
            return None
        try:
            path = self._kin.plan(np.stack(waypoints), q_from)
        except self._unreachable:
            return None
        off_line = [np.linalg.norm(self._kin.hand_pose(q)[:2, 3] - X_WH[:2, 3]) for q in path]
        if max(off_line) > STRAIGHT_UP_TOLERANCE_M:   # IK chose another branch for X_WH: the hand would swing
            return None
        return path

    def _retreat_path(self, memory: ExecutorMemory, arm_q: np.ndarray) -> np.ndarray:
        """Back out along the path the arm came in on, else a transit to the start kept clear of the
        request's object pose with the fingers open (the planner's), else a straight joint-space line."""
        if memory.path_back is not None and np.max(np.abs(memory.path_back[0] - arm_q)) < PATH_BACK_MATCH_RAD:
            return memory.path_back
        open_hand = np.array([memory.hand_cmd[0], 0.0, 0.0, 0.0])
        try:
            return self._kin.plan(self._kin.hand_pose(self._kin.q_start)[None], arm_q,
                                  scene=TransitScene(memory.request.X_WO, open_hand))
        except self._unreachable:
            return np.stack([arm_q, self._kin.q_start])

    def _timed(self, q_path: np.ndarray, speed: float,
               angular_speed: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The path with the times to reach each sample at Cartesian ``speed`` (m/s), the hand turning at most
        ``angular_speed`` (rad/s; default ``rotation_speed_rad_s``), and within the joint speed limits."""
        X_path = np.stack([self._kin.hand_pose(q) for q in q_path])
        angular_speed = self._config.rotation_speed_rad_s if angular_speed is None else angular_speed
        times = time_path(q_path, X_path, speed, angular_speed, self._kin.v_max)
        return q_path, times

    def _limits(self, linear_speed: float) -> SpeedLimits:
        """The baseline's limits of a motion at ``linear_speed``: ``rotation_speed_rad_s`` and ``v_max``."""
        return SpeedLimits(linear_speed, self._config.rotation_speed_rad_s, self._kin.v_max)

    def _profiled(self, region: ObjectRegion, q_path: np.ndarray, X_path: np.ndarray, hand_command,
                  slow: list[SpeedLimits]) -> tuple[np.ndarray, np.ndarray]:
        """Times of a path with the hand at ``hand_command``: full speed along the segments clear of
        ``region`` by ``free_motion_margin_m`` (plus :data:`CLEARANCE_GAP_M`, for the gaps between the samples), the
        baseline's ``slow[k]`` elsewhere; and which segments are free."""
        margin = self._config.free_motion_margin_m + CLEARANCE_GAP_M
        free = free_segments(X_path, hand_samples_H(hand_command), region, margin)
        return time_profiled_path(q_path, X_path, free, slow, self._free_limits), free

    def _begin_preshape(self, memory: ExecutorMemory, t: float):
        wrt = memory.request.wrt
        memory.hand_cmd = wrt.preshape_command()
        memory.arm_cmd = self._kin.q_start.copy()
        self._enter(memory, Phase.PRESHAPE, t)

    def _finish(self, memory: ExecutorMemory, t: float, status: str, message: str = "", lifted: bool = False):
        observation = None
        if status == STATUS_DONE and not memory.request.in_place:
            observation = self._observation(memory)
        memory.result = ExecutionResult(request_id=memory.request.request_id, status=status,
                                        observation=observation, request=memory.request, message=message,
                                        lifted=lifted, turned=memory.turned,
                                        t_start=memory.t_start, t_end=t)
        memory.completed = memory.completed + (memory.result,)
        self._enter(memory, Phase.DONE, t)

    # ----------------------------------------------------------------------------------------- phases
    def _idle(self, memory, t, arm_q, hand_q, tactile):
        """``idle``: from construction until the first request is accepted; holds the start commands."""

    def _done(self, memory, t, arm_q, hand_q, tactile):
        """``done``: from the end of a request (its result in ``memory.result``) until the next request is
        accepted; holds the last commands."""

    def _open_fingers(self, memory, t, hand_q) -> bool:
        """Ramp the inner-joint commands down to open at the fingers' closing speed; True once the measured
        inner joints are open (below :data:`OPEN_RAD`, or after :data:`OPEN_TIMEOUT_S`). A step command would
        swing a finger that closed fully past the object back at tens of rad/s, and its back would bat the
        object away. The speed is the one the fingers last closed at (:meth:`_finger_step`)."""
        step = self._finger_step(memory.finger_speed)
        memory.hand_cmd = np.concatenate([memory.hand_cmd[:1], np.maximum(memory.hand_cmd[1:] - step, 0.0)])
        inner = hand_q[list(hand_layout.INNER_INDICES)]
        opened = bool(np.all(memory.hand_cmd[1:] == 0.0) and np.all(inner < OPEN_RAD))
        return opened or t - memory.phase_t0 > self._finger_time(OPEN_TIMEOUT_S, memory.finger_speed)

    def _finger_step(self, speed: float | None) -> float:
        """How far a moving finger's inner-joint command goes in one control period (rad):
        ``speed * control_period_s``, ``speed`` a WRT's ``finger_speed_rad_s`` (None: the execution's)."""
        return (self._config.finger_speed_rad_s if speed is None else speed) * self._config.control_period_s

    def _finger_time(self, timeout_s: float, speed: float | None) -> float:
        """A finger time-out (s) for fingers moving at ``speed`` (a WRT's ``finger_speed_rad_s``; None: the
        execution's, for which it is ``timeout_s`` itself): ``timeout_s * max(1, v_exec / speed)``, so that a
        slower finger gets as far before it is cut off."""
        if speed is None:
            return timeout_s
        return timeout_s * max(1.0, self._config.finger_speed_rad_s / speed)

    @staticmethod
    def _follow_path(memory, t) -> float:
        """Command the arm along the phase's timed path (``path_t``, ``path_q``) at the time elapsed since the
        phase began, and return that elapsed time (s): what every path-following phase compares with the
        path's end time to know when it is over."""
        elapsed = t - memory.phase_t0
        memory.arm_cmd = interpolate_path(memory.path_t, memory.path_q, elapsed)
        return elapsed

    def _open(self, memory, t, arm_q, hand_q, tactile):
        """``open``: starts when a request is accepted with the arm more than :data:`AT_START_TOLERANCE_RAD`
        from the start; opens the fingers before the arm moves; ends (to ``retreat``) once they are open or
        after :data:`OPEN_TIMEOUT_S`."""
        if self._open_fingers(memory, t, hand_q):
            self._enter(memory, Phase.RETREAT, t)

    def _retreat(self, memory, t, arm_q, hand_q, tactile):
        """``retreat``: after ``open``; the arm follows the way back to the start; ends (to ``preshape``)
        ``settle_time_s`` after the path's end time."""
        elapsed = self._follow_path(memory, t)
        if elapsed > memory.path_t[-1] + self._config.settle_time_s:
            self._begin_preshape(memory, t)

    def _preshape(self, memory, t, arm_q, hand_q, tactile):
        """``preshape``: starts with the arm at the start configuration and the hand commanded to the WRT's
        spread and inner angles; ends once the hand is within :data:`PRESHAPE_TOLERANCE_RAD` of them (or
        after :data:`PRESHAPE_TIMEOUT_S`): then the WRT is planned and timed (transit to its first waypoint
        at ``transit_speed_m_s``, the rest at ``approach_speed_m_s``) and ``follow`` begins, or the request
        ends ``unreachable`` if the arm cannot follow it."""
        target = memory.hand_cmd
        inner = hand_q[list(hand_layout.INNER_INDICES)]
        settled = (np.max(np.abs(inner - target[1:])) < PRESHAPE_TOLERANCE_RAD
                   and abs(hand_q[0] - target[0]) < PRESHAPE_TOLERANCE_RAD)
        if not (settled or t - memory.phase_t0 > PRESHAPE_TIMEOUT_S):
            return
        wrt, X_WO = memory.request.wrt, memory.request.X_WO
        try:
            q_path = self._kin.plan(wrt.instantiate(X_WO), self._kin.q_start,
                                    names=[f"{wrt.name} waypoint {k}" for k in range(len(wrt.X_OH))],
                                    scene=TransitScene(X_WO, memory.hand_cmd.copy()))
        except self._unreachable as error:
            self._finish(memory, t, STATUS_UNREACHABLE, message=f"WRT {wrt.name!r} is unreachable: {error}")
            return
        memory.path_q = q_path
        X_path = np.stack([self._kin.hand_pose(q) for q in q_path])
        transit_end = transit_end_index(X_path, wrt.instantiate(X_WO)[0])
        memory.path_free = None
        if memory.region is not None:
            slow = ([self._limits(self._config.transit_speed_m_s)] * transit_end
                    + [self._limits(self._config.approach_speed_m_s)] * (len(q_path) - 1 - transit_end))
            memory.path_t, memory.path_free = self._profiled(memory.region, q_path, X_path, memory.hand_cmd, slow)
            self._enter(memory, Phase.FOLLOW, t)
            return
        t_transit = time_path(q_path[: transit_end + 1], X_path[: transit_end + 1], self._config.transit_speed_m_s,
                              self._config.rotation_speed_rad_s, self._kin.v_max)
        t_approach = time_path(q_path[transit_end:], X_path[transit_end:], self._config.approach_speed_m_s,
                               self._config.rotation_speed_rad_s, self._kin.v_max)
        memory.path_t = np.concatenate([t_transit, t_transit[-1] + t_approach[1:]])
        self._enter(memory, Phase.FOLLOW, t)

    def _follow(self, memory, t, arm_q, hand_q, tactile):
        """``follow``: the guarded move along the timed WRT path, recording the measured arm joints, hand
        pose and hand joints every period; ends (to ``close``) at the first sensed contact anywhere on the
        hand (the arm commanded to stay where it is) or ``settle_time_s`` after the path's end time."""
        memory.arm_X_WH += (self._kin.hand_pose(arm_q),)
        memory.arm_hand_q += (hand_q.copy(),)
        memory.executed_q += (arm_q.copy(),)
        if tactile.any_contact():
            memory.arm_contacts = tactile.contacts
            memory.arm_by_contact = True
            memory.arm_cmd = arm_q.copy()
            self._begin_close(memory, t, hand_q, tactile)
            return
        elapsed = self._follow_path(memory, t)
        if elapsed > memory.path_t[-1] + self._config.settle_time_s:
            self._begin_close(memory, t, hand_q, tactile)

    def _begin_close(self, memory, t, hand_q, tactile):
        # The way back out: the executed path reversed, from where the arm stopped to the start.
        executed = np.stack(memory.executed_q) if memory.executed_q else memory.arm_cmd[None]
        memory.path_back = np.concatenate([memory.arm_cmd[None], executed[::-1], self._kin.q_start[None]])
        memory.path_back_guarded = 0
        if memory.arm_X_WH:   # where the guarded segment began: the executed sample nearest the first waypoint
            first = transit_end_index(memory.arm_X_WH, memory.request.wrt.instantiate(memory.request.X_WO)[0])
            memory.path_back_guarded = 1 + len(executed) - first
        active, by_contact, contacts = [], [], []
        for finger in FINGER_ASPECTS:
            felt = tactile.finger_contacts(finger)
            active.append(not felt)
            by_contact.append(bool(felt))
            contacts.append(felt)
        memory.finger_active = tuple(active)
        memory.finger_by_contact = tuple(by_contact)
        memory.finger_contacts = tuple(contacts)
        memory.finger_q = tuple((hand_q.copy(),) for _ in FINGER_ASPECTS)
        memory.finger_speed = memory.request.wrt.finger_speed_rad_s
        self._enter(memory, Phase.CLOSE, t)

    def _close(self, memory, t, arm_q, hand_q, tactile):
        """``close``: after ``follow``, a finger already touching is stopped at once; every other finger
        closes at ``finger_speed_rad_s`` until it feels a contact, stalls (:data:`STALL_RAD`) or is fully
        closed (:data:`FULLY_CLOSED_MARGIN_RAD`). Ends when no finger is active or after
        :data:`CLOSE_TIMEOUT_S`: to ``squeeze`` for a final grasp or a re-orientation, else to ``done``."""
        cmd = memory.hand_cmd.copy()
        active = list(memory.finger_active)
        by_contact = list(memory.finger_by_contact)
        contacts = list(memory.finger_contacts)
        finger_q = list(memory.finger_q)
        step = self._finger_step(memory.finger_speed)
        for i, finger in enumerate(FINGER_ASPECTS):
            if not active[i]:
                continue
            finger_q[i] = finger_q[i] + (hand_q.copy(),)
            measured = hand_q[hand_layout.INNER_INDICES[i]]
            felt = tactile.finger_contacts(finger)
            if felt:
                active[i], by_contact[i], contacts[i] = False, True, felt
                cmd[1 + i] = measured
            elif cmd[1 + i] - measured > STALL_RAD or (cmd[1 + i] >= hand_layout.INNER_MAX
                                                      and hand_layout.INNER_MAX - measured < FULLY_CLOSED_MARGIN_RAD):
                active[i] = False
                cmd[1 + i] = measured
            else:
                cmd[1 + i] = min(cmd[1 + i] + step, hand_layout.INNER_MAX)
        memory.hand_cmd = cmd
        memory.finger_active, memory.finger_by_contact = tuple(active), tuple(by_contact)
        memory.finger_contacts, memory.finger_q = tuple(contacts), tuple(finger_q)
        if any(active) and t - memory.phase_t0 < self._finger_time(CLOSE_TIMEOUT_S, memory.finger_speed):
            return
        memory.stop_inner = hand_q[list(hand_layout.INNER_INDICES)].copy()
        if memory.request.lift or memory.request.wrt.kind == REORIENT:
            squeeze = np.minimum(memory.stop_inner + self._config.squeeze_rad, hand_layout.INNER_MAX)
            memory.hand_cmd = np.concatenate([[cmd[0]], squeeze])
            self._enter(memory, Phase.SQUEEZE, t)
        else:
            self._finish(memory, t, STATUS_DONE)

    def _squeeze(self, memory, t, arm_q, hand_q, tactile):
        """``squeeze``: after ``close`` (or at once for an in-place request), the fingers commanded
        ``squeeze_rad`` past where they stopped; ends after ``squeeze_time_s``: a re-orientation plans its
        turn (to ``turn``; or, if the hand did not close on the top grasp it planned, see
        :meth:`_grasp_problem`, it lets go without turning: to ``release``), a final grasp plans a vertical
        lift of ``lift_height_m`` (to ``lift``, or to ``done`` with a message if the arm cannot lift)."""
        if t - memory.phase_t0 < self._config.squeeze_time_s:
            return
        if memory.request.wrt.kind == REORIENT and not memory.request.lift:
            memory.note = self._grasp_problem(memory, arm_q)
            if memory.note:
                self._enter(memory, Phase.RELEASE, t)
            else:
                self._begin_turn(memory, t, arm_q)
            return
        X_WH = self._kin.hand_pose(arm_q)
        X_lift = X_WH.copy()
        X_lift[2, 3] += self._config.lift_height_m
        try:
            q_path = self._kin.plan(X_lift[None], arm_q)
        except self._unreachable as error:
            self._finish(memory, t, STATUS_DONE, message=f"cannot lift: {error}")
            return
        memory.path_q, memory.path_t = self._timed(q_path, self._config.lift_speed_m_s)
        self._enter(memory, Phase.LIFT, t)

    def _lift(self, memory, t, arm_q, hand_q, tactile):
        """``lift``: the arm follows the timed lift path; ends (to ``hold``) after its end time."""
        elapsed = self._follow_path(memory, t)
        if elapsed > memory.path_t[-1]:
            self._enter(memory, Phase.HOLD, t)

    def _hold(self, memory, t, arm_q, hand_q, tactile):
        """``hold``: the object held up; ends (to ``done``, ``lifted=True``) after ``hold_time_s``."""
        if t - memory.phase_t0 > self._config.hold_time_s:
            self._finish(memory, t, STATUS_DONE, lifted=True)

    # ---------------------------------------------------------------------------------- re-orientation
    def _grasp_problem(self, memory, arm_q) -> str:
        """Why the hand does not hold the re-orientation's top grasp (an empty string if it does): it stopped
        more than :data:`REORIENT_GRASP_TOLERANCE_M` (horizontally) from the WRT's last waypoint
        ``X_WH* = X_WO X_OH[-1]``, or fewer than :data:`REORIENT_MIN_FINGERS` fingers stopped on a contact."""
        X_grasp = memory.request.wrt.instantiate(memory.request.X_WO)[-1]
        off = float(np.linalg.norm(self._kin.hand_pose(arm_q)[:2, 3] - X_grasp[:2, 3]))
        if off > REORIENT_GRASP_TOLERANCE_M:
            return (f"did not turn the object: the hand stopped {100 * off:.1f} cm from the top grasp "
                    f"(a contact before it), so it let go")
        fingers = sum(memory.finger_by_contact)
        if fingers < REORIENT_MIN_FINGERS:
            return (f"did not turn the object: {fingers} finger(s) closed on it (at least "
                    f"{REORIENT_MIN_FINGERS} hold it), so it let go")
        return ""

    def _begin_turn(self, memory, t, arm_q):
        """Raise the grasped object by :data:`REORIENT_RAISE_M`, turn it by the WRT's angle ``delta`` about the
        vertical through the hand in steps of at most :data:`REORIENT_TURN_STEP_RAD`, at most
        :data:`REORIENT_TURN_SPEED_RAD_S`, and set it down again. Re-orientation WRTs grasp from above over the
        centre of mass, so the vertical through the hand is the one through it: the turned hand poses are
        ``X_WH_k = (Rz(k delta / n) R_WH, p_WH + RAISE z)``, a pure rotation about that vertical, the
        position held (IK along the densely sampled path, so the hand does not sweep sideways)."""
        X_WH = self._kin.hand_pose(arm_q)
        angle = memory.request.wrt.reorientation_angle
        up = X_WH.copy()
        up[2, 3] += REORIENT_RAISE_M
        steps = max(REORIENT_MIN_TURN_STEPS, int(np.ceil(abs(angle) / REORIENT_TURN_STEP_RAD)))
        turned = [poses.transform(poses.rotation_z(angle * k / steps), np.zeros(3)) for k in range(1, steps + 1)]
        pivot = up[:3, 3]
        waypoints = [up]
        for R in turned:
            X = up.copy()
            X[:3, :3] = R[:3, :3] @ up[:3, :3]
            X[:3, 3] = pivot
            waypoints.append(X)
        down = waypoints[-1].copy()
        down[2, 3] -= REORIENT_RAISE_M
        waypoints.append(down)
        try:
            q_path = self._kin.plan(np.stack(waypoints), arm_q)
        except self._unreachable as error:
            memory.note = f"cannot turn the object, so it let go: {error}"
            self._enter(memory, Phase.RELEASE, t)
            return
        memory.path_q, memory.path_t = self._timed(q_path, self._config.approach_speed_m_s,
                                                   min(self._config.rotation_speed_rad_s, REORIENT_TURN_SPEED_RAD_S))
        self._enter(memory, Phase.TURN, t)

    def _turn(self, memory, t, arm_q, hand_q, tactile):
        """``turn``: after ``squeeze`` of a re-orientation, the arm follows the raise-turn-lower path; ends
        (to ``release``) ``settle_time_s`` after its end time."""
        elapsed = self._follow_path(memory, t)
        if elapsed > memory.path_t[-1] + self._config.settle_time_s:
            memory.turned = True
            self._enter(memory, Phase.RELEASE, t)

    def _release(self, memory, t, arm_q, hand_q, tactile):
        """``release``: after ``turn`` (or after ``squeeze`` when the hand did not hold the top grasp), the
        fingers open (as in ``open``); once open, the withdraw is planned (:meth:`_withdraw_path`) and
        ``withdraw`` begins."""
        if not self._open_fingers(memory, t, hand_q):
            return
        memory.path_q, memory.path_t = self._withdraw_path(memory, arm_q)
        self._enter(memory, Phase.WITHDRAW, t)

    def _withdraw_path(self, memory, arm_q) -> tuple[np.ndarray, np.ndarray]:
        """The open hand's way up and away from the object it let go of, timed: straight up by
        :data:`REORIENT_WITHDRAW_M` at ``approach_speed_m_s``, then on straight up at ``transit_speed_m_s`` to
        the height of the WRT's first waypoint (where its descent onto the object began). The next request's
        retreat to the start then begins far above the object: from 8 cm above the lid, with the hand turned
        by the re-orientation, the WAM's retreat swept the open fingers through the pitcher and knocked it
        over. Falls back to the first part alone, or to standing still, where the arm cannot follow. The path
        is kept clear of the object where the turn left it (:func:`turned_object_pose` about the hand's
        vertical; where it was if it did not turn)."""
        away = self._kin.hand_pose(arm_q)
        X_WO = memory.request.X_WO
        if memory.turned:
            X_WO = turned_object_pose(X_WO, memory.request.wrt.reorientation_angle, away[:3, 3])
        scene = TransitScene(X_WO, np.array([memory.hand_cmd[0], 0.0, 0.0, 0.0]))
        away[2, 3] += REORIENT_WITHDRAW_M
        clear = away.copy()
        clear[2, 3] = max(away[2, 3], memory.request.wrt.instantiate(memory.request.X_WO)[0][2, 3])
        for waypoints in ([away, clear], [away]):
            try:
                q_path = self._kin.plan(np.stack(waypoints), arm_q, scene=scene)
                break
            except self._unreachable:
                q_path = None
        if q_path is None:
            return self._timed(np.stack([arm_q, arm_q]), self._config.approach_speed_m_s)
        X_path = np.stack([self._kin.hand_pose(q) for q in q_path])
        k = transit_end_index(X_path, away)       # the sample where the slow first part ends
        rotation, v_max = self._config.rotation_speed_rad_s, self._kin.v_max
        slow = time_path(q_path[: k + 1], X_path[: k + 1], self._config.approach_speed_m_s, rotation, v_max)
        fast = time_path(q_path[k:], X_path[k:], self._config.transit_speed_m_s, rotation, v_max)
        return q_path, np.concatenate([slow, slow[-1] + fast[1:]])

    def _withdraw(self, memory, t, arm_q, hand_q, tactile):
        """``withdraw``: the open hand backs off upward (:meth:`_withdraw_path`); ends (to ``done``, with the
        message why it did not turn the object if it did not) after the path's end time."""
        elapsed = self._follow_path(memory, t)
        if elapsed > memory.path_t[-1]:
            self._finish(memory, t, STATUS_DONE, message=memory.note)

    # ------------------------------------------------------------------------------------ observation
    def _observation(self, memory: ExecutorMemory) -> Observation:
        """The observation ``<phi, c, psi>``: the arm aspect from the follow phase's samples, one finger
        aspect per finger from the close phase's samples (the hand still at the arm's final pose)."""
        X_final = memory.arm_X_WH[-1] if memory.arm_X_WH else self._kin.hand_pose(memory.arm_cmd)
        arm = Aspect(name=ARM_ASPECT,
                     X_WH_path=np.stack(memory.arm_X_WH) if memory.arm_X_WH else X_final[None],
                     hand_q_path=np.stack(memory.arm_hand_q) if memory.arm_hand_q else np.zeros((1, 8)),
                     contacts=tuple(memory.arm_contacts), stopped_by_contact=memory.arm_by_contact)
        aspects = [arm]
        for i, finger in enumerate(FINGER_ASPECTS):
            q_samples = np.stack(memory.finger_q[i]) if memory.finger_q[i] else arm.hand_q_path[-1:]
            aspects.append(Aspect(name=finger, X_WH_path=X_final[None], hand_q_path=q_samples,
                                  contacts=tuple(memory.finger_contacts[i]),
                                  stopped_by_contact=memory.finger_by_contact[i]))
        arm_q_final = memory.executed_q[-1] if memory.executed_q else memory.arm_cmd
        return Observation(wrt_name=memory.request.wrt.name, X_WO_assumed=memory.request.X_WO,
                           aspects=tuple(aspects), arm_q_final=np.asarray(arm_q_final))
