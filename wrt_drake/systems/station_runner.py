"""Run WRTs on a station inside Drake's Simulator, observe them, and judge the grasp.

``execute_wrt(scenario, wrt, X_WO_assumed, lift=True)`` builds station + :class:`WrtExecutor`, simulates until
the executor reports, and returns a :class:`WrtRun`: the observation, the object's true pose before and
after (it may have been bumped), and for a final grasp whether it succeeded: the actual hand-object pose at
the moment of lifting is inside the goal region, and the object rises with the hand.

Observation points. A runner observes the simulation every :data:`STEP_S` of simulated time: it advances the
simulator to the next point (``t + STEP_S`` from the last one) and an :class:`ObservationMonitor`, the
simulator's monitor (``Simulator.set_monitor``), looks at the state there (the executor's phase and results,
the true poses); the true poses recorded and the grasp judgement are sampled at these points and nowhere else.
The monitor ends the simulation (``EventStatus.ReachedTermination``) at the point where what it watches is
over: one WRT (:class:`WrtWatch`), or a whole episode (:mod:`wrt_drake.systems.closed_loop`).

Judging a grasp without seeing the object. On a station that does not know the object's pose (a real robot, or a
simulated robot in another process), the hand's own sensors are the only evidence: a final grasp also records
what the hand felt (:class:`TouchRecord`: the fingers that stopped on a contact when the hand closed, and the
sensors in contact at every observation point of the lift and hold), and :func:`touch_problem` says why it is not
a grasp: the arm did not lift, no finger closed on anything, or nothing was felt any more at the end of the hold.
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus

from wrt_drake import poses
from wrt_drake.objects.spec import ObjectSpec
from wrt_drake.scenario import Scenario
from wrt_drake.systems.executor import ActionRequest, ExecutionResult, Phase, RequestSource, WrtExecutor
from wrt_drake.systems.station import build_station
from wrt_drake.systems.station_interface import Station
from wrt_drake.task.goal import GraspDeviation, grasp_error, in_goal_region
from wrt_drake.task.object_goal import goal_grasp_region
from wrt_drake.task.observation import FINGER_ASPECTS, Observation
from wrt_drake.task.wrt import WorldRelativeTrajectory

#: The observation period (s of simulated time): the runner looks at the simulation this often.
STEP_S = 0.05
#: A lifted object counts as held when the hand-object offset changed by less than this during the lift (m).
HELD_OFFSET_M = 0.03
#: ... and as risen when it rose by more than this fraction of the lift height.
RISEN_FRACTION = 0.5


@dataclass(frozen=True)
class TouchRecord:
    """What the executor and the hand's tactile sensors say of a final grasp (see the module docstring).

    ``lifted``: the executor lifted and held it (its ``ExecutionResult.lifted``); ``closed_on``: the sensors of the
    fingers that stopped on a contact when the hand closed (empty: every finger closed on nothing; None for an
    in-place lift, which does not close again); ``lifting``: ``(t, sensors)`` at each observation point of the lift
    and the hold, ``sensors`` the names of those in contact at time ``t`` (s).
    """

    lifted: bool
    closed_on: tuple[str, ...] | None
    lifting: tuple[tuple[float, tuple[str, ...]], ...] = ()


def touch_problem(touch: TouchRecord, message: str = "") -> str | None:
    """Why a final grasp whose object nobody can see is not a grasp, judged from the touch record alone, or None:

    * the arm did not lift it (``touch.lifted`` False; ``message``: the executor's reason);
    * no finger stopped on a contact when the hand closed (``closed_on`` empty): the hand closed on nothing;
    * no sensor felt anything at the last observation point of the hold: the object was lost during the lift
      (reported from the first point of that final run of empty samples). Points without contact followed by
      contact again (a sensor flickering) are not a loss.
    """
    if not touch.lifted:
        return f"the arm did not lift the final grasp{': ' + message if message else ''}"
    if touch.closed_on is not None and not touch.closed_on:
        return "the final grasp felt nothing: no finger stopped on a contact when the hand closed (the hand is empty)"
    if touch.lifting and not touch.lifting[-1][1]:
        first_empty = len(touch.lifting) - 1
        while first_empty > 0 and not touch.lifting[first_empty - 1][1]:
            first_empty -= 1
        held = "" if first_empty == 0 else f" (last felt at t = {touch.lifting[first_empty - 1][0]:.2f} s)"
        return (f"the hand lost contact during the lift: no sensor felt anything from t = "
                f"{touch.lifting[first_empty][0]:.2f} s to the end of the hold at t = {touch.lifting[-1][0]:.2f} s"
                f"{held} (the hand is empty)")
    return None


@dataclass
class WrtRun:
    """The outcome of one simulated WRT execution."""

    status: str
    message: str
    observation: Observation | None
    X_WO_before: np.ndarray
    X_WO_after: np.ndarray
    grasp_error: GraspDeviation | None = None
    in_goal_region: bool = False
    lifted: bool = False
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    notes: list = field(default_factory=list)
    touch: TouchRecord | None = None    # a final grasp's touch record (None otherwise)

    @property
    def success(self) -> bool:
        return self.status == "done" and self.in_goal_region and self.lifted

    @property
    def sees_object(self) -> bool:
        """Whether the station knew the object's true pose (a simulation in this process), so that the grasp
        was judged on it; False on a real robot (NaN poses), where only :meth:`unseen_problem` can judge."""
        return bool(np.all(np.isfinite(self.X_WO_after)))

    def unseen_problem(self) -> str | None:
        """Why this final grasp is not a grasp, judged by touch alone (:func:`touch_problem`), or None."""
        return None if self.touch is None else touch_problem(self.touch, self.message)


class ObservationMonitor:
    """The simulator's monitor: calls ``observe()`` at every observation point (see the module docstring) and
    ends the simulation when it returns a reason (a str) to stop.

    ``next_point_s`` is the next observation point, ``STEP_S`` after the last one (or after the start); the
    runner advances the simulator to it (:meth:`StationRunner.advance_until`), so the simulator's last step
    ends there. Between points the monitor does nothing. ``reason`` is what ended it (None before).
    """

    def __init__(self, observe, start_s: float):
        self._observe = observe
        self.next_point_s = start_s + STEP_S
        self.reason: str | None = None

    @property
    def over(self) -> bool:
        return self.reason is not None

    def __call__(self, root_context) -> EventStatus:
        t = root_context.get_time()
        if self.over or t < self.next_point_s:
            return EventStatus.DidNothing()
        self.reason = self._observe()
        if self.reason is not None:
            return EventStatus.ReachedTermination(None, self.reason)
        self.next_point_s = t + STEP_S
        return EventStatus.DidNothing()


class StationRunner:
    """A station + executor diagram, kept to run several requests (each from the start configuration).

    ``station`` is any :class:`~wrt_drake.systems.station_interface.Station`; by default the simulated station
    built for ``scenario`` (:func:`wrt_drake.systems.station.build_station`). A hardware scenario needs its
    station passed in (the app layer builds it: :func:`wrt_drake.hardware.interface.build_hardware_station`, or
    :class:`wrt_drake.hardware.loopback.Loopback` for a simulated robot behind an in-process bus).

    By default the requests come from a :class:`RequestSource` that :meth:`execute` sets; a ``controller``
    (``controller(builder, station, executor) -> system`` with a ``request`` output port) puts a decision
    procedure in the loop instead (see :mod:`wrt_drake.systems.closed_loop`).
    """

    def __init__(self, scenario: Scenario, station: Station | None = None, object_spec: ObjectSpec | None = None,
                 meshcat=None, record_object_trace: bool = False, controller=None):
        if station is None:
            if scenario.hardware:
                raise ValueError("a hardware scenario (hardware: true) runs on the station the caller builds: pass "
                                 "station=build_hardware_station(scenario) (wrt_drake.hardware.interface), or a "
                                 "Loopback's station for a simulated robot behind an in-process bus")
            station = build_station(scenario, object_spec=object_spec)
        self.station: Station = station
        builder = DiagramBuilder()
        builder.AddNamedSystem("station", self.station.diagram)
        self.executor = builder.AddNamedSystem("executor", WrtExecutor(self.station.kinematics, scenario.execution))
        if controller is None:
            self.request_source = builder.AddNamedSystem("request", RequestSource())
        else:
            self.request_source = controller(builder, self.station, self.executor)
        station_diagram = self.station.diagram
        builder.Connect(self.request_source.GetOutputPort("request"), self.executor.GetInputPort("request"))
        for name in ("arm.state_measured", "hand.state_measured", "tactile"):
            builder.Connect(station_diagram.GetOutputPort(name), self.executor.GetInputPort(name))
        builder.Connect(self.executor.GetOutputPort("arm.position"), station_diagram.GetInputPort("arm.position"))
        builder.Connect(self.executor.GetOutputPort("hand.position"), station_diagram.GetInputPort("hand.position"))
        self.visualizer = None
        if meshcat is not None and self.station.has_scene_graph:
            from pydrake.geometry import MeshcatVisualizer
            self.visualizer = MeshcatVisualizer.AddToBuilder(
                builder, station_diagram.GetOutputPort("query_object"), meshcat)
        self.diagram = builder.Build()
        self.diagram.set_name("wrt_episode")
        simulator = Simulator(self.diagram)
        self.context = simulator.get_mutable_context()
        self.station_context = station_diagram.GetMyMutableContextFromRoot(self.context)
        self.station.initialize(self.station_context)
        self.executor_context = self.executor.GetMyMutableContextFromRoot(self.context)
        self.source_context = self.request_source.GetMyMutableContextFromRoot(self.context)
        #: (time, X_WO) after every simulator step, when asked for (tests compare readings with the truth).
        self.object_trace: list[tuple[float, np.ndarray]] = []
        self._monitors: list = []
        if record_object_trace:
            def trace(root_context):
                self.object_trace.append((root_context.get_time(), self.X_WO()))
                return EventStatus.DidNothing()
            self._monitors.append(trace)
        # The simulator (C++) holds its monitor; a bound method would hold this runner, and the runner the
        # simulator: a cycle through C++ that Python's collector cannot see, which kept every station built
        # in a process alive (about 10 MB each). The monitor holds the runner weakly instead.
        simulator.set_monitor(_weak_monitor(weakref.ref(self)))
        simulator.Initialize()
        #: What the runner advances: Drake's Simulator, or the station's wrapper around it (the loopback's
        #: lockstep, which then calls the monitor after each tick of both sides).
        self.simulator = self.station.wrap_simulator(simulator)
        self._next_id = 0
        self.scenario = scenario

    def _monitor(self, root_context) -> EventStatus:
        status = EventStatus.DidNothing()
        for monitor in self._monitors:
            status.KeepMoreSevere(monitor(root_context))
        return status

    def advance_until(self, observe) -> str:
        """Simulate from now, observing every :data:`STEP_S` (``observe()`` at each observation point, see
        :class:`ObservationMonitor`), until ``observe()`` returns a reason to stop; returns that reason."""
        monitor = ObservationMonitor(observe, self.context.get_time())
        self._monitors.append(monitor)
        try:
            while not monitor.over:
                self.simulator.AdvanceTo(monitor.next_point_s)
        finally:
            self._monitors.remove(monitor)
        return monitor.reason

    def X_WO(self) -> np.ndarray:
        """The object's true pose now (NaN where the station does not know it)."""
        return self.station.X_WO(self.context)

    def X_WO_at(self, t: float) -> np.ndarray:
        """The object's true pose at time ``t`` from the recorded trace (the last step at or before ``t``)."""
        if not self.object_trace:
            raise RuntimeError("build the runner with record_object_trace=True")
        times = np.array([time for time, _ in self.object_trace])
        return self.object_trace[max(int(np.searchsorted(times, t + 1e-9)) - 1, 0)][1]

    def X_WH(self) -> np.ndarray:
        """The hand's true pose now (NaN where the station does not know it)."""
        return self.station.X_WH(self.context)

    def execute(self, wrt: WorldRelativeTrajectory, X_WO_assumed: np.ndarray, lift: bool = False) -> WrtRun:
        """Run ``wrt`` instantiated at ``X_WO_assumed`` to completion; judge the grasp if ``lift``."""
        request = ActionRequest(request_id=self._next_id, wrt=wrt, X_WO=np.asarray(X_WO_assumed), lift=lift)
        self._next_id += 1
        self.request_source.set_request(self.source_context, request)
        return self.run_until_done(request.request_id, lift)

    def run_until_done(self, request_id: int, lift: bool) -> WrtRun:
        """Simulate until the executor reports on request ``request_id`` (or the time-out); judge the grasp
        if it is a final one (see :class:`WrtWatch`)."""
        watch = WrtWatch(self, request_id, lift)
        self.advance_until(lambda: None if watch.observe() is None else "the WRT ended")
        return watch.run


class WrtWatch:
    """Watches one request through the executor, from now, at the observation points: its result (or the
    executor's time-out, ``execution.timeout_s`` of simulated time), and for a final grasp the hand-object pose
    ``X_OH = X_WO^-1 X_WH`` at the first point where the lift has begun. :meth:`observe` returns the
    :class:`WrtRun` once the request is over (then also in ``run``), else None.

    The grasp succeeded when the executor is done and lifted, ``X_OH`` at the lift is in the goal region, the
    object stayed in the hand (``X_OH``'s position moved less than :data:`HELD_OFFSET_M`) and rose (by more
    than :data:`RISEN_FRACTION` of the lift height). A final grasp also gets its :class:`TouchRecord` (the
    station's ``tactile`` output read at the observation points of the lift and hold), for stations that cannot
    see the object.
    """

    def __init__(self, runner: StationRunner, request_id: int, lift: bool):
        self.runner, self.request_id, self.lift = runner, request_id, lift
        self._start_wall = time.perf_counter()
        self.t_begin = runner.context.get_time()
        self.X_WO_before = runner.X_WO()
        self.deadline = self.t_begin + runner.scenario.execution.timeout_s
        self._X_OH_at_lift = None
        self._z_at_lift = None
        self._lifting: list[tuple[float, tuple[str, ...]]] = []
        self.run: WrtRun | None = None

    def observe(self) -> WrtRun | None:
        runner = self.runner
        memory = runner.executor.memory(runner.executor_context)
        if (self.lift and self._X_OH_at_lift is None and memory.phase in ("lift", "hold", "done")
                and memory.handled_id == self.request_id):
            X_WO_now = runner.X_WO()
            self._X_OH_at_lift = poses.invert(X_WO_now) @ runner.X_WH()
            self._z_at_lift = X_WO_now[2, 3]
        if self.lift and memory.phase in (Phase.LIFT, Phase.HOLD) and memory.handled_id == self.request_id:
            frame = runner.station.diagram.GetOutputPort("tactile").Eval(runner.station_context)
            self._lifting.append((runner.context.get_time(), tuple(frame.sensor_names())))
        # Look the request up among all completed ones: in a closed loop the next request may already have
        # started between two observation points.
        result = next((r for r in memory.completed if r.request_id == self.request_id), None)
        if result is None and runner.context.get_time() < self.deadline:
            return None
        self.run = self._judge(result)
        return self.run

    def _judge(self, result: ExecutionResult | None) -> WrtRun:
        runner, scenario = self.runner, self.runner.scenario
        X_WO_after = runner.X_WO()
        run = WrtRun(status="timeout" if result is None else result.status,
                     message="" if result is None else result.message,
                     observation=None if result is None else result.observation,
                     X_WO_before=self.X_WO_before, X_WO_after=X_WO_after,
                     sim_time_s=runner.context.get_time() - self.t_begin)
        if result is None:
            phase = runner.executor.memory(runner.executor_context).phase
            run.message = (f"the executor did not finish within {scenario.execution.timeout_s} s of simulated "
                           f"time (stuck in phase {phase!r})")
        if self.lift and result is not None:
            fingers = [] if result.observation is None else \
                [a for a in result.observation.aspects if a.name in FINGER_ASPECTS]
            closed_on = None if result.observation is None else \
                tuple(c.sensor for a in fingers if a.stopped_by_contact for c in a.contacts)
            run.touch = TouchRecord(lifted=bool(result.status == "done" and result.lifted), closed_on=closed_on,
                                    lifting=tuple(self._lifting))
        if self.lift and result is not None and result.status == "done" and self._X_OH_at_lift is not None:
            region = goal_grasp_region(runner.station.object_spec)
            run.grasp_error = grasp_error(self._X_OH_at_lift, region)
            run.in_goal_region = in_goal_region(run.grasp_error, region)
            X_OH_now = poses.invert(X_WO_after) @ runner.X_WH()
            stayed = np.linalg.norm(X_OH_now[:3, 3] - self._X_OH_at_lift[:3, 3]) < HELD_OFFSET_M
            rose = X_WO_after[2, 3] - self._z_at_lift > RISEN_FRACTION * scenario.execution.lift_height_m
            run.lifted = bool(result.lifted and stayed and rose)
        run.wall_time_s = time.perf_counter() - self._start_wall
        return run


def execute_wrt(scenario: Scenario, wrt: WorldRelativeTrajectory | None = None,
                X_WO_assumed: np.ndarray | None = None, lift: bool = True, meshcat=None) -> WrtRun:
    """One WRT (default: the object's goal WRT) at the assumed pose (default: the nominal pose)."""
    runner = StationRunner(scenario, meshcat=meshcat)
    wrt = wrt or runner.station.goal_wrt()
    X_WO = runner.station.X_WO_nominal if X_WO_assumed is None else X_WO_assumed
    return runner.execute(wrt, X_WO, lift=lift)


def _weak_monitor(runner_ref):
    """A simulator monitor that calls ``runner._monitor`` while the runner lives (see ``StationRunner``)."""
    def monitor(root_context) -> EventStatus:
        runner = runner_ref()
        return runner._monitor(root_context) if runner is not None else EventStatus.DidNothing()
    return monitor
