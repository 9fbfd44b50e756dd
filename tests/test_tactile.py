"""The tactile sensor model, on synthetic contact forces (no simulation)."""

import numpy as np
import pytest

from wrt_drake.systems.tactile import FINGERTIP_FT, PAD, NoiseModel, SensorSite, perturb_direction, read_sensors

PAD_SITE = SensorSite(name="palm_pad", kind=PAD, finger=None, body_index=1, geometry_ids=frozenset({10}),
                      p_BC=np.array([0.0, 0.0, 0.08]), n_B=np.array([0.0, 0.0, 1.0]))
TIP_SITE = SensorSite(name="f1_tip_ft", kind=FINGERTIP_FT, finger="f1", body_index=2,
                      geometry_ids=frozenset({20, 21}), p_BC=np.zeros(3), n_B=np.array([0.0, 1.0, 0.0]))
X_WB = {1: np.eye(4), 2: np.eye(4)}
X_WB[1][:3, 3] = [0.5, 0.0, 0.0]


def _read(forces, noise=NoiseModel()):
    return read_sensors([PAD_SITE, TIP_SITE], forces, X_WB.__getitem__, noise, time=0.1)


def test_fingertip_reports_force_weighted_location_and_force_direction():
    forces = {"f1_tip_ft": [(np.array([0.0, 0.0, 0.0]), np.array([0.0, 3.0, 0.0])),
                            (np.array([0.01, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))]}
    frame = _read(forces)
    (contact,) = frame.contacts
    assert contact.sensor == "f1_tip_ft" and contact.kind == FINGERTIP_FT
    assert contact.p_W == pytest.approx([0.0025, 0.0, 0.0])
    assert contact.n_W == pytest.approx([0.0, 1.0, 0.0])
    assert contact.force == pytest.approx(4.0)
    assert frame.finger_contacts("f1") == frame.contacts and frame.finger_contacts("f2") == ()


def test_pad_reports_its_centre_and_faces_the_object():
    frame = _read({"palm_pad": [(np.array([0.51, 0.02, 0.08]), np.array([0.0, 0.0, -2.0]))]})
    (contact,) = frame.contacts
    assert contact.p_W == pytest.approx([0.5, 0.0, 0.08])   # pad centre, not the true point
    assert contact.n_W == pytest.approx([0.0, 0.0, -1.0])   # the object's surface faces the pad
    assert np.isnan(contact.force)


def test_forces_below_threshold_are_not_contacts():
    frame = _read({"palm_pad": [(np.zeros(3), np.array([0.0, 0.0, 0.2]))],
                   "f1_tip_ft": [(np.zeros(3), np.array([0.1, 0.0, 0.0]))]},
                  NoiseModel(fingertip_threshold=0.3, pad_threshold=0.3))
    assert frame.contacts == ()


def test_noise_is_seeded_by_time_and_seed():
    forces = {"f1_tip_ft": [(np.zeros(3), np.array([0.0, 2.0, 0.0]))]}
    noisy = NoiseModel(location_sigma=0.002, normal_sigma=0.1, seed=7, period=0.002)
    a = read_sensors([TIP_SITE], forces, X_WB.__getitem__, noisy, time=0.1).contacts[0]
    b = read_sensors([TIP_SITE], forces, X_WB.__getitem__, noisy, time=0.1).contacts[0]
    c = read_sensors([TIP_SITE], forces, X_WB.__getitem__, NoiseModel(location_sigma=0.002, normal_sigma=0.1,
                                                                        seed=8, period=0.002), time=0.1).contacts[0]
    assert np.array_equal(a.p_W, b.p_W) and np.array_equal(a.n_W, b.n_W)
    assert not np.allclose(a.p_W, c.p_W)
    assert np.linalg.norm(a.n_W) == pytest.approx(1.0)


def test_normal_perturbation_has_the_stated_spread():
    rng = np.random.default_rng(0)
    n = np.array([0.0, 0.0, 1.0])
    angles = [np.arccos(np.clip(perturb_direction(n, 0.2, rng) @ n, -1, 1)) for _ in range(4000)]
    # |N(0, sigma)| has mean sigma * sqrt(2 / pi).
    assert np.mean(angles) == pytest.approx(0.2 * np.sqrt(2 / np.pi), rel=0.05)
