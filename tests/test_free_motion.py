"""The fast motion profile: full speed only where the belief says nothing can be touched.

The region's distances are checked against a brute-force nearest-centre distance (``scipy``'s k-d tree); the
executor's timed paths (the real WRTs of the box and the cup, the gantry's kinematics, a Gaussian belief) are
checked with a denser sampling of the hand than the executor's own: wherever the commanded hand is within the
margin of a believed pose or of the table, it is commanded no faster than the baseline would command it there
(the guarded speed along a WRT). The physics episodes check the measured hand speed at each guarded move's first
contact.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from wrt_drake.belief.grid import initial_belief
from wrt_drake.experiments.campaign import Trial
from wrt_drake.geometry.hand_points import hand_points_W
from wrt_drake.objects.geometry import object_geometry
from wrt_drake.objects.spec import load_object
from wrt_drake.robot import hand_layout
from wrt_drake.scenario import BASELINE_MOTION, FAST_MOTION, ExecutionConfig, Scenario
from wrt_drake.systems.kinematics import Unreachable
from wrt_drake.systems.station import make_kinematics
from wrt_drake.task import free_motion
from wrt_drake.task.execution_machine import ActionRequest, ExecutionMachine, Phase, interpolate_path
from wrt_drake.task.free_motion import ObjectRegion, believed_region, object_extent
from wrt_drake.task.observation import TactileFrame
from wrt_drake.task.wrt_library import wrt_set

NOTHING = TactileFrame(time=0.0, contacts=(), finger_of={})
#: The largest amount by which the region's distance may fall short of the true one (the raster's bound).
RASTER_SLACK_M = 2 * free_motion.RASTER_PIXEL_M * np.sqrt(2.0)


def brute_distance(points, centres, radius, top):
    """Distance of points to the union of vertical cylinders, the nearest centre found by a k-d tree."""
    horizontal = cKDTree(centres).query(points[:, :2])[0] - radius
    return np.hypot(np.maximum(horizontal, 0.0), np.maximum(points[:, 2] - top, 0.0))


# ------------------------------------------------------------------------------------------- the region
def test_region_distance_is_a_tight_lower_bound_of_the_distance_to_the_cylinders():
    rng = np.random.default_rng(3)
    centres = rng.uniform(-0.1, 0.1, size=(40, 2))
    region = ObjectRegion(centres_xy=centres, radius_m=0.06, top_m=0.2)
    points = np.column_stack([rng.uniform(-0.8, 0.8, size=(4000, 2)), rng.uniform(0.0, 0.5, size=4000)])
    truth = brute_distance(points, centres, 0.06, 0.2)
    d = region.distance(points)
    assert np.all(d <= truth + 1e-12)
    # tight on the raster; beyond it (the bounding box's bound) never nearer than the pad
    assert np.all(d >= np.minimum(truth, free_motion.RASTER_PAD_M) - RASTER_SLACK_M)
    assert (truth > free_motion.RASTER_PAD_M).sum() > 1000


def test_region_distance_by_hand():
    region = ObjectRegion(centres_xy=[[0.1, 0.2]], radius_m=0.05, top_m=0.3)
    d_side, d_above, d_inside, d_corner = region.distance(np.array(
        [[0.35, 0.2, 0.1], [0.1, 0.2, 0.5], [0.12, 0.21, 0.1], [0.1, 0.45, 0.7]]))
    assert 0.2 - RASTER_SLACK_M <= d_side <= 0.2      # 0.25 m from the axis, 0.05 m radius
    assert d_above == pytest.approx(0.2)              # straight above the top
    assert d_inside == 0.0
    assert np.hypot(0.2, 0.4) - RASTER_SLACK_M <= d_corner <= np.hypot(0.2, 0.4)
    # the clearance is the smaller of that and the height above the table
    assert region.clearance(np.array([[0.35, 0.2, 0.05]]))[0] == pytest.approx(0.05)


def test_believed_region_takes_the_most_probable_cells_up_to_the_mass():
    cells = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 1.0], [0.3, 0.3, 0.0]])
    p = np.array([0.3, 0.6, 0.05, 0.05])
    region = believed_region(cells, p, (0.02, 0.04, 0.1), object_radius_m=0.07, object_top_m=0.25, mass=0.85)
    assert sorted(map(tuple, region.centres_xy)) == [(0.0, 0.0), (0.1, 0.0)]
    assert region.radius_m == pytest.approx(0.07 + 0.5 * np.hypot(0.02, 0.04))
    assert region.top_m == 0.25
    assert len(believed_region(cells, p, (0.02, 0.04, 0.1), 0.07, 0.25, mass=1.0).centres_xy) == 4
    with pytest.raises(ValueError, match="mass"):
        believed_region(cells, p, (0.02, 0.04, 0.1), 0.07, 0.25, mass=0.0)


def test_object_extent_is_the_largest_horizontal_radius_and_the_top():
    vertices = np.array([[0.03, 0.04, 0.0], [-0.01, 0.0, 0.12], [0.0, -0.02, 0.05]])
    assert object_extent(vertices) == (pytest.approx(0.05), pytest.approx(0.12))


# ------------------------------------------------------------------------------------- the timed paths
def setup_for(object_name: str, uncertainty: str):
    spec = load_object(object_name)
    scenario = Scenario(object=object_name)
    prior = initial_belief(np.zeros(3), scenario.belief.sigma(uncertainty), scenario.belief.shape, 3.0)
    radius, top = object_extent(object_geometry(spec).mesh.vertices)
    region = believed_region(prior.grid.poses(), prior.p, prior.grid.spacing, radius, top, 0.999)
    return spec, scenario, region


def follow_memory(machine, kinematics, request, region, arm_q=None):
    """Drive the machine (perfect tracking, no contact) from ``arm_q`` until it follows a path (``follow``, or
    ``retreat`` when it starts away from the start); the memory then."""
    h = machine._config.control_period_s
    arm_q = kinematics.q_start.copy() if arm_q is None else arm_q
    memory = machine.initial_memory()
    hand_q = np.zeros(hand_layout.NUM_JOINTS)
    t = 0.0
    memory = machine.step(memory, t, arm_q, hand_q, request, NOTHING, region)
    for _ in range(2000):
        if memory.phase in (Phase.FOLLOW, Phase.RETREAT):
            return memory
        t += h
        hand_q = np.array(hand_layout.expand_command(memory.hand_cmd))
        memory = machine.step(memory, t, memory.arm_cmd, hand_q, request, NOTHING, region)
    raise AssertionError(f"the machine did not start moving (phase {memory.phase})")


def check_commanded(memory, kinematics, region, hand_command, margin, slow_speed_at):
    """Wherever the commanded hand (densely sampled) is within ``margin`` of the region or the table, its commanded
    speed is at most ``slow_speed_at(k)`` for segment k. Returns the largest commanded speed anywhere."""
    points_H = hand_points_W(np.eye(4), np.array(hand_layout.expand_command(hand_command)), spacing=0.0075)
    q, t = memory.path_q, memory.path_t
    fastest = 0.0
    for k in range(len(q) - 1):
        p_a, p_b = kinematics.hand_pose(q[k])[:3, 3], kinematics.hand_pose(q[k + 1])[:3, 3]
        speed = np.linalg.norm(p_b - p_a) / (t[k + 1] - t[k])
        fastest = max(fastest, speed)
        for s in (0.0, 0.5, 1.0):
            X = kinematics.hand_pose(interpolate_path(t, q, t[k] + s * (t[k + 1] - t[k])))
            p_W = points_H @ X[:3, :3].T + X[:3, 3]
            near = min(brute_distance(p_W, region.centres_xy, region.radius_m, region.top_m).min(), p_W[:, 2].min())
            if near < margin:
                assert speed <= slow_speed_at(k) * (1 + 1e-9), (
                    f"segment {k}: the hand {near * 100:.1f} cm from the region, commanded at {speed:.3f} m/s")
    return fastest


@pytest.mark.parametrize("object_name, uncertainty", [("box", "low"), ("cup", "high"), ("power_drill", "low")])
def test_the_follow_path_is_guarded_wherever_the_hand_is_within_the_margin(object_name, uncertainty):
    spec, scenario, region = setup_for(object_name, uncertainty)
    config = ExecutionConfig(motion_profile=FAST_MOTION)
    kinematics = make_kinematics(scenario)
    machine = ExecutionMachine(kinematics, config, unreachable=Unreachable)
    baseline = ExecutionMachine(kinematics, ExecutionConfig(motion_profile=BASELINE_MOTION), unreachable=Unreachable)
    wrts = [w for w in wrt_set(spec, object_geometry(spec), "floating") if w.kind != "reorient"]
    faster = 0
    for wrt in wrts:
        request = ActionRequest(request_id=0, wrt=wrt, X_WO=np.eye(4))
        memory = follow_memory(machine, kinematics, request, region)
        before = follow_memory(baseline, kinematics, request, region)
        np.testing.assert_array_equal(memory.path_q, before.path_q)
        transit_end = int(np.argmin([np.linalg.norm(kinematics.hand_pose(q)[:3, 3] - wrt.instantiate(np.eye(4))[0][:3, 3])
                                     for q in memory.path_q]))

        def slow_speed(k):
            return config.transit_speed_m_s if k < transit_end else config.approach_speed_m_s

        fastest = check_commanded(memory, kinematics, region, memory.hand_cmd, config.free_motion_margin_m, slow_speed)
        assert memory.path_t[-1] <= before.path_t[-1] + 1e-9      # never slower than the baseline
        faster += memory.path_t[-1] < 0.9 * before.path_t[-1]
        assert fastest <= config.free_motion_speed_m_s * (1 + 1e-9)
    assert faster >= 1    # the profile makes some WRT of the object at least 10 % quicker


def test_the_retreat_keeps_the_baseline_speed_near_the_object_and_speeds_up_away_from_it():
    spec, scenario, region = setup_for("cup", "low")
    config = ExecutionConfig(motion_profile=FAST_MOTION)
    kinematics = make_kinematics(scenario)
    machine = ExecutionMachine(kinematics, config, unreachable=Unreachable)
    wrt = next(w for w in wrt_set(spec, object_geometry(spec), "floating") if w.kind == "goal")
    request = ActionRequest(request_id=0, wrt=wrt, X_WO=np.eye(4))
    follow = follow_memory(machine, kinematics, request, region)
    q_end = follow.path_q[-1]      # the arm where the WRT ends, beside the cup
    memory = follow_memory(machine, kinematics, ActionRequest(request_id=1, wrt=wrt, X_WO=np.eye(4)), region, q_end)
    assert memory.phase == Phase.OPEN or memory.phase == Phase.RETREAT
    open_hand = np.array([memory.hand_cmd[0], 0.0, 0.0, 0.0])
    fastest = check_commanded(memory, kinematics, region, open_hand, config.free_motion_margin_m,
                              lambda k: config.transit_speed_m_s)
    assert fastest > config.transit_speed_m_s * 1.05


def test_without_a_region_or_with_the_baseline_profile_nothing_changes():
    spec, scenario, region = setup_for("box", "low")
    kinematics = make_kinematics(scenario)
    wrt = next(w for w in wrt_set(spec, object_geometry(spec), "floating") if w.kind == "goal")
    request = ActionRequest(request_id=0, wrt=wrt, X_WO=np.eye(4))
    fast = ExecutionMachine(kinematics, ExecutionConfig(motion_profile=FAST_MOTION), unreachable=Unreachable)
    baseline = ExecutionMachine(kinematics, ExecutionConfig(motion_profile=BASELINE_MOTION), unreachable=Unreachable)
    reference = follow_memory(baseline, kinematics, request, None).path_t
    np.testing.assert_array_equal(follow_memory(baseline, kinematics, request, region).path_t, reference)
    np.testing.assert_array_equal(follow_memory(fast, kinematics, request, None).path_t, reference)
    # the baseline's guarded approach: the last 15 cm stand-off at 0.1 m/s, whatever the belief
    approach = reference[-1] - reference[-16]
    assert approach == pytest.approx(0.15 / 0.1, rel=0.02)


# ------------------------------------------------------------------------------------------ the records
def test_a_record_or_manifest_without_the_profile_ran_with_the_baseline():
    from wrt_drake.experiments.campaign import Campaign

    trial = Trial(object="box", uncertainty="low", strategy="rrg-goal", target_success=0.9, robot="floating",
                  index=0, seed=1, pose_seed=2)
    assert "motion_profile" not in trial.to_dict()                   # the default is left out, as before it existed
    assert Trial.from_dict(trial.to_dict()).motion_profile == BASELINE_MOTION
    fast = Trial(**{**trial.__dict__, "motion_profile": "fast"})
    assert fast.to_dict()["motion_profile"] == "fast" and Trial.from_dict(fast.to_dict()) == fast
    assert fast.trial_id == trial.trial_id                            # the same trial, under either profile
    assert "motion_profile" not in Campaign(objects=("box",)).to_dict()
    manifest = Campaign(objects=("box",), motion_profile="fast").to_dict()
    assert Campaign.from_dict(manifest).motion_profile == "fast"
    del manifest["motion_profile"]
    assert Campaign.from_dict(manifest).motion_profile == BASELINE_MOTION


def test_comparing_runs_reads_a_record_without_the_profile_as_baseline(tmp_path):
    import json

    from wrt_drake.experiments.compare import compare_runs

    record = {"trial_id": "box/low/rrg-goal/t0.9/floating/0", "success": True}
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "c").mkdir()
    (tmp_path / "a" / "results.jsonl").write_text(json.dumps(record) + "\n")
    (tmp_path / "b" / "results.jsonl").write_text(json.dumps(record | {"motion_profile": "baseline"}) + "\n")
    (tmp_path / "c" / "results.jsonl").write_text(json.dumps(record | {"motion_profile": "fast"}) + "\n")
    assert compare_runs(tmp_path / "a", tmp_path / "b").identical
    assert "motion_profile" in compare_runs(tmp_path / "a", tmp_path / "c").summary()


# ------------------------------------------------------------------------------------------- physics
def contact_speeds(trial: Trial) -> list[float]:
    """The measured hand speed (m/s) at the first contact of every guarded move of the trial's episode that
    stopped on a contact: the last two measured hand poses of its observation, one control period apart."""
    from wrt_drake.experiments.trial import build_scenario
    from wrt_drake.systems.closed_loop import EpisodeWatch, build_episode_diagram, episode_time_limit_s

    built = build_episode_diagram(build_scenario(trial), trial.policy, depth=trial.depth or 2)
    runner = built.runner
    watch = EpisodeWatch(runner, built.decision, episode_time_limit_s(built.scenario))
    if watch.observe() is None:
        runner.advance_until(watch.observe)
    h = built.scenario.execution.control_period_s
    speeds = []
    for result in runner.executor.memory(runner.executor_context).completed:
        arm = None if result.observation is None else result.observation.aspects[0]
        if arm is not None and arm.stopped_by_contact and len(arm.X_WH_path) >= 2:
            speeds.append(float(np.linalg.norm(arm.X_WH_path[-1][:3, 3] - arm.X_WH_path[-2][:3, 3]) / h))
    return speeds


@pytest.mark.parametrize("robot, object_name, uncertainty, strategy, seed, pose_seed", [
    ("floating", "cup", "high", "rrg-info:2", 16, 26),
    ("floating", "power_drill", "low", "rrg-info:2", 5, 7),
    ("floating", "power_drill", "high", "rrg-goal", 1360737008, 89810200),
    ("wam", "box", "low", "rrg-info:1", 11, 21),
])
def test_contacts_are_made_at_the_guarded_speed(robot, object_name, uncertainty, strategy, seed, pose_seed):
    trial = Trial(object=object_name, uncertainty=uncertainty, strategy=strategy, target_success=0.9, robot=robot,
                  index=0, seed=seed, pose_seed=pose_seed, motion_profile=FAST_MOTION)
    speeds = contact_speeds(trial)
    assert speeds, "no guarded move stopped on a contact: the episode checks nothing"
    guarded = ExecutionConfig().approach_speed_m_s
    print(f"{robot} {object_name}: contact speeds {np.round(speeds, 3)} m/s")
    assert max(speeds) <= 1.2 * guarded, f"contact speeds {np.round(speeds, 3)} m/s"
