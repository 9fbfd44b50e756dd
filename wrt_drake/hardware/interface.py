"""The hardware station: the simulated station's port contract, backed by LCM.

``build_hardware_station(scenario)`` returns a :class:`HardwareStation` whose diagram exports the same ports
with the same meanings as :func:`wrt_drake.systems.station.build_station`, so the controller (executor,
estimator, decision procedure) is wired to it unchanged:

==========================  =====  ==========================================================================
port                        dir    meaning
==========================  =====  ==========================================================================
``arm.position``            in     commanded arm joints -> CommandSafety -> ``WAM_COMMAND``
``hand.position``           in     commanded ``[spread, f1, f2, f3]`` -> CommandSafety -> ``BHAND_COMMAND``
``arm.state_measured``      out    ``[q; v]`` decoded from ``WAM_STATUS``
``hand.state_measured``     out    ``[q; v]`` decoded from ``BHAND_STATUS`` (hand_layout.JOINT_NAMES order)
``tactile``                 out    :class:`~wrt_drake.task.observation.TactileFrame` from ``BHAND_CONTACTS``
``fingertip_wrenches``      out    hardware only: 18 values, ``[fx fy fz tx ty tz]`` of F1, F2, F3 (sensor frames)
``arm.command``             out    hardware only: the arm command as published (after the safety filter)
``hand.command``            out    hardware only: the hand command as published
``fault``                   out    hardware only: the latched safety fault (str) or None
==========================  =====  ==========================================================================

There is no ``object.pose``, ``contact_results`` or ``query_object``: a real robot does not know the object's
true pose. Inside: one ``LcmInterfaceSystem`` (it polls the bus at every simulator step), one
``LcmSubscriberSystem`` per status channel feeding small decoders, the :class:`CommandSafety` filter, and
one ``LcmPublisherSystem`` per command channel publishing every ``lcm_interface.command_period_s``.
The controller diagram must run in real time on hardware (``Simulator.set_target_realtime_rate(1)``):
stream ages are measured on its clock.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from drake import lcmt_contact_results_for_viz, lcmt_force_torque, lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcm
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem

from wrt_drake import poses
from wrt_drake.hardware import channels as ch
from wrt_drake.hardware.channels import HardwareFault
from wrt_drake.hardware.lockstep import Lockstep
from wrt_drake.hardware.safety import CommandSafety, arm_limits, hand_limits
from wrt_drake.objects.spec import ObjectSpec
from wrt_drake.robot import barrett, hand_layout
from wrt_drake.scenario import Scenario
from wrt_drake.systems.kinematics import ArmKinematics
from wrt_drake.task.observation import TactileFrame

_BUSES: dict[str, DrakeLcm] = {}


def shared_lcm(url: str) -> DrakeLcm:
    """One DrakeLcm per URL in this process (a ``memq://`` bus exists only inside its DrakeLcm object, so
    both ends of an in-process loopback must share it)."""
    if url not in _BUSES:
        _BUSES[url] = DrakeLcm(url)
    return _BUSES[url]


def release_lcm(url: str, lcm: DrakeLcm) -> None:
    """Forget ``url``'s shared DrakeLcm if it is ``lcm`` (the next :func:`shared_lcm` makes a new one)."""
    if _BUSES.get(url) is lcm:
        del _BUSES[url]


def arm_joint_names(robot: str) -> tuple[str, ...]:
    return barrett.WAM_JOINT_NAMES if robot == "wam" else barrett.GANTRY_JOINT_NAMES


def status_prototypes() -> dict:
    """An empty message of each status channel's type (the safety filter watches their timestamps)."""
    types = {c.name: c.message for c in ch.CHANNELS if c.direction == ch.TO_CONTROLLER}
    return {name: message() for name, message in types.items()}


