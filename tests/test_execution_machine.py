"""The pure WRT execution state machine, driven without a plant.

A hand-made arm stands in for the kinematics: joints ``q = (x, y, z, yaw)``, the hand pose
``X_WH = T(x, y, z) Rz(yaw)``, paths straight lines in joint space, and waypoints outside a height band
unreachable. The measured states are built by hand from the commands (the joints reach each command one
control period later, unless a test blocks a finger), and the tactile frames are written by each test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.robot import hand_layout
from wrt_drake.scenario import ExecutionConfig
from wrt_drake.task import execution_machine as em
from wrt_drake.task.execution_machine import ActionRequest, ExecutionMachine, Phase
from wrt_drake.task.observation import Contact, TactileFrame
from wrt_drake.task.wrt import GOAL, INFO, REORIENT, WorldRelativeTrajectory

CONFIG = ExecutionConfig()
H = CONFIG.control_period_s
Q_START = np.array([0.0, 0.0, 0.5, 0.0])
SENSORS = {"palm": None, "f1_pad": "f1", "f2_pad": "f2", "f3_pad": "f3"}
NOTHING = TactileFrame(time=0.0, contacts=(), finger_of=SENSORS)
GRASP_Z = 0.10      # the WRTs below end with the hand here
STANDOFF_Z = 0.30   # and start here


class OutOfReach(RuntimeError):
    pass


class HandMadeArm:
    """``q = (x, y, z, yaw)``; a waypoint is reachable when ``z_min <= z <= z_max``."""

    def __init__(self, z_min=0.0, z_max=1.0):
        self.q_start = Q_START.copy()
        self.v_max = np.full(4, 10.0)
        self.z_min, self.z_max = z_min, z_max
        self.plans = 0
        self.scenes = []   # the ``scene`` of every plan, in order

    @property
    def num_positions(self):
        return 4

    def hand_pose(self, q):
        return poses.transform(poses.rotation_z(q[3]), np.asarray(q[:3], dtype=float))

    def plan(self, X_WH_waypoints, q_from, max_joint_jump=0.35, names=None, scene=None):
        self.plans += 1
        self.scenes.append(scene)
        path = [np.asarray(q_from, dtype=float)]
        for k, X in enumerate(X_WH_waypoints):
            if not self.z_min <= X[2, 3] <= self.z_max:
                label = names[k] if names else f"waypoint {k}"
                raise OutOfReach(f"{label} is out of reach at z = {X[2, 3]:.3f} m")
            q = np.array([X[0, 3], X[1, 3], X[2, 3], math.atan2(X[1, 0], X[0, 0])])
            steps = max(1, int(np.ceil(np.max(np.abs(q - path[-1])) / 0.005)))
            path += [path[-1] + (q - path[-1]) * s / steps for s in range(1, steps + 1)]
        return np.stack(path)


def top_down(kind=INFO, angle=0.0, low_z=GRASP_Z, name="probe"):
    X_OH = np.stack([poses.transform(p=np.array([0.0, 0.0, STANDOFF_Z])),
                     poses.transform(p=np.array([0.0, 0.0, low_z]))])
    return WorldRelativeTrajectory(name=name, kind=kind, X_OH=X_OH, reorientation_angle=angle)


def request(wrt, request_id=0, lift=False, in_place=False):
    return ActionRequest(request_id=request_id, wrt=wrt, X_WO=np.eye(4), lift=lift, in_place=in_place)


def contact(sensor, z=GRASP_Z):
    return Contact(sensor=sensor, kind="pad", p_W=np.array([0.0, 0.0, z]), n_W=np.array([0.0, 0.0, 1.0]))


def frame(*sensors):
    return TactileFrame(time=0.0, contacts=tuple(contact(s) for s in sensors), finger_of=SENSORS)


def measured_hand(hand_cmd, inner_limits=(np.inf, np.inf, np.inf), spread_reached=True):
    """Hand joints that reach the command, except that finger i's inner joint stops at ``inner_limits[i]``."""
    q = np.zeros(hand_layout.NUM_JOINTS)
    q[list(hand_layout.SPREAD_INDICES)] = hand_cmd[0] if spread_reached else 0.0
    for i, (inner, tip) in enumerate(zip(hand_layout.INNER_INDICES, hand_layout.TIP_INDICES)):
        q[inner] = min(hand_cmd[1 + i], inner_limits[i])
        q[tip] = q[inner] * hand_layout.TIP_RATIO
    return q


