"""The simulated robot behind LCM: the Drake station on the far side of the hardware channels.

:class:`SimDriver` wraps the simulated station (:func:`wrt_drake.systems.station.build_station`) in a diagram
that subscribes to ``WAM_COMMAND`` and ``BHAND_COMMAND`` and publishes ``WAM_STATUS``, ``BHAND_STATUS``,
``BHAND_FT_F1..3`` and ``BHAND_CONTACTS`` every plant step (see :mod:`wrt_drake.hardware.channels`), which
is what a robot-side bridge does for the real WAM and BarrettHand. Before the first command arrives the
robot holds its start configuration. ``wrt-drake sim-driver`` runs it in real time; the in-process loopback
(:mod:`wrt_drake.hardware.loopback`) steps it in lockstep with the controller.

Given a :class:`~wrt_drake.hardware.world.WorldDraw`, the driver simulates that world instead of the scenario's own
(its contact model, sensor noise, the object's friction and mass) and holds every status message for the world's
latency (:class:`MessageDelay`, a FIFO of whole ticks); whoever commands it over the bus keeps the nominal model.
"""

from __future__ import annotations

import numpy as np
from drake import (lcmt_contact_results_for_viz, lcmt_force_torque, lcmt_iiwa_command, lcmt_iiwa_status)
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem

from wrt_drake.hardware import channels as ch
from wrt_drake.hardware.world import WorldDraw
from wrt_drake.objects.spec import ObjectSpec
from wrt_drake.robot import barrett, hand_layout
from wrt_drake.scenario import Scenario
from wrt_drake.systems.station import build_station, load_scenario_object
from wrt_drake.systems.tactile import FINGERTIP_FT, _collect_wrenches
from wrt_drake.task.observation import TactileFrame


