"""The simulated Barrett station: MultibodyPlant(robot + table + object) + SceneGraph + drivers + tactile.

``build_station(scenario)`` returns a :class:`SimulatedStation` (a
:class:`~wrt_drake.systems.station_interface.Station`) whose diagram exports the port contract that the hardware
interface copies (a controller never knows which one it is wired to):

==========================  =====  ==========================================================================
port                        dir    meaning
==========================  =====  ==========================================================================
``arm.position``            in     commanded arm joints (WAM: 7 joint angles; floating: x, y, z, yaw, pitch, roll)
``hand.position``           in     commanded ``[spread, f1_inner, f2_inner, f3_inner]`` (rad)
``arm.state_measured``      out    measured arm ``[q; v]``
``hand.state_measured``     out    measured hand ``[q; v]``, joints in :data:`hand_layout.JOINT_NAMES` order
``tactile``                 out    :class:`~wrt_drake.task.observation.TactileFrame`
``object.pose``             out    sim only (cheat): the object's true pose ``X_WO`` (RigidTransform)
``contact_results``         out    sim only (cheat): the plant's ContactResults
``query_object``            out    SceneGraph's query object (for visualisers)
==========================  =====  ==========================================================================

The robot is position controlled by the plant's own PD actuators (implicit in the SAP solver: stable and
fast); gravity is off for the robot, which stands for the real arm's gravity compensation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue, List, Value
from pydrake.geometry import (AddContactMaterial, Box, CollisionFilterDeclaration, GeometrySet, ProximityProperties,
                              SceneGraph)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (AddMultibodyPlant, CoulombFriction, MultibodyPlant,
                                     MultibodyPlantConfig)
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import MatrixGain, StateInterpolatorWithDiscreteDerivative

from wrt_drake import poses
from wrt_drake.contact_properties import HUNT_CROSSLEY_DISSIPATION_S_PER_M, POINT_CONTACT_STIFFNESS_N_PER_M
from wrt_drake.objects.geometry import ObjectGeometry, object_geometry
from wrt_drake.objects.sdformat import object_sdf
from wrt_drake.objects.spec import ObjectSpec, load_object
from wrt_drake.robot import barrett, hand_layout
from wrt_drake.scenario import Scenario
from wrt_drake.systems.kinematics import X_EH_GANTRY, ArmKinematics, GantryKinematics
from wrt_drake.systems.tactile import NoiseModel, SensorSite, TactileSensorSystem

TABLE_SIZE = (1.2, 1.2, 0.05)
TABLE_CENTRE_XY = (0.05, 0.0)
START_HEIGHT = 0.40


@dataclass
class SimulatedStation:
    """A built simulated station diagram and the handles a runner needs (implements
    :class:`~wrt_drake.systems.station_interface.Station`; the true poses come from its plant)."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    scenario: Scenario
    object_spec: ObjectSpec
    object_geometry: ObjectGeometry
    arm_instance: object
    hand_instance: object
    object_body: object
    kinematics: ArmKinematics
    tactile: TactileSensorSystem
    arm_interpolator: StateInterpolatorWithDiscreteDerivative
    hand_interpolator: StateInterpolatorWithDiscreteDerivative
    hand_targets: HandCommandToTargets

    def initialize(self, station_context, hand_command=(0.0, 0.0, 0.0, 0.0)):
        """Start the drivers at rest at the robot's initial configuration (no derivative kick)."""
        self.arm_interpolator.set_initial_position(
            self.diagram.GetMutableSubsystemContext(self.arm_interpolator, station_context),
            self.kinematics.q_start)
        targets = self.hand_targets.targets_for(np.asarray(hand_command, dtype=float))
        self.hand_interpolator.set_initial_position(
            self.diagram.GetMutableSubsystemContext(self.hand_interpolator, station_context), targets)

    def goal_wrt(self):
        """The object's goal WRT ``tau*`` for the scenario's robot."""
        from wrt_drake.task.object_goal import goal_wrt
        return goal_wrt(self.object_spec, self.scenario.robot)

    @property
    def X_WO_nominal(self) -> np.ndarray:
        return poses.planar_pose_matrix(*self.scenario.nominal_pose.as_vector())

    def X_WO(self, root_context) -> np.ndarray:
        """The object's true pose (its body's pose in the plant) at ``root_context``."""
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        return self.plant.EvalBodyPoseInWorld(plant_context, self.object_body).GetAsMatrix4()

    def X_WH(self, root_context) -> np.ndarray:
        """The palm's true pose at ``root_context``."""
        palm = self.plant.GetBodyByName(barrett.HAND_PALM_BODY, self.hand_instance)
        return self.plant.EvalBodyPoseInWorld(self.plant.GetMyContextFromRoot(root_context), palm).GetAsMatrix4()

    @property
    def has_scene_graph(self) -> bool:
        return True

    def wrap_simulator(self, simulator):
        """The robot is in the diagram: Drake's Simulator advances everything."""
        return simulator


