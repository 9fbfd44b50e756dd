"""Fitting the stay/bump transition ``Pr(w' | w, a)`` to the robot's own records (issue 16, item 2).

The model (:mod:`wrt_drake.belief.transition`). An information or goal action whose observation holds contacts
``c = {(l_i, n_i)}`` moves the object from ``w`` to ``w'`` with the density

    ``Pr(w' | w, a) = (1 - p_b) N(w'; w, sigma_s) + p_b N(w'; bump(w, c), sigma_b)``

where ``N(w'; mu, sigma)`` is the isotropic Gaussian in the ``d_p`` metric, ``d_p^2 = dx^2 + dy^2 +
(k dtheta)^2`` with ``k = 0.1 m/rad`` (:data:`~wrt_drake.belief.transition.POSE_METRIC_M_PER_RAD`): in the
coordinates ``(x, y, theta)``, a product of ``N(dx; 0, sigma^2) N(dy; 0, sigma^2) N(dtheta; 0, (sigma/k)^2)``,
whose log density is ``-3/2 log 2 pi - 3 log sigma + log k - d_p^2 / 2 sigma^2``. ``bump(w, c)`` adds
``g_F F`` to the position and ``g_tau tau`` to the heading, with the net unit force ``F = sum -n_i`` (horizontal
part) and its torque ``tau = sum ((l_i - c_W(w)) x -n_i)_z`` about the centre of mass at ``w``
(:func:`bump_pose`, the continuous twin of :func:`~wrt_drake.belief.transition.bump_targets`). This is the
mixture the grid implements, evaluated at the recorded poses instead of on cells. A rotationally symmetric
object's heading means nothing (the estimator's observations cannot see it), so its fit leaves theta out
(a 2-D Gaussian, ``-log 2 pi - 2 log sigma - d_p^2 / 2 sigma^2``); an object with an ``n``-fold symmetry
measures ``dtheta`` modulo ``2 pi / n``.

Actions without contacts: the model says the object stays (``w' = w``); :func:`free_motion` reports how often
it did not. Re-orientation actions are not fitted here (:func:`reorientation_motion` only reports them).

The fit. Maximum likelihood of ``w'_k`` given ``w_k`` and ``c_k`` over the steps ``k`` by expectation
maximisation, exact in closed form at every iteration because the bump's mean is linear in its gains:
responsibilities ``r_k = p_b N_b / (mixture)``; then ``p_b = mean r``; ``sigma_s^2 = sum (1-r) d_s^2 / (D sum
(1-r))``; the gains by weighted least squares, ``g_F = sum r (F . dxy) / sum r |F|^2`` and ``g_tau = sum r tau
dtheta / sum r tau^2``; ``sigma_b^2 = sum r d_b^2 / (D sum r)`` (``D`` = 3, or 2 without theta). Guards:
sigmas at least :data:`SIGMA_FLOOR_M` (a component shrinking onto one step would make the likelihood
unbounded), ``sigma_b >= sigma_s`` (the bump is the wide component), ``p_b`` within :data:`P_BUMP_BOUNDS`,
gains >= 0; the best of a few starts is kept. The force/torque gains are *fitted only where the data support
them*: the fit with free gains must beat the fit with today's gains by a likelihood-ratio test at 1 %
(``2 dLL > chi2_{df, 0.99}``, df the number of free gains); else today's gains are kept.

Groups and fallbacks (:func:`fit_object`). The model is fitted per object from its contact steps; under a
grouping (:mod:`wrt_drake.belief.motion_model`: per WRT or per contact type) a group with at least
:data:`MIN_STEPS` contact steps in the fit set gets its own model, a smaller one uses the object's; an object
with fewer than :data:`MIN_STEPS` contact steps keeps today's fixed ``BumpModel()``.

Held-out judgement. The records are split by trial (:func:`split_trials`, seeded, per object) into a fit set
and a held-out set; the score is the held-out mean log-likelihood per contact step of the true ``w'``, fitted
model against the fixed one.

Without true poses (a real robot): the same fit runs on the estimator's own MAP poses, ``w_k`` the MAP pose the
action was instantiated at and ``w'_k`` the MAP pose of the next decision (the belief after folding in that
action's observation) (:data:`MAP_POSES`). That pair also moves when the object did not (the observation sharpened
the belief, the MAP jumped a cell), so the MAP fit is wider than the true motion; it is still judged on the true
poses of the held-out steps.

The contacts every step is fitted with pass through one function, :func:`fit_contacts`: each physical contact
once, as the estimator pushes the object with them (a finger already touching when the arm stopped is recorded by
both aspects).

This module does not import pydrake.
"""

