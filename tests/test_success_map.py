"""The measured success map ``P_s``: its interpolation, the risk it gives, its file (one per robot), its command,
its physics."""

import json
import shutil
from dataclasses import replace

import numpy as np
import pytest

from wrt_drake.belief.grid import Belief, PoseGrid, initial_belief
from wrt_drake.objects.goal_map import goal_map_path, load_goal_map, save_goal_map
from wrt_drake.objects.spec import ObjectSpecError, load_object, object_dir
from wrt_drake.planning.risk import goal_fraction, risk
from wrt_drake.task.goal_calibration import map_lattice, measure_outcomes
from wrt_drake.task.object_goal import borrowed_map_note, goal_offset_region, goal_success_map
from wrt_drake.objects.success_map import SuccessMap, lattice_axes, smooth_outcomes, success_map_from_outcomes

THETA_20 = float(np.deg2rad(20.0))


def _map(values, center=(0.0, 0.0, 0.0), half=(0.03, 0.03, THETA_20), info=None) -> SuccessMap:
    """A hand-made map of ``values`` (an array, or a constant on 9 x 9 x 7 points) over ``center +- half``."""
    values = np.full((9, 9, 7), float(values)) if np.ndim(values) == 0 else np.asarray(values, dtype=float)
    axes = lattice_axes(center, half, values.shape)
    spacing = tuple(float(a[1] - a[0]) if len(a) > 1 else 0.0 for a in axes)
    return SuccessMap(lower=tuple(float(a[0]) for a in axes), spacing=spacing, values=values, info=info or {})


# ---------------------------------------------------------------------------------------------------------
# Interpolation.


def test_interpolation_reproduces_a_linear_function_and_is_zero_outside():
    """Trilinear interpolation is exact for a function linear in each axis; outside the box it is 0."""
    axes = lattice_axes((0.001, -0.002, 0.05), (0.02, 0.01, 0.3), (5, 4, 6))
    ex, ey, et = np.meshgrid(*axes, indexing="ij")
    f = lambda x, y, t: 0.3 + 4.0 * x - 6.0 * y + 0.5 * t  # noqa: E731  (within [0, 1] on the box)
    success_map = _map(f(ex, ey, et), center=(0.001, -0.002, 0.05), half=(0.02, 0.01, 0.3))
    rng = np.random.default_rng(3)
    e = np.array([0.001, -0.002, 0.05]) + rng.uniform(-1, 1, (200, 3)) * [0.02, 0.01, 0.3]
    assert np.allclose(success_map(e), f(e[:, 0], e[:, 1], e[:, 2]))
    outside = np.array([[0.0215, 0.0, 0.05], [0.001, -0.0125, 0.05], [0.001, -0.002, 0.36]])
    assert np.all(success_map(outside) == 0.0)


def test_interpolation_between_two_lattice_points_is_the_weighted_mean():
    values = np.zeros((3, 3, 3))
    values[1, 1, 1] = 1.0
    success_map = _map(values, half=(0.01, 0.01, 0.1))
    assert success_map(np.array([0.0, 0.0, 0.0])) == pytest.approx(1.0)
    assert success_map(np.array([0.0025, 0.0, 0.0])) == pytest.approx(0.75)      # a quarter of the way
    assert success_map(np.array([0.005, 0.005, 0.05])) == pytest.approx(0.125)   # half way on all three axes


def test_a_map_with_one_theta_point_ignores_theta():
    values = np.zeros((3, 3, 1))
    values[1, 1, 0] = 1.0
    success_map = _map(values, half=(0.01, 0.01, 0.0))
    assert success_map.ignores_theta
    assert success_map(np.array([0.0, 0.0])) == 1.0
    assert success_map(np.array([0.0, 0.005, 2.5])) == pytest.approx(0.5)


@pytest.mark.parametrize("values, problem", [(np.full((3, 3, 3), 1.2), "probabilities"),
                                             (np.zeros((1, 3, 3)), "at least 2 points"),
                                             (np.zeros((3, 3)), "3-d lattice")])
def test_a_bad_map_is_refused(values, problem):
    with pytest.raises(ValueError, match=problem):
        SuccessMap(lower=(0.0, 0.0, 0.0), spacing=(0.01, 0.01, 0.1), values=values)