def load_scenario_object(scenario: Scenario) -> ObjectSpec:
    """The object a scenario names (``object_file`` wins over ``object``)."""
    return load_object(scenario.object_file if scenario.object_file is not None else scenario.object)


class HandCommandToTargets(LeafSystem):
    """``[spread, f1, f2, f3]`` -> eight joint targets in the plant's actuator order (spread mirrored,
    fingertip coupled as ``tip = inner / 3``), like the BarrettHand's own controller.

    The targets depend on the command alone, so the output is recomputed only when the command is (once
    per control tick, when the executor's state changes), not at every plant step."""

    def __init__(self, actuator_joint_names: list[str]):
        super().__init__()
        order = [hand_layout.JOINT_NAMES.index(name) for name in actuator_joint_names]
        self._order = np.array(order)
        command = self.DeclareVectorInputPort("command", hand_layout.COMMAND_SIZE)
        self.DeclareVectorOutputPort("targets", len(order), self._calc,
                                     prerequisites_of_calc={self.input_port_ticket(command.get_index())})

    def targets_for(self, command: np.ndarray) -> np.ndarray:
        return np.asarray(hand_layout.expand_command(command))[self._order]

    def _calc(self, context, output):
        output.SetFromVector(self.targets_for(self.get_input_port(0).Eval(context)))


class BodyPoseSelector(LeafSystem):
    """Picks one body's pose out of the plant's ``body_poses`` output."""

    def __init__(self, body_index: int):
        super().__init__()
        self._index = int(body_index)
        self.DeclareAbstractInputPort("body_poses", Value[List[RigidTransform]]())
        self.DeclareAbstractOutputPort("pose", lambda: AbstractValue.Make(RigidTransform()), self._calc)

    def _calc(self, context, output):
        output.set_value(self.get_input_port(0).Eval(context)[self._index])


def _add_table(plant: MultibodyPlant, friction: float):
    X_WT = RigidTransform([TABLE_CENTRE_XY[0], TABLE_CENTRE_XY[1], -TABLE_SIZE[2] / 2])
    shape = Box(*TABLE_SIZE)
    body = plant.world_body()
    properties = ProximityProperties()
    AddContactMaterial(dissipation=HUNT_CROSSLEY_DISSIPATION_S_PER_M,
                       point_stiffness=POINT_CONTACT_STIFFNESS_N_PER_M,
                       friction=CoulombFriction(friction, friction), properties=properties)
    plant.RegisterCollisionGeometry(body, X_WT, shape, "table", properties)
    plant.RegisterVisualGeometry(body, X_WT, shape, "table_visual", np.array([0.55, 0.42, 0.3, 1.0]))


def _set_gains(plant: MultibodyPlant, instance, gains: dict[str, tuple[float, float]]):
    # GetJointActuatorIndices(instance) is empty before Finalize(), so walk every actuator.
    for i in range(plant.num_actuators()):
        actuator = plant.get_mutable_joint_actuator(JointActuatorIndex(i))
        if actuator.model_instance() != instance:
            continue
        kp, kd = gains[actuator.joint().name()]
        actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))


def _filter_robot_self_collisions(plant: MultibodyPlant, scene_graph: SceneGraph, instances):
    """The robot never collides with itself (the arm's planner keeps the hand off the arm); only contacts
    with the object and the table are simulated and sensed."""
    geometries = []
    for instance in instances:
        for body_index in plant.GetBodyIndices(instance):
            geometries += plant.GetCollisionGeometriesForBody(plant.get_body(body_index))
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(GeometrySet(geometries)))


def _actuated_joint_names(plant: MultibodyPlant, instance) -> list[str]:
    return [plant.get_joint_actuator(i).joint().name() for i in plant.GetJointActuatorIndices(instance)]


def _state_permutation(plant: MultibodyPlant, instance, names: list[str]) -> np.ndarray:
    """Matrix taking the instance's state ``[q; v]`` to ``[q; v]`` with joints in ``names`` order."""
    nq = plant.num_positions(instance)
    P = np.zeros((2 * len(names), 2 * nq))
    q_start = min(plant.GetJointByName(n, instance).position_start() for n in names)
    v_start = min(plant.GetJointByName(n, instance).velocity_start() for n in names)
    for row, name in enumerate(names):
        joint = plant.GetJointByName(name, instance)
        P[row, joint.position_start() - q_start] = 1.0
        P[len(names) + row, nq + joint.velocity_start() - v_start] = 1.0
    return P