class JointStatusDecoder(LeafSystem):
    """``lcmt_iiwa_status`` -> ``[q; v]`` (joints in ``joint_names`` order); a non-finite reading or a wrong
    joint count raises :class:`HardwareFault` naming the channel and the joint."""

    def __init__(self, channel_name: str, joint_names):
        super().__init__()
        self._channel, self._names = channel_name, tuple(joint_names)
        self.DeclareAbstractInputPort("message", AbstractValue.Make(lcmt_iiwa_status()))
        self.DeclareVectorOutputPort("state", 2 * len(self._names), self._calc)

    def _calc(self, context, output):
        output.SetFromVector(ch.decode_joint_status(self.get_input_port(0).Eval(context), self._names, self._channel))


class ContactsDecoder(LeafSystem):
    """``lcmt_contact_results_for_viz`` -> :class:`TactileFrame`."""

    def __init__(self):
        super().__init__()
        self.DeclareAbstractInputPort("message", AbstractValue.Make(lcmt_contact_results_for_viz()))
        empty = TactileFrame(time=0.0, contacts=(), finger_of=dict(ch.FINGER_OF))
        self.DeclareAbstractOutputPort("tactile", lambda: AbstractValue.Make(empty), self._calc)

    def _calc(self, context, output):
        output.set_value(ch.decode_contacts(self.get_input_port(0).Eval(context)))


class WrenchDecoder(LeafSystem):
    """Three ``lcmt_force_torque`` -> 18 values (F1, F2, F3 wrenches in their sensor frames)."""

    def __init__(self):
        super().__init__()
        for name in ch.FINGERTIP_FT:
            self.DeclareAbstractInputPort(name, AbstractValue.Make(lcmt_force_torque()))
        self.DeclareVectorOutputPort("wrenches", 6 * len(ch.FINGERTIP_FT), self._calc)

    def _calc(self, context, output):
        output.SetFromVector(np.concatenate([
            ch.decode_wrench(self.get_input_port(k).Eval(context), name, f"f{k + 1}_tip_ft")
            for k, name in enumerate(ch.FINGERTIP_FT)]))


class JointCommandEncoder(LeafSystem):
    """A joint command vector -> ``lcmt_iiwa_command`` stamped with the controller's clock."""

    def __init__(self, size: int):
        super().__init__()
        self.DeclareVectorInputPort("position", size)
        self.DeclareAbstractOutputPort("message", lambda: AbstractValue.Make(lcmt_iiwa_command()), self._calc)

    def _calc(self, context, output):
        output.set_value(ch.encode_joint_command(ch.to_utime(context.get_time()),
                                                 self.get_input_port(0).Eval(context)))


