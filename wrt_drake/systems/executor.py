"""WrtExecutor: runs one world relative trajectory as a guarded move, then closes the fingers.

The paper's action (section III-A): move to the common start configuration, execute ``tau(w)`` until it
completes or a contact is sensed anywhere on the hand, stop the arm, then close each finger until it feels a
contact or is fully closed. The four motions give the observation ``<phi, c, psi>`` per aspect
(:class:`~wrt_drake.task.observation.Observation`), recorded from proprioception and the tactile sensors.
A final grasp (``lift=True``) then squeezes and lifts.

Ports (the same names face the simulated station and the hardware interface):

* inputs ``request`` (ActionRequest or None), ``arm.state_measured``, ``hand.state_measured``, ``tactile``;
* outputs ``arm.position`` (commanded arm joints), ``hand.position`` (commanded [spread, f1, f2, f3] inner
  joint angles), ``result`` (ExecutionResult or None until the request is done).

The state machine lives in :class:`ExecutorMemory`, one abstract state; phases are ``idle``, ``open`` and
``retreat`` (when the previous action left the arm away from the start), ``preshape``, ``follow``, ``close``, ``squeeze``, ``lift``, ``hold``, ``done``; a re-orientation WRT goes from
``squeeze`` through ``turn`` (raise, turn about the vertical through the hand, set down), ``release`` and
``withdraw`` instead of lifting.

The update runs every control period, so it is kept cheap: the memory is copied shallowly (no field is
modified in place), and the ``tactile`` input is read only in the phases that use it (``follow`` and
``close``; a tactile frame is a pure function of the plant's state and the time, so reading it less often
changes nothing).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from wrt_drake import poses
from wrt_drake.robot import hand_layout
from wrt_drake.scenario import ExecutionConfig
from wrt_drake.systems.kinematics import ArmKinematics, Unreachable
from wrt_drake.task.observation import ARM_ASPECT, FINGER_ASPECTS, Aspect, Observation, TactileFrame
from wrt_drake.task.wrt import REORIENT, WorldRelativeTrajectory

STALL_RAD = 0.25  # a finger lagging its command by this much is blocked (e.g. by an unsensed surface)
REORIENT_RAISE_M = 0.015    # how high a re-orientation lifts the object before turning it
OPEN_TIMEOUT_S = 1.5        # longest wait for the fingers to open (a finger held by the object stays put)
OPEN_RAD = 0.1              # inner joints below this count as open
REORIENT_WITHDRAW_M = 0.08  # how far the open hand backs off upward afterwards
TACTILE_PHASES = frozenset({"follow", "close"})  # the phases that read the tactile input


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
class ExecutionResult:
    """The outcome of one request: ``status`` is ``"done"`` or ``"unreachable"``."""

    request_id: int
    status: str
    observation: Observation | None
    request: ActionRequest | None = None
    message: str = ""
    lifted: bool = False
    t_start: float = 0.0
    t_end: float = 0.0


class RequestSource(LeafSystem):
    """Holds the current :class:`ActionRequest` (abstract state) and outputs it on ``request``.

    ``set_request(context, request)`` changes it between simulator advances (one-shot runs and tests);
    the decision procedure system takes this role in the closed loop.
    """

    def __init__(self):
        super().__init__()
        self._index = self.DeclareAbstractState(AbstractValue.Make(None))
        self.DeclareStateOutputPort("request", self._index)

    def set_request(self, context, request: "ActionRequest | None"):
        context.get_mutable_abstract_state(self._index).set_value(request)


def time_path(q_path: np.ndarray, X_WH_path: np.ndarray, linear_speed: float, angular_speed: float,
              v_max: np.ndarray) -> np.ndarray:
    """Times at which to reach each sample of a dense path, respecting Cartesian and joint speeds."""
    times = [0.0]
    for k in range(1, len(q_path)):
        dp = np.linalg.norm(X_WH_path[k][:3, 3] - X_WH_path[k - 1][:3, 3])
        R = X_WH_path[k - 1][:3, :3].T @ X_WH_path[k][:3, :3]
        da = poses.rotation_angle(R)
        dq = np.max(np.abs(q_path[k] - q_path[k - 1]) / v_max)
        times.append(times[-1] + max(dp / linear_speed, da / angular_speed, dq, 1e-4))
    return np.array(times)


def interpolate_path(times: np.ndarray, q_path: np.ndarray, t: float) -> np.ndarray:
    """Piecewise-linear joint command at time ``t`` along a timed path (clamped at both ends)."""
    if t <= times[0]:
        return q_path[0].copy()
    if t >= times[-1]:
        return q_path[-1].copy()
    k = int(np.searchsorted(times, t)) - 1
    s = (t - times[k]) / (times[k + 1] - times[k])
    return (1.0 - s) * q_path[k] + s * q_path[k + 1]


@dataclass
class ExecutorMemory:
    """Everything the executor remembers.

    No field is ever modified in place (arrays are replaced, the per-sample records are tuples that grow by
    concatenation), so a shallow copy is a full copy: ``copy.copy`` and ``copy.deepcopy`` (what Drake does
    to clone abstract state, twice per update) both make one.
    """

    phase: str = "idle"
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
    result: ExecutionResult | None = None
    completed: tuple = ()  # every result so far, oldest first (a runner may look past the current one)

    def __copy__(self):
        clone = object.__new__(type(self))
        clone.__dict__.update(self.__dict__)
        return clone

    def __deepcopy__(self, memo):
        return self.__copy__()


class WrtExecutor(LeafSystem):
    """Guarded WRT execution for an arm (any :class:`ArmKinematics`) carrying the BarrettHand."""

    def __init__(self, kinematics: ArmKinematics, config: ExecutionConfig):
        super().__init__()
        self._kin = kinematics
        self._config = config
        n = kinematics.num_positions
        self._request_port = self.DeclareAbstractInputPort("request", AbstractValue.Make(None))
        self._arm_state_port = self.DeclareVectorInputPort("arm.state_measured", 2 * n)
        self._hand_state_port = self.DeclareVectorInputPort("hand.state_measured", 2 * hand_layout.NUM_JOINTS)
        self._tactile_port = self.DeclareAbstractInputPort(
            "tactile", AbstractValue.Make(TactileFrame(time=0.0, contacts=(), finger_of={})))
        initial = ExecutorMemory(arm_cmd=kinematics.q_start.copy())
        self._memory_index = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.control_period_s, 0.0, self._update)
        self.DeclareVectorOutputPort("arm.position", n, self._calc_arm,
                                       prerequisites_of_calc={self.all_state_ticket()})
        self.DeclareVectorOutputPort("hand.position", 4, self._calc_hand,
                                       prerequisites_of_calc={self.all_state_ticket()})
        self.DeclareAbstractOutputPort("result", lambda: AbstractValue.Make(None), self._calc_result,
                                       prerequisites_of_calc={self.all_state_ticket()})

    # ----------------------------------------------------------------------------------------- outputs
    def _memory(self, context) -> ExecutorMemory:
        return context.get_abstract_state(self._memory_index).get_value()

    def _calc_arm(self, context, output: BasicVector):
        output.SetFromVector(self._memory(context).arm_cmd)

    def _calc_hand(self, context, output: BasicVector):
        output.SetFromVector(self._memory(context).hand_cmd)

    def _calc_result(self, context, output):
        output.set_value(self._memory(context).result)

    def memory(self, context) -> ExecutorMemory:
        """The executor's memory in the given (executor) context, for inspection."""
        return self._memory(context)

    # ------------------------------------------------------------------------------------------ update
    def _update(self, context, state):
        memory = copy.copy(self._memory(context))
        t = context.get_time()
        n = self._kin.num_positions
        arm_q = self._arm_state_port.Eval(context)[:n]
        hand_q = self._hand_state_port.Eval(context)[: hand_layout.NUM_JOINTS]
        request: ActionRequest | None = self._request_port.Eval(context)
        if request is not None and request.request_id != memory.handled_id and memory.phase in ("idle", "done"):
            self._start(memory, request, arm_q, hand_q, t)
        tactile: TactileFrame | None = (self._tactile_port.Eval(context) if memory.phase in TACTILE_PHASES
                                        else None)
        step = getattr(self, f"_phase_{memory.phase}")
        step(memory, t, np.asarray(arm_q), np.asarray(hand_q), tactile)
        state.get_mutable_abstract_state(self._memory_index).set_value(memory)

    def _enter(self, memory: ExecutorMemory, phase: str, t: float):
        memory.phase = phase
        memory.phase_t0 = t

    def _start(self, memory: ExecutorMemory, request: ActionRequest, arm_q, hand_q, t):
        memory.request = request
        memory.handled_id = request.request_id
        memory.result = None
        memory.t_start = t
        if request.in_place:
            # The hand holds the grasp where the last request left it: squeeze past where the fingers
            # stopped, then lift (the arm command stays where it is).
            memory.stop_inner = np.asarray(hand_q)[list(hand_layout.INNER_INDICES)].copy()
            squeeze = np.minimum(memory.stop_inner + self._config.squeeze_rad, hand_layout.INNER_MAX)
            memory.hand_cmd = np.concatenate([memory.hand_cmd[:1], squeeze])
            self._enter(memory, "squeeze", t)
            return
        memory.arm_X_WH, memory.arm_hand_q, memory.executed_q = (), (), ()
        memory.arm_contacts, memory.arm_by_contact = (), False
        memory.finger_active = (True, True, True)
        memory.finger_by_contact = (False, False, False)
        memory.finger_contacts, memory.finger_q = ((), (), ()), ((), (), ())
        if np.max(np.abs(np.asarray(arm_q) - self._kin.q_start)) > 0.02:
            self._enter(memory, "open", t)
            memory.path_q, memory.path_t = self._timed(self._retreat_path(memory, np.asarray(arm_q)),
                                                   self._config.transit_speed_m_s)
        else:
            self._begin_preshape(memory, t)

    def _retreat_path(self, memory: ExecutorMemory, arm_q: np.ndarray) -> np.ndarray:
        """Back out along the path the arm came in on, else straight (Cartesian) to the start."""
        if memory.path_back is not None and np.max(np.abs(memory.path_back[0] - arm_q)) < 0.05:
            return memory.path_back
        try:
            return self._kin.plan(self._kin.hand_pose(self._kin.q_start)[None], arm_q)
        except Unreachable:
            return np.stack([arm_q, self._kin.q_start])

    def _timed(self, q_path: np.ndarray, speed: float) -> tuple[np.ndarray, np.ndarray]:
        """The path with the times to reach each sample at Cartesian ``speed`` (and the rotation and joint
        speed limits)."""
        X_path = np.stack([self._kin.hand_pose(q) for q in q_path])
        times = time_path(q_path, X_path, speed, self._config.rotation_speed_rad_s, self._kin.v_max)
        return q_path, times

    def _begin_preshape(self, memory: ExecutorMemory, t: float):
        wrt = memory.request.wrt
        memory.hand_cmd = np.array([wrt.spread, wrt.preshape_inner, wrt.preshape_inner, wrt.preshape_inner])
        memory.arm_cmd = self._kin.q_start.copy()
        self._enter(memory, "preshape", t)

    def _finish(self, memory: ExecutorMemory, t: float, status: str, message: str = "", lifted: bool = False):
        observation = None
        if status == "done" and not memory.request.in_place:
            observation = self._observation(memory)
        memory.result = ExecutionResult(request_id=memory.request.request_id, status=status,
                                        observation=observation, request=memory.request, message=message,
                                        lifted=lifted,
                                        t_start=memory.t_start, t_end=t)
        memory.completed = memory.completed + (memory.result,)
        self._enter(memory, "done", t)

    # ------------------------------------------------------------------------------------------ phases
    def _phase_idle(self, memory, t, arm_q, hand_q, tactile):
        pass

    def _phase_done(self, memory, t, arm_q, hand_q, tactile):
        pass

    def _open_fingers(self, memory, t, hand_q) -> bool:
        """Ramp the inner-joint commands down to open at the fingers' closing speed; True once the measured
        inner joints are open (or after :data:`OPEN_TIMEOUT_S`). A step command would swing a finger that
        closed fully past the object back at tens of rad/s, and its back would bat the object away."""
        step = self._config.finger_speed_rad_s * self._config.control_period_s
        memory.hand_cmd = np.concatenate([memory.hand_cmd[:1], np.maximum(memory.hand_cmd[1:] - step, 0.0)])
        inner = hand_q[list(hand_layout.INNER_INDICES)]
        opened = bool(np.all(memory.hand_cmd[1:] == 0.0) and np.all(inner < OPEN_RAD))
        return opened or t - memory.phase_t0 > OPEN_TIMEOUT_S

    def _phase_open(self, memory, t, arm_q, hand_q, tactile):
        if self._open_fingers(memory, t, hand_q):  # open the fingers before moving away
            self._enter(memory, "retreat", t)

    def _phase_retreat(self, memory, t, arm_q, hand_q, tactile):
        memory.arm_cmd = interpolate_path(memory.path_t, memory.path_q, t - memory.phase_t0)
        if t - memory.phase_t0 > memory.path_t[-1] + self._config.settle_time_s:
            self._begin_preshape(memory, t)

    def _phase_preshape(self, memory, t, arm_q, hand_q, tactile):
        target = memory.hand_cmd
        inner = hand_q[list(hand_layout.INNER_INDICES)]
        settled = np.max(np.abs(inner - target[1:])) < 0.05 and abs(hand_q[0] - target[0]) < 0.05
        if not (settled or t - memory.phase_t0 > 1.0):
            return
        wrt, X_WO = memory.request.wrt, memory.request.X_WO
        try:
            q_path = self._kin.plan(wrt.instantiate(X_WO), self._kin.q_start,
                                    names=[f"{wrt.name} waypoint {k}" for k in range(len(wrt.X_OH))])
        except Unreachable as error:
            self._finish(memory, t, "unreachable", message=f"WRT {wrt.name!r} is unreachable: {error}")
            return
        # Transit (start to first waypoint) runs at transit speed, the rest at the approach speed.
        memory.path_q = q_path
        X_path = np.stack([self._kin.hand_pose(q) for q in q_path])
        transit_end = self._transit_end_index(X_path, wrt.instantiate(X_WO)[0])
        t_transit = time_path(q_path[: transit_end + 1], X_path[: transit_end + 1], self._config.transit_speed_m_s,
                              self._config.rotation_speed_rad_s, self._kin.v_max)
        t_approach = time_path(q_path[transit_end:], X_path[transit_end:], self._config.approach_speed_m_s,
                               self._config.rotation_speed_rad_s, self._kin.v_max)
        memory.path_t = np.concatenate([t_transit, t_transit[-1] + t_approach[1:]])
        self._enter(memory, "follow", t)

    @staticmethod
    def _transit_end_index(X_path: np.ndarray, X_first: np.ndarray) -> int:
        distances = [np.linalg.norm(X[:3, 3] - X_first[:3, 3]) for X in X_path]
        return int(np.argmin(distances))

    def _phase_follow(self, memory, t, arm_q, hand_q, tactile):
        memory.arm_X_WH += (self._kin.hand_pose(arm_q),)
        memory.arm_hand_q += (hand_q.copy(),)
        memory.executed_q += (arm_q.copy(),)
        if tactile.any_contact():
            memory.arm_contacts = tactile.contacts
            memory.arm_by_contact = True
            memory.arm_cmd = arm_q.copy()
            self._begin_close(memory, t, hand_q, tactile)
            return
        elapsed = t - memory.phase_t0
        memory.arm_cmd = interpolate_path(memory.path_t, memory.path_q, elapsed)
        if elapsed > memory.path_t[-1] + self._config.settle_time_s:
            self._begin_close(memory, t, hand_q, tactile)

    def _begin_close(self, memory, t, hand_q, tactile):
        # The way back out: the executed path reversed, from where the arm stopped to the start.
        executed = np.stack(memory.executed_q) if memory.executed_q else memory.arm_cmd[None]
        memory.path_back = np.concatenate([memory.arm_cmd[None], executed[::-1], self._kin.q_start[None]])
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
        self._enter(memory, "close", t)

    def _phase_close(self, memory, t, arm_q, hand_q, tactile):
        cmd = memory.hand_cmd.copy()
        active = list(memory.finger_active)
        by_contact = list(memory.finger_by_contact)
        contacts = list(memory.finger_contacts)
        finger_q = list(memory.finger_q)
        step = self._config.finger_speed_rad_s * self._config.control_period_s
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
                                                      and hand_layout.INNER_MAX - measured < 0.02):
                active[i] = False
                cmd[1 + i] = measured
            else:
                cmd[1 + i] = min(cmd[1 + i] + step, hand_layout.INNER_MAX)
        memory.hand_cmd = cmd
        memory.finger_active, memory.finger_by_contact = tuple(active), tuple(by_contact)
        memory.finger_contacts, memory.finger_q = tuple(contacts), tuple(finger_q)
        if any(active) and t - memory.phase_t0 < 3.0:
            return
        memory.stop_inner = hand_q[list(hand_layout.INNER_INDICES)].copy()
        if memory.request.lift or memory.request.wrt.kind == REORIENT:
            squeeze = np.minimum(memory.stop_inner + self._config.squeeze_rad, hand_layout.INNER_MAX)
            memory.hand_cmd = np.concatenate([[cmd[0]], squeeze])
            self._enter(memory, "squeeze", t)
        else:
            self._finish(memory, t, "done")

    def _phase_squeeze(self, memory, t, arm_q, hand_q, tactile):
        if t - memory.phase_t0 < self._config.squeeze_time_s:
            return
        if memory.request.wrt.kind == REORIENT and not memory.request.lift:
            self._begin_turn(memory, t, arm_q)
            return
        X_WH = self._kin.hand_pose(arm_q)
        X_lift = X_WH.copy()
        X_lift[2, 3] += self._config.lift_height_m
        try:
            q_path = self._kin.plan(X_lift[None], arm_q)
        except Unreachable as error:
            self._finish(memory, t, "done", message=f"cannot lift: {error}")
            return
        memory.path_q, memory.path_t = self._timed(q_path, self._config.lift_speed_m_s)
        self._enter(memory, "lift", t)

    # ------------------------------------------------------------------------------------- re-orientation
    def _begin_turn(self, memory, t, arm_q):
        """Raise the grasped object a little, turn it by the WRT's angle about the vertical through the hand
        (re-orientation WRTs grasp from above over the centre of mass), and set it down again."""
        X_WH = self._kin.hand_pose(arm_q)
        angle = memory.request.wrt.reorientation_angle
        up = X_WH.copy()
        up[2, 3] += REORIENT_RAISE_M
        steps = max(2, int(np.ceil(abs(angle) / 0.1)))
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
        except Unreachable as error:
            self._finish(memory, t, "done", message=f"cannot turn the object: {error}")
            return
        memory.path_q, memory.path_t = self._timed(q_path, self._config.approach_speed_m_s)
        self._enter(memory, "turn", t)

    def _phase_turn(self, memory, t, arm_q, hand_q, tactile):
        elapsed = t - memory.phase_t0
        memory.arm_cmd = interpolate_path(memory.path_t, memory.path_q, elapsed)
        if elapsed > memory.path_t[-1] + self._config.settle_time_s:
            self._enter(memory, "release", t)

    def _phase_release(self, memory, t, arm_q, hand_q, tactile):
        if not self._open_fingers(memory, t, hand_q):  # let go
            return
        away = self._kin.hand_pose(arm_q)
        away[2, 3] += REORIENT_WITHDRAW_M
        try:
            q_path = self._kin.plan(away[None], arm_q)
        except Unreachable:
            q_path = np.stack([arm_q, arm_q])
        memory.path_q, memory.path_t = self._timed(q_path, self._config.approach_speed_m_s)
        self._enter(memory, "withdraw", t)

    def _phase_withdraw(self, memory, t, arm_q, hand_q, tactile):
        elapsed = t - memory.phase_t0
        memory.arm_cmd = interpolate_path(memory.path_t, memory.path_q, elapsed)
        if elapsed > memory.path_t[-1]:
            self._finish(memory, t, "done")

    def _phase_lift(self, memory, t, arm_q, hand_q, tactile):
        elapsed = t - memory.phase_t0
        memory.arm_cmd = interpolate_path(memory.path_t, memory.path_q, elapsed)
        if elapsed > memory.path_t[-1]:
            self._enter(memory, "hold", t)

    def _phase_hold(self, memory, t, arm_q, hand_q, tactile):
        if t - memory.phase_t0 > self._config.hold_time_s:
            self._finish(memory, t, "done", lifted=True)

    # ------------------------------------------------------------------------------------- observation
    def _observation(self, memory: ExecutorMemory) -> Observation:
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
