"""A campaign spec and its deterministic expansion into trials.

A :class:`Campaign` names the objects, the initial-uncertainty levels, the strategies (decision procedures
with their search depth, written ``open-loop``, ``rrg-goal``, ``rrg-info:2``, ``rrg-info-entropy:1``), the
trials per cell, the target success rates (the risk threshold is ``delta = 1 - target``), the robot variant
and the campaign seed. :meth:`Campaign.expand` turns it into a list of :class:`Trial` specs, one episode
each, in a fixed order (trial index outermost, so an interrupted campaign has every cell about equally
filled).

Seeds: every trial has two seeds, both derived from the campaign seed and a stable SHA-256 hash of part of
the trial's identity through :class:`numpy.random.SeedSequence` (``spawn_key``), so they do not depend on
the order of expansion, on which other trials the campaign holds, or on Python's per-process ``hash``:

- ``pose_seed`` from (object, uncertainty, index): draws the true pose from the initial belief. The same
  trial index gets the same true pose for every strategy, target success and robot, so the strategies are
  compared on identical poses;
- ``seed`` from the whole identity (object, uncertainty, strategy, target success, robot, index): the
  episode's own seed (sensor noise; through the bus, the world's draws too).

The path: by default each trial is simulated directly (one Drake diagram). ``through_lcm`` runs it through the
hardware interface instead, the simulated robot on the far side of an in-process LCM bus
(:mod:`wrt_drake.hardware.loopback`), in ``world`` (:data:`wrt_drake.hardware.world.WORLDS`: ``nominal``, the
controller's own model, or ``lab``). Neither enters the seeds, so a trial through the bus has the same true pose
and seeds as the same trial on the direct path, and the nominal world reproduces it exactly. Both are left out of
the manifest and the records on the direct path in the nominal world (their defaults), so campaigns recorded
before they existed read, resume and re-run unchanged.

The motion profile (``motion_profile``: ``baseline`` or ``fast``, the scenario's ``execution.motion_profile``)
enters neither the seeds nor the trial ids either, so the same trials run under both profiles are paired; it
too is left out of the manifest and the records at its default (``baseline``), which campaigns recorded
before it existed ran with.
"""

from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass, field

import numpy as np

from wrt_drake.hardware.world import NOMINAL, WORLDS
from wrt_drake.planning.procedures import POLICIES, SEARCH_POLICIES
from wrt_drake.scenario import BASELINE_MOTION, MOTION_PROFILES, ROBOTS, UNCERTAINTY_LEVELS

#: Depth of ``rrg-info`` / ``rrg-info-entropy`` written without one (the paper's Fig. 4/5 use D = 2).
DEFAULT_DEPTH = 2
#: Version of the trial/record layout; part of the manifest so that old results are not silently mixed in.
FORMAT_VERSION = 1
#: The motion profile of a manifest or a record that does not name one (made before the field existed).
MOTION_BEFORE_THE_FIELD = BASELINE_MOTION


class CampaignError(ValueError):
    """A campaign spec that cannot run (an unknown object, strategy, level...); the message names it."""


@dataclass(frozen=True)
class Strategy:
    """A decision procedure and, for the search procedures, its lookahead depth D (None otherwise)."""

    policy: str
    depth: int | None = None

    @property
    def name(self) -> str:
        """Canonical name: ``open-loop``, ``rrg-goal``, ``rrg-info:2``, ``rrg-info-entropy:1``."""
        return self.policy if self.depth is None else f"{self.policy}:{self.depth}"

    @staticmethod
    def parse(text: str) -> "Strategy":
        """``open-loop`` | ``rrg-goal`` | ``rrg-info[:D]`` | ``rrg-info-entropy[:D]`` (D >= 1, default 2)."""
        policy, _, depth_text = str(text).strip().partition(":")
        if policy not in POLICIES:
            raise CampaignError(f"unknown strategy {text!r}; choose from open-loop, rrg-goal, rrg-info:D, "
                                f"rrg-info-entropy:D (D = lookahead depth, e.g. rrg-info:2)")
        if policy not in SEARCH_POLICIES:
            if depth_text:
                raise CampaignError(f"strategy {text!r}: {policy} does not search, so it takes no depth; "
                                    f"write {policy}")
            return Strategy(policy)
        if not depth_text:
            return Strategy(policy, DEFAULT_DEPTH)
        try:
            depth = int(depth_text)
        except ValueError:
            depth = 0
        if depth < 1:
            raise CampaignError(f"strategy {text!r}: the depth after ':' must be a whole number >= 1")
        return Strategy(policy, depth)


def derive_seed(campaign_seed: int, *identity) -> int:
    """A seed in [0, 2**31) from the campaign seed and a stable hash of ``identity`` (SeedSequence spawn key)."""
    digest = hashlib.sha256("\x1f".join(str(part) for part in identity).encode()).digest()
    spawn_key = tuple(int.from_bytes(digest[i:i + 4], "little") for i in range(0, 16, 4))
    sequence = np.random.SeedSequence(entropy=int(campaign_seed), spawn_key=spawn_key)
    return int(sequence.generate_state(1, dtype=np.uint32)[0] >> 1)