def test_smoothing_averages_a_point_with_its_face_neighbours():
    """``(6 s_i + sum_j s_j) / (6 + count)``: counted by hand on a 3 x 3 x 3 lattice with one success."""
    outcomes = np.zeros((3, 3, 3))
    outcomes[1, 1, 1] = 1.0
    smoothed = smooth_outcomes(outcomes)
    assert smoothed[1, 1, 1] == pytest.approx(6.0 / 12.0)     # itself, six failing neighbours
    assert smoothed[0, 1, 1] == pytest.approx(1.0 / 11.0)     # a face centre: five neighbours, one succeeds
    assert smoothed[0, 0, 1] == pytest.approx(0.0)            # an edge: no successful neighbour
    assert np.all(smooth_outcomes(np.ones((4, 3, 5))) == 1.0)
    assert np.all(smooth_outcomes(np.zeros((4, 3, 5))) == 0.0)


# ---------------------------------------------------------------------------------------------------------
# The risk with a map.


def _point_belief(w, grid: PoseGrid) -> Belief:
    p = np.zeros(grid.shape)
    p[grid.index_of(w)] = 1.0
    return Belief(grid, p)


@pytest.mark.parametrize("name", ["brita_pitcher", "can", "toblerone"])
def test_an_all_ones_map_gives_risk_zero_and_a_half_map_one_half(name):
    spec = load_object(name)
    region = goal_offset_region(spec, "inscribed")
    half = (0.03, 0.03, 0.0 if spec.rotational_symmetry else THETA_20)
    shape = (9, 9, 1 if spec.rotational_symmetry else 7)
    narrow = initial_belief((0.0, 0.0, 0.0), (0.002, 0.002, 0.02))
    for level in (1.0, 0.5):
        mapped = replace(region, success_map=_map(np.full(shape, level), half=half))
        assert risk(narrow, mapped, w_hat=(0.0, 0.0, 0.0)) == pytest.approx(1.0 - level, abs=1e-12)


def test_a_map_counts_mass_outside_its_box_as_failure():
    region = replace(goal_offset_region(load_object("brita_pitcher"), "inscribed"), success_map=_map(1.0))
    grid = PoseGrid.around((0.0, 0.0, 0.0), (0.1, 0.1, 0.5), shape=(21, 21, 11))
    assert risk(_point_belief((0.08, 0.0, 0.0), grid), region, w_hat=(0.0, 0.0, 0.0)) == 1.0
    assert risk(_point_belief((0.0, 0.0, 0.0), grid), region, w_hat=(0.0, 0.0, 0.0)) == 0.0


def test_goal_fraction_with_a_map_is_the_cell_average_of_p_s():
    """A map rising linearly in ex: a cell's fraction is the map at its centre's grasp error (the average of a
    linear function over a symmetric set of sub-samples), away from the box's edges."""
    region = goal_offset_region(load_object("box"), "inscribed")
    axes = lattice_axes((0.0, 0.0, 0.0), (0.03, 0.03, THETA_20), (9, 9, 7))
    ex = np.meshgrid(*axes, indexing="ij")[0]
    mapped = replace(region, success_map=_map(0.5 + 10.0 * ex))
    grid = PoseGrid(center=(0.0, 0.0, 0.0), half_extent=(0.01, 0.01, 1e-7), shape=(11, 11, 1))
    fraction = goal_fraction(grid, (0.0, 0.0, 0.0), mapped)
    # theta 0 throughout: the grasp error is e = (w_hat - w) in x, y (the object moved by -e).
    expected = 0.5 + 10.0 * -grid.poses()[..., 0]
    assert np.allclose(fraction, expected, atol=1e-6)