class Run:
    """Steps a machine from ``memory`` at ``t0``: the hand reaches each command a period later, the arm
    ``arm_delay`` periods later."""

    def __init__(self, machine, memory=None, t0=0.0, arm_delay=1):
        self.machine = machine
        self.memory = memory if memory is not None else machine.initial_memory()
        self.arm_commands = [self.memory.arm_cmd.copy()] * arm_delay   # the last ``arm_delay`` commands
        self.k0 = int(round(t0 / H))
        self.t = t0
        self.log = []   # (t, phase, arm_cmd, hand_cmd) after every step

    def until(self, done, req, tactile=lambda run, arm_q, hand_q: NOTHING, inner_limits=(np.inf,) * 3,
              spread_reached=True, max_s=30.0):
        for k in range(int(max_s / H)):
            self.t = (self.k0 + k) * H
            arm_q = self.arm_commands[0].copy()
            hand_q = measured_hand(self.memory.hand_cmd, inner_limits, spread_reached)
            self.memory = self.machine.step(self.memory, self.t, arm_q, hand_q, req, tactile(self, arm_q, hand_q))
            self.log.append((self.t, self.memory.phase, self.memory.arm_cmd.copy(), self.memory.hand_cmd.copy()))
            self.arm_commands = self.arm_commands[1:] + [self.memory.arm_cmd.copy()]
            if done(self.memory):
                self.k0 += k + 1
                return self.memory
        raise AssertionError(f"not done after {max_s} s, in phase {self.memory.phase!r}")

    def phases(self):
        """The phases visited, each once, in order."""
        seen = []
        for _, phase, _, _ in self.log:
            if not seen or seen[-1] != phase:
                seen.append(phase)
        return seen

    def entered(self, phase):
        """The time of the first step that ended in ``phase``."""
        return next(t for t, p, _, _ in self.log if p == phase)


def finished(request_id=0):
    return lambda memory: any(r.request_id == request_id for r in memory.completed)


def fingers_touch_above(inner_rad):
    """Each finger's pad reports a contact once its inner joint is past ``inner_rad``."""
    def tactile(run, arm_q, hand_q):
        return frame(*(f"f{i + 1}_pad" for i, j in enumerate(hand_layout.INNER_INDICES) if hand_q[j] > inner_rad))
    return tactile


# ------------------------------------------------------------------------------------------- phases
def test_phases_equal_their_strings_and_each_has_a_step():
    assert Phase.LIFT == "lift" and Phase.DONE == "done" and "hold" == Phase.HOLD
    assert Phase("close") is Phase.CLOSE
    assert f"{Phase.FOLLOW}" == "follow" and repr(Phase.TURN) == "'turn'"
    assert Phase.LIFT in ("lift", "hold", "done") and "follow" in em.TACTILE_PHASES
    machine = ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach)
    assert machine.phases == frozenset(Phase)
    assert machine.initial_memory().phase == "idle"


def test_only_the_guarded_move_and_the_closing_read_the_tactile_frame():
    assert {p for p in Phase if ExecutionMachine.reads_tactile(p)} == {Phase.FOLLOW, Phase.CLOSE}


# ------------------------------------------------------------------------------------- timed paths
def test_a_segment_takes_the_longest_of_its_translation_rotation_and_joint_times():
    q = np.zeros((5, 2))
    q[2] = [0.0, 0.0]
    q[3] = [2.0, 0.0]           # a 2 rad joint step at 1 rad/s: 2 s
    q[4] = q[3]                 # no motion at all: the minimum segment time
    X = np.stack([np.eye(4)] * 5)
    X[1][:3, 3] = [0.1, 0.0, 0.0]                             # 0.1 m at 0.1 m/s: 1 s
    X[2][:3, 3] = X[1][:3, 3]
    X[2][:3, :3] = poses.rotation_z(0.3)                      # 0.3 rad at 0.6 rad/s: 0.5 s
    X[3], X[4] = X[2], X[2]
    times = em.time_path(q, X, linear_speed=0.1, angular_speed=0.6, v_max=np.array([1.0, 1.0]))
    assert times == pytest.approx([0.0, 1.0, 1.5, 3.5, 3.5 + em.MIN_SEGMENT_TIME_S])


