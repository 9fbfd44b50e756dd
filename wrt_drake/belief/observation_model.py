"""The observation model ``Pr(o | w, a)`` (section IV-A.1), evaluated for every cell of the pose grid.

Assumptions (the paper's): no false or missed contacts; the arm motion and each finger's closing are
independent aspects; the swept path is independent of the contact readings; contacts are independent.
For one aspect with swept path ``psi`` and contacts ``c``:

* no contact:  ``P_f(psi, w) = G(min(d*(psi, w), d_max); 0, sigma_p^2)``, with ``d*`` the deepest penetration of
  the swept hand into the object at the canonical pose ``w_bar``. The clip at ``d_max = 4 sigma_p`` is ours: a
  likelihood floor (``exp(-8)``) that keeps one surprising sweep from zeroing a pose for good, and lets the
  penetration search stop as soon as a cell is that deep;

  thin parts, our change (``thin_parts = True``, the default): inside a part of half-thickness r no point is
  deeper than r, so ``d*`` alone lets a path straight through the giant tea cup's 5 mm handle cost at most
  0.5 nats, and missing the handle said almost nothing about the cup's heading (the paper's own failure
  case). The path term is therefore

      log P_f(psi, w) = -min( min(d*, d_max)^2 / (2 sigma_p^2) + V_C(psi, w) / v_C,  d_max^2 / (2 sigma_p^2) ),

  ``V_C = s^3 n_C`` the swept volume inside the *cores of the thin parts* (points of the solid that no ball
  of radius ``r_thin`` = 6 mm inside it covers, deeper than ``d_core`` = 2 mm;
  :mod:`wrt_drake.geometry.thin_parts`), ``n_C`` the swept samples (one per voxel of side s =
  ``sweep_step_m``) in them, and ``v_C`` = 64 mm^3 (one 4 mm sample) per nat. A finger crossing the handle
  puts some 5-8 samples into its core, 5-8 nats; the floor is the same as before. Parts thicker than 12 mm
  have no core, so on thick objects (the box: one corner node) the term is as before;
* contacts:    ``P_f(floor(psi), w) * prod_i G(d_l(l_i, f*); 0, sigma_l^2) G(d_n(n_i, f*); 0, sigma_n^2)``, where
  ``floor(psi)`` is the path minus a short final segment, ``f*`` the object face nearest the contact location
  ``l_i``, ``d_l`` the distance from ``l_i`` to it and ``d_n`` the angle between the sensed normal ``n_i`` and
  the face normal. Fingertip sensors: sigma_l = 0.5 cm, sigma_n = 30 deg; pads are reported at the pad centre
  with the pad normal: sigma_l = 1 cm, sigma_n = 90 deg.

  Pads, our change (``pad_location = "surface"``, the default): a binary pad says only that the object
  touches it *somewhere*, and its centre can be 35 mm from that place (a finger's inner pad is 70 mm long).
  Measuring ``d_l`` from the centre biases the pose along the contact normal: after one body touch of the
  pitcher at a known pose, the likelihood's mean sits 1.8 mm off the true pose along the normal (its best
  cell 2.5-3.4 mm) with the centre model, 0.03 mm (0.3-0.4 mm) with this one (``tests/test_pad_contacts.py``;
  along the surface a touch says little either way), and in episodes repeated touches walked the belief
  10-20 mm away. So for a pad ``d_l = |min_{p in S} phi_O(p)|``, the distance by which the object's
  surface misses (or crosses) the pad's sensing surface ``S`` (sampled on its collision face, placed by the
  aspect's final hand pose and joint angles), and ``d_n`` is measured at that nearest point ``p*``. The
  face is sampled 8 mm apart (a face point is at most 5.2 mm from a sample: against a smooth surface the
  least distance then errs by a fraction of a millimetre, against an edge or a corner between samples by up
  to that much), and the pads' ``sigma_l`` is 4 mm rather than the paper's 1 cm (which covered the pad's
  extent): on the pitcher, 16 of 16 low-uncertainty episodes then succeeded, against
  10 of 16 with the centre model and 14 of 16 with the surface model at 1 cm (and 80 of 80 over the ten
  objects, 8 each, against 75 of 80). ``pad_location = "centre"`` restores the paper's model (with its
  ``sigma_l`` of 1 cm unless ``pad_sigma_location`` says otherwise).

``Pr(o | w, a)`` is the product over the four aspects. Everything is computed as a log-likelihood
(Gaussian normalising constants dropped: they are the same for every cell and cancel in the update).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wrt_drake.belief.grid import PoseGrid
from wrt_drake.geometry.hand_points import HAND_REACH_M, PAD_SURFACE_SPACING_M, finger_links, pad_surface_points_W
from wrt_drake.geometry.swept_volume import region_swept_points
from wrt_drake.geometry.penetration import max_penetration, nearest_surface
from wrt_drake.geometry.sdf import SignedDistanceGrid
from wrt_drake.geometry.thin_parts import CORE_DEPTH_M, THIN_RADIUS_M, cached_thin_cores, thin_core_samples
from wrt_drake.task.observation import ARM_ASPECT, Aspect, Contact, Observation


#: Where a pad contact is measured from (see the module docstring), and the pads' default sigma_l (m) for each.
PAD_LOCATIONS = ("surface", "centre")
PAD_SIGMA_LOCATION_M = {"surface": 0.004, "centre": 0.01}

#: Cells whose posterior is provably below exp(-PRUNE_LOG_RATIO) of the best cell's are not evaluated further.
PRUNE_LOG_RATIO = 40.0


class InvalidObservation(ValueError):
    """An observation that cannot be used (NaN or infinite readings, malformed paths)."""


@dataclass(frozen=True)
class ObservationModelConfig:
    """Sigmas of the observation model (SI units) and how the swept path is sampled.

    ``sigma_path``: ``sigma_p`` of ``P_f``; ``depth_cap_sigmas``: ``d_max / sigma_p``; ``floor_arm_m`` /
    ``floor_finger_rad``: the final segment dropped from a path that ended on a contact (``floor(psi)``);
    ``sweep_step_m``: the largest gap between consecutive samples of any hand point along the swept path
    (thin features are never jumped over); ``pad_location``: where a pad contact is measured from,
    ``"surface"`` (its sensing surface, sampled ``pad_spacing_m`` apart) or ``"centre"`` (the paper's: the
    reported pad centre); ``pad_sigma_location``: the pads' ``sigma_l``, by default
    ``PAD_SIGMA_LOCATION_M[pad_location]`` (4 mm for the surface, the paper's 1 cm for the centre);
    ``thin_parts``: add the thin-part term (module docstring; False: ``d*`` alone, the paper's), with
    ``thin_radius_m`` (``r_thin``), ``thin_core_depth_m`` (``d_core``) and ``thin_volume_per_nat_m3`` (``v_C``).
    """

    sigma_path: float = 0.005
    fingertip_sigma_location: float = 0.005
    fingertip_sigma_normal: float = float(np.deg2rad(30.0))
    pad_sigma_location: float | None = None
    pad_sigma_normal: float = float(np.deg2rad(90.0))
    floor_arm_m: float = 0.005
    floor_finger_rad: float = 0.08
    sweep_step_m: float = 0.004
    depth_cap_sigmas: float = 4.0
    pad_location: str = "surface"
    pad_spacing_m: float = PAD_SURFACE_SPACING_M
    thin_parts: bool = True
    thin_radius_m: float = THIN_RADIUS_M
    thin_core_depth_m: float = CORE_DEPTH_M
    thin_volume_per_nat_m3: float = 0.004 ** 3

    def __post_init__(self):
        if not self.thin_volume_per_nat_m3 > 0:
            raise ValueError(f"thin_volume_per_nat_m3 must be > 0 m^3, got {self.thin_volume_per_nat_m3}")
        if self.pad_location not in PAD_LOCATIONS:
            raise ValueError(f"pad_location {self.pad_location!r}: choose one of {PAD_LOCATIONS}")
        if self.pad_sigma_location is None:
            object.__setattr__(self, "pad_sigma_location", PAD_SIGMA_LOCATION_M[self.pad_location])
        if not self.pad_sigma_location > 0:
            raise ValueError(f"pad_sigma_location must be > 0 m, got {self.pad_sigma_location}")


def validate(observation: Observation) -> None:
    """Raise :class:`InvalidObservation` naming the aspect and sensor of any non-finite reading."""
    for aspect in observation.aspects:
        if not np.all(np.isfinite(aspect.X_WH_path)) or not np.all(np.isfinite(aspect.hand_q_path)):
            raise InvalidObservation(f"observation of {observation.wrt_name!r}: the {aspect.name} aspect's "
                                     f"swept path has NaN or infinite values (proprioception)")
        for contact in aspect.contacts:
            if not (np.all(np.isfinite(contact.p_W)) and np.all(np.isfinite(contact.n_W))):
                raise InvalidObservation(f"observation of {observation.wrt_name!r}: sensor {contact.sensor!r} "
                                         f"({aspect.name} aspect) reported a NaN or infinite location/normal")
            if abs(np.linalg.norm(contact.n_W) - 1.0) > 1e-3:
                raise InvalidObservation(f"sensor {contact.sensor!r} reported a normal that is not a unit vector")


def floored_path(aspect: Aspect, floor_arm_m: float, floor_finger_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """``floor(psi)``: the aspect's path without its last segment when it stopped on a contact."""
    X, q = aspect.X_WH_path, aspect.hand_q_path
    if len(X) != len(q):  # a finger aspect: the hand stood still at its final pose while the finger closed
        X = np.repeat(X[-1:], len(q), axis=0)
    if not aspect.stopped_by_contact or len(q) < 2:
        return X, q
    if aspect.name == ARM_ASPECT:
        remaining = np.linalg.norm(X[:, :3, 3] - X[-1, :3, 3], axis=1)
        keep = remaining > floor_arm_m
    else:
        inner = {"f1": 2, "f2": 4, "f3": 6}[aspect.name]
        keep = np.abs(q[:, inner] - q[-1, inner]) > floor_finger_rad
    keep[0] = True
    last = int(np.nonzero(keep)[0].max())
    return X[: last + 1], q[: last + 1]


def unique_contacts(observation: Observation) -> list[tuple[Aspect, Contact]]:
    """Each contact once, with the aspect it was read in: a finger that was already touching when the arm
    stopped repeats the arm's reading."""
    seen = []
    out = []
    for aspect in observation.aspects:
        for contact in aspect.contacts:
            key = (contact.sensor, tuple(np.round(contact.p_W, 6)))
            if key in seen:
                continue
            seen.append(key)
            out.append((aspect, contact))
    return out


class ObservationModel:
    """``log Pr(o | w, a)`` on a pose grid, for one object (its signed-distance grid in the object frame)."""

    def __init__(self, sdf: SignedDistanceGrid, object_radius: float, object_height: float,
                 config: ObservationModelConfig = ObservationModelConfig()):
        self.sdf = sdf
        self.config = config
        self._radius = float(object_radius)
        self._height = float(object_height)
        self.thin_cores = (cached_thin_cores(sdf, config.thin_radius_m, config.thin_core_depth_m)
                           if config.thin_parts else None)

    def _near_runs(self, X: np.ndarray, grid: PoseGrid) -> list[slice]:
        """Contiguous runs of path samples whose hand could reach the object at some pose of the grid.

        The rest of the path (e.g. the transit high above) cannot touch the object, so it is not swept at
        all; runs are kept separate so that no sweep is interpolated across a gap.
        """
        reach = self._radius + float(np.hypot(grid.half_extent[0], grid.half_extent[1])) + HAND_REACH_M
        d = np.hypot(X[:, 0, 3] - grid.center[0], X[:, 1, 3] - grid.center[1])
        near = (d < reach) & (X[:, 2, 3] < self._height + HAND_REACH_M)
        runs, start = [], None
        for k, flag in enumerate(np.append(near, False)):
            if flag and start is None:
                start = max(k - 1, 0)
            elif not flag and start is not None:
                runs.append(slice(start, min(k + 1, len(X))))
                start = None
        return runs

    def swept_points(self, aspect: Aspect, grid: PoseGrid) -> np.ndarray:
        """The samples of the space swept by ``floor(psi)`` that can touch the object at some pose of the grid
        (the arm aspect sweeps the whole hand, a finger aspect that finger's links)."""
        c = self.config
        X, q = floored_path(aspect, c.floor_arm_m, c.floor_finger_rad)
        links = None if aspect.name == ARM_ASPECT else finger_links(int(aspect.name[1]))
        radius = self._radius + float(np.hypot(grid.half_extent[0], grid.half_extent[1])) + 0.01
        chunks = [region_swept_points(X[run], q[run], links=links, max_step=c.sweep_step_m,
                                      center_xy=grid.center[:2], radius=radius, z_max=self._height + 0.01,
                                      z_min=-0.01)
                  for run in self._near_runs(X, grid)]
        return np.concatenate(chunks) if chunks else np.zeros((0, 3))

    def path_log_likelihood(self, aspect: Aspect, grid: PoseGrid, active: np.ndarray | None) -> np.ndarray:
        """``log P_f(psi, w) = -min(d*^2 / (2 sigma_p^2) + V_C / v_C, d_max^2 / (2 sigma_p^2))`` (with
        ``floor(psi)`` after a contact; ``V_C`` only with ``thin_parts``, see the module docstring)."""
        c = self.config
        points = self.swept_points(aspect, grid)
        if len(points) == 0:
            return np.zeros(grid.shape)
        cap = c.depth_cap_sigmas * c.sigma_path
        depth = max_penetration(points, grid.xs, grid.ys, grid.thetas, self.sdf, active=active, cap=cap)
        cost = 0.5 * (np.minimum(depth, cap) / c.sigma_path) ** 2
        floor = 0.5 * c.depth_cap_sigmas ** 2
        if self.thin_cores is not None and not self.thin_cores.empty:
            nats_per_sample = c.sweep_step_m ** 3 / c.thin_volume_per_nat_m3
            open_cells = cost < floor if active is None else active & (cost < floor)
            samples = thin_core_samples(points, grid.xs, grid.ys, grid.thetas, self.thin_cores, active=open_cells,
                                        cap=int(np.ceil(floor / nats_per_sample)))
            cost = np.minimum(cost + nats_per_sample * samples, floor)
        return -cost

    def contact_patch(self, aspect: Aspect, contact: Contact) -> np.ndarray:
        """The points (K, 3) in W that ``contact`` says the object's surface reaches: a fingertip's estimated
        location, or (``pad_location = "surface"``) a pad's sensing surface at the aspect's final hand pose
        and joint angles."""
        if contact.kind == "pad" and self.config.pad_location == "surface":
            return pad_surface_points_W(contact.sensor, aspect.X_WH_final, aspect.hand_q_final,
                                        self.config.pad_spacing_m)
        return np.asarray(contact.p_W, dtype=float).reshape(1, 3)

    def contact_log_likelihood(self, contacts: list[tuple[Aspect, Contact]], grid: PoseGrid,
                               active: np.ndarray | None = None) -> np.ndarray:
        """``sum_i log G(d_l(l_i, f*)) + log G(d_n(n_i, f*))`` for the given (aspect, contact) pairs
        (``-inf`` where ``active`` is False; no contacts: 0 everywhere, the caller masks inactive cells)."""
        if not contacts:
            return np.zeros(grid.shape)
        c = self.config
        patches = [self.contact_patch(aspect, contact) for aspect, contact in contacts]
        normals = np.stack([contact.n_W / np.linalg.norm(contact.n_W) for _, contact in contacts])
        distance, face_normal_W = nearest_surface(patches, grid.xs, grid.ys, grid.thetas, self.sdf, active)
        cos_angle = np.clip(np.einsum("ijkcd,cd->ijkc", face_normal_W, normals), -1.0, 1.0)
        angle = np.arccos(cos_angle)
        is_tip = np.array([contact.kind == "fingertip_ft" for _, contact in contacts])
        sigma_l = np.where(is_tip, c.fingertip_sigma_location, c.pad_sigma_location)
        sigma_n = np.where(is_tip, c.fingertip_sigma_normal, c.pad_sigma_normal)
        return (-0.5 * (distance / sigma_l) ** 2 - 0.5 * (angle / sigma_n) ** 2).sum(axis=-1)

    def log_likelihood(self, observation: Observation, grid: PoseGrid, active: np.ndarray | None = None,
                       log_prior: np.ndarray | None = None) -> np.ndarray:
        """``log Pr(o | w, a)`` for every cell; cells with ``active`` False hold ``-inf``.

        With ``log_prior`` (the log of the predicted belief) the terms are added cheapest first (contacts,
        then the arm's sweep, then each finger's) and a cell is dropped as soon as its posterior is provably
        below ``exp(-PRUNE_LOG_RATIO)`` times the best cell's: every sweep term lies in
        ``[-d_max^2 / 2 sigma_p^2, 0]``, so a cell more than ``PRUNE_LOG_RATIO`` plus that much per remaining
        term below the best can never catch up. Dropped cells' posterior is below ``exp(-40)`` of the MAP's;
        the result is otherwise exact.
        """
        validate(observation)
        active = np.ones(grid.shape, dtype=bool) if active is None else active.copy()
        total = self.contact_log_likelihood(unique_contacts(observation), grid, active)
        floor = 0.5 * self.config.depth_cap_sigmas ** 2
        aspects = list(observation.aspects)
        for index, aspect in enumerate(aspects):
            if log_prior is not None:
                score = np.where(active, log_prior + total, -np.inf)
                remaining = len(aspects) - index
                active &= score >= score.max() - PRUNE_LOG_RATIO - remaining * floor
            total += self.path_log_likelihood(aspect, grid, active)
        return np.where(active, total, -np.inf)