def test_a_toblerone_turned_by_a_third_of_a_turn_is_in_its_map():
    """3-fold symmetry: the object turned by 120 deg about its axis is the same object, so an all-ones map
    counts it as a success, and a map that is 1 only far from zero does not count the pose at zero."""
    spec = load_object("toblerone")
    region = replace(goal_offset_region(spec, "inscribed"), success_map=_map(1.0, half=(0.01, 0.01, 0.1)))
    turn = region.symmetry_turns()[1]
    from wrt_drake.planning.risk import turned_poses
    w_turned = turned_poses(np.zeros(3), turn)
    grid = PoseGrid.around(tuple(w_turned), (0.002, 0.002, 0.01), shape=(3, 3, 3))
    assert risk(_point_belief(w_turned, grid), region, w_hat=(0.0, 0.0, 0.0)) == pytest.approx(0.0)
    off = replace(region, success_map=_map(1.0, center=(0.05, 0.0, 0.0), half=(0.01, 0.01, 0.1)))
    assert risk(_point_belief(w_turned, grid), off, w_hat=(0.0, 0.0, 0.0)) == pytest.approx(1.0)


def test_a_symmetric_goal_needs_a_theta_free_map():
    region = goal_offset_region(load_object("can"), "inscribed")
    with pytest.raises(ValueError, match="one point along theta"):
        replace(region, success_map=_map(1.0))


# ---------------------------------------------------------------------------------------------------------
# The file and the loader.


def _copy_object(tmp_path, name: str):
    """``tmp/objects/NAME.yaml`` (with its meshes) copied from the bundled one; returns its path."""
    folder = tmp_path / "objects"
    folder.mkdir()
    shutil.copy(object_dir() / f"{name}.yaml", folder / f"{name}.yaml")
    if (object_dir() / "meshes").is_dir():
        shutil.copytree(object_dir() / "meshes", folder / "meshes")
    return folder / f"{name}.yaml"


def test_an_object_with_a_map_gets_it_in_its_region(tmp_path):
    path = _copy_object(tmp_path, "box")
    assert load_object(path).success_map is None
    assert goal_offset_region(load_object(path)).success_map is None
    values = np.random.default_rng(1).uniform(0, 1, (5, 5, 5))
    save_goal_map(goal_map_path(path, "box"), _map(values, info={"object": "box", "robot": "floating"}))
    assert goal_map_path(path, "box") == tmp_path / "goal_maps" / "box.npz"
    spec = load_object(path)
    assert np.array_equal(spec.success_map.values, values)
    assert np.array_equal(goal_offset_region(spec).success_map.values, values)
    assert goal_offset_region(spec, "inscribed").success_map is None
    with pytest.raises(ValueError, match="goal_set"):
        goal_offset_region(spec, "measured")


def test_a_map_of_another_object_or_a_broken_file_is_an_error_naming_the_file(tmp_path):
    path = _copy_object(tmp_path, "box")
    save_goal_map(goal_map_path(path, "box"), _map(1.0, info={"object": "can"}))
    with pytest.raises(ObjectSpecError, match=r"goal_maps/box.npz: object: 'can' is not the object 'box'"):
        load_object(path)
    goal_map_path(path, "box").write_bytes(b"not an archive")
    with pytest.raises(ObjectSpecError, match=r"goal_maps/box.npz: not a success map archive"):
        load_object(path)


def test_a_saved_map_loads_back_the_same(tmp_path):
    outcomes = (np.random.default_rng(2).uniform(0, 1, (4, 5, 3)) > 0.5).astype(float)
    axes = lattice_axes((0.001, 0.0, 0.0), (0.01, 0.02, 0.2), outcomes.shape)
    saved = success_map_from_outcomes(axes, outcomes, {"object": "box", "robot": "floating"})
    save_goal_map(tmp_path / "box.npz", saved)
    loaded = load_goal_map(tmp_path / "box.npz", "box")
    assert np.array_equal(loaded.values, smooth_outcomes(outcomes))
    assert np.array_equal(loaded.outcomes, outcomes)
    assert np.allclose(loaded.lower, (-0.009, -0.02, -0.2)) and loaded.info["robot"] == "floating"
    assert load_goal_map(tmp_path / "none.npz", "box") is None


def test_measuring_resumes_without_repeating_known_points():
    axes = map_lattice((0.0, 0.0, 0.0), (0.01, 0.01, 0.1), symmetric=False, points=3)
    calls = []

    def succeeds(e):
        calls.append(tuple(e))
        return bool(e[0] <= 0.0)

    outcomes = measure_outcomes(axes, succeeds, known={0: 0, 1: 1})
    assert len(calls) == 25
    assert outcomes.ravel()[0] == 0.0 and outcomes.ravel()[1] == 1.0   # the known outcomes, not re-measured
    assert np.array_equal(outcomes.ravel()[2:], (np.meshgrid(*axes, indexing="ij")[0].ravel()[2:] <= 0.0))
    symmetric = map_lattice((0.001, 0.0, 0.3), (0.01, 0.01, 0.1), symmetric=True, points=5)
    assert [len(a) for a in symmetric] == [5, 5, 1] and symmetric[2][0] == 0.0
    assert symmetric[0][0] == pytest.approx(0.001 - 0.03)


