"""The closed loop in one Drake diagram: station, WRT executor, belief estimator, decision procedure.

``run_episode(scenario, policy)`` builds the diagram, simulates from the initial belief until the
decision procedure's final grasp has been executed and judged, and returns an :class:`EpisodeResult` with
every step (:class:`~wrt_drake.systems.episode_step.EpisodeStep`: the WRT chosen, the risk and MAP pose when
it was chosen, the object's true pose around it) and the outcome.

The episode's status is the decision log's (:mod:`wrt_drake.systems.decision`). An :class:`EpisodeWatch`
observes the episode every ``STEP_S`` (:mod:`wrt_drake.systems.station_runner`): it runs each request the decision
procedure issues to its end (:class:`~wrt_drake.systems.station_runner.WrtWatch`) and ends the episode in the log on
what only the simulation knows: the object lost (:func:`object_lost`, from its true pose), the executor timing
out, or the episode's simulated time passing :func:`episode_time_limit_s` while no request comes; and, on a
station that cannot see the object, a final grasp the hand did not feel (``empty_hand``, see
:func:`~wrt_drake.systems.station_runner.touch_problem`). The simulator's monitor stops the simulation at the
observation point where the log says the episode is over; the reason an episode ended is among its notes.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field, replace

import numpy as np

from wrt_drake import poses
from wrt_drake.belief.estimator import StateEstimator
from wrt_drake.belief.grid import Belief, initial_belief
from wrt_drake.belief.motion_model import motion_model_from
from wrt_drake.belief.refinement import from_config as refinement_from_config
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.planning.procedures import POLICIES, OpenLoop, RrgGoal, RrgInfo, prepare_search
from wrt_drake.scenario import ESTIMATOR_SEARCH, FAST_MOTION, PlanarPose, Scenario
from wrt_drake.systems.belief_estimator import BeliefEstimatorSystem
from wrt_drake.systems.believed_region import BelievedRegion
from wrt_drake.systems.decision import EMPTY_HAND, GRASPED, DecisionProcedureSystem, episode_outcome
from wrt_drake.systems.station_runner import StationRunner, WrtRun, WrtWatch
from wrt_drake.systems.episode_step import UNREACHABLE, EpisodeStep, executed_actions, observation_contact_records
from wrt_drake.systems.station import load_scenario_object
from wrt_drake.systems.station_interface import Station
from wrt_drake.task.object_goal import borrowed_map_note, goal_offset_region, goal_wrt


@dataclass
class EpisodeResult:
    """One episode: the policy's steps, the final grasp's judgement and the poses involved."""

    policy: str
    status: str
    steps: list[EpisodeStep]
    final_run: WrtRun | None
    true_pose_initial: np.ndarray
    true_pose_final: np.ndarray
    final_belief: Belief
    wall_time_s: float = 0.0
    notes: list = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.final_run is not None and self.final_run.success

    @property
    def actions(self) -> int:
        """Actions executed (a WRT found unreachable, which moved nothing, does not count)."""
        return executed_actions(self.steps)


def object_wrts(spec, geometry, robot: str = "floating") -> list:
    """The object's WRT set for the robot (goal first, then information and re-orientation WRTs)."""
    try:
        from wrt_drake.task.wrt_library import wrt_set
    except ImportError:  # pragma: no cover - the library is optional for the goal-only procedures
        return [goal_wrt(spec, robot)]
    return wrt_set(spec, geometry, robot)