#: The start pose is this far back from the nominal pose toward the robot's side of the table (-x).
START_SETBACK = 0.30


def start_hand_pose(scenario: Scenario) -> np.ndarray:
    """The common start configuration's hand pose: palm down, ``START_HEIGHT`` above the table and
    ``START_SETBACK`` back from the nominal pose toward -x, the robot's side of the table (for both robots,
    so both variants sweep the same transit; whatever the WAM's mount)."""
    x, y, _ = scenario.nominal_pose.as_vector()
    x = x - START_SETBACK
    return poses.transform(poses.rotation_rpy(np.pi, 0.0, 0.0), np.array([x, y, START_HEIGHT]))


def make_kinematics(scenario: Scenario, object_spec: ObjectSpec | None = None) -> ArmKinematics:
    """The arm kinematics for the scenario's robot variant, with its start configuration. For the WAM with
    an ``object_spec``, transits are kept clear of the table and that object
    (:class:`~wrt_drake.systems.transit.TransitPlanner`)."""
    if scenario.robot == "floating":
        return GantryKinematics(q_start=GantryKinematics.from_hand_pose(start_hand_pose(scenario)),
                                position_limit=barrett.GANTRY_PRISMATIC_LIMIT,
                                angle_limit=barrett.GANTRY_REVOLUTE_LIMIT)
    from wrt_drake.systems.wam_kinematics import WamKinematics
    kinematics = WamKinematics(X_WB=poses.transform(p=np.asarray(scenario.wam_base)),
                               X_WH_start=start_hand_pose(scenario))
    if object_spec is not None:
        from wrt_drake.systems.transit import TransitPlanner
        kinematics.transit_planner = TransitPlanner(kinematics, object_spec)
    return kinematics


def _sensor_sites(plant: MultibodyPlant, scene_graph: SceneGraph, hand_instance) -> list[SensorSite]:
    inspector = scene_graph.model_inspector()
    sites = []
    for sensor in barrett.SENSORS:
        body = plant.GetBodyByName(sensor.body, hand_instance)
        wanted = set(sensor.geometry)
        ids = [g for g in plant.GetCollisionGeometriesForBody(body)
               if inspector.GetName(g).split("::")[-1] in wanted]
        if len(ids) != len(wanted):
            raise RuntimeError(f"hand model is missing collision geometry for sensor {sensor.name}: "
                               f"expected {sorted(wanted)} on body {sensor.body}")
        sites.append(SensorSite(name=sensor.name, kind=sensor.kind,
                                finger=None if sensor.finger is None else f"f{sensor.finger}",
                                body_index=int(body.index()), geometry_ids=frozenset(ids),
                                p_BC=np.asarray(sensor.p_BC, dtype=float), n_B=np.asarray(sensor.n_B, dtype=float)))
    return sites


def add_robot(plant: MultibodyPlant, scenario: Scenario) -> tuple[Parser, object, object, list[str]]:
    """Add the scenario's robot to ``plant``: the hand welded to the gantry's end (``X_EH_GANTRY``) or to the
    WAM's flange, the WAM's base at ``scenario.wam_base``. Returns the parser (with the models' package
    registered), the arm and hand model instances, and the arm joint names in ``arm.state_measured`` order."""
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(barrett.model_path("package.xml")))
    hand = parser.AddModels(str(barrett.model_path("bhand.sdf")))[0]
    if scenario.robot == "floating":
        arm = parser.AddModels(str(barrett.model_path("hand_gantry.sdf")))[0]
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("gantry_root", arm))
        plant.WeldFrames(plant.GetFrameByName("gantry_end", arm), plant.GetFrameByName(barrett.HAND_PALM_BODY, hand),
                         RigidTransform(X_EH_GANTRY))
        return parser, arm, hand, list(barrett.GANTRY_JOINT_NAMES)
    arm = parser.AddModels(str(barrett.model_path("wam7.sdf")))[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("wam_base", arm),
                     RigidTransform(np.asarray(scenario.wam_base, dtype=float)))
    plant.WeldFrames(plant.GetFrameByName("wam_hand_mount", arm), plant.GetFrameByName(barrett.HAND_PALM_BODY, hand))
    return parser, arm, hand, list(barrett.WAM_JOINT_NAMES)


