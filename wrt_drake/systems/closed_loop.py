"""The closed loop in one Drake diagram: station, WRT executor, belief estimator, decision procedure.

``run_episode(scenario, policy)`` builds the diagram, simulates from the initial belief until the
decision procedure's final grasp has been executed and judged, and returns an :class:`EpisodeResult` with
every step (the WRT chosen, the risk and MAP pose when it was chosen) and the outcome.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from wrt_drake import poses
from wrt_drake.belief.estimator import StateEstimator
from wrt_drake.belief.grid import Belief, initial_belief
from wrt_drake.belief.refinement import from_config as refinement_from_config
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.planning.procedures import POLICIES, OpenLoop, RrgGoal, RrgInfo, prepare_search
from wrt_drake.scenario import PlanarPose, Scenario
from wrt_drake.systems.belief_estimator import BeliefEstimatorSystem
from wrt_drake.systems.decision import DecisionProcedureSystem
from wrt_drake.systems.episode import STEP_S, StationRunner, WrtRun
from wrt_drake.systems.station import load_scenario_object
from wrt_drake.task.library import goal_set_region, goal_wrt


@dataclass
class EpisodeResult:
    """One episode: the policy's steps, the final grasp's judgement and the poses involved."""

    policy: str
    status: str
    steps: list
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
        return sum(1 for step in self.steps if step.get("outcome") != "unreachable")


def object_wrts(spec, geometry) -> list:
    """The object's WRT set (goal first, then information and re-orientation WRTs)."""
    try:
        from wrt_drake.task.wrt_library import wrt_set
    except ImportError:  # pragma: no cover - the library is optional for the goal-only procedures
        return [goal_wrt(spec)]
    return wrt_set(spec, geometry)


def goal_feasibility(scenario: Scenario, goal):
    """``feasible(w_hat)``: whether the arm can execute the goal WRT instantiated at ``w_hat`` (Drake IK from
    the start configuration; cached per millimetre and centiradian). None for the floating hand."""
    if scenario.robot != "wam":
        return None
    from wrt_drake.systems.kinematics import Unreachable
    from wrt_drake.systems.station import make_kinematics

    kinematics = make_kinematics(scenario)
    cache: dict = {}

    def feasible(w_hat) -> bool:
        key = tuple(np.round(np.asarray(w_hat, dtype=float) * [1000, 1000, 100]).astype(int))
        if key not in cache:
            try:
                kinematics.plan(goal.instantiate(poses.planar_pose_matrix(*w_hat)), kinematics.q_start)
                cache[key] = True
            except Unreachable:
                cache[key] = False
        return cache[key]

    return feasible


def make_procedure(policy: str, spec, target_success: float, depth: int = 2, estimator=None, prior=None,
                   scenario: Scenario | None = None):
    """The decision procedure called ``policy`` for the object ``spec``; the risk threshold is
    ``delta = 1 - target_success``. The RRG-Info procedures need the estimator (its geometry) and the prior
    (its grid and spread) to prepare their search, and the scenario (its robot) to judge reachability."""
    goal, region = goal_wrt(spec), goal_set_region(spec)
    delta = 1.0 - target_success
    lift_held = scenario is not None and scenario.decision.lift_held_grasp
    if policy == "open-loop":
        return OpenLoop(goal, region)
    if policy == "rrg-goal":
        return RrgGoal(goal, region, delta=delta, lift_held_grasp=lift_held)
    if policy in ("rrg-info", "rrg-info-entropy"):
        # Re-orientation WRTs make a goal WRT the arm cannot reach feasible: they are searched over only
        # when reachability is modelled (the WAM); the floating hand reaches every goal grasp.
        feasible = goal_feasibility(scenario, goal) if scenario is not None else None
        wrts = [w for w in object_wrts(spec, object_geometry(spec)) if feasible is not None or w.kind != "reorient"]
        leaf = "entropy" if policy == "rrg-info-entropy" else "risk"

        def prepared(grid, sigma):
            return prepare_search(wrts, estimator.observation_model.sdf, grid, sigma, region, leaf=leaf,
                                  feasible=feasible, com_O=estimator.com_O)

        search = prepared(prior.grid, np.sqrt(prior.variance()))
        refined = None
        refinement = estimator.refinement
        if refinement is not None and not refinement.on_lattice(prior.grid) and refinement.finer_than(prior.grid):
            # the adaptive grid's window; its prior spread for pruning is a third of its half extents (num_sigma = 3)
            refined = prepared(refinement.window(prior.grid.center), np.asarray(refinement.half_extent) / 3.0)
        return RrgInfo(search, delta=delta, depth=depth, refined_search=refined, lift_held_grasp=lift_held)
    raise ValueError(f"unknown policy {policy!r}; choose from {', '.join(POLICIES)}")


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


def with_true_poses(step: dict, before_after) -> dict:
    """A decision step with the object's true planar pose before and after its action (x m, y m, theta rad;
    simulation only: NaN on a real robot), what the bump model is fitted to."""
    if before_after is None:
        return dict(step)
    before, after = before_after
    return dict(step, true_pose_before=[float(v) for v in before], true_pose_after=[float(v) for v in after])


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