def wrt_feasibility(scenario: Scenario, object_spec=None):
    """``feasible(wrt, w_hat)``: whether the arm can execute ``wrt`` instantiated at ``w_hat``, the way the
    executor will: IK along its whole path from the start configuration (and, for the goal WRT, the lift
    after it), and with ``object_spec`` a transit clear of the table and the object at ``w_hat``
    (:class:`~wrt_drake.systems.transit.TransitPlanner`). Cached per WRT, millimetre and centiradian. None for
    the floating hand, which reaches every WRT."""
    if scenario.robot != "wam":
        return None
    from wrt_drake.systems.kinematics import Unreachable
    from wrt_drake.systems.reachability import checkpoints
    from wrt_drake.systems.station import make_kinematics
    from wrt_drake.task.execution_machine import TransitScene

    kinematics = make_kinematics(scenario, object_spec)
    lift_m = scenario.execution.lift_height_m
    cache: dict = {}

    def feasible(wrt, w_hat) -> bool:
        key = (wrt.name, *np.round(np.asarray(w_hat, dtype=float) * [1000, 1000, 100]).astype(int))
        if key not in cache:
            X_WO = poses.planar_pose_matrix(*w_hat)
            scene = TransitScene(X_WO, wrt.preshape_command())
            try:
                kinematics.plan(checkpoints(wrt, X_WO, lift_m), kinematics.q_start, scene=scene)
                cache[key] = True
            except Unreachable:
                cache[key] = False
        return cache[key]

    return feasible


def goal_feasibility(scenario: Scenario, goal, object_spec=None):
    """``feasible(w_hat)``: :func:`wrt_feasibility` of the goal WRT; None for the floating hand."""
    feasible = wrt_feasibility(scenario, object_spec)
    return None if feasible is None else (lambda w_hat: feasible(goal, w_hat))


def make_procedure(policy: str, spec, target_success: float, depth: int = 2, estimator=None, prior=None,
                   scenario: Scenario | None = None):
    """The decision procedure called ``policy`` for the object ``spec``; the risk threshold is
    ``delta = 1 - target_success``. The RRG-Info procedures need the estimator (its geometry) and the prior
    (its grid and spread) to prepare their search, and the scenario (its robot) to judge reachability."""
    robot = scenario.robot if scenario is not None else "floating"
    goal_set = scenario.decision.goal_set if scenario is not None else "map"
    goal, region = goal_wrt(spec, robot), goal_offset_region(spec, goal_set, robot)
    say_borrowed_map(spec, robot, goal_set)
    delta = 1.0 - target_success
    lift_held = scenario is not None and scenario.decision.lift_held_grasp
    if policy in ("open-loop", "rrg-goal"):
        # On the WAM the goal grasp goes to a reachable pose of the belief when the MAP pose is out of reach.
        goal_feasible = goal_feasibility(scenario, goal, spec) if scenario is not None else None
        if policy == "open-loop":
            return OpenLoop(goal, region, goal_feasible=goal_feasible)
        return RrgGoal(goal, region, delta=delta, lift_held_grasp=lift_held, goal_feasible=goal_feasible)
    if policy in ("rrg-info", "rrg-info-entropy"):
        # Re-orientation WRTs make a goal WRT the arm cannot reach feasible: they are searched over only
        # when reachability is modelled (the WAM); the floating hand reaches every goal grasp.
        wrt_feasible = wrt_feasibility(scenario, spec) if scenario is not None else None
        feasible = None if wrt_feasible is None else (lambda w_hat: wrt_feasible(goal, w_hat))
        wrts = [w for w in object_wrts(spec, object_geometry(spec), robot) if feasible is not None or w.kind != "reorient"]
        leaf = "entropy" if policy == "rrg-info-entropy" else "risk"

        search_model = scenario.decision.search_model if scenario is not None else ESTIMATOR_SEARCH

        def prepared(grid, sigma):
            return prepare_search(wrts, estimator.observation_model.sdf, grid, sigma, region, leaf=leaf,
                                  feasible=feasible, com_O=estimator.com_O,
                                  model=estimator if search_model == ESTIMATOR_SEARCH else None)

        search = prepared(prior.grid, np.sqrt(prior.variance()))
        refined = None
        refinement = estimator.refinement
        if refinement is not None and not refinement.on_lattice(prior.grid) and refinement.finer_than(prior.grid):
            # the adaptive grid's window; its prior spread for pruning is a third of its half extents (num_sigma = 3)
            refined = prepared(refinement.window(prior.grid.center), np.asarray(refinement.half_extent) / 3.0)
        return RrgInfo(search, delta=delta, depth=depth, refined_search=refined, lift_held_grasp=lift_held,
                       wrt_feasible=wrt_feasible)
    raise ValueError(f"unknown policy {policy!r}; choose from {', '.join(POLICIES)}")


