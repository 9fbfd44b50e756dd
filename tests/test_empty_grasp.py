"""On a station that cannot see the object, a final grasp that felt nothing is not a grasp (issue 15 item 7).

The slow tests run ``wrt-drake run --scenario diagrams/hardware_floating_can.yaml --policy open-loop`` (the hardware
path, in real time) against :class:`ReadmeBridge`, a robot-side bridge written only from the channel table in
docs/hardware.md: it echoes the commands as the measured joints (measured = commanded) and reports the contacts a
test gives it (none, or some that vanish once the arm moves again). The quick tests check the touch judgement
itself, and that a simulated grasp, whose object the simulation sees, feels the object through its lift.
"""

from pathlib import Path

import numpy as np
import pytest
from drake import (lcmt_contact_results_for_viz, lcmt_force_torque, lcmt_iiwa_command, lcmt_iiwa_status,
                   lcmt_point_pair_contact_info_for_viz)

ROOT = Path(__file__).resolve().parents[1]

# ------------------------------------------------------------------------- the bridge, from the table
#: The channels of docs/hardware.md's table, typed by hand from it (not imported from the project).
ARM_COMMAND, HAND_COMMAND = "WAM_COMMAND", "BHAND_COMMAND"
ARM_STATUS, HAND_STATUS, CONTACTS = "WAM_STATUS", "BHAND_STATUS", "BHAND_CONTACTS"
FINGERTIP_FT = ("BHAND_FT_F1", "BHAND_FT_F2", "BHAND_FT_F3")


class ReadmeBridge:
    """A robot that is where it was told to be, on an in-process LCM bus.

    On every ``WAM_COMMAND`` it publishes every status channel stamped with the command's ``utime``: ``WAM_STATUS``
    with ``joint_position_measured`` = ``joint_position_commanded`` = the last arm command and zero velocities and
    torques; ``BHAND_STATUS`` with the eight joints ``f1_spread f2_spread f1_inner f1_tip f2_inner f2_tip f3_inner
    f3_tip`` the last hand command ``[spread, f1, f2, f3]`` expands to (the spread mirrored onto F1 and F2, each
    tip a third of its inner joint); zero wrenches on ``BHAND_FT_F1..3``; and on ``BHAND_CONTACTS`` one
    ``point_pair_contact_info`` per fingertip sensor ``f{i}_tip_ft`` that ``touching(arm, hand)`` names (2 N
    along ``-x`` in world). It also listens to its own status channels (an in-process bus delivers only to
    channels someone listens to), so its first status, sent before the controller starts, is waiting for it.
    """

    def __init__(self, lcm, arm_q, touching=lambda arm, hand: ()):
        self.lcm, self.touching = lcm, touching
        self.arm = np.asarray(arm_q, dtype=float)
        self.hand = np.zeros(4)
        self.commands = 0
        self.sent_contacts = 0
        lcm.Subscribe(ARM_COMMAND, self._on_arm)
        lcm.Subscribe(HAND_COMMAND, self._on_hand)
        for name in (ARM_STATUS, HAND_STATUS, CONTACTS, *FINGERTIP_FT):
            lcm.Subscribe(name, lambda data: None)

    def _on_hand(self, data):
        self.hand = np.asarray(lcmt_iiwa_command.decode(data).joint_position, dtype=float)

    def _on_arm(self, data):
        message = lcmt_iiwa_command.decode(data)
        self.arm = np.asarray(message.joint_position, dtype=float)
        self.commands += 1
        self.publish(message.utime)

    def publish(self, utime: int):
        self._joints(ARM_STATUS, utime, self.arm)
        spread, f1, f2, f3 = self.hand
        self._joints(HAND_STATUS, utime, [spread, spread, f1, f1 / 3, f2, f2 / 3, f3, f3 / 3])
        for name in FINGERTIP_FT:
            wrench = lcmt_force_torque()
            wrench.timestamp = utime
            self.lcm.Publish(name, wrench.encode())
        contacts = lcmt_contact_results_for_viz()
        contacts.timestamp = utime
        infos = []
        for sensor in self.touching(self.arm, self.hand):
            info = lcmt_point_pair_contact_info_for_viz()
            info.timestamp, info.body1_name, info.body2_name = utime, sensor, ""
            info.contact_point, info.normal, info.contact_force = [0.0, 0.0, 0.1], [-1.0, 0.0, 0.0], [-2.0, 0.0, 0.0]
            infos.append(info)
        self.sent_contacts += len(infos)
        contacts.num_point_pair_contacts, contacts.point_pair_contact_info = len(infos), infos
        contacts.num_hydroelastic_contacts = 0
        self.lcm.Publish(CONTACTS, contacts.encode())

    def _joints(self, channel, utime, q):
        status = lcmt_iiwa_status()
        status.utime, status.num_joints = utime, len(q)
        status.joint_position_measured = [float(v) for v in q]
        status.joint_velocity_estimated = [0.0] * len(q)
        status.joint_position_commanded = [float(v) for v in q]
        status.joint_position_ipo = [float(v) for v in q]
        status.joint_torque_measured = status.joint_torque_commanded = status.joint_torque_external = [0.0] * len(q)
        self.lcm.Publish(channel, status.encode())