from __future__ import annotations

import zlib
from collections import Counter, defaultdict
from dataclasses import dataclass, field, replace

import numpy as np

from wrt_drake.belief.motion_model import BY_OBJECT, MotionModel, group_key
from wrt_drake.belief.transition import POSE_METRIC_M_PER_RAD, BumpModel

#: Smallest fitted sigma (``d_p`` metres): below a tenth of a grid cell a blur changes nothing on the grid.
SIGMA_FLOOR_M = 0.0002
#: The range ``p_bump`` is kept in.
P_BUMP_BOUNDS = (0.001, 0.999)
#: Fewest contact steps for an object's or a group's own fit (see the module docstring).
MIN_STEPS = 30
#: ``chi2`` quantiles at 0.99 for one and two degrees of freedom: the gains' likelihood-ratio test.
CHI2_99 = {1: 6.635, 2: 9.210}
#: A step without contact counts as having moved the object when ``d_p`` exceeds this (m).
MOVED_M = 0.001
#: Where a step's poses come from.
TRUE_POSES, MAP_POSES = "true", "map"
POSE_SOURCES = (TRUE_POSES, MAP_POSES)

INFO_KINDS = ("info", "goal")
REORIENT_KIND = "reorient"


class MotionFitError(ValueError):
    """The records cannot be fitted as asked (none usable, of the wrong object, ...); the message says why."""


# ----------------------------------------------------------------------------------------------
# Steps from records.


def fit_contacts(contacts: list[dict]) -> list[dict]:
    """The contacts the bump model is fitted with for one step, from the step record's ``contacts``: every
    physical contact once, as the estimator pushes the object with them
    (:func:`~wrt_drake.belief.transition.transition_contacts`: a sensor felt by the arm and again by its
    finger is the same reading, kept where it was first read; records list contacts in the observation's
    order, aspect by aspect)."""
    seen, out = set(), []
    for contact in contacts:
        key = (contact["sensor"], tuple(round(float(v), 6) for v in contact["p_W"]))
        if key not in seen:
            seen.add(key)
            out.append(contact)
    return out


@dataclass(frozen=True)
class MotionStep:
    """One information or goal action of a trial: the true poses around it, the MAP poses (the one it was
    instantiated at, and the next decision's, if there was one), and the contacts the model is fitted with."""

    object: str
    trial_id: str
    wrt: str
    before: np.ndarray
    after: np.ndarray
    points_W: np.ndarray              # (n, 3)
    normals_W: np.ndarray             # (n, 3)
    aspects: tuple[str, ...]          # the aspect of each contact
    map_before: np.ndarray | None = None
    map_after: np.ndarray | None = None

    @property
    def has_contact(self) -> bool:
        return len(self.points_W) > 0

    def group(self, by: str) -> str:
        return group_key(by, self.wrt, self.aspects)

    def poses(self, source: str) -> tuple[np.ndarray, np.ndarray] | None:
        """``(w, w')`` from the true poses or the MAP poses (None if the MAP pair is not recorded)."""
        if source == TRUE_POSES:
            return self.before, self.after
        if self.map_before is None or self.map_after is None:
            return None
        return self.map_before, self.map_after


@dataclass
class RecordSteps:
    """What one record gives the fit: its information and goal steps, with and without contacts, and the
    re-orientation steps (true poses before and after), which are only reported."""

    steps: list[MotionStep] = field(default_factory=list)
    reorientations: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    without_contacts_record: int = 0      # executed steps whose record has no ``contacts`` (older records)
    #: ``(after_k, before_k+1)``: the true poses between two consecutive actions (what moved the object while
    #: no action was being watched, which no transition models)
    between: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)


def _pose(value) -> np.ndarray | None:
    if value is None:
        return None
    pose = np.asarray(value, dtype=float)
    return pose if pose.shape == (3,) and np.all(np.isfinite(pose)) else None