def test_the_command_is_linear_between_samples_and_clamped_at_the_ends():
    times = np.array([0.0, 1.0, 3.0])
    q = np.array([[0.0], [1.0], [2.0]])
    assert em.interpolate_path(times, q, 2.0) == pytest.approx([1.5])
    assert em.interpolate_path(times, q, 0.25) == pytest.approx([0.25])
    assert em.interpolate_path(times, q, -1.0) == pytest.approx([0.0])
    assert em.interpolate_path(times, q, 9.0) == pytest.approx([2.0])


# --------------------------------------------------------------------------------------- approach
def test_the_guarded_move_stops_where_the_first_contact_is_felt():
    touch_z = 0.2

    def palm_below(run, arm_q, hand_q):
        return frame("palm") if arm_q[2] < touch_z else NOTHING

    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach), arm_delay=3)
    memory = run.until(lambda m: m.phase == Phase.CLOSE, request(top_down()), tactile=palm_below)
    stop_z = memory.arm_cmd[2]
    assert touch_z - CONFIG.approach_speed_m_s * H - 1e-9 < stop_z < touch_z   # held where it felt the palm,
    assert run.log[-2][2][2] < stop_z - CONFIG.approach_speed_m_s * H          # not where it was commanded to be
    assert memory.arm_by_contact and [c.sensor for c in memory.arm_contacts] == ["palm"]
    memory = run.until(finished(), request(top_down()), tactile=palm_below)
    observation = memory.result.observation
    arm = observation.aspect("arm")
    assert arm.stopped_by_contact and arm.X_WH_final[2, 3] == pytest.approx(stop_z)
    assert all(cmd[2] == stop_z for t, p, cmd, _ in run.log if p in (Phase.CLOSE, Phase.DONE))
    assert run.phases() == ["follow", "close", "done"]


def test_without_contact_the_move_runs_to_the_end_of_the_path_then_settles_and_closes():
    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    run.until(lambda m: m.phase == Phase.CLOSE, request(top_down()))
    memory = run.memory
    assert not memory.arm_by_contact
    assert memory.arm_cmd == pytest.approx([0.0, 0.0, GRASP_Z, 0.0])
    follow_t0 = run.entered(Phase.FOLLOW)
    assert run.entered(Phase.CLOSE) - follow_t0 == pytest.approx(memory.path_t[-1] + CONFIG.settle_time_s, abs=H)
    # The approach (stand-off to grasp) runs at the approach speed: 0.2 m at 0.1 m/s.
    assert memory.path_t[-1] > (STANDOFF_Z - GRASP_Z) / CONFIG.approach_speed_m_s


def test_an_unreachable_wrt_ends_the_request_without_moving_and_names_the_wrt():
    arm = HandMadeArm(z_min=0.15)
    run = Run(ExecutionMachine(arm, CONFIG, unreachable=OutOfReach))
    memory = run.until(finished(), request(top_down(name="too low")))
    assert memory.result.status == em.STATUS_UNREACHABLE and memory.result.observation is None
    assert "'too low' is unreachable" in memory.result.message and "waypoint 1" in memory.result.message
    assert run.phases() == ["done"] and arm.plans == 1        # planned once, in the first step's preshape
    assert all(np.array_equal(cmd, Q_START) for _, _, cmd, _ in run.log)


def test_the_guarded_move_waits_for_the_preshape_but_not_longer_than_its_time_out():
    wrt = WorldRelativeTrajectory(name="spread", kind=INFO, X_OH=top_down().X_OH, spread=0.5)
    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    run.until(lambda m: m.phase == Phase.FOLLOW, request(wrt), spread_reached=False)
    assert run.entered(Phase.FOLLOW) == pytest.approx(em.PRESHAPE_TIMEOUT_S, abs=1.5 * H)
    prompt = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    prompt.until(lambda m: m.phase == Phase.FOLLOW, request(wrt))
    assert prompt.entered(Phase.FOLLOW) < 3 * H        # the hand reached the spread a period later