def build_station(scenario: Scenario, object_spec: ObjectSpec | None = None) -> SimulatedStation:
    """Build the simulated station for ``scenario`` (see the module docstring for its ports)."""
    spec = object_spec or load_scenario_object(scenario)
    geometry = object_geometry(spec)
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=scenario.plant.time_step, contact_model=scenario.plant.contact_model,
                                  discrete_contact_approximation=scenario.plant.discrete_contact_approximation)
    plant, scene_graph = AddMultibodyPlant(config, builder)
    parser, arm, hand, arm_joints = add_robot(plant, scenario)
    arm_gains = barrett.GANTRY_PD_GAINS if scenario.robot == "floating" else barrett.WAM_PD_GAINS
    object_instance = parser.AddModelsFromString(object_sdf(spec, geometry), "sdf")[0]
    object_body = plant.GetBodyByName("object", object_instance)
    _add_table(plant, spec.friction)
    for instance in (arm, hand):
        plant.set_gravity_enabled(instance, False)
    _set_gains(plant, arm, arm_gains)
    _set_gains(plant, hand, barrett.HAND_PD_GAINS)
    plant.Finalize()
    _filter_robot_self_collisions(plant, scene_graph, [arm, hand])

    kinematics = make_kinematics(scenario, spec)
    X_WO_true = poses.planar_pose_matrix(*scenario.true_planar_pose())
    plant.SetDefaultFloatingBaseBodyPose(object_body, RigidTransform(X_WO_true))
    for name, q in zip(arm_joints, kinematics.q_start):
        plant.GetJointByName(name, arm).set_default_positions([q])

    # Arm: position command -> desired state (with a discrete derivative) -> the plant's PD actuators.
    arm_actuated = _actuated_joint_names(plant, arm)
    if arm_actuated != arm_joints:
        raise RuntimeError(f"arm actuator order {arm_actuated} differs from the joint order {arm_joints}")
    n_arm = len(arm_joints)
    arm_interp = builder.AddNamedSystem("arm.interpolator", StateInterpolatorWithDiscreteDerivative(
        n_arm, scenario.plant.time_step, suppress_initial_transient=True))
    builder.Connect(arm_interp.get_output_port(), plant.get_desired_state_input_port(arm))
    arm_state = builder.AddNamedSystem("arm.state_selector", MatrixGain(_state_permutation(plant, arm, arm_joints)))
    builder.Connect(plant.get_state_output_port(arm), arm_state.get_input_port())

    hand_actuated = _actuated_joint_names(plant, hand)
    hand_targets = builder.AddNamedSystem("hand.controller", HandCommandToTargets(hand_actuated))
    hand_interp = builder.AddNamedSystem("hand.interpolator", StateInterpolatorWithDiscreteDerivative(
        len(hand_actuated), scenario.plant.time_step, suppress_initial_transient=True))
    builder.Connect(hand_targets.get_output_port(), hand_interp.get_input_port())
    builder.Connect(hand_interp.get_output_port(), plant.get_desired_state_input_port(hand))
    hand_state = builder.AddNamedSystem("hand.state_selector", MatrixGain(
        _state_permutation(plant, hand, list(hand_layout.JOINT_NAMES))))
    builder.Connect(plant.get_state_output_port(hand), hand_state.get_input_port())

    sensors = scenario.sensors
    noise = NoiseModel(location_sigma=sensors.fingertip_location_sigma_m,
                       normal_sigma=np.deg2rad(sensors.fingertip_normal_sigma_deg),
                       fingertip_threshold=sensors.fingertip_threshold_n, pad_threshold=sensors.pad_threshold_n,
                       seed=scenario.seed, period=scenario.plant.time_step)
    tactile = builder.AddNamedSystem("tactile", TactileSensorSystem(_sensor_sites(plant, scene_graph, hand), noise))
    builder.Connect(plant.get_contact_results_output_port(), tactile.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_poses_output_port(), tactile.GetInputPort("body_poses"))
    object_pose = builder.AddNamedSystem("object.pose_selector", BodyPoseSelector(object_body.index()))
    builder.Connect(plant.get_body_poses_output_port(), object_pose.get_input_port())

    builder.ExportInput(arm_interp.get_input_port(), "arm.position")
    builder.ExportInput(hand_targets.get_input_port(), "hand.position")
    builder.ExportOutput(arm_state.get_output_port(), "arm.state_measured")
    builder.ExportOutput(hand_state.get_output_port(), "hand.state_measured")
    builder.ExportOutput(tactile.GetOutputPort("tactile"), "tactile")
    builder.ExportOutput(object_pose.get_output_port(), "object.pose")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    diagram = builder.Build()
    diagram.set_name(f"station({scenario.robot}, {spec.name})")
    return SimulatedStation(diagram=diagram, plant=plant, scene_graph=scene_graph, scenario=scenario,
                            object_spec=spec, object_geometry=geometry, arm_instance=arm, hand_instance=hand,
                            object_body=object_body, kinematics=kinematics, tactile=tactile,
                            arm_interpolator=arm_interp, hand_interpolator=hand_interp, hand_targets=hand_targets)