#: The (object file, robot) pairs :func:`say_borrowed_map` has spoken of in this process.
_BORROWED_SAID: set = set()


def say_borrowed_map(spec, robot: str, goal_set: str = "map") -> None:
    """Print (to stderr) the line of :func:`~wrt_drake.task.object_goal.borrowed_map_note` when ``robot`` has no
    success map of its own and its risk reads the floating hand's: once per object and robot in a process (an
    episode on its own prints it as it starts; a campaign worker, for its first episode of the object)."""
    note = borrowed_map_note(spec, robot, goal_set)
    key = (str(spec.source), robot)
    if note is not None and key not in _BORROWED_SAID:
        _BORROWED_SAID.add(key)
        print(note, file=sys.stderr, flush=True)


#: The object counts as knocked over past this tilt of its z axis, and as off the table below this height.
KNOCKED_OVER_RAD = np.deg2rad(45.0)
OFF_TABLE_Z_M = -0.05


def object_lost(X_WO: np.ndarray) -> str | None:
    """Why the object can no longer be grasped as the task assumes (knocked over, off the table), or None.
    A pose that is unknown (NaN, on a real robot) is never judged lost."""
    X_WO = np.asarray(X_WO, dtype=float)
    if not np.all(np.isfinite(X_WO)):
        return None
    if X_WO[2, 3] < OFF_TABLE_Z_M:
        return f"the object fell off the table (it is at z = {X_WO[2, 3]:.2f} m)"
    tilt = float(np.arccos(np.clip(X_WO[2, 2], -1.0, 1.0)))
    if tilt > KNOCKED_OVER_RAD:
        return f"the object was knocked over (tilted {np.rad2deg(tilt):.0f} deg)"
    return None


def scenario_refinement(scenario: Scenario, prior: Belief):
    """The scenario's adaptive grid (None if ``belief.refined_grid`` is ``off``), coarsening onto the prior's
    grid before a re-orientation."""
    refinement = refinement_from_config(scenario.belief)
    return None if refinement is None else replace(refinement, home=prior.grid)


def object_estimator(spec, refinement=None) -> StateEstimator:
    """The state estimator of the object ``spec``: its geometry, the adaptive grid ``refinement``, and its
    fitted transition models (``spec.motion``, from ``models/motion/NAME.yaml``; an object without them keeps
    the fixed ``BumpModel()``)."""
    return StateEstimator.for_object(object_geometry(spec), refinement=refinement,
                                     motion=motion_model_from(spec.motion))


def with_true_poses(step: EpisodeStep, before_after, contacts: list | None = None) -> EpisodeStep:
    """A decision step with the object's true planar pose before and after its action (x m, y m, theta rad;
    simulation only: NaN on a real robot) and the contacts the estimator was given for it
    (:func:`~wrt_drake.systems.episode_step.observation_contact_records`), what the bump model is fitted to."""
    if contacts is not None:
        step = step.with_changes(contacts=contacts)
    if before_after is None:
        return step
    before, after = before_after
    return step.with_changes(true_pose_before=[float(v) for v in before], true_pose_after=[float(v) for v in after])


def sample_true_pose(scenario: Scenario, belief: Belief) -> Scenario:
    """The scenario with its true pose drawn from the initial belief (seeded), unless it gives one."""
    if scenario.true_pose is not None:
        return scenario
    w = belief.sample(np.random.default_rng(scenario.seed))
    return scenario.with_changes(true_pose=PlanarPose.from_vector(w))