class ClosesOnSomething:
    """Contacts on every fingertip whose inner joint is commanded past ``inner_rad``; with ``slips``, none from
    the moment the arm is commanded away (by more than 1 mm or 1 mrad on any joint) from where it was when the
    fingers first touched: an object that stays on the table while the hand lifts."""

    def __init__(self, inner_rad: float = 1.0, slips: bool = False):
        self.inner_rad, self.slips = inner_rad, slips
        self.arm_at_touch = None

    def __call__(self, arm, hand):
        touching = tuple(f"f{i + 1}_tip_ft" for i in range(3) if hand[1 + i] >= self.inner_rad)
        if touching and self.arm_at_touch is None:
            self.arm_at_touch = arm.copy()
        if self.slips and self.arm_at_touch is not None and np.max(np.abs(arm - self.arm_at_touch)) > 1e-3:
            return ()
        return touching


def _run_against_the_bridge(url, capsys, touching=lambda arm, hand: ()):
    """``wrt-drake run`` (open loop, the floating can's hardware scenario) on ``url`` against a bridge that starts
    at the arm's start configuration; returns the exit status, the output lines and the bridge."""
    from wrt_drake.cli import main as cli_main
    from wrt_drake.hardware.interface import shared_lcm
    from wrt_drake.scenario import load_scenario
    from wrt_drake.systems.station import make_kinematics

    lcm = shared_lcm(url)
    q_start = make_kinematics(load_scenario("diagrams/hardware_floating_can.yaml")).q_start   # the robot parked there
    bridge = ReadmeBridge(lcm, q_start, touching)
    bridge.publish(0)
    code = cli_main(["run", "--scenario", "diagrams/hardware_floating_can.yaml", "--policy", "open-loop",
                     "--lcm-url", url])
    captured = capsys.readouterr()
    assert bridge.commands > 100, captured.out + captured.err          # it really drove the bridge
    return code, captured.out.splitlines(), bridge


@pytest.mark.slow
def test_an_empty_hand_on_hardware_ends_with_status_1_and_says_so(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    code, lines, bridge = _run_against_the_bridge("memq://test_empty_grasp_nothing", capsys)
    assert bridge.sent_contacts == 0
    assert code == 1, lines[-3:]
    assert lines[-1].startswith("episode ended: empty_hand after 1 action(s): ")
    assert "the final grasp felt nothing: no finger stopped on a contact when the hand closed" in lines[-1]


@pytest.mark.slow
def test_a_hand_that_lost_contact_during_the_lift_ends_with_status_1_and_says_so(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    code, lines, bridge = _run_against_the_bridge("memq://test_empty_grasp_slips", capsys,
                                                  ClosesOnSomething(slips=True))
    assert bridge.sent_contacts > 0
    assert code == 1, lines[-3:]
    assert lines[-1].startswith("episode ended: empty_hand after 1 action(s): ")
    assert "the hand lost contact during the lift: no sensor felt anything from t = " in lines[-1]


@pytest.mark.slow
def test_a_hand_that_kept_its_contacts_through_the_lift_ends_as_a_grasp(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    code, lines, _ = _run_against_the_bridge("memq://test_empty_grasp_holds", capsys, ClosesOnSomething())
    assert code == 0, lines[-3:]
    assert lines[-1].startswith("episode ended: grasped after 1 action(s); the final grasp felt f1_tip_ft, "
                                "f2_tip_ft, f3_tip_ft. There is no ground truth on a robot")


# --------------------------------------------------------------------------------- the judgement itself
def test_the_touch_judgement_names_what_is_missing():
    from wrt_drake.systems.station_runner import TouchRecord, touch_problem

    held = (("f1_tip_ft",), ("f1_tip_ft", "f3_tip_ft"))
    lifting = tuple((1.0 + 0.05 * k, held[k % 2]) for k in range(6))
    assert touch_problem(TouchRecord(lifted=True, closed_on=("f1_tip_ft", "f3_tip_ft"), lifting=lifting)) is None
    assert touch_problem(TouchRecord(lifted=True, closed_on=None, lifting=lifting)) is None       # in-place lift
    flicker = lifting[:2] + ((1.1, ()),) + lifting[3:]
    assert touch_problem(TouchRecord(lifted=True, closed_on=("f1_tip_ft",), lifting=flicker)) is None
    nothing = touch_problem(TouchRecord(lifted=True, closed_on=(), lifting=lifting))
    assert nothing.startswith("the final grasp felt nothing")
    lost = lifting[:3] + ((1.15, ()), (1.2, ()), (1.25, ()))
    problem = touch_problem(TouchRecord(lifted=True, closed_on=("f2_tip_ft",), lifting=lost))
    assert problem == ("the hand lost contact during the lift: no sensor felt anything from t = 1.15 s to the end "
                       "of the hold at t = 1.25 s (last felt at t = 1.10 s) (the hand is empty)")
    unlifted = touch_problem(TouchRecord(lifted=False, closed_on=("f2_tip_ft",)), "cannot lift: out of reach")
    assert unlifted == "the arm did not lift the final grasp: cannot lift: out of reach"


def test_a_simulated_grasp_feels_the_object_through_its_lift_and_is_judged_on_the_truth():
    from wrt_drake.scenario import scenario_from_dict
    from wrt_drake.systems.station_runner import execute_wrt

    scenario = scenario_from_dict({"robot": "floating", "object": "can", "seed": 1, "belief": {"uncertainty": "none"}})
    run = execute_wrt(scenario)                           # the goal WRT at the true (nominal) pose, lifted
    assert run.success and run.sees_object
    assert run.touch.lifted and len(run.touch.closed_on) >= 2
    assert len(run.touch.lifting) >= 4 and all(sensors for _, sensors in run.touch.lifting)
    assert run.unseen_problem() is None