# ---------------------------------------------------------------------------------------------------------
# One map per robot.


def _two_maps(tmp_path, name="box"):
    """A copied object with a floating hand's map and a WAM map of different values; returns (path, floating
    values, WAM values)."""
    path = _copy_object(tmp_path, name)
    rng = np.random.default_rng(7)
    floating, wam = rng.uniform(0, 1, (5, 5, 5)), rng.uniform(0, 1, (5, 5, 5))
    save_goal_map(goal_map_path(path, name), _map(floating, info={"object": name, "robot": "floating"}))
    save_goal_map(goal_map_path(path, name, "wam"), _map(wam, info={"object": name, "robot": "wam"}))
    return path, floating, wam


def test_each_robot_has_its_own_map_file(tmp_path):
    path = tmp_path / "objects" / "box.yaml"
    assert goal_map_path(path, "box") == tmp_path / "goal_maps" / "box.npz"
    assert goal_map_path(path, "box", "floating") == tmp_path / "goal_maps" / "box.npz"
    assert goal_map_path(path, "box", "wam") == tmp_path / "goal_maps" / "box.wam.npz"
    with pytest.raises(ValueError, match="unknown robot 'ur5'"):
        goal_map_path(path, "box", "ur5")


def test_the_goal_set_of_each_robot_carries_that_robots_map(tmp_path):
    path, floating, wam = _two_maps(tmp_path)
    spec = load_object(path)
    assert np.array_equal(spec.success_map.values, floating)
    assert set(spec.robot_success_maps) == {"wam"}
    assert np.array_equal(goal_success_map(spec, "wam").values, wam)
    assert np.array_equal(goal_offset_region(spec, robot="wam").success_map.values, wam)
    assert np.array_equal(goal_offset_region(spec, robot="floating").success_map.values, floating)
    assert goal_offset_region(spec, "inscribed", robot="wam").success_map is None
    assert borrowed_map_note(spec, "wam") is None and borrowed_map_note(spec, "floating") is None


def test_a_robot_without_a_map_borrows_the_floating_hands_and_says_so(tmp_path):
    path = _copy_object(tmp_path, "box")
    assert goal_offset_region(load_object(path), robot="wam").success_map is None
    assert borrowed_map_note(load_object(path), "wam") is None        # nothing to borrow: the inscribed set
    floating = np.random.default_rng(8).uniform(0, 1, (5, 5, 5))
    save_goal_map(goal_map_path(path, "box"), _map(floating, info={"object": "box", "robot": "floating"}))
    spec = load_object(path)
    assert spec.robot_success_maps == {}
    assert np.array_equal(goal_offset_region(spec, robot="wam").success_map.values, floating)
    note = borrowed_map_note(spec, "wam")
    assert "no success map measured on the wam (goal_maps/box.wam.npz)" in note
    assert "reads the floating hand's (goal_maps/box.npz)" in note
    assert borrowed_map_note(spec, "wam", "inscribed") is None and borrowed_map_note(spec, "floating") is None