# ---------------------------------------------------------------------------------------- closing
def test_each_finger_stops_on_its_own_contact_stall_or_joint_limit():
    """f1 feels the object at 1.0 rad, f2 is blocked at 0.6 rad without feeling it, f3 closes fully."""
    def f1_touches(run, arm_q, hand_q):
        return frame("f1_pad") if hand_q[hand_layout.INNER_INDICES[0]] > 1.0 else NOTHING

    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    memory = run.until(finished(), request(top_down()), tactile=f1_touches, inner_limits=(np.inf, 0.6, np.inf))
    f1, f2, f3 = (memory.result.observation.aspect(f) for f in ("f1", "f2", "f3"))
    assert (f1.stopped_by_contact, f2.stopped_by_contact, f3.stopped_by_contact) == (True, False, False)
    assert [c.sensor for c in f1.contacts] == ["f1_pad"] and f2.contacts == () and f3.contacts == ()
    inner = list(hand_layout.INNER_INDICES)
    assert 1.0 < f1.hand_q_final[inner[0]] < 1.0 + CONFIG.finger_speed_rad_s * H + 1e-9
    assert f2.hand_q_final[inner[1]] == 0.6
    assert hand_layout.INNER_MAX - f3.hand_q_final[inner[2]] < em.FULLY_CLOSED_MARGIN_RAD
    # Each stopped finger is commanded to stay where it stopped.
    assert memory.hand_cmd[1:] == pytest.approx([f1.hand_q_final[inner[0]], 0.6, f3.hand_q_final[inner[2]]])
    # The blocked finger stopped once its command led it by more than the stall margin.
    f2_cmds = [cmd[2] for _, p, _, cmd in run.log if p == Phase.CLOSE]
    assert max(f2_cmds) - 0.6 == pytest.approx(em.STALL_RAD, abs=CONFIG.finger_speed_rad_s * H + 1e-9)
    assert memory.result.status == em.STATUS_DONE and not memory.result.lifted


def test_a_finger_touching_when_the_move_stops_does_not_close_at_all():
    def f2_touching(run, arm_q, hand_q):
        return frame("palm", "f2_pad") if arm_q[2] < 0.2 else NOTHING

    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    memory = run.until(finished(), request(top_down()), tactile=f2_touching)
    f2 = memory.result.observation.aspect("f2")
    assert f2.stopped_by_contact and len(f2.hand_q_path) == 1
    assert all(cmd[2] == 0.0 for *_, cmd in run.log)


def test_fingers_that_never_stop_are_stopped_by_the_closing_time_out():
    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    run.until(lambda m: m.phase == Phase.CLOSE, request(top_down()), inner_limits=(2.3, 2.3, 2.3))
    close_t0 = run.t
    memory = run.until(finished(), request(top_down()), inner_limits=(2.3, 2.3, 2.3))
    assert memory.result.t_end - close_t0 == pytest.approx(em.CLOSE_TIMEOUT_S, abs=1.5 * H)
    assert memory.finger_active == (True, True, True)        # none of them had stopped on its own
    assert not any(a.stopped_by_contact for a in memory.result.observation.aspects[1:])


# ---------------------------------------------------------------------------------- final grasps
@pytest.mark.parametrize("kind", [INFO, GOAL])
def test_a_request_without_lift_never_squeezes_or_lifts(kind):
    """An information WRT, or the goal WRT executed as a probe."""
    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    memory = run.until(finished(), request(top_down(kind=kind)), tactile=fingers_touch_above(1.0))
    assert run.phases() == ["follow", "close", "done"]
    assert not memory.result.lifted and memory.arm_cmd[2] == pytest.approx(GRASP_Z)


def test_a_final_grasp_squeezes_lifts_and_holds():
    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    run.until(lambda m: m.phase == Phase.SQUEEZE, request(top_down(kind=GOAL), lift=True),
              tactile=fingers_touch_above(1.0))
    stopped = run.memory.stop_inner
    assert run.memory.hand_cmd[1:] == pytest.approx(stopped + CONFIG.squeeze_rad)
    memory = run.until(finished(), request(top_down(kind=GOAL), lift=True), tactile=fingers_touch_above(1.0))
    assert run.phases() == ["follow", "close", "squeeze", "lift", "hold", "done"]
    assert memory.result.lifted and memory.result.status == em.STATUS_DONE
    assert memory.arm_cmd[2] == pytest.approx(GRASP_Z + CONFIG.lift_height_m)
    assert run.entered(Phase.LIFT) - run.entered(Phase.SQUEEZE) == pytest.approx(CONFIG.squeeze_time_s, abs=1.5 * H)
    assert memory.result.t_end - run.entered(Phase.HOLD) == pytest.approx(CONFIG.hold_time_s, abs=1.5 * H)


