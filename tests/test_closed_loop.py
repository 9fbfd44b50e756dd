"""The closed loop in Drake: station, executor, belief estimator and decision procedure in one diagram."""

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.closed_loop import run_episode
from decision_stub import LogOnlyDecision

SEEDS = range(6)


def _scenario(obj, uncertainty, seed):
    return scenario_from_dict({"robot": "floating", "object": obj, "seed": seed,
                               "belief": {"uncertainty": uncertainty}})


@pytest.mark.slow
def test_rrg_goal_on_the_can_at_low_uncertainty_terminates_and_succeeds_on_most_seeds():
    episodes = [run_episode(_scenario("can", "low", seed), "rrg-goal", target_success=0.9) for seed in SEEDS]
    assert all(e.status == "grasped" for e in episodes)
    assert all(1 <= e.actions <= 10 for e in episodes)
    assert sum(e.success for e in episodes) >= 5, [(e.success, e.final_run.grasp_error) for e in episodes]


@pytest.mark.slow
def test_rrg_goal_probes_until_the_risk_is_below_the_threshold():
    episode = run_episode(_scenario("can", "high", 0), "rrg-goal", target_success=0.9)
    risks = [step.risk for step in episode.steps]
    assert episode.actions >= 2 and risks[0] > 0.5                  # the prior is far too uncertain to grasp
    assert risks[-1] < 0.1 and all(r >= 0.1 for r in risks[:-1])    # it stops as soon as rho < delta
    assert [step.final for step in episode.steps] == [False] * (episode.actions - 1) + [True]
    # The estimate found the can: the MAP pose is within the can's goal tolerance of the truth.
    assert np.hypot(*(episode.final_belief.map_pose() - episode.true_pose_final)[:2]) < 0.02
    # Every step records where the object really was around its action (what the bump model is fitted to):
    # the first starts where the episode did, and the last ends where it ended.
    steps = episode.steps
    assert all(np.all(np.isfinite(s.true_pose_before + s.true_pose_after)) for s in steps)
    assert np.allclose(steps[0].true_pose_before, episode.true_pose_initial, atol=5e-3)
    assert np.allclose(steps[-1].true_pose_after, episode.true_pose_final, atol=1e-9)


@pytest.mark.slow
def test_with_lift_held_grasp_the_goal_probe_that_holds_the_can_is_lifted_where_it_is():
    """The paper's "if the hand is not already grasping at the new w_hat(b)": the probe closed every finger
    on the can and its own risk under the updated belief is below 0.1, so it is lifted without letting go."""
    from dataclasses import replace

    # The inscribed goal set, with which this case was found (with the can's success map, seed 0's second
    # step regrasps instead; the mechanism does not depend on the goal set).
    scenario = scenario_from_dict({"robot": "floating", "object": "can", "seed": 0, "belief": {"uncertainty": "low"},
                                   "decision": {"lift_held_grasp": True, "goal_set": "inscribed"}})
    held = run_episode(scenario, "rrg-goal", target_success=0.9)
    again = run_episode(scenario.with_changes(decision=replace(scenario.decision, lift_held_grasp=False)),
                        "rrg-goal", target_success=0.9)
    assert held.success and held.actions == 2 and held.steps[-1].final and held.steps[-1].in_place
    assert held.steps[-1].risk < 0.1
    # Lifted where it stood: no retreat, approach and closing (about 6 s of simulated time when regrasped).
    assert not again.steps[-1].in_place and again.final_run.sim_time_s > 3.0
    assert held.final_run.sim_time_s < 1.5 and held.final_run.lifted
    assert np.allclose(held.steps[-1].map_pose, poses.planar_pose_from_matrix(
        poses.planar_pose_matrix(*held.steps[0].map_pose)), atol=1e-9)   # the grasp the first probe made


@pytest.mark.slow
def test_open_loop_executes_the_goal_grasp_once():
    episode = run_episode(_scenario("box", "low", 1), "open-loop")
    assert episode.actions == 1 and episode.steps[0].final and episode.status == "grasped"


@pytest.mark.slow
def test_the_true_pose_is_drawn_from_the_initial_belief_with_the_seed():
    a = run_episode(_scenario("cup", "low", 3), "open-loop")
    b = run_episode(_scenario("cup", "low", 3), "open-loop")
    c = run_episode(_scenario("cup", "low", 4), "open-loop")
    assert np.array_equal(a.true_pose_initial, b.true_pose_initial)
    assert not np.allclose(a.true_pose_initial, c.true_pose_initial)
    assert np.all(np.abs(a.true_pose_initial[:2]) < 0.04)           # within 4 sigma of the 1 cm prior