def _target_text(target: float) -> str:
    return f"{target:.4g}"


@dataclass(frozen=True)
class Trial:
    """One episode of a campaign: what to run and with which seeds (see the module docstring).

    ``target_success`` is the success rate the procedure aims for (risk threshold ``1 - target_success``);
    ``index`` is the trial's number within its cell (0-based); ``uncertainty`` a level of
    :data:`wrt_drake.scenario.UNCERTAINTY_LEVELS`; ``through_lcm`` and ``world``: the path (see the module
    docstring).
    """

    object: str
    uncertainty: str
    strategy: str
    target_success: float
    robot: str
    index: int
    seed: int
    pose_seed: int
    through_lcm: bool = False
    world: str = NOMINAL
    motion_profile: str = BASELINE_MOTION

    @property
    def trial_id(self) -> str:
        """Unique, stable name of the trial within its campaign, e.g. ``box/low/rrg-info:2/t0.9/floating/7``."""
        return "/".join((self.object, self.uncertainty, self.strategy, f"t{_target_text(self.target_success)}",
                         self.robot, str(self.index)))

    @property
    def policy(self) -> str:
        return Strategy.parse(self.strategy).policy

    @property
    def depth(self) -> int | None:
        return Strategy.parse(self.strategy).depth

    def to_dict(self) -> dict:
        """The trial's fields and ``trial_id``; the path's only when not the default (direct, nominal world)."""
        return _without_default_path(asdict(self)) | {"trial_id": self.trial_id}

    @staticmethod
    def from_dict(data: dict) -> "Trial":
        """The trial a :meth:`to_dict` (or a record) describes; absent setting fields mean their defaults
        (:data:`SETTING_DEFAULTS`: direct, nominal, baseline motions)."""
        fields = Trial.__dataclass_fields__
        return Trial(**{key: data[key] for key in fields if key in data or key not in SETTING_DEFAULTS})


#: The path fields and their defaults (the direct simulation of the nominal world).
PATH_DEFAULTS = {"through_lcm": False, "world": NOMINAL}
#: Every field a manifest or a record leaves out at its default: the path and the motion profile. Campaigns
#: recorded before these existed ran with exactly these.
SETTING_DEFAULTS = PATH_DEFAULTS | {"motion_profile": BASELINE_MOTION}


def _without_default_path(data: dict) -> dict:
    """``data`` without the path fields if they say the direct path in the nominal world (else with both),
    and without the motion profile at its default."""
    if any(data[key] != value for key, value in PATH_DEFAULTS.items()):
        dropped = set()
    else:
        dropped = set(PATH_DEFAULTS)
    if data.get("motion_profile") == SETTING_DEFAULTS["motion_profile"]:
        dropped.add("motion_profile")
    return {key: value for key, value in data.items() if key not in dropped}


#: Ready-made campaigns; options given on the command line replace a preset's values.
PRESETS: dict[str, dict] = {
    # A few trials per cell on two cheap objects: what CI runs end to end, figures included.
    "quick": dict(objects=("can", "box"), uncertainties=("low",),
                  strategies=("open-loop", "rrg-goal", "rrg-info:1"), trials=2, target_successes=(0.9,)),
    # The paper's Fig. 4 and 5: every object, both levels, three strategies (D = 2), target 90 %.
    "fig45": dict(objects=None, uncertainties=("low", "high"), strategies=("open-loop", "rrg-goal", "rrg-info:2"),
                  trials=100, target_successes=(0.9,)),
    # The paper's Fig. 6: the drill at high uncertainty, targets 10 % to 90 %.
    "fig6": dict(objects=("power_drill",), uncertainties=("high",),
                 strategies=("rrg-goal", "rrg-info:1", "rrg-info:2", "rrg-info:3", "rrg-info-entropy:1"),
                 trials=100, target_successes=tuple(round(0.1 * k, 1) for k in range(1, 10))),
}


def _bundled_objects() -> list[str]:
    from wrt_drake.objects.spec import list_objects
    return list_objects()


def _no_duplicates(kind: str, values) -> None:
    seen = set()
    for value in values:
        if value in seen:
            raise CampaignError(f"{kind} {value!r} is listed twice")
        seen.add(value)