@dataclass
class HardwareStation:
    """A built hardware-interface diagram and the handles a runner needs (see the module docstring; implements
    :class:`~wrt_drake.systems.station_interface.Station`).

    ``simulated_robot`` is the simulated robot behind the bus when there is one in this process (the loopback's
    :class:`~wrt_drake.hardware.sim_driver.SimDriver`), which knows the true poses; None on a real robot, whose
    true poses are unknown (NaN). ``lockstep`` then advances both tick by tick (:mod:`wrt_drake.hardware.lockstep`).
    """

    diagram: Diagram
    scenario: Scenario
    object_spec: ObjectSpec
    kinematics: ArmKinematics
    lcm: DrakeLcm
    safety: CommandSafety
    subscribers: dict
    publishers: dict
    first_message_timeout_s: float
    simulated_robot: object = None
    lockstep: Lockstep | None = None
    received: dict = field(default_factory=dict)

    def wait_for_first_messages(self, timeout_s: float | None = None):
        """Handle the bus until every status channel has delivered a message, or raise
        :class:`HardwareFault` naming the silent channels after ``timeout_s`` (wall clock)."""
        timeout_s = self.first_message_timeout_s if timeout_s is None else timeout_s
        deadline = time.monotonic() + timeout_s
        while True:
            silent = [name for name in ch.STATUS_CHANNELS if self.received[name] == 0]
            if not silent:
                return
            if time.monotonic() >= deadline:
                raise HardwareFault(
                    f"no message on {', '.join(silent)} within {timeout_s} s on {self.scenario.lcm_url} (waiting for "
                    f"the robot's first status); is the robot-side bridge (or `wrt-drake sim-driver`) running and "
                    f"publishing on this LCM URL?")
            self.lcm.HandleSubscriptions(10)

    def absorb_messages(self, root_context):
        """Copy each subscriber's newest received message into ``root_context`` now."""
        for subscriber in self.subscribers.values():
            subscriber.ExecuteForcedEvents(subscriber.GetMyMutableContextFromRoot(root_context))

    def publish_commands(self, root_context):
        """Publish the current (filtered) commands now, besides the periodic publishing."""
        for publisher in self.publishers.values():
            publisher.ForcedPublish(publisher.GetMyContextFromRoot(root_context))

    def initialize(self, station_context, hand_command=None):
        """Await the first message on every status channel, and start the safety filter from the measured
        robot (so the first command published is where the robot is)."""
        self.wait_for_first_messages()
        for subscriber in self.subscribers.values():
            subscriber.ExecuteForcedEvents(self.diagram.GetMutableSubsystemContext(subscriber, station_context))
        arm_q = self.diagram.GetOutputPort("arm.state_measured").Eval(station_context)[: self.kinematics.num_positions]
        hand_q = self.diagram.GetOutputPort("hand.state_measured").Eval(station_context)[: hand_layout.NUM_JOINTS]
        measured_hand = np.array([hand_q[0]] + [hand_q[i] for i in hand_layout.INNER_INDICES])
        self.safety.start(self.diagram.GetMutableSubsystemContext(self.safety, station_context), arm_q,
                          measured_hand, station_context.get_time())

    def goal_wrt(self):
        from wrt_drake.task.object_goal import goal_wrt
        return goal_wrt(self.object_spec, self.scenario.robot)

    @property
    def X_WO_nominal(self) -> np.ndarray:
        return poses.planar_pose_matrix(*self.scenario.nominal_pose.as_vector())

    def X_WO(self, root_context=None) -> np.ndarray:
        """The object's true pose if a simulated robot is behind the bus (at its time, which the lockstep keeps
        equal to the controller's); NaN (unknown) on a real robot."""
        return self.simulated_robot.X_WO() if self.simulated_robot is not None else np.full((4, 4), np.nan)

    def X_WH(self, root_context=None) -> np.ndarray:
        """The palm's true pose, as :meth:`X_WO`."""
        return self.simulated_robot.X_WH() if self.simulated_robot is not None else np.full((4, 4), np.nan)

    @property
    def has_scene_graph(self) -> bool:
        """No SceneGraph: the robot is drawn from its measured joints."""
        return False

    def wrap_simulator(self, simulator):
        """The controller's Simulator, or with a simulated robot behind the bus the lockstep around it."""
        return simulator if self.lockstep is None else self.lockstep.wrap(simulator)


