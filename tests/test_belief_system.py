"""The BeliefEstimator LeafSystem: updates once per completed action, outputs the belief and its MAP pose."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from wrt_drake import poses
from wrt_drake.belief.estimator import StateEstimator
from wrt_drake.belief.grid import Belief, PoseGrid
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.systems.belief_estimator import SUMMARY_SIZE, BeliefEstimatorSystem
from wrt_drake.systems.executor import ActionRequest, ExecutionResult
from wrt_drake.task.geometric_execution import GeometricExecutor
from wrt_drake.task.object_goal import goal_wrt

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("belief_system")]


@pytest.fixture(scope="module")
def setting():
    spec = load_object("tea_box")
    estimator = StateEstimator.for_object(object_geometry(spec))
    sigma = (0.015, 0.015, 0.1)
    grid = PoseGrid.around((0.0, 0.0, 0.0), sigma, shape=(21, 21, 15))
    start = poses.transform(poses.rotation_rpy(np.pi, 0.0, 0.0), np.array([-0.3, 0.0, 0.4]))
    executor = GeometricExecutor(estimator.observation_model.sdf, start)
    wrt = goal_wrt(spec)
    observation = executor.execute(wrt, np.eye(4), (0.006, -0.004, 0.05))
    request = ActionRequest(request_id=0, wrt=wrt, X_WO=np.eye(4))
    return estimator, Belief.gaussian(grid, sigma), observation, request


def test_the_system_folds_each_new_result_in_once(setting):
    estimator, prior, observation, request = setting
    system = BeliefEstimatorSystem(estimator, prior)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    port = system.GetInputPort("result")
    port.FixValue(context, AbstractValue.Make(None))
    simulator.AdvanceTo(0.1)
    assert np.array_equal(system.memory(context).belief.p, prior.p)

    result = ExecutionResult(request_id=0, status="done", observation=observation, request=request)
    port.FixValue(context, AbstractValue.Make(result))
    simulator.AdvanceTo(0.2)
    memory = system.memory(context)
    expected, _ = estimator.update(prior, observation)
    assert memory.last_result_id == 0 and len(memory.history) == 1
    assert memory.belief.p == pytest.approx(expected.p, abs=1e-12)

    simulator.AdvanceTo(0.5)                                   # same result: no second update
    assert len(system.memory(context).history) == 1

    port.FixValue(context, AbstractValue.Make(ExecutionResult(request_id=1, status="done",
                                                              observation=observation, request=request)))
    simulator.AdvanceTo(0.6)
    twice, _ = estimator.update(expected, observation)
    assert system.memory(context).belief.p == pytest.approx(twice.p, abs=1e-12)

    X_WO_map = system.GetOutputPort("X_WO_map").Eval(context).GetAsMatrix4()
    assert X_WO_map == pytest.approx(twice.X_WO_map())
    summary = system.GetOutputPort("summary").Eval(context)
    assert len(summary) == SUMMARY_SIZE
    assert summary[:3] == pytest.approx(twice.map_pose())
    assert summary[9] == pytest.approx(twice.entropy())
    assert system.GetOutputPort("belief").Eval(context).p == pytest.approx(twice.p)


def test_an_unreachable_result_leaves_the_belief_and_is_logged(setting):
    estimator, prior, _, request = setting
    system = BeliefEstimatorSystem(estimator, prior)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.GetInputPort("result").FixValue(context, AbstractValue.Make(
        ExecutionResult(request_id=3, status="unreachable", observation=None, request=request)))
    simulator.AdvanceTo(0.1)
    memory = system.memory(context)
    assert np.array_equal(memory.belief.p, prior.p)
    assert "unreachable" in memory.history[-1].warnings[0]