def record_steps(record: dict) -> RecordSteps:
    """The steps of one trial record that the fit can use (see :class:`RecordSteps`): executed, not the final
    grasp, with finite true poses; the MAP pose after a step is the next step's ``map_pose``."""
    found = RecordSteps()
    steps = record.get("steps") or []
    previous_after = None
    for index, step in enumerate(steps):
        if step.get("outcome") is None:
            before = _pose(step.get("true_pose_before"))
            if previous_after is not None and before is not None:
                found.between.append((previous_after, before))
            previous_after = _pose(step.get("true_pose_after"))
        if step.get("final") or step.get("outcome") is not None:
            continue
        before, after = _pose(step.get("true_pose_before")), _pose(step.get("true_pose_after"))
        if before is None or after is None:
            continue
        if step.get("kind") == REORIENT_KIND:
            found.reorientations.append((before, after))
            continue
        if step.get("kind") not in INFO_KINDS:
            continue
        if step.get("contacts") is None:
            found.without_contacts_record += 1
            continue
        contacts = fit_contacts(step["contacts"])
        following = steps[index + 1] if index + 1 < len(steps) else None
        found.steps.append(MotionStep(
            object=record["object"], trial_id=record["trial_id"], wrt=step["wrt"], before=before, after=after,
            points_W=np.asarray([c["p_W"] for c in contacts], dtype=float).reshape(-1, 3),
            normals_W=np.asarray([c["n_W"] for c in contacts], dtype=float).reshape(-1, 3),
            aspects=tuple(c["aspect"] for c in contacts), map_before=_pose(step.get("map_pose")),
            map_after=None if following is None else _pose(following.get("map_pose"))))
    return found


def split_trials(trial_ids, held_out: float, seed: int, object_name: str) -> tuple[set, set]:
    """A fixed split of one object's trials into ``(fit, held_out)``: the sorted ids permuted by a generator
    seeded with ``(seed, crc32(object_name))``, the first ``round(held_out n)`` held out (at least one of each
    when ``0 < held_out < 1`` and there are two trials or more)."""
    if not 0.0 <= held_out < 1.0:
        raise MotionFitError(f"the held-out fraction must be in [0, 1), got {held_out}")
    ids = sorted(set(trial_ids))
    n_held = int(round(held_out * len(ids)))
    if held_out > 0 and len(ids) >= 2:
        n_held = min(max(n_held, 1), len(ids) - 1)
    order = np.random.default_rng([seed, zlib.crc32(object_name.encode())]).permutation(len(ids))
    held = {ids[i] for i in order[:n_held]}
    return set(ids) - held, held


# ----------------------------------------------------------------------------------------------
# The mixture in continuous pose space.


@dataclass(frozen=True)
class PoseMetric:
    """How an object's pose differences are measured: ``theta_period`` (2 pi, or 2 pi / n for an ``n``-fold
    symmetry) or None when the heading is left out (a rotationally symmetric object)."""

    theta_period: float | None = 2 * np.pi

    @staticmethod
    def for_symmetry(rotational: bool, order: int = 1) -> "PoseMetric":
        return PoseMetric(None if rotational else 2 * np.pi / order)

    @property
    def dims(self) -> int:
        return 2 if self.theta_period is None else 3

    def wrap(self, dtheta):
        p = self.theta_period
        return (np.asarray(dtheta) + p / 2) % p - p / 2

    def log_density(self, residual: np.ndarray, sigma: float) -> np.ndarray:
        """``log N(residual; 0, sigma)`` per row of ``residual`` (dx, dy, dtheta), in the ``d_p`` metric."""
        d2 = residual[:, 0] ** 2 + residual[:, 1] ** 2
        out = -np.log(2 * np.pi) - 2 * np.log(sigma)
        if self.dims == 3:
            d2 = d2 + (POSE_METRIC_M_PER_RAD * residual[:, 2]) ** 2
            out = out - 0.5 * np.log(2 * np.pi) - np.log(sigma) + np.log(POSE_METRIC_M_PER_RAD)
        return out - 0.5 * d2 / sigma ** 2


