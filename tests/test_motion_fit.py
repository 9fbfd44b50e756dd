"""The transition model fitted to records (wrt_drake.belief.motion_fit), its file, its command and its use."""

import json
import shutil

import numpy as np
import pytest
import yaml

from wrt_drake.belief.estimator import StateEstimator
from wrt_drake.belief.grid import Belief, PoseGrid
from wrt_drake.belief.motion_fit import (MIN_STEPS, MotionData, MotionStep, PoseMetric, bump_pose, fit_bump_model,
                                         fit_object, log_likelihoods, mean_log_likelihood, record_steps,
                                         split_trials)
from wrt_drake.belief.motion_model import ARM_CONTACT, FINGER_CONTACT, MotionModel, contact_type
from wrt_drake.belief.transition import BumpModel, bump_targets, predict_contact
from wrt_drake.cli import main as cli_main
from wrt_drake.objects.spec import ObjectSpecError, load_object
from wrt_drake.systems.episode_step import EpisodeStep, contact_records
from wrt_drake.task.observation import Aspect, Contact, Observation

COM_O = np.array([0.01, -0.005, 0.04])
#: The known mixture the synthetic steps are drawn from (gains unlike today's, so that recovering them means
#: something).
TRUE_MODEL = BumpModel(p_bump=0.3, sigma_stay=0.001, sigma_bump=0.006, metres_per_unit_force=0.004,
                       radians_per_unit_torque=0.5)


def draw_step(rng, model: BumpModel, wrt="goal", trial="t0", aspect="f1", n_contacts=None, com_O=COM_O):
    """One step: a random pose and contacts, the next pose drawn from ``model``'s mixture (in d_p: theta's
    spread is sigma / 0.1)."""
    w = np.array([rng.normal(0, 0.02), rng.normal(0, 0.02), rng.uniform(-np.pi, np.pi)])
    n = int(rng.integers(1, 4)) if n_contacts is None else n_contacts
    points = np.c_[rng.normal(0, 0.05, (n, 2)), rng.uniform(0.0, 0.1, n)]
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    if rng.random() < model.p_bump:
        mean, sigma = bump_pose(w, com_O, points, normals, model), model.sigma_bump
    else:
        mean, sigma = w.copy(), model.sigma_stay
    after = mean + np.array([rng.normal(0, sigma), rng.normal(0, sigma), rng.normal(0, sigma / 0.1)])
    return MotionStep(object="box", trial_id=trial, wrt=wrt, before=w, after=after, points_W=points,
                      normals_W=normals, aspects=(aspect,) * n)


def test_the_fit_recovers_a_known_mixture():
    """3000 steps from TRUE_MODEL: every parameter within 10 % (p_bump within 0.03)."""
    rng = np.random.default_rng(7)
    steps = [draw_step(rng, TRUE_MODEL) for _ in range(3000)]
    data = MotionData.from_steps(steps, COM_O, PoseMetric())
    fit = fit_bump_model(data)
    got = fit.model
    assert fit.gains_fitted
    assert got.p_bump == pytest.approx(TRUE_MODEL.p_bump, abs=0.03)
    assert got.sigma_stay == pytest.approx(TRUE_MODEL.sigma_stay, rel=0.1)
    assert got.sigma_bump == pytest.approx(TRUE_MODEL.sigma_bump, rel=0.1)
    assert got.metres_per_unit_force == pytest.approx(TRUE_MODEL.metres_per_unit_force, rel=0.1)
    assert got.radians_per_unit_torque == pytest.approx(TRUE_MODEL.radians_per_unit_torque, rel=0.1)
    # a maximum of the likelihood: at least the true model's, and well above today's fixed model
    assert fit.mean_log_likelihood >= mean_log_likelihood(TRUE_MODEL, data) - 1e-6
    assert fit.mean_log_likelihood > mean_log_likelihood(BumpModel(), data) + 0.5