@dataclass
class EpisodeDiagram:
    """A closed-loop episode's diagram, built and initialised but not yet simulated."""

    runner: StationRunner
    scenario: Scenario            # with the true pose (drawn from the prior unless the scenario gave it)
    prior: Belief
    estimator: BeliefEstimatorSystem
    decision: DecisionProcedureSystem
    belief_visualizer: object = None       # BeliefMeshcatVisualizer, with a meshcat
    measured_robot_view: object = None     # MeasuredRobotView, with a meshcat and a station without SceneGraph

    @property
    def diagram(self):
        return self.runner.diagram


def add_meshcat_views(builder, station: Station, executor, estimator_system, decision_system, meshcat,
                      prior: Belief, geometry, scenario: Scenario) -> dict:
    """The belief visualiser (MAP ghost, belief cloud, last contacts, risk) wired to the estimator, the
    executor and the decision procedure; and, for a station without a scene graph (hardware), a view of the
    measured robot."""
    from wrt_drake.systems.belief_visualizer import BeliefMeshcatVisualizer

    views = {}
    vis = builder.AddNamedSystem("belief_visualizer", BeliefMeshcatVisualizer(
        meshcat, prior, geometry.mesh.vertices, geometry.mesh.faces))
    builder.Connect(estimator_system.GetOutputPort("belief"), vis.GetInputPort("belief"))
    builder.Connect(estimator_system.GetOutputPort("updated_through"), vis.GetInputPort("updated_through"))
    builder.Connect(estimator_system.GetOutputPort("X_WO_map"), vis.GetInputPort("X_WO_map"))
    builder.Connect(executor.GetOutputPort("result"), vis.GetInputPort("result"))
    builder.Connect(decision_system.GetOutputPort("log"), vis.GetInputPort("log"))
    views["belief_visualizer"] = vis
    station_system = station.diagram
    if not station.has_scene_graph:
        from wrt_drake.systems.measured_robot_view import add_measured_robot_view
        views["measured_robot_view"] = add_measured_robot_view(
            builder, scenario, station_system.GetOutputPort("arm.state_measured"),
            station_system.GetOutputPort("hand.state_measured"), meshcat)
    return views


def build_episode_diagram(scenario: Scenario, policy: str = "rrg-goal", target_success: float = 0.9,
                          meshcat=None, depth: int = 2, make_station=None) -> EpisodeDiagram:
    """The closed loop of ``policy`` (see the module docstring), ready to simulate; with a ``meshcat``, the robot
    and object (MeshcatVisualizer) and the belief (BeliefMeshcatVisualizer).

    ``make_station(scenario, object_spec) -> Station`` builds the station, given the scenario with its true
    pose drawn; by default the simulated station (a hardware scenario must give one, e.g.
    :func:`wrt_drake.hardware.interface.build_hardware_station` or a
    :class:`~wrt_drake.hardware.loopback.Loopback`'s ``station``)."""
    spec = load_scenario_object(scenario)
    prior = initial_belief(scenario.nominal_pose.as_vector(), scenario.belief.sigma(), scenario.belief.shape,
                           scenario.belief.num_sigma)
    estimator = object_estimator(spec, scenario_refinement(scenario, prior))
    scenario = sample_true_pose(scenario, prior)
    procedure = make_procedure(policy, spec, target_success, depth=depth, estimator=estimator, prior=prior,
                               scenario=scenario)
    parts = {}

    def controller(builder, station, executor):
        est = builder.AddNamedSystem("belief_estimator", BeliefEstimatorSystem(estimator, prior))
        dec = builder.AddNamedSystem("decision_procedure", DecisionProcedureSystem(procedure, prior))
        builder.Connect(executor.GetOutputPort("result"), est.GetInputPort("result"))
        builder.Connect(executor.GetOutputPort("result"), dec.GetInputPort("result"))
        builder.Connect(est.GetOutputPort("belief"), dec.GetInputPort("belief"))
        builder.Connect(est.GetOutputPort("updated_through"), dec.GetInputPort("updated_through"))
        if scenario.execution.motion_profile == FAST_MOTION:
            region = builder.AddNamedSystem("believed_region", BelievedRegion(
                object_geometry(spec).mesh.vertices, scenario.execution.free_motion_belief_mass, prior))
            builder.Connect(est.GetOutputPort("belief"), region.GetInputPort("belief"))
            builder.Connect(region.GetOutputPort("object_region"), executor.GetInputPort("object_region"))
        parts.update(estimator=est, decision=dec)
        if meshcat is not None:
            parts.update(add_meshcat_views(builder, station, executor, est, dec, meshcat, prior,
                                           object_geometry(spec), scenario))
        return dec

    station = None if make_station is None else make_station(scenario, spec)
    runner = StationRunner(scenario, station=station, object_spec=spec, meshcat=meshcat, controller=controller)
    view = parts.get("measured_robot_view")
    if runner.visualizer is None and view is not None:
        runner.visualizer = view.visualizer     # the robot's visualiser (to record a replay): the measured one
    return EpisodeDiagram(runner=runner, scenario=scenario, prior=prior, estimator=parts["estimator"],
                          decision=parts["decision"], belief_visualizer=parts.get("belief_visualizer"),
                          measured_robot_view=parts.get("measured_robot_view"))