@pytest.mark.slow
def test_simulate_with_a_policy_reports_every_step(capsys):
    import json

    from wrt_drake.cli import main as cli_main

    code = cli_main(["simulate", "--object", "can", "--policy", "rrg-goal", "--uncertainty", "high",
                     "--seed", "0", "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == (0 if summary["success"] else 1)
    assert summary["policy"] == "rrg-goal" and summary["actions"] == len(summary["steps"]) >= 2
    for step in summary["steps"]:
        assert {"wrt", "risk", "map_pose", "final", "reason"} <= set(step)
    assert summary["steps"][-1]["final"] and summary["status"] == "grasped"


def test_an_object_knocked_over_or_off_the_table_is_named_and_a_standing_one_is_not():
    from wrt_drake.systems.closed_loop import object_lost

    standing = poses.planar_pose_matrix(0.05, -0.02, 1.0)
    assert object_lost(standing) is None
    fallen = standing.copy()
    fallen[2, 3] = -0.8
    assert "fell off the table" in object_lost(fallen)
    on_its_side = poses.transform(poses.rotation_x(np.pi / 2), np.array([0.0, 0.0, 0.03]))
    assert "knocked over" in object_lost(on_its_side)
    slightly_tilted = poses.transform(poses.rotation_x(np.deg2rad(20.0)), np.zeros(3))
    assert object_lost(slightly_tilted) is None
    assert object_lost(np.full((4, 4), np.nan)) is None          # a real robot does not know the pose


# ------------------------------------------------------------------------------ the end of an episode
class _Ramp:
    """A minimal diagram with events every 0.02 s (so the simulator takes steps between observation points)."""

    def __new__(cls):
        from pydrake.systems.framework import LeafSystem

        class Ramp(LeafSystem):
            def __init__(self):
                super().__init__()
                self.DeclareDiscreteState(1)
                self.DeclarePeriodicDiscreteUpdateEvent(0.02, 0.0, self._step)

            def _step(self, context, state):
                state.get_mutable_vector().SetAtIndex(0, context.get_discrete_state(0).GetAtIndex(0) + 1.0)
        return Ramp()


def test_the_observation_monitor_observes_every_step_s_and_ends_the_simulation_where_observe_says():
    from pydrake.systems.analysis import Simulator

    from wrt_drake.systems.station_runner import STEP_S, ObservationMonitor

    simulator = Simulator(_Ramp())
    steps, observed = [], []

    def observe():
        observed.append(simulator.get_context().get_time())
        return "enough" if len(observed) == 4 else None

    monitor = ObservationMonitor(observe, 0.0)
    simulator.set_monitor(lambda context: (steps.append(context.get_time()), monitor(context))[1])
    simulator.Initialize()
    statuses = []
    while not monitor.over:
        statuses.append(simulator.AdvanceTo(monitor.next_point_s))
    expected, t = [], 0.0
    for _ in range(4):
        t = t + STEP_S
        expected.append(t)
    assert observed == expected                        # at the points it was advanced to, and only there
    assert len(steps) > 2 * len(observed)               # the monitor was called at the steps between them too
    assert monitor.reason == "enough" and simulator.get_context().get_time() == expected[-1]
    assert statuses[-1].reason() == statuses[-1].ReturnReason.kReachedTerminationCondition
    assert statuses[-1].message() == "enough"
    assert all(s.reason() == s.ReturnReason.kReachedBoundaryTime for s in statuses[:-1])


class _Clock:
    def __init__(self):
        self.t = 0.0

    def get_time(self):
        return self.t


def test_an_episode_without_a_request_ends_at_its_time_limit_naming_it():
    from types import SimpleNamespace

    from wrt_drake.systems.closed_loop import TIME_LIMIT, EpisodeWatch, episode_time_limit_s

    scenario = scenario_from_dict({"execution": {"timeout_s": 2.0}})
    assert episode_time_limit_s(scenario) == 24.0        # twelve executor time-outs
    runner = SimpleNamespace(context=_Clock(), scenario=scenario)
    decision = LogOnlyDecision()
    watch = EpisodeWatch(runner, decision, episode_time_limit_s(scenario))
    for t in (0.0, 10.0, 24.0):                          # no request yet, but within the limit
        runner.context.t = t
        assert watch.observe() is None and not decision.log(None).done
    runner.context.t = 24.05
    assert watch.observe() == "episode over: time_limit"
    log = decision.log(None)
    assert log.done and log.status == TIME_LIMIT
    assert "no request 0 from the decision procedure within the episode's time limit (24 s" in log.reason


def test_the_decision_log_keeps_one_verdict():
    from wrt_drake.belief.grid import initial_belief
    from wrt_drake.systems.decision import DecisionProcedureSystem

    prior = initial_belief(np.zeros(3), np.array([0.01, 0.01, 0.1]), (5, 5, 5), 3.0)
    system = DecisionProcedureSystem(procedure=None, initial_belief=prior)
    context = system.CreateDefaultContext()
    system.end_episode(context, "object_lost", "the object was knocked over")
    system.end_episode(context, "object_lost")                      # the same verdict again changes nothing
    log = system.log(context)
    assert (log.done, log.status, log.reason) == (True, "object_lost", "the object was knocked over")
    with pytest.raises(RuntimeError, match="already ended as 'object_lost'; cannot end it as 'grasped'"):
        system.end_episode(context, "grasped")