def test_gains_are_kept_when_the_contacts_push_nowhere():
    """Two opposite contacts through the centre of mass: zero net force and torque, nothing to fit the gains
    from; they stay today's."""
    rng = np.random.default_rng(3)
    steps = []
    for _ in range(400):
        step = draw_step(rng, TRUE_MODEL, n_contacts=1)
        w = step.before
        c, s = np.cos(w[2]), np.sin(w[2])
        com = np.array([w[0] + c * COM_O[0] - s * COM_O[1], w[1] + s * COM_O[0] + c * COM_O[1], 0.05])
        points = np.stack([com + [0.03, 0, 0], com - [0.03, 0, 0]])
        normals = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
        steps.append(MotionStep("box", "t", "goal", w, step.after, points, normals, ("f1", "f2")))
    fit = fit_bump_model(MotionData.from_steps(steps, COM_O, PoseMetric()))
    assert not fit.gains_fitted
    assert fit.model.metres_per_unit_force == BumpModel().metres_per_unit_force
    assert fit.model.radians_per_unit_torque == BumpModel().radians_per_unit_torque


def test_bump_pose_is_the_grid_bump_at_every_cell():
    """The continuous bump is the one the grid's transition uses (bump_targets), cell by cell."""
    grid = PoseGrid(center=np.array([0.01, -0.02, 0.3]), half_extent=np.array([0.02, 0.02, 0.5]), shape=(5, 4, 3))
    points = np.array([[0.05, 0.0, 0.04], [-0.02, 0.03, 0.06]])
    normals = np.array([[0.8, 0.6, 0.0], [0.0, -1.0, 0.0]])
    model = BumpModel(metres_per_unit_force=0.02, radians_per_unit_torque=0.7)
    targets = bump_targets(grid, COM_O, points, normals, model)
    W = grid.poses()
    for index in np.ndindex(grid.shape):
        assert np.allclose(bump_pose(W[index], COM_O, points, normals, model), targets[index], atol=1e-12)


def test_a_symmetric_object_is_not_charged_for_its_heading():
    step = MotionStep("can", "t", "goal", np.zeros(3), np.array([0.001, 0.0, 0.0]), np.array([[0.05, 0, 0.05]]),
                      np.array([[1.0, 0, 0]]), ("arm",))
    turned = MotionStep("can", "t", "goal", np.zeros(3), np.array([0.001, 0.0, 1.2]), step.points_W,
                        step.normals_W, ("arm",))
    round_metric, plain = PoseMetric.for_symmetry(True), PoseMetric()
    ll = [log_likelihoods(BumpModel(), MotionData.from_steps([s], COM_O, round_metric))[0] for s in (step, turned)]
    assert ll[0] == pytest.approx(ll[1])
    assert log_likelihoods(BumpModel(), MotionData.from_steps([turned], COM_O, plain))[0] < ll[0] - 10
    # a three-fold symmetry measures the heading modulo 120 deg
    third = MotionStep("t", "t", "goal", np.zeros(3), np.array([0.0, 0.0, 2 * np.pi / 3]), step.points_W,
                       step.normals_W, ("arm",))
    data = MotionData.from_steps([third], COM_O, PoseMetric.for_symmetry(False, 3))
    assert data.d[0, 2] == pytest.approx(0.0, abs=1e-12)


def test_the_split_is_by_trial_fixed_and_seeded():
    ids = [f"trial{i}" for i in range(12)] * 3              # several steps per trial
    fit, held = split_trials(ids, 0.3, seed=5, object_name="box")
    assert fit | held == set(ids) and not fit & held
    assert len(held) == 4
    assert split_trials(reversed(ids), 0.3, seed=5, object_name="box") == (fit, held)
    assert split_trials(ids, 0.3, seed=6, object_name="box")[1] != held
    assert split_trials(ids, 0.0, seed=5, object_name="box") == (set(ids), set())
    assert len(split_trials(["a", "b"], 0.01, seed=0, object_name="x")[1]) == 1   # at least one held out


def _step_record(step, kind="goal", wrt="goal", final=False, before=(0, 0, 0), after=(0.001, 0, 0), contacts=(),
                 map_pose=(0, 0, 0), **extra):
    record = {"step": step, "wrt": wrt, "kind": kind, "final": final, "risk": 0.5, "map_pose": list(map_pose),
              "reason": "r", "true_pose_before": list(before), "true_pose_after": list(after)}
    if contacts is not None:
        record["contacts"] = [{"aspect": a, "sensor": f"{a}_tip_ft", "p_W": [0.05, 0.0, 0.05], "n_W": [1.0, 0, 0]}
                              for a in contacts]
    return record | extra