def net_force_and_torque(w: np.ndarray, com_O: np.ndarray, points_W: np.ndarray, normals_W: np.ndarray):
    """``F = sum -n_i`` (x, y) and ``tau = sum ((l_i - c_W(w)) x -n_i)_z`` for the object at ``w``."""
    v = -np.asarray(normals_W, dtype=float).reshape(-1, 3)
    l = np.asarray(points_W, dtype=float).reshape(-1, 3)
    c, s = np.cos(w[2]), np.sin(w[2])
    com = np.array([w[0] + c * com_O[0] - s * com_O[1], w[1] + s * com_O[0] + c * com_O[1]])
    F = v[:, :2].sum(axis=0)
    tau = float(((l[:, 0] - com[0]) * v[:, 1] - (l[:, 1] - com[1]) * v[:, 0]).sum())
    return F, tau


def bump_pose(w, com_O, points_W, normals_W, model: BumpModel) -> np.ndarray:
    """``bump(w, c)``: the pose ``w`` pushed by the contacts (see the module docstring)."""
    w = np.asarray(w, dtype=float)
    F, tau = net_force_and_torque(w, com_O, points_W, normals_W)
    out = w.copy()
    out[:2] += model.metres_per_unit_force * F
    out[2] = (out[2] + model.radians_per_unit_torque * tau + np.pi) % (2 * np.pi) - np.pi
    return out


@dataclass(frozen=True)
class MotionData:
    """Contact steps as arrays: displacement ``d = w' - w`` (heading wrapped by the metric), net force ``F``
    (n, 2) and torque ``tau`` (n,) at ``w``."""

    d: np.ndarray
    F: np.ndarray
    tau: np.ndarray
    metric: PoseMetric

    def __len__(self) -> int:
        return len(self.d)

    @staticmethod
    def from_steps(steps, com_O, metric: PoseMetric, source: str = TRUE_POSES) -> "MotionData":
        d, F, tau = [], [], []
        for step in steps:
            pair = step.poses(source)
            if pair is None or not step.has_contact:
                continue
            w, w_next = pair
            f, t = net_force_and_torque(w, com_O, step.points_W, step.normals_W)
            d.append(w_next - w)
            F.append(f)
            tau.append(t)
        d = np.asarray(d, dtype=float).reshape(-1, 3)
        if metric.dims == 3:
            d[:, 2] = metric.wrap(d[:, 2])
        return MotionData(d, np.asarray(F, dtype=float).reshape(-1, 2), np.asarray(tau, dtype=float), metric)

    def bump_residual(self, model: BumpModel) -> np.ndarray:
        r = self.d.copy()
        r[:, :2] -= model.metres_per_unit_force * self.F
        r[:, 2] -= model.radians_per_unit_torque * self.tau
        if self.metric.dims == 3:
            r[:, 2] = self.metric.wrap(r[:, 2])
        return r


def component_log_densities(model: BumpModel, data: MotionData) -> tuple[np.ndarray, np.ndarray]:
    """``log((1 - p_b) N_s)`` and ``log(p_b N_b)`` per step."""
    stay = np.log1p(-model.p_bump) + data.metric.log_density(data.d, model.sigma_stay)
    bump = np.log(model.p_bump) + data.metric.log_density(data.bump_residual(model), model.sigma_bump)
    return stay, bump


def log_likelihoods(model: BumpModel, data: MotionData) -> np.ndarray:
    """``log Pr(w'_k | w_k, a_k)`` per contact step (nats, density in m, m, rad)."""
    stay, bump = component_log_densities(model, data)
    return np.logaddexp(stay, bump)


def mean_log_likelihood(model: BumpModel, data: MotionData) -> float:
    return float(log_likelihoods(model, data).mean()) if len(data) else float("nan")


def _dp2(residual: np.ndarray, metric: PoseMetric) -> np.ndarray:
    d2 = residual[:, 0] ** 2 + residual[:, 1] ** 2
    return d2 + (POSE_METRIC_M_PER_RAD * residual[:, 2]) ** 2 if metric.dims == 3 else d2


