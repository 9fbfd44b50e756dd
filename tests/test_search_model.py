"""The lookahead search's model of an update, and the planner's prediction error (issue 16, item 3)."""

import json

import numpy as np
import pytest

from wrt_drake.experiments.prediction import prediction_error, prediction_error_of, prediction_pairs
from wrt_drake.systems.episode_step import EpisodeStep


def _step(step, risk, predicted=None, **more):
    record = {"step": step, "wrt": "probe", "kind": "info", "final": False, "risk": risk,
              "map_pose": [0.0, 0.0, 0.0], "reason": "test"}
    if predicted is not None:
        record["predicted_risk"] = predicted
    return record | more


def _record(name, steps):
    return {"trial_id": f"{name}-{len(steps)}-{steps[0]['risk']}", "object": name, "steps": steps}


def test_the_prediction_error_pairs_each_prediction_with_the_next_steps_risk():
    """realised - predicted per step: the next step's risk (the belief after the action) against the step's
    prediction; a final step, an action that was not executed, the step before an in-place lift and a record
    without predictions give no pair. Bias and MAE by hand: box errors +0.1 and -0.3, cup +0.2."""
    box = _record("box", [_step(0, 0.9, 0.5), _step(1, 0.6, 0.5), _step(2, 0.2, 0.1, final=True)])
    box2 = _record("box", [_step(0, 0.8, 0.4, outcome="unreachable"), _step(1, 0.8, 0.3),
                           _step(2, 0.0, 0.5), _step(3, 0.1, None, final=True)])
    cup = _record("cup", [_step(0, 0.7, 0.3), _step(1, 0.5, 0.2, final=False), _step(2, 0.4, None, final=True,
                                                                                    in_place=True)])
    old = _record("cup", [_step(0, 0.9), _step(1, 0.4, final=True)])       # a record from before the field
    assert [(p["predicted"], p["realised"]) for p in prediction_pairs(box)] == [(0.5, 0.6), (0.5, 0.2)]
    assert [(p["predicted"], p["realised"]) for p in prediction_pairs(box2)] == [(0.3, 0.0), (0.5, 0.1)]
    assert prediction_pairs(old) == []
    error = prediction_error([box, box2, cup, old])
    errors = [0.1, -0.3, -0.3, -0.4, 0.2]   # box: 0.6-0.5, 0.2-0.5; box2: 0.0-0.3, 0.1-0.5; cup: 0.5-0.3
    assert error["overall"]["pairs"] == 5
    assert error["overall"]["bias"] == pytest.approx(np.mean(errors))
    assert error["overall"]["mae"] == pytest.approx(np.mean(np.abs(errors)))
    assert error["objects"]["cup"] == pytest.approx({"pairs": 1, "bias": 0.2, "mae": 0.2})
    assert error["objects"]["box"]["bias"] == pytest.approx(np.mean(errors[:4]))