def test_record_steps_takes_the_fitted_steps_and_the_next_map_pose():
    record = {"object": "box", "trial_id": "t1", "steps": [
        _step_record(0, wrt="side", kind="info", contacts=("arm", "f3"), map_pose=(0.0, 0.0, 0.0)),
        _step_record(1, contacts=(), map_pose=(0.002, 0.0, 0.0)),
        _step_record(2, kind="reorient", wrt="turn", contacts=("f1",), after=(0, 0, 0.5)),
        _step_record(3, contacts=("f1",), outcome="unreachable"),
        _step_record(4, contacts=None),                                    # recorded before contacts were
        _step_record(5, final=True, contacts=("f1", "f2", "f3"), map_pose=(0.004, 0.0, 0.0))]}
    found = record_steps(record)
    assert [s.wrt for s in found.steps] == ["side", "goal"]
    first, second = found.steps
    assert first.aspects == ("arm", "f3") and first.points_W.shape == (2, 3)
    assert np.allclose(first.map_after, [0.002, 0.0, 0.0]) and np.allclose(second.map_after, [0.0, 0.0, 0.0])
    assert not second.has_contact
    assert len(found.reorientations) == 1 and found.without_contacts_record == 1
    assert first.group("contact") == ARM_CONTACT and first.group("wrt") == "side"


def test_a_step_record_keeps_its_contacts_and_old_records_still_load():
    contact = Contact(sensor="f1_tip_ft", kind="fingertip_ft", p_W=np.array([0.1, 0.2, 0.3]),
                      n_W=np.array([0.0, 1.0, 0.0]))
    step = EpisodeStep(step=0, wrt="goal", kind="goal", final=False, risk=0.3, map_pose=[0, 0, 0], reason="r",
                       contacts=contact_records([("f1", contact)]))
    back = EpisodeStep.from_record(json.loads(json.dumps(step.to_record())))
    assert back.contacts == [{"aspect": "f1", "sensor": "f1_tip_ft", "p_W": [0.1, 0.2, 0.3], "n_W": [0.0, 1.0, 0.0]}]
    old = {k: v for k, v in step.to_record().items() if k != "contacts"}
    assert EpisodeStep.from_record(old).contacts is None


def test_small_groups_fall_back_to_the_object_and_small_objects_to_the_fixed_model():
    rng = np.random.default_rng(11)
    wide = BumpModel(p_bump=0.5, sigma_stay=0.003, sigma_bump=0.012)
    steps = ([draw_step(rng, TRUE_MODEL, wrt="goal", trial=f"g{i % 10}") for i in range(3 * MIN_STEPS)]
             + [draw_step(rng, wide, wrt="side", trial=f"s{i % 10}") for i in range(3 * MIN_STEPS)]
             + [draw_step(rng, TRUE_MODEL, wrt="top", trial="p0") for _ in range(MIN_STEPS - 1)])
    fit = fit_object("box", steps[::2], steps[1::2], COM_O, PoseMetric(), by="wrt")
    assert set(fit.group_fits) == {"goal", "side"}
    assert fit.group_sizes["top"] < MIN_STEPS
    motion = fit.motion
    assert motion.bump_for("top") == motion.default
    assert motion.bump_for("side").sigma_stay > 2 * motion.bump_for("goal").sigma_stay
    assert fit.held_out_fitted > fit.held_out_object > fit.held_out_fixed
    few = fit_object("box", steps[:MIN_STEPS - 1], steps[MIN_STEPS:], COM_O, PoseMetric())
    assert few.motion is None and np.isnan(few.held_out_fitted) and np.isfinite(few.held_out_fixed)


def _parameters(p_bump, sigma_stay):
    return {"p_bump": p_bump, "sigma_stay": sigma_stay, "sigma_bump": 0.005, "metres_per_unit_force": 0.003,
            "radians_per_unit_torque": 0.4}