def em_fit(data: MotionData, start: BumpModel, fit_force: bool, fit_torque: bool, iterations: int = 400,
           tolerance: float = 1e-10) -> tuple[BumpModel, float]:
    """Expectation maximisation from ``start`` (see the module docstring); returns the model and its mean
    log-likelihood on ``data``."""
    model, D, metric = start, data.metric.dims, data.metric
    previous = -np.inf
    for _ in range(iterations):
        stay, bump = component_log_densities(model, data)
        total = np.logaddexp(stay, bump)
        mean = float(total.mean())
        r = np.exp(bump - total)
        if mean - previous < tolerance:
            break
        previous = mean
        s_r, s_1r = r.sum(), (1.0 - r).sum()
        p_bump = float(np.clip(r.mean(), *P_BUMP_BOUNDS))
        sigma_stay = max(SIGMA_FLOOR_M, float(np.sqrt((1 - r) @ _dp2(data.d, metric) / (D * max(s_1r, 1e-12)))))
        g_F, g_tau = model.metres_per_unit_force, model.radians_per_unit_torque
        if fit_force:
            denominator = float(r @ (data.F ** 2).sum(axis=1))
            if denominator > 1e-12:
                g_F = max(0.0, float(r @ (data.F * data.d[:, :2]).sum(axis=1)) / denominator)
        if fit_torque and D == 3:
            denominator = float(r @ data.tau ** 2)
            if denominator > 1e-12:
                g_tau = max(0.0, float(r @ (data.tau * data.d[:, 2])) / denominator)
        model = replace(model, p_bump=p_bump, sigma_stay=sigma_stay, metres_per_unit_force=g_F,
                        radians_per_unit_torque=g_tau)
        residual = data.bump_residual(model)
        sigma_bump = float(np.sqrt(r @ _dp2(residual, metric) / (D * max(s_r, 1e-12)))) if s_r > 1e-9 \
            else model.sigma_bump
        model = replace(model, sigma_bump=max(sigma_stay, SIGMA_FLOOR_M, sigma_bump))
    return model, mean_log_likelihood(model, data)


def _starts(data: MotionData, base: BumpModel) -> list[BumpModel]:
    """Starting points: today's model, and spreads from the data's small and large displacements."""
    dp = np.sqrt(_dp2(data.d, data.metric) / data.metric.dims)
    small = max(SIGMA_FLOOR_M, float(np.median(dp)))
    large = max(2 * small, float(np.sqrt(np.mean(dp ** 2))))
    return [base] + [replace(base, p_bump=p, sigma_stay=small, sigma_bump=large) for p in (0.1, 0.3, 0.5)]


@dataclass(frozen=True)
class BumpFit:
    """A fitted model, its mean log-likelihood on the fit steps, how many steps, and whether (and how strongly)
    the data supported fitting the gains (``gain_statistic = 2 n dLL``)."""

    model: BumpModel
    mean_log_likelihood: float
    steps: int
    gains_fitted: bool
    gain_statistic: float


def fit_bump_model(data: MotionData, base: BumpModel = BumpModel()) -> BumpFit:
    """The maximum-likelihood stay/bump model of ``data``, gains fitted only where the data support them."""
    if len(data) == 0:
        raise MotionFitError("no contact steps to fit")

    def best(fit_force, fit_torque):
        fits = [em_fit(data, start, fit_force, fit_torque) for start in _starts(data, base)]
        return max(fits, key=lambda fit: fit[1])

    fixed_gains, ll_fixed = best(False, False)
    free_torque = data.metric.dims == 3
    free_gains, ll_free = best(True, free_torque)
    statistic = 2.0 * len(data) * (ll_free - ll_fixed)
    if statistic > CHI2_99[2 if free_torque else 1]:
        return BumpFit(free_gains, ll_free, len(data), True, statistic)
    return BumpFit(fixed_gains, ll_fixed, len(data), False, statistic)


# ----------------------------------------------------------------------------------------------
# Per object: groups, held-out score, steps without contact.


@dataclass(frozen=True)
class FreeMotion:
    """Steps without contact (the model: the object stays): how many, how many moved more than
    :data:`MOVED_M`, and the median, 90th percentile and largest ``d_p`` (m)."""

    steps: int
    moved: int
    median_m: float
    p90_m: float
    max_m: float


def free_motion(steps, metric: PoseMetric) -> FreeMotion:
    """How far the steps without contact moved the object (true poses)."""
    return pose_changes([(s.before, s.after) for s in steps if not s.has_contact], metric)


def pose_changes(pairs, metric: PoseMetric) -> FreeMotion:
    """How far the object moved from the first pose of each pair to the second (``d_p``, see FreeMotion)."""
    d = np.asarray([after - before for before, after in pairs], dtype=float).reshape(-1, 3)
    if metric.dims == 3:
        d[:, 2] = metric.wrap(d[:, 2])
    dp = np.sqrt(_dp2(d, metric))
    if len(dp) == 0:
        return FreeMotion(0, 0, float("nan"), float("nan"), float("nan"))
    return FreeMotion(len(dp), int((dp > MOVED_M).sum()), float(np.median(dp)), float(np.percentile(dp, 90)),
                      float(dp.max()))