#: An episode's simulated time is bounded by this many executor time-outs (``execution.timeout_s``, see
#: :func:`episode_time_limit_s`).
EPISODE_TIMEOUTS = 12
#: Statuses the episode runner ends an episode with (besides the executor's and the decision procedure's).
OBJECT_LOST = "object_lost"
TIME_LIMIT = "time_limit"


def episode_time_limit_s(scenario: Scenario) -> float:
    """The bound on an episode's simulated time (s): :data:`EPISODE_TIMEOUTS` executor time-outs. Every action
    ends within one time-out (or ends the episode as ``timeout``) and the procedures stop after at most ten
    actions, so an episode that passes this bound while waiting for the next request makes no progress: it
    ends as :data:`TIME_LIMIT`."""
    return EPISODE_TIMEOUTS * scenario.execution.timeout_s


class EpisodeWatch:
    """Observes a closed-loop episode at the observation points (see the module docstring).

    It waits for request 0, 1, ... of the decision procedure in turn, watches each to its end
    (:class:`~wrt_drake.systems.station_runner.WrtWatch`: the true poses before and after, the grasp judgement) and
    then, at the same observation point, looks for the next. Requests that began and ended between two
    observation points (WRTs found unreachable at once, one per decision period) are taken from the executor's
    completed results in order, so the watch never waits for a request that is already over. :meth:`observe`
    returns why the episode is over once the decision log says so, else None. ``moved``: request id -> the
    object's true planar pose before and after it ran; ``felt``: request id -> the contacts its observation
    gave the estimator (records); ``notes``: what happened besides the decisions;
    ``final_run``: the judged final grasp.
    """

    def __init__(self, runner: StationRunner, decision: DecisionProcedureSystem, time_limit_s: float):
        self.runner, self.decision = runner, decision
        self.decision_context = decision.GetMyMutableContextFromRoot(runner.context)
        self.time_limit_s = runner.context.get_time() + time_limit_s
        self.request_id = 0
        self.request = None
        self.watch: WrtWatch | None = None
        self.moved: dict[int, tuple] = {}
        self.felt: dict[int, list] = {}
        self.notes: list[str] = []
        self.final_run: WrtRun | None = None
        self._ended_here = False        # the watch ended the episode (and noted why)
        self._noted_end = False

    def log(self):
        return self.decision.log(self.decision_context)

    def observe(self) -> str | None:
        if self.watch is not None:
            run = self.watch.observe()
            if run is None:
                return None
            self.watch = None
            self._ran(run)
        if not self.log().done:
            self._await_request()
        now = self.runner.context.get_time()
        if self.watch is None and not self.log().done and now > self.time_limit_s:
            reason = (f"no request {self.request_id} from the decision procedure within the episode's time limit "
                      f"({self.time_limit_s:g} s of simulated time)")
            self.notes.append(reason)
            self._end(TIME_LIMIT, reason)
        log = self.log()
        if log.done and log.reason and not self._ended_here and not self._noted_end:
            self.notes.append(log.reason)       # the decision procedure ended it (it could make no progress)
            self._noted_end = True
        return f"episode over: {log.status}" if log.done else None

    def _await_request(self):
        request = self.log().request
        if request is None:
            return
        while self.request_id < request.request_id and not self.log().done:
            if not self._ran_unobserved(self.request_id):
                return
        if request.request_id == self.request_id and not self.log().done:
            self.request = request
            self.watch = WrtWatch(self.runner, request.request_id, request.lift)

    def _ran_unobserved(self, request_id: int) -> bool:
        """Account for request ``request_id``, which began and ended between two observation points, from the
        executor's completed result (False if there is none yet)."""
        runner = self.runner
        completed = runner.executor.memory(runner.executor_context).completed
        result = next((r for r in completed if r.request_id == request_id), None)
        if result is None:
            return False
        self.request = result.request
        self._ran(WrtWatch(runner, request_id, result.request.lift).observe())
        return True

    def _ran(self, run: WrtRun):
        """What a finished request means for the episode (it goes on unless this ends it)."""
        request, n = self.request, self.request.request_id
        self.moved[n] = (poses.planar_pose_from_matrix(run.X_WO_before), poses.planar_pose_from_matrix(run.X_WO_after))
        felt = observation_contact_records(run.observation)
        if felt is not None:
            self.felt[n] = felt
        outcome = episode_outcome(request, run)
        if outcome is None and run.status == UNREACHABLE:
            self.notes.append(f"step {n}: {run.message}; choosing again")
        elif outcome == GRASPED:
            self.final_run = run
            empty = None if run.sees_object else run.unseen_problem()
            if empty:
                self.notes.append(f"step {n}: {empty}")
                self._end(EMPTY_HAND, empty)
            else:
                self._end(GRASPED)
        elif outcome is not None:
            self.notes.append(f"step {n}: {run.message}")
            self._end(outcome, run.message)
        else:
            lost = object_lost(run.X_WO_after)
            if lost:
                self.notes.append(f"step {n} ({request.wrt.name}): {lost}; the episode cannot go on")
                self._end(OBJECT_LOST, lost)
                return
        self.request_id = n + 1

    def _end(self, status: str, reason: str = ""):
        self._ended_here = True
        self.decision.end_episode(self.decision_context, status, reason)


