"""No silent stall (issue 15 item 7): an episode that cannot make progress says so and ends, in bounded time.

* A procedure that chooses again a WRT the arm just found unreachable from the same belief (RRG-Goal has only its
  goal WRT) ends the episode as ``unreachable`` with the reason, instead of re-issuing it every decision period.
* The episode watch accounts for requests that began and ended between two of its observation points, instead
  of waiting for one that is already over until the episode's time limit.
* The WAM hardware dry-run of ``diagrams/hardware_wam.yaml`` runs to its end (slow).
"""

import os
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from wrt_drake.belief.grid import initial_belief
from wrt_drake.planning.procedures import Decision
from wrt_drake.scenario import scenario_from_dict
from wrt_drake.systems.decision import DecisionProcedureSystem
from wrt_drake.systems.episode_step import UNREACHABLE
from wrt_drake.systems.executor import ActionRequest, ExecutionResult
from decision_stub import LogOnlyDecision

GOAL = SimpleNamespace(name="goal", kind="goal")
PROBE = SimpleNamespace(name="side_touch", kind="info")


class Scripted:
    """A decision procedure that returns the decisions it is given, in turn (the last one from then on), and
    records the ``exclude`` sets it was asked with."""

    def __init__(self, *wrts, final=False):
        self.wrts, self.final, self.excludes = list(wrts), final, []

    def decide(self, belief, actions_taken, exclude=frozenset(), held_at=None):
        self.excludes.append(set(exclude))
        wrt = self.wrts.pop(0) if len(self.wrts) > 1 else self.wrts[0]
        return Decision(wrt, np.array([0.01, -0.02, 0.1]), final=self.final, risk=0.5, reason="scripted")


def _decision_system(procedure):
    """The decision system alone in a Simulator, its inputs fixed (the belief: a prior; no result yet)."""
    from pydrake.systems.analysis import Simulator

    prior = initial_belief(np.zeros(3), np.array([0.01, 0.01, 0.1]), (5, 5, 5), 3.0)
    system = DecisionProcedureSystem(procedure, prior)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.GetInputPort("belief").FixValue(context, prior)
    system.GetInputPort("updated_through").FixValue(context, np.array([-1.0]))
    system.GetInputPort("result").FixValue(context, None)
    simulator.Initialize()
    return system, SimpleNamespace(simulator=simulator, context=context)


def _update(system, sim):
    """Simulate one more decision period (the system's periodic update happens once)."""
    sim.simulator.AdvanceTo(sim.context.get_time() + 0.02)


def _unreachable(request_id, wrt, lift=False):
    request = ActionRequest(request_id=request_id, wrt=wrt, X_WO=np.eye(4), lift=lift)
    return ExecutionResult(request_id=request_id, status=UNREACHABLE, observation=None, request=request,
                           message=f"WRT {wrt.name!r} is unreachable: waypoint 0 is out of reach")


def test_choosing_again_a_wrt_found_unreachable_from_the_same_belief_ends_the_episode_saying_why():
    procedure = Scripted(GOAL)                       # RRG-Goal: the goal WRT, whatever is excluded
    system, sim = _decision_system(procedure)
    _update(system, sim)
    assert system.log(sim.context).request.request_id == 0
    system.GetInputPort("result").FixValue(sim.context, _unreachable(0, GOAL))
    _update(system, sim)
    log = system.log(sim.context)
    assert log.done and log.status == "unreachable"
    assert log.request.request_id == 0               # nothing more was issued
    assert [step.outcome for step in log.steps] == [UNREACHABLE]
    assert procedure.excludes[-1] == {"goal"}
    assert "chose 'goal' again at the MAP pose x=+0.010 m, y=-0.020 m, theta=+5.7 deg" in log.reason
    assert "waypoint 0 is out of reach" in log.reason and "cannot make progress" in log.reason
    _update(system, sim)                         # and it stays over
    assert system.log(sim.context).request.request_id == 0 and len(system.log(sim.context).steps) == 1


def test_a_procedure_that_moves_on_to_another_wrt_is_not_stopped():
    procedure = Scripted(GOAL, PROBE)                # skips the unreachable WRT, as RRG-Info does
    system, sim = _decision_system(procedure)
    _update(system, sim)
    system.GetInputPort("result").FixValue(sim.context, _unreachable(0, GOAL))
    _update(system, sim)
    log = system.log(sim.context)
    assert not log.done and log.request.request_id == 1 and log.request.wrt is PROBE