def test_a_lift_out_of_reach_ends_the_grasp_unlifted_with_the_reason():
    run = Run(ExecutionMachine(HandMadeArm(z_max=0.5 + 1e-9), CONFIG, unreachable=OutOfReach))
    low = top_down(kind=GOAL, low_z=0.45)
    X_OH = np.stack([poses.transform(p=np.array([0.0, 0.0, 0.48])), low.X_OH[1]])
    wrt = WorldRelativeTrajectory(name="high", kind=GOAL, X_OH=X_OH)
    memory = run.until(finished(), request(wrt, lift=True), tactile=fingers_touch_above(1.0))
    assert memory.result.message.startswith("cannot lift:") and not memory.result.lifted
    assert run.phases() == ["follow", "close", "squeeze", "done"]
    assert memory.result.observation is not None


def test_an_in_place_grasp_squeezes_and_lifts_without_letting_go():
    machine = ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach)
    run = Run(machine)
    run.until(finished(0), request(top_down(kind=GOAL)), tactile=fingers_touch_above(1.0))
    held = run.memory.hand_cmd.copy()
    memory = run.until(finished(1), request(top_down(kind=GOAL), request_id=1, lift=True, in_place=True),
                       tactile=fingers_touch_above(1.0))
    assert run.phases()[-4:] == ["squeeze", "lift", "hold", "done"] and "open" not in run.phases()
    assert memory.completed[-1].lifted and memory.completed[-1].observation is None
    assert memory.hand_cmd[1:] == pytest.approx(
        np.minimum(held[1:] + CONFIG.squeeze_rad, hand_layout.INNER_MAX))


# --------------------------------------------------------------------------------- re-orientation
def test_a_reorientation_turns_the_hand_by_its_angle_sets_down_lets_go_and_backs_off():
    angle = 0.5
    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    wrt = top_down(kind=REORIENT, angle=angle)
    run.until(lambda m: m.phase == Phase.RELEASE, request(wrt), tactile=fingers_touch_above(1.0))
    turned = run.memory.arm_cmd
    assert turned == pytest.approx([0.0, 0.0, GRASP_Z, angle])
    peak = max(cmd[2] for _, p, cmd, _ in run.log if p == Phase.TURN)
    assert peak == pytest.approx(GRASP_Z + em.REORIENT_RAISE_M)
    memory = run.until(finished(), request(wrt), tactile=fingers_touch_above(1.0))
    assert run.phases() == ["follow", "close", "squeeze", "turn", "release", "withdraw", "done"]
    # up and away to the height where the WRT's descent began (its first waypoint), well above the object
    assert GRASP_Z + em.REORIENT_WITHDRAW_M < STANDOFF_Z
    assert memory.arm_cmd == pytest.approx([0.0, 0.0, STANDOFF_Z, angle])
    first_withdraw = next(i for i, (_, p, _, _) in enumerate(run.log) if p == Phase.WITHDRAW)
    assert np.all(run.log[first_withdraw][3][1:] == 0.0)     # the fingers were open before backing off
    assert memory.result.status == em.STATUS_DONE and not memory.result.lifted
    assert memory.result.turned and memory.result.message == ""


def test_a_reorientation_turns_the_object_no_faster_than_its_turn_speed():
    angle = 1.0
    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    run.until(finished(), request(top_down(kind=REORIENT, angle=angle)), tactile=fingers_touch_above(1.0))
    turn = [(t, cmd[3]) for t, p, cmd, _ in run.log if p == Phase.TURN]
    rates = np.abs(np.diff([yaw for _, yaw in turn])) / H
    assert max(yaw for _, yaw in turn) == pytest.approx(angle)
    assert rates.max() <= em.REORIENT_TURN_SPEED_RAD_S * (1 + 1e-6)
    assert turn[-1][0] - turn[0][0] >= angle / em.REORIENT_TURN_SPEED_RAD_S


def _reorientation_that_lets_go(wrt, tactile, arm=None):
    run = Run(ExecutionMachine(arm or HandMadeArm(), CONFIG, unreachable=OutOfReach))
    memory = run.until(finished(), request(wrt), tactile=tactile)
    assert run.phases() == ["follow", "close", "squeeze", "release", "withdraw", "done"]
    assert all(cmd[3] == 0.0 for _, _, cmd, _ in run.log)                 # the hand never turned
    assert np.all(run.log[-1][3][1:] == 0.0)                              # and let go
    assert memory.result.status == em.STATUS_DONE and memory.result.observation is not None
    assert not memory.result.turned                                       # what the belief is told
    return memory.result.message