@pytest.fixture
def models_copy(tmp_path, monkeypatch):
    """A models folder holding the bundled box (and no motion files), in place of the bundled one."""
    models = tmp_path / "models"
    (models / "objects").mkdir(parents=True)
    shutil.copy(load_object("box").source, models / "objects" / "box.yaml")
    monkeypatch.setenv("WRT_DRAKE_MODELS", str(models))
    return models


def test_a_motion_file_reaches_the_objects_estimator(models_copy):
    from wrt_drake.systems.closed_loop import object_estimator

    assert load_object("box").motion is None
    assert object_estimator(load_object("box")).motion is None
    (models_copy / "motion").mkdir()
    (models_copy / "motion" / "box.yaml").write_text(yaml.safe_dump({
        "object": "box", "by": "wrt", "default": _parameters(0.05, 0.0007), "groups": {"goal": _parameters(0.1, 0.0004)}}))
    estimator = object_estimator(load_object("box"))

    def observation(wrt):
        contact = Contact("f1_tip_ft", "fingertip_ft", np.array([0.03, 0.0, 0.04]), np.array([1.0, 0.0, 0.0]))
        aspect = Aspect("f1", np.eye(4)[None], np.zeros((1, 8)), (contact,), True)
        return Observation(wrt, np.eye(4), (aspect,), np.zeros(3))

    goal, side = estimator.bump_model(observation("goal")), estimator.bump_model(observation("side_touch"))
    assert (goal.p_bump, goal.sigma_stay) == (0.1, 0.0004)
    assert (side.p_bump, side.sigma_stay, side.radians_per_unit_torque) == (0.05, 0.0007, 0.4)
    # and the prediction blurs with it: the goal's narrower stay keeps more mass on the starting cell
    grid = PoseGrid(center=np.zeros(3), half_extent=np.array([0.01, 0.01, 0.1]), shape=(11, 11, 11))
    p = np.zeros(grid.shape)
    p[5, 5, 5] = 1.0
    belief = Belief(grid, p)
    predicted = estimator.predict(belief, observation("goal"))
    expected = predict_contact(belief, estimator.com_O, np.array([[0.03, 0.0, 0.04]]), np.array([[1.0, 0.0, 0.0]]), goal)
    assert np.allclose(predicted.p, expected.p)
    assert predicted.p[5, 5, 5] > estimator.predict(belief, observation("side_touch")).p[5, 5, 5]
    assert StateEstimator(estimator.observation_model, estimator.com_O).bump_model(observation("goal")) == BumpModel()


def test_a_motion_file_of_another_object_or_with_a_bad_value_is_refused(models_copy):
    (models_copy / "motion").mkdir()
    path = models_copy / "motion" / "box.yaml"
    path.write_text(yaml.safe_dump({"object": "can", "default": _parameters(0.05, 0.001)}))
    with pytest.raises(ObjectSpecError, match="'can' is not the object 'box'"):
        load_object("box")
    path.write_text(yaml.safe_dump({"object": "box", "default": _parameters(1.0, 0.001)}))
    with pytest.raises(ObjectSpecError, match=r"box.yaml: default.p_bump: must be in \(0, 1\)"):
        load_object("box")
    path.write_text(yaml.safe_dump({"object": "box", "default": _parameters(0.2, 0.001), "by": "sensor"}))
    with pytest.raises(ObjectSpecError, match="by"):
        load_object("box")


def test_contact_types():
    assert contact_type(["arm", "f2"]) == ARM_CONTACT and contact_type(["f1", "f2"]) == FINGER_CONTACT
    model = MotionModel(BumpModel(), by="contact", groups={ARM_CONTACT: BumpModel(p_bump=0.5)})
    assert model.bump_for("goal", ["arm"]).p_bump == 0.5 and model.bump_for("goal", ["f1"]) == BumpModel()
    with pytest.raises(ValueError, match="unknown grouping"):
        MotionModel(BumpModel(), by="sensor")


# ----------------------------------------------------------------------------------------------
# The command.