def test_an_episode_on_the_wam_reads_the_wam_map_and_says_once_when_it_borrows(tmp_path, capsys):
    """The robot reaches the goal set where the closed loop builds it (make_procedure), and the borrowed map's
    line is printed once per object and robot in a process."""
    from wrt_drake.scenario import scenario_from_dict
    from wrt_drake.systems.closed_loop import make_procedure
    path = _copy_object(tmp_path, "box")
    floating = np.random.default_rng(9).uniform(0, 1, (5, 5, 5))
    save_goal_map(goal_map_path(path, "box"), _map(floating, info={"object": "box", "robot": "floating"}))
    spec = load_object(path)
    wam_scenario = scenario_from_dict({"robot": "wam", "object_file": str(path)})
    for _ in range(2):
        procedure = make_procedure("open-loop", spec, 0.9, scenario=wam_scenario)
        assert np.array_equal(procedure.region.success_map.values, floating)
    assert capsys.readouterr().err.count("no success map measured on the wam") == 1
    wam = np.random.default_rng(10).uniform(0, 1, (5, 5, 5))
    save_goal_map(goal_map_path(path, "box", "wam"), _map(wam, info={"object": "box", "robot": "wam"}))
    spec = load_object(path)
    assert np.array_equal(make_procedure("open-loop", spec, 0.9, scenario=wam_scenario).region.success_map.values,
                          wam)
    floating_scenario = scenario_from_dict({"robot": "floating", "object_file": str(path)})
    assert np.array_equal(make_procedure("open-loop", spec, 0.9, scenario=floating_scenario).region.success_map
                          .values, floating)
    assert "success map" not in capsys.readouterr().err


@pytest.mark.parametrize("file_robot, info_robot", [("wam", "floating"), ("floating", "wam"), ("wam", None)])
def test_a_map_of_another_robot_in_a_robots_file_is_an_error_naming_the_file(tmp_path, file_robot, info_robot):
    path = _copy_object(tmp_path, "box")
    info = {"object": "box"} if info_robot is None else {"object": "box", "robot": info_robot}
    target = goal_map_path(path, "box", file_robot)
    save_goal_map(target, _map(1.0, info=info))
    with pytest.raises(ObjectSpecError, match=rf"goal_maps/{target.name}: robot: {info_robot!r} is not the robot "
                                              rf"'{file_robot}' this file is for"):
        load_object(path)


def test_the_floating_hands_region_is_bit_identical_with_a_wam_map_beside_it(tmp_path):
    """The floating hand's goal set reads goal_maps/NAME.npz as before: the committed pitcher's map, array for
    array, and the same risk to the last bit whether or not a WAM map sits beside it."""
    bundled = load_object("brita_pitcher")
    committed = load_goal_map(object_dir().parent / "goal_maps" / "brita_pitcher.npz", "brita_pitcher")
    region = goal_offset_region(bundled)
    assert region.success_map is goal_offset_region(bundled, robot="floating").success_map is bundled.success_map
    for key in ("values", "outcomes"):
        assert np.array_equal(getattr(region.success_map, key), getattr(committed, key))
    assert (region.success_map.lower, region.success_map.spacing) == (committed.lower, committed.spacing)

    path = _copy_object(tmp_path, "brita_pitcher")
    shutil.copytree(object_dir().parent / "goal_maps", tmp_path / "goal_maps",
                    ignore=shutil.ignore_patterns("*.partial.json", "*.wam.npz"))
    belief = initial_belief((0.002, -0.003, 0.01), (0.01, 0.01, 0.1), shape=(9, 9, 9))
    before = risk(belief, goal_offset_region(load_object(path)), w_hat=(0.0, 0.0, 0.0))
    save_goal_map(goal_map_path(path, "brita_pitcher", "wam"),
                  _map(0.5, half=(0.05, 0.05, THETA_20), info={"object": "brita_pitcher", "robot": "wam"}))
    with_wam = load_object(path)
    assert with_wam.robot_success_maps                              # the WAM's map is there ...
    after = risk(belief, goal_offset_region(with_wam), w_hat=(0.0, 0.0, 0.0))
    assert after == before                                          # ... and the floating hand does not see it
    assert risk(belief, goal_offset_region(with_wam, robot="wam"), w_hat=(0.0, 0.0, 0.0)) != before