def test_a_reorientation_stopped_short_of_its_top_grasp_lets_go_without_turning():
    """The guarded move meets something 5 cm before the grasp over the centre of mass (as the WAM's transit
    met the pitcher's side): turning that grip would roll the object over, so the hand lets go."""
    X_OH = np.stack([poses.transform(p=np.array([0.10, 0.0, STANDOFF_Z])),
                     poses.transform(p=np.array([0.0, 0.0, GRASP_Z]))])
    wrt = WorldRelativeTrajectory(name="slanted", kind=REORIENT, X_OH=X_OH, reorientation_angle=0.5)

    def palm_met_midway(run, arm_q, hand_q):
        fingers = fingers_touch_above(1.0)(run, arm_q, hand_q)
        return frame("palm", *(c.sensor for c in fingers.contacts)) if arm_q[2] < 0.2 else fingers

    message = _reorientation_that_lets_go(wrt, palm_met_midway)
    assert message.startswith("did not turn the object: the hand stopped 5.") and "from the top grasp" in message


def test_a_reorientation_held_by_one_finger_lets_go_without_turning():
    def only_f3(run, arm_q, hand_q):
        return frame("f3_pad") if hand_q[hand_layout.INNER_INDICES[2]] > 1.0 else NOTHING

    message = _reorientation_that_lets_go(top_down(kind=REORIENT, angle=0.5), only_f3)
    assert message == "did not turn the object: 1 finger(s) closed on it (at least 2 hold it), so it let go"


class WristLimitedArm(HandMadeArm):
    """A hand-made arm whose wrist cannot turn the hand past ``yaw_max`` (rad)."""

    def __init__(self, yaw_max):
        super().__init__()
        self.yaw_max = yaw_max

    def plan(self, X_WH_waypoints, q_from, max_joint_jump=0.35, names=None, scene=None):
        for X in X_WH_waypoints:
            if abs(math.atan2(X[1, 0], X[0, 0])) > self.yaw_max:
                raise OutOfReach("the wrist is at its limit")
        return super().plan(X_WH_waypoints, q_from, max_joint_jump, names)


def test_a_reorientation_whose_turn_is_out_of_reach_lets_go_and_backs_off():
    message = _reorientation_that_lets_go(top_down(kind=REORIENT, angle=0.5), fingers_touch_above(1.0),
                                          arm=WristLimitedArm(yaw_max=0.3))
    assert message == "cannot turn the object, so it let go: the wrist is at its limit"


# ------------------------------------------------------------------------------ between requests
def test_a_request_away_from_the_start_opens_the_fingers_then_backs_out_the_way_it_came():
    machine = ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach)
    run = Run(machine)
    run.until(finished(0), request(top_down()), tactile=fingers_touch_above(1.0))
    grasped_at = run.memory.arm_cmd.copy()
    start = len(run.log)
    run.until(lambda m: m.phase == Phase.FOLLOW, request(top_down(), request_id=1),
              tactile=fingers_touch_above(1.0))
    second = run.log[start:]
    assert [p for p in run.phases() if p in ("open", "retreat", "preshape")] == ["open", "retreat", "preshape"]
    opening = [(arm, hand) for _, p, arm, hand in second if p == Phase.OPEN]
    assert all(np.array_equal(arm, grasped_at) for arm, _ in opening)         # the arm waits for the fingers
    inner_cmds = [hand[1] for _, hand in opening]                               # ramped down, not stepped
    assert np.all(np.diff(inner_cmds) < 0) and -np.diff(inner_cmds).max() <= CONFIG.finger_speed_rad_s * H + 1e-12
    retreating = [(arm, hand) for _, p, arm, hand in second if p == Phase.RETREAT]
    assert np.all(retreating[0][1][1:] == 0.0) and np.array_equal(retreating[0][0], grasped_at)  # open, then move
    retreat = [arm for arm, _ in retreating]
    assert retreat[-1] == pytest.approx(Q_START)
    assert np.all(np.diff([arm[2] for arm in retreat]) >= 0)                   # straight back up