def test_a_final_grasp_found_unreachable_still_ends_the_episode_with_the_executors_status():
    system, sim = _decision_system(Scripted(GOAL, final=True))
    _update(system, sim)
    system.GetInputPort("result").FixValue(sim.context, _unreachable(0, GOAL, lift=True))
    _update(system, sim)
    log = system.log(sim.context)
    assert log.done and log.status == "unreachable" and log.reason == ""
    assert log.steps[-1].outcome.endswith("out of reach")


# ---------------------------------------------------------------------------------------- the watch
class _Log(SimpleNamespace):
    pass


class _Executor:
    def __init__(self, completed):
        self.completed = completed

    def memory(self, context):
        return SimpleNamespace(completed=tuple(self.completed), phase="done", handled_id=len(self.completed) - 1)


def test_the_watch_accounts_for_requests_that_ended_between_two_observation_points():
    from wrt_drake.systems.closed_loop import EpisodeWatch

    scenario = scenario_from_dict({"execution": {"timeout_s": 2.0}})
    clock = SimpleNamespace(t=0.05)
    clock.get_time = lambda: clock.t
    completed = [_unreachable(k, wrt) for k, wrt in enumerate((GOAL, PROBE, GOAL))]
    current = ActionRequest(request_id=3, wrt=PROBE, X_WO=np.eye(4))
    runner = SimpleNamespace(context=clock, scenario=scenario, executor=_Executor(completed), executor_context=None,
                             X_WO=lambda: np.eye(4), X_WH=lambda: np.eye(4))
    log = _Log(done=False, status="running", reason="", request=current)
    watch = EpisodeWatch(runner, LogOnlyDecision(log), time_limit_s=24.0)
    assert watch.observe() is None
    assert watch.request_id == 3 and watch.watch is not None and watch.watch.request_id == 3
    assert [note.split(":")[0] for note in watch.notes] == ["step 0", "step 1", "step 2"]
    assert all(note.endswith("choosing again") for note in watch.notes)
    assert sorted(watch.moved) == [0, 1, 2]


def test_an_episode_the_decision_procedure_ends_has_its_reason_among_the_notes():
    from wrt_drake.systems.closed_loop import EpisodeWatch

    scenario = scenario_from_dict({})
    clock = SimpleNamespace(get_time=lambda: 1.0)
    runner = SimpleNamespace(context=clock, scenario=scenario, executor=_Executor([]), executor_context=None)
    log = _Log(done=True, status="unreachable", reason="no WRT it can choose is reachable", request=None)
    watch = EpisodeWatch(runner, LogOnlyDecision(log), time_limit_s=24.0)
    assert watch.observe() == "episode over: unreachable"
    assert watch.observe() == "episode over: unreachable"
    assert watch.notes == ["no WRT it can choose is reachable"]


# ------------------------------------------------------------------------------ the WAM dry-run (slow)
#: Wall-clock bound on the WAM dry-run (s): it ends in about 1.5 min on a 2-core machine; it used not to end.
DRY_RUN_WALL_LIMIT_S = 900


@pytest.mark.slow
def test_the_wam_hardware_dry_run_runs_to_its_end_and_says_how_it_ended():
    command = [sys.executable, "-c", "import sys; from wrt_drake.cli import main; sys.exit(main(sys.argv[1:]))",
               "run", "--scenario", "diagrams/hardware_wam.yaml", "--dry-run", "--print-period", "5"]
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    try:
        done = subprocess.run(command, cwd=root, capture_output=True, text=True, timeout=DRY_RUN_WALL_LIMIT_S)
    except subprocess.TimeoutExpired as stalled:
        out = stalled.stdout.decode() if isinstance(stalled.stdout, bytes) else (stalled.stdout or "")
        pytest.fail(f"the WAM dry-run had not ended after {DRY_RUN_WALL_LIMIT_S} s; its last lines:\n"
                    + "\n".join(out.splitlines()[-5:]))
    lines = done.stdout.splitlines()
    assert done.returncode in (0, 1), done.stdout + done.stderr
    assert "Traceback" not in done.stderr
    assert lines[0].startswith("dry run: nothing is sent on udpm://")
    assert any(line.startswith("commands that would have been sent: WAM_COMMAND ") for line in lines)
    last = lines[-1]
    assert last.startswith("episode ended: "), lines[-5:]
    verdict = next(line for line in lines if line.startswith(("SUCCESS:", "FAILURE:")))
    status, rest = last[len("episode ended: "):].split(" after ", 1)
    if done.returncode == 0:
        assert verdict.startswith("SUCCESS:") and status == "grasped" and "failed" not in rest, last
    else:
        # a failure says why in the last line: the judge's reason for a grasp, else the episode's last note
        assert verdict.startswith("FAILURE:") and status != "running", last
        why = rest.split("but it failed: ", 1)[1] if status == "grasped" else rest.split(": ", 1)[1]
        assert len(why) > 10, last
