"""WrtExecutor: the Drake system that runs world relative trajectories; it only adapts ports.

The state machine itself (guarded move, finger closing, squeeze, lift, re-orientation; its phases and
constants) is the pure :class:`~wrt_drake.task.execution_machine.ExecutionMachine`. This system holds its
:class:`~wrt_drake.task.execution_machine.ExecutorMemory` as one abstract state and, every control period,
reads its input ports, calls the machine and stores the new memory; the outputs are read from the memory.

Ports (the same names face the simulated station and the hardware interface):

* inputs ``request`` (ActionRequest or None), ``arm.state_measured``, ``hand.state_measured``, ``tactile``, and
  ``object_region`` (:class:`~wrt_drake.task.free_motion.ObjectRegion` or None; may be left unconnected): the
  object's region under the current belief, read when a request is accepted, with ``motion_profile: fast`` only
  (:class:`~wrt_drake.systems.believed_region.BelievedRegion` computes it in the closed loop);
* outputs ``arm.position`` (commanded arm joints), ``hand.position`` (commanded [spread, f1, f2, f3] inner
  joint angles), ``result`` (ExecutionResult or None until the request is done).

The update runs every control period, so it is kept cheap: the ``tactile`` input is evaluated only in the
phases that read it (:data:`~wrt_drake.task.execution_machine.TACTILE_PHASES`; a tactile frame is a pure
function of the plant's state and the time, so reading it less often changes nothing).

``ActionRequest``, ``ExecutionResult``, ``ExecutorMemory``, ``Phase``, ``time_path`` and ``interpolate_path``
are defined in :mod:`wrt_drake.task.execution_machine` and importable from here as before.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from wrt_drake.robot import hand_layout
from wrt_drake.scenario import ExecutionConfig
from wrt_drake.systems.kinematics import ArmKinematics, Unreachable
from wrt_drake.task.execution_machine import (TACTILE_PHASES, ActionRequest, ExecutionMachine, ExecutionResult,
                                              ExecutorMemory, Phase, interpolate_path, time_path)
from wrt_drake.task.observation import TactileFrame

__all__ = ["ActionRequest", "ExecutionResult", "ExecutorMemory", "Phase", "RequestSource", "TACTILE_PHASES",
           "WrtExecutor", "interpolate_path", "time_path"]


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


class WrtExecutor(LeafSystem):
    """Guarded WRT execution for an arm (any :class:`ArmKinematics`) carrying the BarrettHand: the ports
    around an :class:`ExecutionMachine`."""

    def __init__(self, kinematics: ArmKinematics, config: ExecutionConfig):
        super().__init__()
        self._machine = ExecutionMachine(kinematics, config, unreachable=Unreachable)
        self._num_arm_joints = n = kinematics.num_positions
        self._request_port = self.DeclareAbstractInputPort("request", AbstractValue.Make(None))
        self._arm_state_port = self.DeclareVectorInputPort("arm.state_measured", 2 * n)
        self._hand_state_port = self.DeclareVectorInputPort("hand.state_measured", 2 * hand_layout.NUM_JOINTS)
        self._tactile_port = self.DeclareAbstractInputPort(
            "tactile", AbstractValue.Make(TactileFrame(time=0.0, contacts=(), finger_of={})))
        self._region_port = self.DeclareAbstractInputPort("object_region", AbstractValue.Make(None))
        self._memory_index = self.DeclareAbstractState(AbstractValue.Make(self._machine.initial_memory()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(config.control_period_s, 0.0, self._update)
        self.DeclareVectorOutputPort("arm.position", n, self._calc_arm,
                                     prerequisites_of_calc={self.all_state_ticket()})
        self.DeclareVectorOutputPort("hand.position", hand_layout.COMMAND_SIZE, self._calc_hand,
                                     prerequisites_of_calc={self.all_state_ticket()})
        self.DeclareAbstractOutputPort("result", lambda: AbstractValue.Make(None), self._calc_result,
                                       prerequisites_of_calc={self.all_state_ticket()})

    @property
    def machine(self) -> ExecutionMachine:
        """The pure state machine this system runs."""
        return self._machine

    def memory(self, context) -> ExecutorMemory:
        """The executor's memory in the given (executor) context, for inspection."""
        return context.get_abstract_state(self._memory_index).get_value()

    # ----------------------------------------------------------------------------------------- outputs
    def _calc_arm(self, context, output: BasicVector):
        output.SetFromVector(self.memory(context).arm_cmd)

    def _calc_hand(self, context, output: BasicVector):
        output.SetFromVector(self.memory(context).hand_cmd)

    def _calc_result(self, context, output):
        output.set_value(self.memory(context).result)

    # ------------------------------------------------------------------------------------------ update
    def _update(self, context, state):
        t = context.get_time()
        arm_q = self._arm_state_port.Eval(context)[: self._num_arm_joints]
        hand_q = self._hand_state_port.Eval(context)[: hand_layout.NUM_JOINTS]
        request: ActionRequest | None = self._request_port.Eval(context)
        memory = self.memory(context)
        region = None
        if (self._machine.uses_region and self._machine.would_accept(memory, request)
                and self._region_port.HasValue(context)):
            region = self._region_port.Eval(context)
        memory = self._machine.accept(memory, t, arm_q, hand_q, request, region)
        tactile: TactileFrame | None = (self._tactile_port.Eval(context)
                                        if self._machine.reads_tactile(memory.phase) else None)
        memory = self._machine.advance(memory, t, arm_q, hand_q, tactile)
        state.get_mutable_abstract_state(self._memory_index).set_value(memory)