def reorientation_motion(pairs) -> dict:
    """What the records say about re-orientation actions: how many, and the heading change (deg) each made."""
    turns = [float(np.rad2deg((a[2] - b[2] + np.pi) % (2 * np.pi) - np.pi)) for b, a in pairs]
    return {"steps": len(turns), "turn_deg": turns}


@dataclass
class ObjectFit:
    """The fit of one object: the model its estimator will use (None: too few steps, today's fixed model),
    the per-object fit, the groups' own fits, and the held-out scores (mean log-likelihood per contact step of
    the true ``w'``: ``held_out_fitted`` for :attr:`motion`, ``held_out_object`` for the per-object model alone,
    ``held_out_fixed`` for ``BumpModel()``)."""

    object: str
    by: str
    source: str
    fit_steps: int
    held_out_steps: int
    object_fit: BumpFit | None
    group_fits: dict[str, BumpFit]
    group_sizes: dict[str, int]
    free: FreeMotion
    held_out_fitted: float = float("nan")
    held_out_object: float = float("nan")
    held_out_fixed: float = float("nan")
    fit_trials: int = 0
    held_out_trials: int = 0

    @property
    def motion(self) -> MotionModel | None:
        if self.object_fit is None:
            return None
        return MotionModel(default=self.object_fit.model, by=self.by,
                           groups={key: fit.model for key, fit in self.group_fits.items()})

    @property
    def beats_fixed(self) -> bool:
        """Whether the fitted model scored higher than the fixed one on held-out steps."""
        return self.motion is not None and bool(self.held_out_fitted > self.held_out_fixed)


def held_out_scores(motion: MotionModel | None, steps, com_O, metric: PoseMetric) -> tuple[float, int]:
    """Mean log-likelihood per contact step of the true ``w'`` under ``motion`` (None: ``BumpModel()``), each
    step scored by the model of its group; and the number of steps."""
    values = []
    for step in steps:
        if not step.has_contact:
            continue
        model = BumpModel() if motion is None else motion.bump_for(step.wrt, step.aspects)
        values.append(log_likelihoods(model, MotionData.from_steps([step], com_O, metric))[0])
    return (float(np.mean(values)) if values else float("nan")), len(values)


def fit_object(name: str, fit_steps, held_steps, com_O, metric: PoseMetric, by: str = BY_OBJECT,
               source: str = TRUE_POSES) -> ObjectFit:
    """Fit one object's model from ``fit_steps`` (poses from ``source``) with the fallbacks of the module
    docstring, and score it on ``held_steps`` (true poses)."""
    fit_steps, held_steps = list(fit_steps), list(held_steps)
    contact = [s for s in fit_steps if s.has_contact and s.poses(source) is not None]
    sizes = Counter(s.group(by) for s in contact)
    object_fit, groups = None, {}
    if len(contact) >= MIN_STEPS:
        object_fit = fit_bump_model(MotionData.from_steps(contact, com_O, metric, source))
        if by != BY_OBJECT:
            members = defaultdict(list)
            for step in contact:
                members[step.group(by)].append(step)
            for key, group in sorted(members.items()):
                if len(group) >= MIN_STEPS:
                    groups[key] = fit_bump_model(MotionData.from_steps(group, com_O, metric, source))
    result = ObjectFit(object=name, by=by, source=source, fit_steps=len(contact), held_out_steps=0,
                       object_fit=object_fit, group_fits=groups, group_sizes=dict(sorted(sizes.items())),
                       free=free_motion(fit_steps + held_steps, metric),
                       fit_trials=len({s.trial_id for s in fit_steps}),
                       held_out_trials=len({s.trial_id for s in held_steps}))
    result.held_out_fixed, result.held_out_steps = held_out_scores(None, held_steps, com_O, metric)
    if object_fit is not None:
        result.held_out_fitted, _ = held_out_scores(result.motion, held_steps, com_O, metric)
        result.held_out_object, _ = held_out_scores(MotionModel(object_fit.model), held_steps, com_O, metric)
    return result