class CommandDecoder(LeafSystem):
    """``lcmt_iiwa_command`` -> joint positions, sampled and held at every servo tick (``period_s``), like a
    robot's servo loop taking the newest command; ``default`` until the first command has arrived.

    The sample is an unrestricted update, which Drake applies together with the plant's step at the same
    tick (the plant steps with the command held so far, the station's drivers then see the new one): the
    same order as in the single-diagram simulation, where the executor's unrestricted update plays this
    role."""

    def __init__(self, channel_name: str, default: np.ndarray, period_s: float):
        super().__init__()
        self._channel, self._default = channel_name, np.asarray(default, dtype=float)
        self._message = self.DeclareAbstractInputPort("message", AbstractValue.Make(lcmt_iiwa_command()))
        self._held = self.DeclareAbstractState(AbstractValue.Make(self._default.copy()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._sample)
        self.DeclareVectorOutputPort("position", len(self._default),
                                     lambda c, o: o.SetFromVector(c.get_abstract_state(self._held).get_value()),
                                     prerequisites_of_calc={self.all_state_ticket()})

    def _sample(self, context, state):
        q = ch.decode_joint_command(self._message.Eval(context), len(self._default), self._channel)
        if q is not None:
            state.get_mutable_abstract_state(self._held).set_value(q)


class JointStatusEncoder(LeafSystem):
    """``[q; v]`` and the command received -> ``lcmt_iiwa_status`` (``expand`` maps the command to the
    joints' targets, e.g. the hand's four set-points to its eight joints)."""

    def __init__(self, num_joints: int, command_size: int, expand=None):
        super().__init__()
        self._n, self._expand = num_joints, expand
        self.DeclareVectorInputPort("state", 2 * num_joints)
        self.DeclareVectorInputPort("command", command_size)
        self.DeclareAbstractOutputPort("message", lambda: AbstractValue.Make(lcmt_iiwa_status()), self._calc)

    def _calc(self, context, output):
        x = self.get_input_port(0).Eval(context)
        command = self.get_input_port(1).Eval(context)
        commanded = command if self._expand is None else self._expand(command)
        output.set_value(ch.encode_joint_status(ch.to_utime(context.get_time()), x[: self._n], x[self._n:],
                                                commanded))


class FingertipWrenchEncoder(LeafSystem):
    """ContactResults + measured joints -> one ``lcmt_force_torque`` per fingertip: the net force the world
    applies to the fingertip's sensed geometry and its moment about the sensor origin, both expressed in the
    sensor frame ``f{i}_ft_sensor`` (forward kinematics from the measured arm and hand joints)."""

    def __init__(self, sites, kinematics):
        super().__init__()
        self._sites = [s for s in sites if s.kind == FINGERTIP_FT]
        self._geometry_to_site = {g: s for s in self._sites for g in s.geometry_ids}
        self._kin = kinematics
        n = kinematics.num_positions
        self._n = n
        self._contacts = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._arm = self.DeclareVectorInputPort("arm.state_measured", 2 * n)
        self._hand = self.DeclareVectorInputPort("hand.state_measured", 2 * hand_layout.NUM_JOINTS)
        for k, name in enumerate(ch.FINGERTIP_FT):
            self.DeclareAbstractOutputPort(name, lambda: AbstractValue.Make(lcmt_force_torque()),
                                           lambda context, output, k=k: self._calc_message(context, output, k))

    def wrenches(self, context) -> dict:
        """{finger: (force_S, torque_S)} for the fingertips that touch something now."""
        forces = _collect_wrenches(self._contacts.Eval(context), self._geometry_to_site)
        wrenches = {}
        if forces:
            X_WH = self._kin.hand_pose(self._arm.Eval(context)[: self._n])
            hand_q = dict(zip(hand_layout.JOINT_NAMES, self._hand.Eval(context)[: hand_layout.NUM_JOINTS]))
            for site in self._sites:
                if site.name not in forces:
                    continue
                finger = int(site.name[1])
                X_WS = X_WH @ barrett.hand_finger_poses(hand_q, finger)["T"] @ barrett.X_T_FT
                R_WS, p_WS = X_WS[:3, :3], X_WS[:3, 3]
                f_W = np.sum([f for _, f in forces[site.name]], axis=0)
                tau_W = np.sum([np.cross(p - p_WS, f) for p, f in forces[site.name]], axis=0)
                wrenches[finger] = (R_WS.T @ f_W, R_WS.T @ tau_W)
        return wrenches

    def _calc_message(self, context, output, k):
        force, torque = self.wrenches(context).get(k + 1, (np.zeros(3), np.zeros(3)))
        output.set_value(ch.encode_wrench(ch.to_utime(context.get_time()), force, torque))


class ContactsEncoder(LeafSystem):
    """TactileFrame -> ``lcmt_contact_results_for_viz``."""

    def __init__(self):
        super().__init__()
        self.DeclareAbstractInputPort("tactile", AbstractValue.Make(TactileFrame(time=0.0, contacts=(), finger_of={})))
        self.DeclareAbstractOutputPort("message", lambda: AbstractValue.Make(lcmt_contact_results_for_viz()),
                                       self._calc)

    def _calc(self, context, output):
        output.set_value(ch.encode_contacts(ch.to_utime(context.get_time()), self.get_input_port(0).Eval(context)))


class MessageDelay(LeafSystem):
    """Holds each message ``ticks`` ticks of ``period_s`` (``ticks >= 1``): a FIFO of the last ``ticks`` inputs.

    At every tick ``t_j`` (an unrestricted update, which reads the state before that tick's plant step, as the
    publishers at the end of the previous step saw it) the input message ``m_j`` joins the queue and the oldest
    beyond ``ticks`` leaves it; the output is the oldest queued message. A publisher at the end of the step to
    ``t_{k+1}`` therefore sends ``m_{k+1-ticks}`` where the undelayed publisher sends ``m_{k+1}``: the stream is the
    undelayed one ``ticks`` ticks later. Until ``ticks`` messages have been queued the oldest one (the first status,
    the robot at rest) is repeated, and before the first tick the input passes through, so that the streams are
    alive from the start, as a real robot's already are when a controller connects."""

    def __init__(self, prototype, ticks: int, period_s: float):
        super().__init__()
        if ticks < 1:
            raise ValueError(f"a message delay needs at least one tick, got {ticks}")
        self._ticks = int(ticks)
        self._input = self.DeclareAbstractInputPort("message", AbstractValue.Make(prototype))
        self._queue = self.DeclareAbstractState(AbstractValue.Make(()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._push)
        self.DeclareAbstractOutputPort("message", lambda: AbstractValue.Make(prototype), self._calc)

    def _push(self, context, state):
        queue = context.get_abstract_state(self._queue).get_value()
        newest = self._input.Eval(context)
        message = type(newest).decode(newest.encode())   # a copy, not the input's cached value
        state.get_mutable_abstract_state(self._queue).set_value((queue + (message,))[-self._ticks:])

    def _calc(self, context, output):
        queue = context.get_abstract_state(self._queue).get_value()
        output.set_value(queue[0] if queue else self._input.Eval(context))


class SimDriver:
    """The simulated station behind the LCM channels (see the module docstring).

    Its publishers run every plant time step; its subscribers take the newest command. ``X_WO()`` and
    ``X_WH()`` are the simulation's ground truth (the object's and the palm's true poses), which the
    loopback uses to judge a grasp exactly as the direct simulation does. ``world``: the world it simulates
    (default: the scenario's own, unchanged); ``scenario`` and ``station.object_spec`` are then the perturbed
    ones, ``nominal_scenario`` the one it was given.
    """

    def __init__(self, scenario: Scenario, lcm, object_spec: ObjectSpec | None = None, world: WorldDraw | None = None):
        self.world = world or WorldDraw()
        self.nominal_scenario = scenario
        spec = object_spec or load_scenario_object(scenario)
        if not self.world.is_nominal:
            scenario, spec = self.world.driver_scenario(scenario), self.world.driver_object(spec)
        self.scenario = scenario
        self.lcm = lcm
        self.station = build_station(scenario, object_spec=spec)
        station = self.station.diagram
        n = self.station.kinematics.num_positions
        period = scenario.plant.time_step
        self.status_delay_ticks = self.world.status_delay_ticks(period)
        builder = DiagramBuilder()
        builder.AddNamedSystem("station", station)
        bus = builder.AddNamedSystem("lcm", LcmInterfaceSystem(lcm))
        self.subscribers, self.publishers = {}, {}
        decoders = {}
        for channel_name, port, default in ((ch.ARM_COMMAND, "arm.position", self.station.kinematics.q_start),
                                            (ch.HAND_COMMAND, "hand.position", np.zeros(4))):
            subscriber = builder.AddNamedSystem(f"subscribe.{channel_name}",
                                                LcmSubscriberSystem.Make(channel_name, lcmt_iiwa_command, bus))
            decoder = builder.AddNamedSystem(f"decode.{channel_name}", CommandDecoder(channel_name, default, period))
            builder.Connect(subscriber.get_output_port(), decoder.get_input_port())
            builder.Connect(decoder.get_output_port(), station.GetInputPort(port))
            self.subscribers[channel_name], decoders[port] = subscriber, decoder

        def publish(channel_name, message_type, output_port):
            publisher = builder.AddNamedSystem(f"publish.{channel_name}", LcmPublisherSystem.Make(
                channel_name, message_type, bus, publish_period=period))
            if self.status_delay_ticks:
                delay = builder.AddNamedSystem(f"delay.{channel_name}", MessageDelay(
                    message_type(), self.status_delay_ticks, period))
                builder.Connect(output_port, delay.get_input_port())
                output_port = delay.get_output_port()
            builder.Connect(output_port, publisher.get_input_port())
            self.publishers[channel_name] = publisher

        arm = builder.AddNamedSystem("encode.arm", JointStatusEncoder(n, n))
        builder.Connect(station.GetOutputPort("arm.state_measured"), arm.GetInputPort("state"))
        builder.Connect(decoders["arm.position"].get_output_port(), arm.GetInputPort("command"))
        publish(ch.ARM_STATUS, lcmt_iiwa_status, arm.get_output_port())
        hand = builder.AddNamedSystem("encode.hand", JointStatusEncoder(
            hand_layout.NUM_JOINTS, 4, expand=lambda c: np.asarray(hand_layout.expand_command(c))))
        builder.Connect(station.GetOutputPort("hand.state_measured"), hand.GetInputPort("state"))
        builder.Connect(decoders["hand.position"].get_output_port(), hand.GetInputPort("command"))
        publish(ch.HAND_STATUS, lcmt_iiwa_status, hand.get_output_port())
        ft = builder.AddNamedSystem("encode.fingertip_ft", FingertipWrenchEncoder(self.station.tactile.sites,
                                                                                  self.station.kinematics))
        builder.Connect(station.GetOutputPort("contact_results"), ft.GetInputPort("contact_results"))
        builder.Connect(station.GetOutputPort("arm.state_measured"), ft.GetInputPort("arm.state_measured"))
        builder.Connect(station.GetOutputPort("hand.state_measured"), ft.GetInputPort("hand.state_measured"))
        for name in ch.FINGERTIP_FT:
            publish(name, lcmt_force_torque, ft.GetOutputPort(name))
        contacts = builder.AddNamedSystem("encode.contacts", ContactsEncoder())
        builder.Connect(station.GetOutputPort("tactile"), contacts.get_input_port())
        publish(ch.CONTACTS, lcmt_contact_results_for_viz, contacts.get_output_port())
        self.diagram = builder.Build()
        self.diagram.set_name(f"sim_driver({scenario.robot}, {self.station.object_spec.name})")
        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()
        self.station.initialize(station.GetMyMutableContextFromRoot(self.context))
        self.plant_context = self.station.plant.GetMyMutableContextFromRoot(self.context)
        self._initialized = False

    def publish_initial(self):
        """Initialise the simulator, which publishes the first status on every channel (t = 0)."""
        if not self._initialized:
            self.simulator.Initialize()
            self._initialized = True

    def advance_to(self, t: float):
        self.publish_initial()
        self.simulator.AdvanceTo(t)

    def publish_status(self):
        """Publish every status channel now (the state after the updates so far), besides the periodic
        publishing."""
        for publisher in self.publishers.values():
            publisher.ForcedPublish(publisher.GetMyContextFromRoot(self.context))

    def absorb_messages(self):
        """Copy each command subscriber's newest received message into the context now."""
        for subscriber in self.subscribers.values():
            subscriber.ExecuteForcedEvents(subscriber.GetMyMutableContextFromRoot(self.context))

    def X_WO(self) -> np.ndarray:
        """The object's true pose now."""
        return self.station.plant.EvalBodyPoseInWorld(self.plant_context, self.station.object_body).GetAsMatrix4()

    def X_WH(self) -> np.ndarray:
        """The palm's true pose now."""
        palm = self.station.plant.GetBodyByName(barrett.HAND_PALM_BODY, self.station.hand_instance)
        return self.station.plant.EvalBodyPoseInWorld(self.plant_context, palm).GetAsMatrix4()

    def run(self, duration_s: float | None = None, realtime_rate: float = 1.0, report=None, report_period_s=1.0):
        """Run in real time (``realtime_rate``) for ``duration_s`` (None: until interrupted), calling
        ``report(driver)`` every ``report_period_s`` of simulated time."""
        self.publish_initial()
        self.simulator.set_target_realtime_rate(realtime_rate)
        end = np.inf if duration_s is None else duration_s
        while self.context.get_time() < end:
            self.simulator.AdvanceTo(min(self.context.get_time() + report_period_s, end))
            if report is not None:
                report(self)
