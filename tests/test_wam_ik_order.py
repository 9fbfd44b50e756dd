"""A WAM answer is a function of its question only, not of what the process solved before (issue 15).

The WAM's IK answers are cached per process (keyed by the exact base pose, target and seed) and its fallback
solver, Drake's ``InverseKinematics`` on one kinematics-only plant per base pose, is built once and reused; the
decision procedure's feasibility check (``closed_loop.wrt_feasibility``) plans on top of both. If either carried
state from one question to the next (a cached answer for a question that was not exactly the same, an initial
guess or solver state kept between solves), the same question would get another answer after other work: the
pitcher's back probe measured 79.4 % executable over the high prior in the full suite against >= 88 % alone,
which is why this was checked (the difference was the mount's riser, not the order; the test's comment in
tests/test_pitcher_wam_probes.py). Checked here: the same questions asked with nothing cached and fresh solvers,
then, again from nothing, after other work (another object's reach report, the same WRTs at nearby poses), then
with the cache emptied but the solvers used by all that kept, get identical answers and bit-identical paths.
"""

from collections import OrderedDict

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.objects.spec import load_object
from wrt_drake.scenario import Scenario
from wrt_drake.systems import wam_kinematics
from wrt_drake.systems.closed_loop import wrt_feasibility
from wrt_drake.systems.kinematics import Unreachable
from wrt_drake.systems.reachability import checkpoints, prior_quadrature, reach_report
from wrt_drake.systems.station import make_kinematics
from wrt_drake.task.execution_machine import TransitScene
from wrt_drake.task.wrt_library import wrt_set

PITCHER = "brita_pitcher"
#: The WRTs asked about: the goal (out of reach at some turns) and the back probe (its transit is the edge case).
NAMES = ("goal", "wam_handle_back_fingertips")
#: Every other cell of the high prior's 3 x 3 x 5 quadrature (23 poses).
POINTS = (3, 3, 5)


def _cells() -> np.ndarray:
    xyt, _ = prior_quadrature(np.zeros(3), Scenario(robot="wam").belief.sigma("high"), 3.0, POINTS)
    return xyt[::2]


def _answers(cells: np.ndarray) -> dict[str, list]:
    """Per WRT of :data:`NAMES` at ``cells``: ``wrt_feasibility``'s answer (from a new check, its own per-check
    cache empty) and the joint path the executor's planner returns for it (None when it raises
    :class:`Unreachable`), which shows any difference in the IK's solutions, not only in feasibility."""
    scenario, spec = Scenario(robot="wam", object=PITCHER), load_object(PITCHER)
    feasible = wrt_feasibility(scenario, spec)
    kinematics = make_kinematics(scenario, spec)
    wrts = {w.name: w for w in wrt_set(spec, robot="wam")}

    def path(wrt, w):
        X_WO = poses.planar_pose_matrix(*w)
        try:
            return kinematics.plan(checkpoints(wrt, X_WO, scenario.execution.lift_height_m), kinematics.q_start,
                                   scene=TransitScene(X_WO, wrt.preshape_command()))
        except Unreachable:
            return None

    return {name: [(bool(feasible(wrts[name], w)), path(wrts[name], w)) for w in cells] for name in NAMES}


def _same(a: dict, b: dict) -> bool:
    """Whether two :func:`_answers` are identical: the same feasibility and bit-identical paths."""
    return all(fa == fb and (pa is None and pb is None or pa is not None and pb is not None
                             and np.array_equal(pa, pb))
               for name in NAMES for (fa, pa), (fb, pb) in zip(a[name], b[name]))


def _forget_everything(monkeypatch):
    monkeypatch.setattr(wam_kinematics, "_IK_CACHE", OrderedDict())
    monkeypatch.setattr(wam_kinematics, "_DRAKE_IK", {})


@pytest.mark.slow
def test_the_same_question_gets_the_same_answer_whatever_ran_before(monkeypatch):
    cells = _cells()
    _forget_everything(monkeypatch)
    fresh = _answers(cells)
    # Both outcomes occur, so an answer that changed would show.
    assert all({f for f, _ in answers} == {True, False} for answers in fresh.values()), fresh

    _forget_everything(monkeypatch)
    can = Scenario(robot="wam", object="can")
    reach_report(make_kinematics(can), wrt_set(load_object("can"), robot="wam"), np.zeros(3),
                 {"high": can.belief.sigma("high")}, 3.0, can.execution.lift_height_m, points=(2, 2, 3))
    _answers(cells + [0.001, -0.001, 0.002])     # the same WRTs 1 mm and a tenth of a degree away
    assert _same(_answers(cells), fresh)          # after other work: its cache entries and solver state

    monkeypatch.setattr(wam_kinematics, "_IK_CACHE", OrderedDict())
    assert _same(_answers(cells), fresh)          # the cache emptied, the used solvers kept
