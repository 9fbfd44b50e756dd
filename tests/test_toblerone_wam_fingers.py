"""The toblerone's fingers on the WAM close (and open) at 1 rad/s (``wam_finger_speed_rad_s`` in its object file).

A closing finger that meets a face stops on it, but only after an impact that grows with its speed. At the
execution's 3 rad/s the goal grasp, run at an offset the high prior often leaves (2-3 cm, 25 deg) as the
information touch RRG-Info makes of it, pushed the 200 g, 21 cm prism over on the WAM (issue 15: the three
objects lost in the seed-9301 sample each followed a goal WRT used as an information touch). Checked here: the
machine closes and opens a WRT's fingers at the WRT's own speed (the execution's when it has none) with time-outs
scaled to it, only the WAM's toblerone WRTs carry the slower speed, a bad speed is refused, and in physics the
goal grasp at off-belief poses, with the next request opening the fingers and retreating, leaves the prism
upright where it stood.
"""

import dataclasses

import numpy as np
import pytest
import yaml
from pydrake.systems.framework import EventStatus

from wrt_drake import poses
from wrt_drake.objects.spec import ObjectSpecError, load_object, parse_object
from wrt_drake.scenario import ExecutionConfig, scenario_from_dict
from wrt_drake.systems.station_runner import StationRunner
from wrt_drake.task import execution_machine as em
from wrt_drake.task.execution_machine import ExecutionMachine, Phase
from wrt_drake.task.object_goal import goal_wrt
from wrt_drake.task.wrt_library import wrt_set

from test_execution_machine import HandMadeArm, OutOfReach, Run, finished, request, top_down

TOBLERONE = "toblerone"
SLOW_RAD_S = 1.0
CONFIG = ExecutionConfig()
H = CONFIG.control_period_s


# ------------------------------------------------------------------------------------- the machine
def _inner_steps(run, phase):
    """The per-period changes of F1's inner-joint command in ``phase``."""
    commands = [hand[1] for _, p, _, hand in run.log if p == phase]
    return np.abs(np.diff(commands))


@pytest.mark.parametrize("speed", [None, SLOW_RAD_S])
def test_the_fingers_close_and_open_at_the_wrts_speed(speed):
    """Nothing to touch: every finger closes fully at the WRT's speed (the execution's without one), and the next
    request opens them at that speed again before the arm moves."""
    wrt = dataclasses.replace(top_down(), finger_speed_rad_s=speed)
    expected = (CONFIG.finger_speed_rad_s if speed is None else speed) * H
    run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
    run.until(finished(0), request(wrt))
    closing = _inner_steps(run, Phase.CLOSE)
    assert closing.max() == pytest.approx(expected, rel=1e-9)
    run.until(lambda m: m.phase == Phase.RETREAT, request(top_down(), request_id=1))
    opening = _inner_steps(run, Phase.OPEN)
    assert opening.max() == pytest.approx(expected, rel=1e-9)
    retreat = [hand for _, p, _, hand in run.log if p == Phase.RETREAT]
    assert np.all(retreat[0][1:] == 0.0)         # fully open before the arm moves, slow or not


def test_slower_fingers_get_proportionally_longer_time_outs():
    """Fingers blocked short of closing (no contact, no stall) run to the closing time-out: the execution's
    CLOSE_TIMEOUT_S at its own speed, three times as long at a third of it."""
    times = {}
    for speed in (None, CONFIG.finger_speed_rad_s / 3.0):
        wrt = dataclasses.replace(top_down(), finger_speed_rad_s=speed)
        run = Run(ExecutionMachine(HandMadeArm(), CONFIG, unreachable=OutOfReach))
        run.until(lambda m: m.phase == Phase.CLOSE, request(wrt), inner_limits=(2.3, 2.3, 2.3))
        close_t0 = run.t
        memory = run.until(finished(), request(wrt), inner_limits=(2.3, 2.3, 2.3))
        times[speed] = memory.result.t_end - close_t0
        assert memory.finger_active == (True, True, True), speed    # stopped by the time-out, not on their own
    assert times[None] == pytest.approx(em.CLOSE_TIMEOUT_S, abs=1.5 * H)
    assert times[CONFIG.finger_speed_rad_s / 3.0] == pytest.approx(3.0 * em.CLOSE_TIMEOUT_S, abs=1.5 * H)


