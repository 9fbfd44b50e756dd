"""The WAM's retreat after a WRT: back out of the guarded segment slowly, rise, go over, come down onto the start.

Measured on the WAM campaign (RRG-Info D=2, high uncertainty, seed 9003), every object knocked over at step 1 was
knocked over by the retreat that began the step: the arm reversed the whole executed path at the transit speed,
its PD lagged that command by up to 0.2 rad (10 cm at the hand), and the open fingers, swept through the lid of a
pitcher standing 10 cm off its assumed pose, tipped it over. The physics test puts the pitcher where it stood in
one of those episodes; the machine test checks the retreat's legs and speeds without a plant.
"""

from __future__ import annotations

import numpy as np
import pytest

from wrt_drake import poses
from wrt_drake.scenario import ExecutionConfig, scenario_from_dict
from wrt_drake.systems.station_runner import StationRunner
from wrt_drake.task import execution_machine as em
from wrt_drake.task.execution_machine import ActionRequest, ExecutionMachine, Phase
from wrt_drake.task.observation import Contact, TactileFrame
from wrt_drake.task.wrt import INFO, WorldRelativeTrajectory
from wrt_drake.task.wrt_library import wrt_set

from test_execution_machine import HandMadeArm, OutOfReach, Run, finished

CONFIG = ExecutionConfig()
H = CONFIG.control_period_s
SENSORS = {"palm": None, "f1_pad": "f1", "f2_pad": "f2", "f3_pad": "f3"}
X_WO = poses.transform(p=np.array([0.3, 0.0, 0.0]))     # the WRT's object, 0.3 m along x from the start
STANDOFF_Z, TOUCH_Z = 0.30, 0.15                          # the WRT's first waypoint; where the palm touches


class CollisionCheckingArm(HandMadeArm):
    """The hand-made arm with a collision-checking planner, as the WAM has: its transits are straight joint lines,
    each recorded with the scene it was asked to keep clear of."""

    transit_planner = "checks collisions"

    def __init__(self):
        super().__init__()
        self.transits = []

    def transit_path(self, q_from, q_to, scene):
        self.transits.append((np.array(q_from), np.array(q_to), scene))
        steps = max(1, int(np.ceil(np.max(np.abs(q_to - q_from)) / 0.005)))
        return np.stack([q_from + (q_to - q_from) * s / steps for s in range(steps + 1)])


def _palm_below(z):
    def tactile(run, arm_q, hand_q):
        if arm_q[2] > z:
            return TactileFrame(time=0.0, contacts=(), finger_of=SENSORS)
        touch = Contact(sensor="palm", kind="pad", p_W=arm_q[:3].copy(), n_W=np.array([0.0, 0.0, 1.0]))
        return TactileFrame(time=0.0, contacts=(touch,), finger_of=SENSORS)
    return tactile


def _wrt():
    X_OH = np.stack([poses.transform(p=np.array([0.0, 0.0, STANDOFF_Z])), poses.transform(p=np.array([0.0, 0.0, 0.05]))])
    return WorldRelativeTrajectory(name="probe", kind=INFO, X_OH=X_OH)


def _retreat(arm):
    """Run a WRT that the palm stops at ``TOUCH_Z``, then the next request's open and retreat; returns the retreat's
    (t, arm command) samples and the next request."""
    machine = ExecutionMachine(arm, CONFIG, unreachable=OutOfReach)
    run = Run(machine)
    run.until(finished(0), ActionRequest(request_id=0, wrt=_wrt(), X_WO=X_WO), tactile=_palm_below(TOUCH_Z))
    start = len(run.log)
    X_WO_next = poses.transform(p=np.array([0.32, 0.01, 0.0]))
    after = ActionRequest(request_id=1, wrt=_wrt(), X_WO=X_WO_next)
    run.until(lambda m: m.phase == Phase.PRESHAPE, after)
    return [(t, arm_cmd) for t, phase, arm_cmd, _ in run.log[start:] if phase == Phase.RETREAT], after


def _speeds(samples):
    t = np.array([s[0] for s in samples])
    p = np.array([s[1][:3] for s in samples])
    return np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(t), p