@dataclass(frozen=True)
class Campaign:
    """What a campaign runs (see the module docstring). Build it, then call :meth:`validated`."""

    objects: tuple = ()
    uncertainties: tuple = ("low",)
    strategies: tuple = ("open-loop", "rrg-goal", "rrg-info:2")
    trials: int = 100
    target_successes: tuple = (0.9,)
    robot: str = "floating"
    seed: int = 0
    version: int = field(default=FORMAT_VERSION)
    through_lcm: bool = False
    world: str = NOMINAL
    motion_profile: str = BASELINE_MOTION

    @staticmethod
    def from_preset(name: str, **overrides) -> "Campaign":
        """The preset ``name`` (quick, fig45, fig6) with the non-None ``overrides`` applied."""
        if name not in PRESETS:
            raise CampaignError(f"unknown preset {name!r}; choose from {', '.join(PRESETS)}")
        values = dict(PRESETS[name])
        if values.get("objects") is None:
            values["objects"] = tuple(_bundled_objects())
        values.update({key: value for key, value in overrides.items() if value is not None})
        return Campaign(**values)

    def validated(self) -> "Campaign":
        """This campaign with canonical strategy names and tuples; raises :class:`CampaignError` on bad input."""
        objects = tuple(str(o) for o in self.objects)
        if not objects:
            raise CampaignError("no objects given")
        known = _bundled_objects()
        for name in objects:
            if name not in known:
                raise CampaignError(f"unknown object {name!r}; available: {', '.join(known)}")
        _no_duplicates("object", objects)
        levels = tuple(str(u) for u in self.uncertainties)
        if not levels:
            raise CampaignError("no uncertainty level given")
        for level in levels:
            if level not in UNCERTAINTY_LEVELS:
                raise CampaignError(f"unknown uncertainty level {level!r}; choose from {', '.join(UNCERTAINTY_LEVELS)}")
        _no_duplicates("uncertainty level", levels)
        strategies = tuple(Strategy.parse(s).name for s in self.strategies)
        if not strategies:
            raise CampaignError("no strategy given")
        _no_duplicates("strategy", strategies)
        targets = tuple(round(float(t), 6) for t in self.target_successes)
        if not targets:
            raise CampaignError("no target success given")
        for target in targets:
            if not 0.0 < target <= 1.0:
                raise CampaignError(f"target success {target} is not a probability in (0, 1]")
        _no_duplicates("target success", targets)
        if self.robot not in ROBOTS:
            raise CampaignError(f"unknown robot {self.robot!r}; choose from {', '.join(ROBOTS)}")
        if int(self.trials) != self.trials or self.trials < 1:
            raise CampaignError(f"trials per cell must be a whole number >= 1, not {self.trials}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise CampaignError(f"the campaign seed must be a whole number >= 0, not {self.seed}")
        if self.world not in WORLDS:
            raise CampaignError(f"unknown world {self.world!r}; choose from {', '.join(WORLDS)}")
        if self.world != NOMINAL and not self.through_lcm:
            raise CampaignError(f"world {self.world!r} is the simulated robot's behind the hardware interface; "
                                f"it needs the path through the bus (--through-lcm)")
        if self.motion_profile not in MOTION_PROFILES:
            raise CampaignError(f"unknown motion profile {self.motion_profile!r}; choose from {', '.join(MOTION_PROFILES)}")
        return Campaign(objects=objects, uncertainties=levels, strategies=strategies, trials=int(self.trials),
                        target_successes=targets, robot=self.robot, seed=int(self.seed), version=self.version,
                        through_lcm=bool(self.through_lcm), world=self.world,
                        motion_profile=self.motion_profile)

    def expand(self) -> list[Trial]:
        """Every trial of the campaign, in a fixed order: index, then level, object, strategy, target."""
        spec = self.validated()
        trials = []
        for index in range(spec.trials):
            for level in spec.uncertainties:
                for name in spec.objects:
                    pose_seed = derive_seed(spec.seed, "pose", name, level, index)
                    for strategy in spec.strategies:
                        for target in spec.target_successes:
                            seed = derive_seed(spec.seed, "episode", name, level, strategy, _target_text(target),
                                               spec.robot, index)
                            trials.append(Trial(object=name, uncertainty=level, strategy=strategy,
                                                target_success=target, robot=spec.robot, index=index, seed=seed,
                                                pose_seed=pose_seed, through_lcm=spec.through_lcm,
                                                world=spec.world, motion_profile=spec.motion_profile))
        return trials

    def to_dict(self) -> dict:
        """JSON-ready form (lists for tuples): what the manifest stores (the path only when not the default)."""
        return {key: list(value) if isinstance(value, tuple) else value
                for key, value in _without_default_path(asdict(self)).items()}

    @property
    def path(self) -> str:
        """How the trials run, for a terminal: ``direct simulation`` or ``through the LCM bus, world W``."""
        return f"through the LCM bus, world {self.world}" if self.through_lcm else "direct simulation"

    @staticmethod
    def from_dict(data: dict) -> "Campaign":
        """The campaign of a manifest; absent setting fields mean their defaults (:data:`SETTING_DEFAULTS`)."""
        fields = Campaign.__dataclass_fields__
        unknown = sorted(set(data) - set(fields))
        if unknown:
            raise CampaignError(f"campaign manifest: unknown keys {', '.join(unknown)}")
        return Campaign(**{key: tuple(value) if isinstance(value, list) else value for key, value in data.items()})