def test_calibrate_goal_map_writes_the_robots_file_and_records_the_robot(tmp_path, monkeypatch, capsys):
    """``calibrate-goal --map --robot wam`` writes goal_maps/NAME.wam.npz (the floating hand's file is left
    alone), and the object then carries it for the WAM. The physics oracle is replaced by a rule."""
    from wrt_drake.app import calibrate_cmd
    from wrt_drake.cli import main
    path = _copy_object(tmp_path, "box")
    monkeypatch.setattr(calibrate_cmd, "grasp_oracle", lambda scenario: (lambda e: bool(e[0] <= 0.0)))
    floating = np.random.default_rng(11).uniform(0, 1, (5, 5, 5))
    save_goal_map(goal_map_path(path, "box"), _map(floating, info={"object": "box", "robot": "floating"}))
    floating_bytes = goal_map_path(path, "box").read_bytes()
    assert main(["calibrate-goal", "--object-file", str(path), "--robot", "wam", "--map", "--points", "3",
                 "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["robot"] == "wam" and report["file"] == str(goal_map_path(path, "box", "wam"))
    assert goal_map_path(path, "box").read_bytes() == floating_bytes
    measured = load_goal_map(goal_map_path(path, "box", "wam"), "box", "wam")
    assert measured.info["robot"] == "wam"
    ex = np.meshgrid(*measured.axes(), indexing="ij")[0]
    assert np.array_equal(measured.outcomes, (ex <= 0.0).astype(float))
    assert np.array_equal(goal_offset_region(load_object(path), robot="wam").success_map.values, measured.values)
    assert not list((tmp_path / "goal_maps").glob("*.partial.json"))


# ---------------------------------------------------------------------------------------------------------
# The command's errors.


@pytest.mark.parametrize("argv, message", [
    (["--object", "box", "--points", "5"], "--points only with --map"),
    (["--object", "box", "--map", "--out", "map.yaml"], "must end in .npz"),
    (["--object", "box", "--map", "--points", "2"], "must be in [3, 41]"),
    (["--object", "box", "--map", "--extent", "0.01", "0", "5"], "argument --extent"),
    (["--object", "no_such_object", "--map"], "unknown object"),
])
def test_calibrate_goal_map_refuses_bad_input_with_status_2(argv, message, tmp_path, capsys, monkeypatch):
    from wrt_drake.cli import main
    monkeypatch.chdir(tmp_path)
    try:
        status = main(["calibrate-goal", *argv])
    except SystemExit as exit_:      # argparse's own usage errors
        status = exit_.code
    assert status == 2
    assert message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())    # nothing written


def test_a_partial_file_of_another_lattice_is_not_resumed(tmp_path):
    from wrt_drake.app.calibrate_cmd import _resumed
    header = {"object": "box", "robot": "floating", "axes": [[0.0, 1.0], [0.0, 1.0], [0.0]]}
    partial = tmp_path / "box.npz.partial.json"
    partial.write_text(json.dumps({**header, "outcomes": {"0": 1, "3": 0}}))
    assert _resumed(partial, header) == {0: 1, 3: 0}
    assert _resumed(partial, {**header, "robot": "wam"}) == {}


# ---------------------------------------------------------------------------------------------------------
# The committed maps in physics.

MAPPED = [(name, "floating") for name in ("brita_pitcher", "spray_bottle", "tea_box")
          if load_object(name).success_map is not None]
MAPPED += [(name, robot) for name in ("brita_pitcher", "power_drill", "giant_tea_cup", "spray_bottle", "cooler")
           for robot in load_object(name).robot_success_maps]


@pytest.mark.slow
@pytest.mark.parametrize("name, robot", MAPPED)
def test_the_committed_map_says_what_physics_does(name, robot):
    """One lattice point the map is sure succeeds (1 after smoothing) does succeed, and one it is sure fails
    (0) does fail, on the robot the map was measured on."""
    from wrt_drake.app.calibrate_cmd import grasp_oracle
    from wrt_drake.scenario import scenario_from_dict
    success_map = goal_success_map(load_object(name), robot)
    assert success_map.info["robot"] == robot
    grids = np.stack(np.meshgrid(*success_map.axes(), indexing="ij"), axis=-1)
    distance = np.linalg.norm((grids - np.asarray(success_map.center)) / np.asarray(success_map.half_extent), axis=-1)
    sure_success = np.argwhere(success_map.values == 1.0)
    sure_failure = np.argwhere(success_map.values == 0.0)
    assert len(sure_success) and len(sure_failure)
    # The surest of each: the success nearest the box's centre, the failure nearest it (the hardest to get right).
    success = tuple(min(sure_success, key=lambda i: distance[tuple(i)]))
    failure = tuple(min(sure_failure, key=lambda i: distance[tuple(i)]))
    oracle = grasp_oracle(scenario_from_dict({"robot": robot, "object": name}))
    assert oracle(grids[success]) is True
    assert oracle(grids[failure]) is False