# ------------------------------------------------------------------------------------------ the data
def test_only_the_wams_toblerone_wrts_close_slowly():
    spec = load_object(TOBLERONE)
    assert {w.name: w.finger_speed_rad_s for w in wrt_set(spec, robot="wam")} == {
        w.name: SLOW_RAD_S for w in wrt_set(spec, robot="wam")}
    assert goal_wrt(spec, "wam").finger_speed_rad_s == SLOW_RAD_S
    assert all(w.finger_speed_rad_s is None for w in wrt_set(spec, robot="floating"))
    assert goal_wrt(spec, "floating").finger_speed_rad_s is None
    assert all(w.finger_speed_rad_s is None for w in wrt_set(load_object("can"), robot="wam"))


def test_a_bad_finger_speed_is_refused_with_its_name():
    with pytest.raises(ValueError, match="finger_speed_rad_s"):
        dataclasses.replace(top_down(), finger_speed_rad_s=0.0)
    source = load_object(TOBLERONE).source
    data = yaml.safe_load(source.read_text())
    data["wam_finger_speed_rad_s"] = -1.0
    with pytest.raises(ObjectSpecError, match="wam_finger_speed_rad_s"):
        parse_object(data, source)


# ------------------------------------------------------------------------------------------- physics
#: Physics limits for the goal grasp used as an information touch plus the next request's opening and retreat
#: (the prism tips at 10 deg). Measured at 1 rad/s at eight off-belief poses: <= 2.3 mm, <= 6.9 deg, tilt <= 3
#: deg; at 3 rad/s the two poses below ended knocked over (tilt 92 deg, moved 14-18 mm).
MAX_SHIFT_M = 0.005
MAX_TURN_DEG = 10.0
MAX_TILT_DEG = 6.0


@pytest.mark.slow
@pytest.mark.parametrize("true_pose", [(0.03, 0.0, 0.0), (-0.02, -0.02, -25.0)])
def test_the_goal_grasp_as_a_touch_leaves_the_prism_standing(true_pose):
    """Physics on the WAM: the goal WRT instantiated at the nominal pose with the prism at ``true_pose`` (x m,
    y m, theta deg), without lifting, then the next request's open and retreat, then 0.5 s more: the prism is
    upright throughout and ends within a few millimetres and degrees of where it stood."""
    x, y, theta = true_pose
    runner = StationRunner(scenario_from_dict({"robot": "wam", "object": TOBLERONE,
                                               "true_pose": {"x_m": x, "y_m": y, "theta_deg": theta}}))
    tilts = []

    def watch_tilt(root_context):
        tilts.append(float(np.degrees(np.arccos(np.clip(runner.X_WO()[2, 2], -1.0, 1.0)))))
        return EventStatus.DidNothing()

    runner._monitors.append(watch_tilt)
    goal = runner.station.goal_wrt()
    assert goal.finger_speed_rad_s == SLOW_RAD_S
    X_nominal = runner.station.X_WO_nominal
    before = poses.planar_pose_from_matrix(runner.X_WO())
    run = runner.execute(goal, X_nominal, lift=False)
    assert run.status == "done", run.message
    assert any(a.stopped_by_contact for a in run.observation.aspects[1:])     # the fingers closed on it
    next_request = em.ActionRequest(request_id=1, wrt=goal, X_WO=X_nominal, lift=False)
    runner.request_source.set_request(runner.source_context, next_request)

    def opened_and_back():
        memory = runner.executor.memory(runner.executor_context)
        return "back" if memory.handled_id == 1 and memory.phase not in (Phase.OPEN, Phase.RETREAT) else None

    runner.advance_until(opened_and_back)
    runner.simulator.AdvanceTo(runner.context.get_time() + 0.5)
    after = poses.planar_pose_from_matrix(runner.X_WO())
    assert max(tilts) < MAX_TILT_DEG, f"tilted {max(tilts):.1f} deg"
    assert np.hypot(*(after[:2] - before[:2])) < MAX_SHIFT_M, (before, after)
    assert abs(np.degrees(float(poses.wrap_angle(after[2] - before[2])))) < MAX_TURN_DEG, (before, after)