def add_meshcat_views(builder, station, executor, estimator_system, decision_system, meshcat, prior: Belief,
                      geometry, scenario: Scenario) -> dict:
    """The belief visualiser (MAP ghost, belief cloud, last contacts, risk) wired to the estimator, the
    executor and the decision procedure; and, for a station without a ``query_object`` port (hardware), a
    view of the measured robot."""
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
    station_system = getattr(station, "diagram", station)
    if not station_system.HasOutputPort("query_object"):
        from wrt_drake.systems.measured_robot_view import add_measured_robot_view
        views["measured_robot_view"] = add_measured_robot_view(
            builder, scenario, station_system.GetOutputPort("arm.state_measured"),
            station_system.GetOutputPort("hand.state_measured"), meshcat)
    return views


def build_episode_diagram(scenario: Scenario, policy: str = "rrg-goal", target_success: float = 0.9,
                          meshcat=None, depth: int = 2) -> EpisodeDiagram:
    """The closed loop of ``policy`` on the simulated station (see the module docstring), ready to simulate;
    with a ``meshcat``, the robot and object (MeshcatVisualizer) and the belief (BeliefMeshcatVisualizer)."""
    spec = load_scenario_object(scenario)
    prior = initial_belief(scenario.nominal_pose.as_vector(), scenario.belief.sigma(), scenario.belief.shape,
                           scenario.belief.num_sigma)
    estimator = StateEstimator.for_object(object_geometry(spec), refinement=scenario_refinement(scenario, prior))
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
        parts.update(estimator=est, decision=dec)
        if meshcat is not None:
            parts.update(add_meshcat_views(builder, station, executor, est, dec, meshcat, prior,
                                           object_geometry(spec), scenario))
        return dec

    runner = StationRunner(scenario, object_spec=spec, meshcat=meshcat, controller=controller)
    view = parts.get("measured_robot_view")
    if getattr(runner, "visualizer", None) is None and view is not None:
        runner.visualizer = view.visualizer     # the robot's visualiser (to record a replay): the measured one
    return EpisodeDiagram(runner=runner, scenario=scenario, prior=prior, estimator=parts["estimator"],
                          decision=parts["decision"], belief_visualizer=parts.get("belief_visualizer"),
                          measured_robot_view=parts.get("measured_robot_view"))


def run_episode(scenario: Scenario, policy: str = "rrg-goal", target_success: float = 0.9,
                meshcat=None, prepare=None, depth: int = 2) -> EpisodeResult:
    """Simulate one episode of ``policy`` (see the module docstring). ``prepare(runner)``, if given, is called
    once the diagram is built (e.g. to start a Meshcat recording or set a real-time rate)."""
    start = time.perf_counter()
    built = build_episode_diagram(scenario, policy, target_success=target_success, meshcat=meshcat, depth=depth)
    runner, scenario = built.runner, built.scenario
    if prepare is not None:
        prepare(runner)
    decision = built.decision
    decision_context = decision.GetMyMutableContextFromRoot(runner.context)
    estimator_system = built.estimator
    true_initial = poses.planar_pose_from_matrix(runner.X_WO())
    final_run, status, notes = None, "running", []
    moved: dict[int, tuple] = {}     # request id -> the object's true planar pose before and after it ran
    deadline = scenario.execution.timeout_s * 12
    for request_id in range(40):
        while True:  # wait for the decision procedure to issue this request (or to stop)
            log = decision.log(decision_context)
            if log.done or (log.request is not None and log.request.request_id == request_id):
                break
            if runner.context.get_time() > deadline:
                break
            runner.simulator.AdvanceTo(runner.context.get_time() + STEP_S)
        log = decision.log(decision_context)
        if log.done or log.request is None or log.request.request_id != request_id:
            status = log.status
            break
        run = runner.run_until_done(request_id, lift=log.request.lift)
        moved[request_id] = (poses.planar_pose_from_matrix(run.X_WO_before),
                             poses.planar_pose_from_matrix(run.X_WO_after))
        if run.status == "unreachable" and not log.request.lift:
            notes.append(f"step {request_id}: {run.message}; choosing again")
            continue
        if run.status != "done":
            status = run.status
            notes.append(f"step {request_id}: {run.message}")
            break
        if log.request.lift:
            final_run, status = run, "grasped"
            break
        lost = object_lost(run.X_WO_after)
        if lost:
            status = "object_lost"
            notes.append(f"step {request_id} ({log.request.wrt.name}): {lost}; the episode cannot go on")
            break
    log = decision.log(decision_context)
    belief = estimator_system.memory(estimator_system.GetMyContextFromRoot(runner.context)).belief
    steps = [with_true_poses(step, moved.get(step["step"])) for step in log.steps]
    return EpisodeResult(policy=policy, status=status, steps=steps, final_run=final_run,
                         true_pose_initial=true_initial,
                         true_pose_final=poses.planar_pose_from_matrix(runner.X_WO()), final_belief=belief,
                         wall_time_s=time.perf_counter() - start, notes=notes)