def run_episode(scenario: Scenario, policy: str = "rrg-goal", target_success: float = 0.9,
                meshcat=None, prepare=None, depth: int = 2, make_station=None) -> EpisodeResult:
    """Simulate one episode of ``policy`` (see the module docstring). ``prepare(runner)``, if given, is called
    once the diagram is built (e.g. to start a Meshcat recording or set a real-time rate); ``make_station`` as
    for :func:`build_episode_diagram`."""
    start = time.perf_counter()
    built = build_episode_diagram(scenario, policy, target_success=target_success, meshcat=meshcat, depth=depth,
                                  make_station=make_station)
    runner, scenario = built.runner, built.scenario
    if prepare is not None:
        prepare(runner)
    estimator_system = built.estimator
    true_initial = poses.planar_pose_from_matrix(runner.X_WO())
    watch = EpisodeWatch(runner, built.decision, episode_time_limit_s(scenario))
    if watch.observe() is None:      # at the start too: the first request may be there already
        runner.advance_until(watch.observe)
    log = watch.log()
    belief = estimator_system.memory(estimator_system.GetMyContextFromRoot(runner.context)).belief
    steps = [with_true_poses(step, watch.moved.get(step.step), watch.felt.get(step.step)) for step in log.steps]
    return EpisodeResult(policy=policy, status=log.status, steps=steps, final_run=watch.final_run,
                         true_pose_initial=true_initial,
                         true_pose_final=poses.planar_pose_from_matrix(runner.X_WO()), final_belief=belief,
                         wall_time_s=time.perf_counter() - start, notes=watch.notes)