def build_hardware_station(scenario: Scenario, object_spec: ObjectSpec | None = None,
                           lcm: DrakeLcm | None = None, simulated_robot=None) -> HardwareStation:
    """The hardware station for ``scenario`` on ``lcm`` (default: the scenario's ``lcm_url``).
    ``simulated_robot``, a :class:`~wrt_drake.hardware.sim_driver.SimDriver` on the same ``lcm`` built for the
    same scenario, is the robot behind an in-process bus (see :mod:`wrt_drake.hardware.loopback`): it is stepped
    in lockstep with the controller and gives the true poses."""
    from wrt_drake.systems.station import load_scenario_object, make_kinematics

    spec = object_spec or load_scenario_object(scenario)
    lcm = lcm or shared_lcm(scenario.lcm_url)
    if simulated_robot is not None and simulated_robot.lcm is not lcm:
        raise ValueError("the simulated robot must be on the hardware station's LCM bus (the same DrakeLcm)")
    config = scenario.lcm_interface
    driver = simulated_robot
    kinematics = make_kinematics(scenario, spec)
    n = kinematics.num_positions

    builder = DiagramBuilder()
    bus = builder.AddNamedSystem("lcm", LcmInterfaceSystem(lcm))
    subscribers = {}
    for c in ch.CHANNELS:
        if c.direction == ch.TO_CONTROLLER:
            subscribers[c.name] = builder.AddNamedSystem(f"subscribe.{c.name}",
                                                         LcmSubscriberSystem.Make(c.name, c.message, bus))
    arm_state = builder.AddNamedSystem("decode.arm", JointStatusDecoder(ch.ARM_STATUS, arm_joint_names(scenario.robot)))
    hand_state = builder.AddNamedSystem("decode.hand", JointStatusDecoder(ch.HAND_STATUS, hand_layout.JOINT_NAMES))
    tactile = builder.AddNamedSystem("decode.contacts", ContactsDecoder())
    wrenches = builder.AddNamedSystem("decode.fingertip_ft", WrenchDecoder())
    builder.Connect(subscribers[ch.ARM_STATUS].get_output_port(), arm_state.get_input_port())
    builder.Connect(subscribers[ch.HAND_STATUS].get_output_port(), hand_state.get_input_port())
    builder.Connect(subscribers[ch.CONTACTS].get_output_port(), tactile.get_input_port())
    for name in ch.FINGERTIP_FT:
        builder.Connect(subscribers[name].get_output_port(), wrenches.GetInputPort(name))

    safety = builder.AddNamedSystem("safety", CommandSafety(
        arm_limits(scenario.robot), hand_limits(config.hand_velocity_limit_rad_s), status_prototypes(),
        period_s=config.command_period_s, source_period_s=scenario.execution.control_period_s,
        stale_after_s=config.stale_after_s, arm_initial=kinematics.q_start))
    for name, subscriber in subscribers.items():
        builder.Connect(subscriber.get_output_port(), safety.GetInputPort(name))
    publishers = {}
    for port, channel_name, size in (("arm", ch.ARM_COMMAND, n), ("hand", ch.HAND_COMMAND, 4)):
        encoder = builder.AddNamedSystem(f"encode.{port}", JointCommandEncoder(size))
        publisher = builder.AddNamedSystem(f"publish.{channel_name}", LcmPublisherSystem.Make(
            channel_name, lcmt_iiwa_command, bus, publish_period=config.command_period_s))
        builder.Connect(safety.GetOutputPort(f"{port}.command"), encoder.get_input_port())
        builder.Connect(encoder.get_output_port(), publisher.get_input_port())
        publishers[channel_name] = publisher

    builder.ExportInput(safety.GetInputPort("arm.position"), "arm.position")
    builder.ExportInput(safety.GetInputPort("hand.position"), "hand.position")
    builder.ExportOutput(arm_state.get_output_port(), "arm.state_measured")
    builder.ExportOutput(hand_state.get_output_port(), "hand.state_measured")
    builder.ExportOutput(tactile.get_output_port(), "tactile")
    builder.ExportOutput(wrenches.get_output_port(), "fingertip_wrenches")
    builder.ExportOutput(safety.GetOutputPort("arm.command"), "arm.command")
    builder.ExportOutput(safety.GetOutputPort("hand.command"), "hand.command")
    builder.ExportOutput(safety.GetOutputPort("fault"), "fault")
    diagram = builder.Build()
    diagram.set_name(f"hardware_station({scenario.robot}, {scenario.lcm_url})")

    station = HardwareStation(diagram=diagram, scenario=scenario, object_spec=spec, kinematics=kinematics, lcm=lcm,
                              safety=safety, subscribers=subscribers, publishers=publishers,
                              first_message_timeout_s=config.first_message_timeout_s)
    station.received = {name: 0 for name in ch.STATUS_CHANNELS}
    for name in ch.STATUS_CHANNELS:
        lcm.Subscribe(name, lambda data, name=name: station.received.__setitem__(name, station.received[name] + 1))
    if driver is not None:
        station.simulated_robot = driver
        station.lockstep = Lockstep(driver, station)
        driver.publish_initial()   # the robot's first status, as a real robot's stream would already be there
    return station