def synthetic_records(model: BumpModel, trials=12, steps=8, seed=0, object_name="box", com_O=COM_O):
    """Campaign records whose goal steps moved the object as ``model`` says (centre of mass ``com_O``)."""
    rng = np.random.default_rng(seed)
    records = []
    for t in range(trials):
        steps_ = []
        for k in range(steps):
            step = draw_step(rng, model, com_O=com_O)
            contacts = [{"aspect": "f1", "sensor": f"s{i}", "p_W": p.tolist(), "n_W": n.tolist()}
                        for i, (p, n) in enumerate(zip(step.points_W, step.normals_W))]
            steps_.append(_step_record(k, before=step.before.tolist(), after=step.after.tolist(), contacts=None)
                          | {"contacts": contacts})
        records.append({"trial_id": f"{object_name}-{t}", "object": object_name, "status": "grasped",
                        "steps": steps_})
    return records


def write_run(folder, records):
    folder.mkdir(parents=True)
    (folder / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return folder


def test_fit_motion_writes_a_file_the_object_picks_up(tmp_path, models_copy, capsys):
    from wrt_drake.objects.geometry import object_geometry

    com_O = np.asarray(object_geometry(load_object("box")).center_of_mass)
    run = write_run(tmp_path / "run", synthetic_records(TRUE_MODEL, com_O=com_O))
    assert cli_main(["fit-motion", str(run), "--write-objects", "--by", "object", "--seed", "1"]) == 0
    out = capsys.readouterr().out
    assert "box" in out and "fitted" in out
    motion = load_object("box").motion
    assert motion is not None and motion.by == "object"
    assert motion.default.p_bump == pytest.approx(TRUE_MODEL.p_bump, abs=0.12)
    assert motion.default.sigma_stay == pytest.approx(TRUE_MODEL.sigma_stay, rel=0.25)
    assert motion.fit["held_out_mean_log_likelihood"]["fitted"] > motion.fit["held_out_mean_log_likelihood"]["fixed"]
    # --out: every object's document in one file, nothing written beside the objects
    (models_copy / "motion" / "box.yaml").unlink()
    assert cli_main(["fit-motion", str(run), "--out", str(tmp_path / "fit.yaml"), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["object"] == "box" and rows[0]["beats_fixed"]
    assert yaml.safe_load((tmp_path / "fit.yaml").read_text())["box"]["object"] == "box"
    assert load_object("box").motion is None


def test_fit_motion_bad_input_exits_2_and_writes_nothing(tmp_path, models_copy, capsys):
    out = tmp_path / "fit.yaml"
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli_main(["fit-motion", str(empty), "--out", str(out)]) == 2
    assert "not a campaign folder" in capsys.readouterr().err
    assert cli_main(["fit-motion", str(tmp_path / "nowhere"), "--out", str(out)]) == 2
    assert "no such folder" in capsys.readouterr().err
    blank = write_run(tmp_path / "blank", [])
    assert cli_main(["fit-motion", str(blank), "--out", str(out)]) == 2
    assert "holds no trial records" in capsys.readouterr().err
    run = write_run(tmp_path / "run", synthetic_records(TRUE_MODEL, trials=3))
    assert cli_main(["fit-motion", str(run), "--objects", "can", "--out", str(out)]) == 2
    assert "no records of can" in capsys.readouterr().err
    old = synthetic_records(TRUE_MODEL, trials=3)
    for record in old:
        for step in record["steps"]:
            del step["contacts"]
    old_run = write_run(tmp_path / "old", old)
    assert cli_main(["fit-motion", str(old_run), "--write-objects"]) == 2
    assert "recorded without their contacts" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        cli_main(["fit-motion", str(run), "--held-out", "1.0"])
    assert exit_.value.code == 2
    assert not out.exists() and not (models_copy / "motion").exists()


def test_every_bundled_motion_file_loads_and_beat_the_fixed_model_on_held_out_steps():
    from wrt_drake import resources

    files = sorted((resources.models_dir() / "motion").glob("*.yaml"))
    assert files, "no bundled motion files"
    for path in files:
        motion = load_object(path.stem).motion
        assert motion is not None and motion.source == path
        score = motion.fit["held_out_mean_log_likelihood"]
        assert score["fitted"] > score["fixed"], path.name