def test_a_collision_checking_arm_backs_out_slowly_rises_goes_over_and_comes_down_onto_the_start():
    arm = CollisionCheckingArm()
    samples, after = _retreat(arm)
    speeds, p = _speeds(samples)
    slow = CONFIG.approach_speed_m_s * 1.05 + 1e-9
    # 1. back out the way the guarded move came in (straight up at x = 0.3 to the first waypoint), slowly
    back = (p[:, 2] <= STANDOFF_Z + em.RETREAT_RISE_M - 1e-9) & (np.abs(p[:, 0] - 0.3) < 1e-3)
    assert p[0, 2] == pytest.approx(TOUCH_Z, abs=0.01) and back[: int(np.argmax(~back))].all()
    assert speeds[back[1:]].max() <= slow
    # 2. on straight up, faster above RETREAT_RISE_M over the first waypoint, to 0.1 m over the start's height
    z_up = arm.q_start[2] + em.RETREAT_OVER_START_M
    rising = np.abs(p[:, 0] - 0.3) < 1e-3
    assert p[rising, 2].max() == pytest.approx(z_up, abs=0.01)
    assert speeds[rising[1:] & (p[1:, 2] > STANDOFF_Z + em.RETREAT_RISE_M + 0.01)].max() > 2 * slow
    # 3. the transit over is the planner's, kept clear of the next request's object with the fingers open
    (q_from, q_to, scene), = arm.transits
    assert q_from[:3] == pytest.approx([0.3, 0.0, z_up], abs=1e-3) and q_to[:3] == pytest.approx([0.0, 0.0, z_up])
    assert np.array_equal(scene.X_WO, after.X_WO) and np.all(scene.hand_command[1:] == 0.0)
    # 4. straight down onto the start configuration, where the retreat ends
    over_start = np.abs(p[:, 0]) < 1e-9
    assert np.all(np.diff(p[over_start, 2]) <= 1e-12)
    assert samples[-1][1] == pytest.approx(arm.q_start)


def test_an_arm_without_a_collision_checking_planner_reverses_its_executed_path_at_the_transit_speed():
    """The floating hand's retreat is not changed: the executed path reversed at the transit speed."""
    samples, _ = _retreat(HandMadeArm())
    speeds, p = _speeds(samples)
    assert speeds.max() > 5 * CONFIG.approach_speed_m_s
    assert np.all(np.abs(np.diff(p[:, 2][p[:, 0] > 0.3 - 1e-9])) >= 0)
    assert samples[-1][1] == pytest.approx(HandMadeArm().q_start)


# ------------------------------------------------------------------------------------------ in physics
#: The pitcher's true pose in the episode (brita_pitcher/high/rrg-info:2/t0.9/wam, seed 9003, trial 4) whose
#: retreat after the goal WRT knocked it over (x m, y m, theta deg): 10 cm off the nominal pose, toward the start.
PITCHER_POSE = {"x_m": -0.06263843313537751, "y_m": 0.0989951759310453, "theta_deg": 8.842182089005824}
PITCHER_SEED = 589518855
#: The object must stay upright and in place while the arm retreats: tilt (rad) and shift across the table (m).
UPRIGHT_TILT_RAD = np.deg2rad(5.0)
SHIFT_M = 0.01
#: How far (rad, any joint) the measured arm may be from the start when the retreat has ended (its PD lag; the
#: next path may have begun: 0.077 rad at the mount's 2 cm riser).
ARM_LAG_RAD = 0.1


@pytest.mark.slow
def test_the_wams_retreat_from_the_pitchers_goal_touch_leaves_it_standing_where_it_was():
    scenario = scenario_from_dict({"robot": "wam", "object": "brita_pitcher", "seed": PITCHER_SEED,
                                   "belief": {"uncertainty": "high"}, "true_pose": PITCHER_POSE})
    runner = StationRunner(scenario, record_object_trace=True)
    station = runner.station
    wrts = {w.name: w for w in wrt_set(station.object_spec, station.object_geometry, "wam")}
    goal = runner.execute(station.goal_wrt(), station.X_WO_nominal, lift=False)
    assert goal.observation.aspects[0].stopped_by_contact        # the goal touch met the pitcher off its pose
    X_WO_touched = runner.X_WO()
    t_touched = runner.context.get_time()
    executor, context = runner.executor, runner.executor_context
    runner.request_source.set_request(runner.source_context, ActionRequest(
        request_id=1, wrt=wrts["top_touch"], X_WO=poses.planar_pose_matrix(-0.087, 0.029, -0.126)))

    def retreated():
        memory = executor.memory(context)
        return "retreated" if memory.handled_id == 1 and memory.phase not in (Phase.OPEN, Phase.RETREAT) else None

    runner.advance_until(retreated)
    assert executor.memory(context).phase in (Phase.PRESHAPE, Phase.FOLLOW)     # the retreat ran to its end
    trace = [X for t, X in runner.object_trace if t >= t_touched]
    tilts = [np.arccos(np.clip(X[2, 2], -1.0, 1.0)) for X in trace]
    assert max(tilts) < UPRIGHT_TILT_RAD
    assert np.linalg.norm(runner.X_WO()[:2, 3] - X_WO_touched[:2, 3]) < SHIFT_M
    # the retreat ended on the start configuration: the next motion starts there, and the arm, tracking its PD
    # command, is close behind (the next WRT's preshape may already be over and its path begun)
    memory = executor.memory(context)
    if memory.phase == Phase.FOLLOW:
        np.testing.assert_allclose(memory.path_q[0], station.kinematics.q_start, atol=1e-9)
    arm_q = station.diagram.GetOutputPort("arm.state_measured").Eval(runner.station_context)[:7]
    assert np.max(np.abs(arm_q - station.kinematics.q_start)) < ARM_LAG_RAD