def test_campaign_folders_are_read_and_an_empty_one_is_named(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    record = _record("box", [_step(0, 0.9, 0.5), _step(1, 0.6, None, final=True)])
    (run / "results.jsonl").write_text(json.dumps(record) + "\n")
    assert prediction_error_of([run])["overall"] == pytest.approx({"pairs": 1, "bias": 0.1, "mae": 0.1})
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(FileNotFoundError, match="empty"):
        prediction_error_of([run, empty])


def test_a_step_record_keeps_its_prediction_and_an_old_record_still_loads():
    step = EpisodeStep(step=0, wrt="probe", kind="info", final=False, risk=0.9, map_pose=[0.0, 0.0, 0.0],
                       reason="test", predicted_risk=0.4, search_value=0.2)
    record = step.to_record()
    assert record["predicted_risk"] == 0.4 and record["search_value"] == 0.2
    assert EpisodeStep.from_record(record) == step
    old = {k: v for k, v in record.items() if k not in ("predicted_risk", "search_value")}
    assert EpisodeStep.from_record(old).predicted_risk is None


# --- the search's simulated update against the estimator's -------------------------------------------------

from wrt_drake.belief.grid import LOW_UNCERTAINTY, Belief, initial_belief  # noqa: E402
from wrt_drake.belief.estimator import StateEstimator  # noqa: E402
from wrt_drake.belief.transition import predict_contact  # noqa: E402
from wrt_drake.objects.geometry import object_geometry  # noqa: E402
from wrt_drake.objects.spec import load_object  # noqa: E402
from wrt_drake.planning.nominal import FINGERTIP_SENSORS  # noqa: E402
from wrt_drake.planning.procedures import prepare_search  # noqa: E402
from wrt_drake.planning.risk import risk  # noqa: E402
from wrt_drake.planning.search_model import NodeTransition  # noqa: E402
from wrt_drake.robot import barrett  # noqa: E402
from wrt_drake.task.object_goal import goal_grasp_region, goal_offset_region  # noqa: E402
from wrt_drake.task.observation import Aspect, Contact  # noqa: E402
from wrt_drake.task.wrt_library import wrt_set  # noqa: E402

pytestmark = pytest.mark.xdist_group("search")


@pytest.fixture(scope="module")
def box():
    """The box's estimator and its searches on the low level's grid, the estimator's model and the paper's."""
    spec = load_object("box")
    geometry = object_geometry(spec)
    estimator = StateEstimator.for_object(geometry)
    prior = initial_belief((0.0, 0.0, 0.0), LOW_UNCERTAINTY)
    args = (wrt_set(spec, geometry), estimator.observation_model.sdf, prior.grid, np.array(LOW_UNCERTAINTY),
            goal_grasp_region(spec))
    return spec, estimator, prior.grid, prepare_search(*args, model=estimator), prepare_search(*args)


def _sparse(belief):
    flat = belief.p.ravel()
    support = np.nonzero(flat > 1e-12 * flat.max())[0]
    return support, flat[support] / flat[support].sum()


def _map_cluster_child(search, j, belief):
    """The search's child of WRT ``j`` for the cluster of the MAP cell, and that cluster's representative
    offset (its most likely cell)."""
    support, p = _sparse(belief)
    offsets = search.index.of(search.index.cells[support[np.argmax(p)]], support)
    labels = search.actions[j].observations.labels[offsets]
    keep = labels == labels[np.argmax(p)]
    cells, child = search.estimator_update(j, support, p, offsets, keep, NodeTransition(search.grid, support, p))
    rep = int(offsets[np.flatnonzero(keep)[np.argmax(p[keep])]])
    dense = np.zeros(search.grid.num_cells)
    dense[cells] = child
    return dense, rep


def _tip_contacts(features, rep):
    slots = [s for s in range(3) if features.touched[rep, s]]
    return slots, np.stack([features.location[rep, s] for s in slots]), np.stack([features.normal[rep, s] for s in slots])


def test_the_search_moves_a_belief_as_the_estimators_transition_does(box):
    """After the box's goal WRT at the MAP pose, the search's predicted belief (before the likelihood) against
    the estimator's ``predict_contact`` for the same fingertip contacts: within 0.02 in total variation (the
    search takes the bump's torque about the MAP pose's centre of mass and shifts a blurred belief; the
    estimator does it per cell)."""
    _, estimator, grid, search, _ = box
    belief = Belief.gaussian(grid, (0.004, 0.004, np.deg2rad(1.5)), mean=(0.002, -0.001, 0.0))
    support, p = _sparse(belief)
    w_hat = search.index.cells[support[np.argmax(p)]]
    offsets = search.index.of(w_hat, support)
    features = search.actions[0].features
    rep = int(offsets[np.argmax(p)])
    bump = search.model.bump("goal")
    assert bump is estimator.bump                              # the estimator's own parameter object
    cells, mass = NodeTransition(grid, support, p).predict(bump, features.bump(rep, estimator.com_O, w_hat[2], bump))
    _, points, normals = _tip_contacts(features, rep)
    points_W = points + np.array([w_hat[0], w_hat[1], 0.0])   # the instantiation frame is w_hat's (theta 0)
    expected = predict_contact(belief, estimator.com_O, points_W, normals, estimator.bump).p.ravel()
    mine = np.zeros(grid.num_cells)
    mine[cells] = mass
    assert abs(w_hat[2]) < 1e-12
    assert 0.5 * np.abs(mine / mine.sum() - expected).sum() < 0.02


def test_a_search_child_is_the_estimators_update_of_the_same_observation(box):
    """The search's child after the box's goal WRT (the cluster of the MAP cell) against the estimator's update
    by the same nominal observation's fingertip contacts (its ``predict_contact`` and the observation model's
    contact likelihood; the swept-path terms, which a nominal observation does not give, left out): within
    0.15 in total variation and 0.03 in the goal grasp's risk. The noise-free search's child of the same
    cluster is the prior's cells, so its risk is the prior's; the estimator's contact blur makes it higher."""
    spec, estimator, grid, search, _ = box
    belief = Belief.gaussian(grid, (0.004, 0.004, np.deg2rad(1.5)))
    child, rep = _map_cluster_child(search, 0, belief)
    slots, points, normals = _tip_contacts(search.actions[0].features, rep)
    aspect = Aspect("arm", np.eye(4)[None], np.zeros((1, 8)), (), True)
    pairs = [(aspect, Contact(barrett.SENSORS[FINGERTIP_SENSORS[s]].name, "fingertip_ft", points[n], normals[n]))
             for n, s in enumerate(slots)]
    log_l = estimator.observation_model.contact_log_likelihood(pairs, grid).ravel()
    expected = predict_contact(belief, estimator.com_O, points, normals, estimator.bump).p.ravel() \
        * np.exp(log_l - log_l.max())
    expected /= expected.sum()
    assert 0.5 * np.abs(child - expected).sum() < 0.15
    region = goal_offset_region(spec, "inscribed")
    rho = risk(Belief(grid, child.reshape(grid.shape)), region)
    assert rho == pytest.approx(risk(Belief(grid, expected.reshape(grid.shape)), region), abs=0.03)
    assert rho > risk(belief, region) + 0.02


def test_the_feature_likelihood_locates_the_box_as_the_observation_model_does(box):
    """The likelihood of one nominal observation (the goal WRT's at zero offset: three fingertips on the box's
    flat faces) over the cells around it, from the nominal observations, against the observation model's
    contact likelihood of the same contacts: under a uniform prior their posteriors agree in mean within
    1 mm / 0.01 rad and in spread within 10 % on every axis."""
    _, estimator, grid, search, _ = box
    features = search.actions[0].features
    rep = search.index.of(np.zeros(3), np.array([np.argmin(np.abs(search.index.cells).sum(axis=1))]))[0]
    assert features.touched[rep].all()
    cells = np.arange(grid.num_cells)
    same = features.mask[search.index.of(np.zeros(3), cells)] == features.mask[rep]
    mine = features.log_likelihood(search.index.of(np.zeros(3), cells), rep, estimator.observation_model.config)
    slots, points, normals = _tip_contacts(features, rep)
    aspect = Aspect("arm", np.eye(4)[None], np.zeros((1, 8)), (), True)
    pairs = [(aspect, Contact(barrett.SENSORS[FINGERTIP_SENSORS[s]].name, "fingertip_ft", points[n], normals[n]))
             for n, s in enumerate(slots)]
    model = estimator.observation_model.contact_log_likelihood(pairs, grid).ravel()
    poses = search.index.cells[same]
    moments = []
    for log_l in (mine[same], model[same]):
        w = np.exp(log_l - log_l.max())
        w /= w.sum()
        mean = w @ poses
        moments.append((mean, np.sqrt(w @ (poses - mean) ** 2)))
    (mean_a, sd_a), (mean_b, sd_b) = moments
    assert np.all(np.abs(mean_a - mean_b) < [0.001, 0.001, 0.01])
    assert np.all(np.abs(sd_a / sd_b - 1.0) < 0.1)


def test_after_a_contact_the_leaf_keeps_the_risk_the_estimators_blur_adds(box):
    """From a tight belief (the goal grasp's risk near 0) every noise-free leaf is 0: the child keeps its
    cells and nothing moves. With the estimator's model the goal probe's leaf keeps the mass its bumps move
    out of the goal set, more than the prior's risk, less than the bump's share."""
    spec, estimator, grid, search, noise_free = box
    belief = Belief.gaussian(grid, (0.002, 0.002, np.deg2rad(0.7)))
    prior_risk = risk(belief, goal_offset_region(spec, "inscribed"))
    assert prior_risk < 1e-3
    assert noise_free.search(belief.p, 1).values[0] < 1e-3
    goal = search.search(belief.p, 1).values[0]
    assert prior_risk + 0.002 < goal < estimator.bump.p_bump


def test_the_estimators_model_is_the_default_and_noise_free_remains_a_choice():
    from wrt_drake.scenario import scenario_from_dict
    from wrt_drake.typed_yaml import ConfigError

    assert scenario_from_dict({"object": "box"}).decision.search_model == "estimator"
    assert scenario_from_dict({"object": "box", "decision": {"search_model": "noise_free"}}).decision.search_model \
        == "noise_free"
    with pytest.raises(ConfigError, match="search_model"):
        scenario_from_dict({"object": "box", "decision": {"search_model": "exact"}})