def test_a_new_request_waits_for_the_current_one_and_a_handled_one_is_not_run_again():
    machine = ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach)
    run = Run(machine)
    run.until(lambda m: m.phase == Phase.FOLLOW, request(top_down()))
    run.until(finished(0), request(top_down(), request_id=7))        # request 7 arrives mid-move
    assert run.memory.handled_id == 0 and [r.request_id for r in run.memory.completed] == [0]
    run.until(finished(7), request(top_down(), request_id=7))
    assert [r.request_id for r in run.memory.completed] == [0, 7]
    done = run.memory
    for k in range(5):                                               # request 7 again: nothing happens
        done_again = machine.step(done, run.t + (k + 1) * H, done.arm_cmd, measured_hand(done.hand_cmd),
                                  request(top_down(), request_id=7), NOTHING)
        assert done_again.phase == Phase.DONE and len(done_again.completed) == 2


def test_a_step_returns_a_new_memory_and_leaves_the_given_one_alone():
    machine = ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach)
    before = machine.initial_memory()
    fields = dict(vars(before))
    after = machine.step(before, 0.0, Q_START, measured_hand(before.hand_cmd), request(top_down()), NOTHING)
    assert after is not before and after.phase == Phase.FOLLOW and after.handled_id == 0
    assert before.phase == Phase.IDLE and before.handled_id == -1
    assert all(vars(before)[name] is value for name, value in fields.items())


# ------------------------------------------------------------------------------------ transit scenes
def test_a_turned_object_pose_turns_about_the_vertical_through_the_pivot():
    X_WO = poses.transform(poses.rotation_z(0.3), np.array([0.1, 0.0, 0.0]))
    X = em.turned_object_pose(X_WO, np.pi / 2, np.array([0.1, 0.1, 0.25]))
    # (0.1, 0) is 0.1 m in -y of the pivot (0.1, 0.1); a quarter turn puts it 0.1 m in +x of it.
    assert X[:3, 3] == pytest.approx([0.2, 0.1, 0.0])
    assert poses.rotation_angle_between(X[:3, :3], poses.rotation_z(0.3 + np.pi / 2)) == pytest.approx(0.0, abs=1e-12)


def test_each_transit_is_planned_with_the_object_pose_and_hand_it_must_keep_clear_of():
    arm = HandMadeArm()
    run = Run(ExecutionMachine(arm, CONFIG, unreachable=OutOfReach))
    wrt = WorldRelativeTrajectory(name="turn", kind=REORIENT, X_OH=top_down().X_OH, spread=0.4,
                                  preshape_inner=0.2, reorientation_angle=0.5)
    X_WO = poses.transform(p=np.array([0.03, -0.02, 0.0]))
    first = ActionRequest(request_id=0, wrt=wrt, X_WO=X_WO)
    run.until(finished(0), first, tactile=fingers_touch_above(1.0))
    X_WO_next = poses.transform(p=np.array([0.01, 0.0, 0.0]))
    run.until(lambda m: m.phase == Phase.FOLLOW, ActionRequest(request_id=1, wrt=top_down(), X_WO=X_WO_next),
              tactile=fingers_touch_above(1.0))
    # The plans in order: transit + guarded move, turn, withdraw, retreat (no executed path to reverse after
    # the withdraw), the next transit.
    approach, turn, withdraw, retreat, approach_next = arm.scenes
    assert np.array_equal(approach.X_WO, X_WO) and approach.hand_command == pytest.approx([0.4, 0.2, 0.2, 0.2])
    assert turn is None                                          # the hand holds the object: nothing to avoid
    # The withdraw avoids the object where the turn left it: turned by 0.5 rad about the vertical through
    # the hand, which grasped it over its origin (so the origin stays put), the fingers open.
    assert withdraw.X_WO[:3, 3] == pytest.approx([0.03, -0.02, 0.0], abs=1e-9)
    assert poses.rotation_angle_between(withdraw.X_WO[:3, :3], poses.rotation_z(0.5)) == pytest.approx(0.0, abs=1e-6)
    assert withdraw.hand_command == pytest.approx([0.4, 0.0, 0.0, 0.0])
    assert np.array_equal(retreat.X_WO, X_WO_next) and retreat.hand_command == pytest.approx([0.4, 0.0, 0.0, 0.0])
    assert np.array_equal(approach_next.X_WO, X_WO_next) and approach_next.hand_command == pytest.approx([0, 0, 0, 0])
