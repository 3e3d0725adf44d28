"""``TrainConfig``: every knob of ``hrlnav train`` in one place, filled from the
defaults, then a TOML file, then command-line flags, and saved with the run."""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import os
import tomllib
import typing
from pathlib import Path
from typing import Any


# What a run saved before each of these settings existed trained with; a saved config
# that lacks one gets this value, not today's default, so old runs resume and evaluate
# as they trained.
SETTINGS_BEFORE_THEY_EXISTED: dict[str, Any] = {
    "orca_safety_margin": 0.0,
    "orca_margin_scales_with_speed": False,
    "orca_imminent_horizon": 0.0,
    "subgoal_pace": False,
    "goal_snap_distance": 0.0,
    "high_collision_reward": 0.0,
    "high_timeout_reward": 0.0,
    "high_gamma": 0.0,
    "fresh_seeds_after_checkpoint": False,
}


DEMO_SEEDS = 100_000  # train seeds of a run set aside for high_demo_via, after its own 900,000
DEMO_SIDES = ("left", "predicted")  # the values of high_demo_side
DEMO_LOSSES = ("squared", "absolute")  # the values of high_demo_loss
SCENES = ("squeeze", "circle", "square", "concentric")
SEEDS = 2**32  # a run's seed is in [0, SEEDS): its train stream starts at seed * 1e6, the world's seeds are u64
CHOICES: dict[str, tuple[str, ...]] = {"scene": SCENES, "policy": ("hrl", "mono"),
                                       "high_prior_toward": ("straight", "start"), "high_demo_side": DEMO_SIDES,
                                       "high_demo_loss": DEMO_LOSSES}


@dataclasses.dataclass(frozen=True)
class Range:
    """Where a number may lie: ``low``/``high`` (None: unbounded), each end closed unless
    ``*_open``; floats must also be finite unless ``finite`` is False (inf allowed, nan
    never)."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    finite: bool = True
    note: str = ""  # after the range in the message: units, or why the bound

    def holds(self, value: float) -> bool:
        if value != value or (self.finite and not math.isfinite(value)):  # nan never
            return False
        if self.low is not None and not (value > self.low if self.low_open else value >= self.low):
            return False
        return self.high is None or (value < self.high if self.high_open else value <= self.high)

    def text(self, integer: bool, note: bool = True) -> str:
        note_text = self.note if note else ""
        number = (lambda x: f"{x:,}") if integer else (lambda x: f"{x:g}")
        if self.low is not None and self.high is not None and not integer:
            return (f"in {'(' if self.low_open else '['}{number(self.low)}, {number(self.high)}"
                    f"{')' if self.high_open else ']'}{note_text}")
        parts = [] if integer or not self.finite else ["finite"]
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {number(self.low)}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {number(self.high)}")
        return " and ".join(parts) + note_text

    def check(self, name: str, value: float, integer: bool) -> None:
        if self.holds(value):
            return
        if integer and self.low is not None and self.high is not None:  # the bound it broke first
            low = Range(self.low, low_open=self.low_open)
            broke = (low if not low.holds(value) else Range(high=self.high, high_open=self.high_open)).text(True)
            allowed = self.text(True, note=False)
            raise ValueError(f"{name} must be {broke}, got {value!r} (allowed: {allowed}){self.note}")
        raise ValueError(f"{name} must be {self.text(integer)}, got {value!r}")


_SHARE, _RATE = Range(0, 1), Range(0, low_open=True)
_COST, _AT_LEAST_0, _AT_LEAST_1 = Range(), Range(0), Range(1)
_MEMORY = " (a transition holds two 9 x 360 float16 lasers, 13 kB: 1,000,000 is 13 GB)"
# Every numeric field's range. The upper bounds of the fields that size allocations
# (worlds, memories, batches, threads) keep a typo from asking for terabytes.
RANGES: dict[str, Range] = {
    "size": Range(0, low_open=True), "humans": Range(0, 10_000, note=" (the world's limit)"),
    "orca_safety_margin": _AT_LEAST_0, "orca_imminent_horizon": _AT_LEAST_0,
    "seed": Range(0, SEEDS - 1, note=" (numpy, torch and the world's u64 episode seeds from seed * 1e6)"),
    "steps": Range(1, 10**12), "num_envs": Range(1, 4096), "torch_threads": Range(1, 256),
    "gamma": Range(0, 1, low_open=True, high_open=True), "tau": Range(0, 1, low_open=True),
    "actor_lr": _RATE, "critic_lr": _RATE, "high_actor_lr": _RATE, "high_critic_lr": _RATE,
    "batch_size": Range(1, 8192), "replay_size": Range(1, 1_000_000, note=_MEMORY),
    "success_share": Range(0, 1, low_open=True, high_open=True, note=" (both memories are drawn from)"),
    "learning_starts": _AT_LEAST_1, "updates_per_step": Range(0, 100),
    "noise_start": _AT_LEAST_0, "noise_end": _AT_LEAST_0,
    "high_batch_size": Range(1, 8192), "high_replay_size": Range(1, 1_000_000, note=_MEMORY),
    "high_learning_starts": _AT_LEAST_1, "high_updates_per_option": Range(0, 100),
    "high_target_every": _AT_LEAST_1, "high_noise": _AT_LEAST_0, "high_prior_weight": _AT_LEAST_0,
    "high_via_spread": _AT_LEAST_0, "high_via_share": _SHARE,
    "high_actor_starts": _AT_LEAST_0, "high_actor_search": Range(0, 256),
    "high_search_spread": Range(0, low_open=True), "high_self_imitation": _AT_LEAST_0,
    "high_demo_via": _AT_LEAST_0, "high_demo_starts": _AT_LEAST_0,
    "high_demo_switch": Range(0, finite=False, note=" (inf: never)"),
    "high_demo_bearing": Range(0, 90, high_open=True, note=" degrees"),
    "high_demo_rounds": _AT_LEAST_1, "high_demo_episodes": _AT_LEAST_1,  # their sum: validate()
    "high_demo_epochs": Range(1, 1000),
    "high_gamma": Range(0, 1, high_open=True), "goal_snap_distance": _AT_LEAST_0,
    "high_collision_reward": _COST, "high_timeout_reward": _COST,
    "val_every": _AT_LEAST_1, "val_episodes": Range(1, 1_000_000), "checkpoint_every": _AT_LEAST_1,
}


def _base(kind: Any) -> type:
    """The field's type without its None (``int | None`` -> int)."""
    return next(t for t in (typing.get_args(kind) or (kind,)) if t is not type(None))


def _check_type(name: str, value: Any, kind: Any) -> None:
    """Refuses a value the field's type does not take (bool is no number here)."""
    if value is None and type(None) in typing.get_args(kind):
        return
    base = _base(kind)
    ok = {bool: lambda v: isinstance(v, bool),
          int: lambda v: isinstance(v, int) and not isinstance(v, bool),
          float: lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
          str: lambda v: isinstance(v, str)}[base](value)
    if not ok:
        raise ValueError(f"{name} must be {base.__name__}, got {value!r}")


@dataclasses.dataclass
class TrainConfig:
    """Hierarchical (or mono-layer) DDPG on one scene. Field docstrings follow each field."""

    scene: str = "circle"
    """Training scene: squeeze, circle, square or concentric."""
    size: float = 8.0
    """Scene size in metres (circle diameter or square side)."""
    humans: int | None = None
    """Humans per world; None takes the scene's count."""
    robot_visible: bool = False
    """Whether humans see the robot (the CrowdNav benchmark convention is not)."""
    protect: bool = True
    """ORCA protection of the low level's velocity (off: the paper's ablation)."""
    orca_safety_margin: float = 0.4
    """Clearance (m) the ORCA protection keeps beyond contact (the world's
    ``orca_safety_margin``; the spec's protection is 0). It is part of the robot, so the
    policy file keeps it and every evaluation of the policy applies it. The humans change
    velocity every step, and a guard planned on this step's velocities needs slack: on
    200 val episodes the policies trained without it collided 0.19 -> 0.04 (concentric
    hrl) and 0.29 -> 0.16 (circle hrl) with a fixed 0.2 m at evaluation."""
    orca_margin_scales_with_speed: bool = True
    """The margin against each human grows with its speed, the full margin at ``v_pref``
    and none for a human standing at its goal (the world's
    ``orca_margin_scales_with_speed``). A fixed margin walls the robot off from gaps
    between standing humans that it fits through: on square (500 val episodes) the ORCA
    baseline with a fixed 0.3 m timed out 0.022, wedged in such gaps, and 0.000 scaled."""
    orca_imminent_horizon: float = 0.5
    """Seconds ahead within which the ORCA protection rules out contact outright (the
    world's ``orca_imminent_horizon``; the spec's protection is 0). Without it, ORCA
    trades all its constraints off alike when they conflict, and a robot dodging a human
    seconds away steps into one it is about to touch. The previous shipped policies'
    collisions on val fell 0.0095 -> 0.0055 (square hrl, 2000 episodes) and 0.047 ->
    0.024 (concentric hrl, 1000 episodes) with 0.5 s."""
    policy: str = "hrl"
    """``hrl``: two levels; ``mono``: the low level alone, aimed at the final goal."""
    seed: int = 0
    """Seeds torch, numpy and the training scenario stream (episode seeds start at
    ``seed * 1_000_000``); 0 <= seed < 2**32, so every seed derived from it fits the
    world's u64 with room to spare."""
    steps: int = 300_000
    """Environment steps to train for, summed over all envs."""
    num_envs: int = 16
    """Worlds stepped together."""
    torch_threads: int = 2
    """CPU threads for torch (the machine has 2 cores)."""

    init_actors: str = ""
    """A checkpoint or exported policy file whose actors this run starts from (its high
    actor too, where both runs are hierarchical): with ``updates_per_step 0`` and no
    low-level noise (``noise_start``, ``noise_end`` 0) the high level learns over a fixed,
    trained low level, five times as fast as training both (concentric, two runs side by
    side: 670 against 135 steps/s). The run's own settings (guard, pace, snap) apply, not
    the file's. Empty: fresh networks."""

    gamma: float = 0.6
    """Low-level discount (the paper: collisions need not matter far ahead)."""
    tau: float = 0.005
    """Soft target-update rate of the low level."""
    actor_lr: float = 1e-4
    """Low-level actor learning rate (Adam)."""
    critic_lr: float = 1e-3
    """Low-level critic learning rate (Adam)."""
    batch_size: int = 128
    """Low-level minibatch size."""
    replay_size: int = 60_000
    """Low-level replay capacity in transitions (half success, half fail)."""
    success_share: float = 0.6
    """Share of each low-level batch drawn from non-collision options (paper: 0.6)."""
    learning_starts: int = 2_000
    """Transitions collected before low-level updates begin."""
    updates_per_step: float = 0.25
    """Low-level gradient updates per environment step (so 4 per 16-env batch step)."""
    noise_start: float = 0.4
    """Std of Gaussian exploration noise on low-level actions (m/s), at the start..."""
    noise_end: float = 0.05
    """...decayed linearly to this by the end of training."""

    high_actor_lr: float = 1e-4
    """High-level actor learning rate."""
    high_critic_lr: float = 1e-3
    """High-level critic learning rate."""
    high_batch_size: int = 64
    """High-level minibatch size."""
    high_replay_size: int = 20_000
    """High-level replay capacity in options."""
    high_learning_starts: int = 500
    """Options collected before high-level updates begin."""
    high_updates_per_option: float = 2.0
    """High-level updates per finished option."""
    high_target_every: int = 200
    """High-level updates between copies of the critic into its target."""
    high_noise: float = 1.0
    """Std of Gaussian noise on sub-goal offsets (m)."""
    high_prior_weight: float = 0.3
    """Weight of the high actor's penalty for leaving "straight at the goal", per unit of
    squared distance in 5 m units: a one-step critic is only trusted near the sub-goals
    it has seen, and a small error far from them would otherwise pull every sub-goal
    sideways (0: plain DDPG actor loss)."""
    high_prior_toward: str = "straight"
    """Where ``high_prior_weight`` pulls the high actor: ``straight`` at the goal, or
    ``start``: the sub-goal of the high actor this run began with (its ``init_actors``
    file's, the route copy of ``high_demo_via``, or a branch's parent's), which keeps a
    fine-tune near a policy that was already good instead of near straight (on concentric
    DDPG pulled toward straight unlearns the route copy: README)."""
    high_via_spread: float = 0.0
    """Std (m) of a via point's sideways distance from the midpoint of the robot's start
    and goal; 0: no via points. A share of the episodes (``high_via_share``) steers its
    sub-goals to one before the high actor takes over (``hrlnav.explore``): per-option
    noise averages out, so a route around a crowd is otherwise never tried."""
    high_via_share: float = 0.5
    """Share of the episodes that follow a via point, when ``high_via_spread`` > 0."""
    high_mirror: bool = False
    """Train the high critic and actor on each sampled option and its mirror image
    (``hrlnav.symmetry``): every scene is left-right symmetric, so this doubles the data
    and keeps the critic from rating the two sides of a crowd differently."""
    high_actor_starts: int = 0
    """High-level updates before the actor follows the critic (it waits for the first
    target copy in any case): a critic that ranks routes needs thousands of episodes,
    and an actor that follows it sooner walks off after its early errors."""
    high_actor_search: int = 0
    """Sub-goals the high actor weighs per state against its own, instead of following
    its critic's gradient: it regresses on the best of them by the target critic
    (``hrlnav.search``), each drawn ``high_search_spread`` around its own sub-goal. The
    gradient climbs only the nearest slope, and on concentric straight lies between two
    better routes round the crowd (where it did no better than the gradient: README).
    0: DDPG's actor loss."""
    high_search_spread: float = 2.5
    """Std (m) of the distance of ``high_actor_search``'s sub-goals from the actor's."""
    high_self_imitation: float = 0.0
    """Weight of the high actor's pull toward replayed sub-goals whose return beat the
    target critic's value of the actor's own sub-goal, by how much they beat it
    (``hrlnav.imitation``): what an episode earned corrects a critic that misranks routes
    it has few episodes of. Needs returns the episodes earned: the one-step scheme or
    ``high_episode_return``. 0: off."""
    high_demo_via: float = 0.0
    """Hierarchical: before any training step the high actor learns by imitation to follow
    a scripted route (``hrlnav.demo``), sub-goals toward a via point this many metres to
    the left of the start-goal midpoint, then at the goal; DDPG goes on from that copy,
    and a validation right after it makes the copy a candidate for ``best.pt``. On
    concentric no learned high level found a route round the crowded centre, and one
    6 m round it succeeds 0.98-0.99 (README). Not the paper's method: the route is
    hand-made, for one scene. 0: off."""
    high_demo_side: str = "left"
    """Which way round the centre ``high_demo_via``'s route goes: ``left``, always, or
    ``predicted``, per episode the side whose route keeps farther from the humans in the
    laser's reach at the start, each predicted to walk straight through the centre to
    its antipode (``hrlnav.demo.PredictedSide``; concentric test: 0.994 scripted, against
    0.986 for always left). The copy must then learn a choice made once per episode, which
    takes more rounds and ``high_demo_starts`` (README)."""
    high_demo_starts: int = 0
    """Episode starts labelled with the route's first sub-goal alone, without playing
    them, added to ``high_demo_via``'s imitation data before its first fit: a side chosen
    once per episode gives the rounds one example of the choice per episode."""
    high_demo_switch: float = math.inf
    """M: a ``high_demo_via`` route whose robot, at an option's start, is this far on the
    other side of its start-goal line from the via point (or, with ``high_demo_bearing``,
    from its side) goes round that side instead (``hrlnav.demo.Route``, ``BearingRoute``).
    The later rounds label the copy's own states, and where the copy went the other way
    round, a route holding to its side labels a crossing back through the crowded
    centre. inf: never. On concentric it lowered the via-point copy's fit but not its
    failures (README)."""
    high_demo_bearing: float = 0.0
    """Degrees: ``high_demo_via``'s route heads this far off the goal direction on its side
    instead of at a via point, less within 16 m of the goal and not at all within 6 m
    (``hrlnav.demo.BearingRoute``); ``high_demo_via`` then only sets the route that
    ``high_demo_side`` ``predicted`` compares. Its sub-goal depends only on the goal
    distance and the side, which the high level's observation shows; a via point's
    depends on where the robot is across its start-goal line, which it does not. 0: the
    via point."""
    high_demo_loss: str = "squared"
    """What ``high_demo_via``'s imitation minimises over the sub-goals: the ``squared``
    distance to the route's, or the ``absolute`` error of each coordinate. Where the
    high level's observation leaves the side in doubt, the squared loss learns the mean
    of the two sides' sub-goals, straight at the goal through the crowded centre; the
    absolute loss learns the median, one side or the other."""
    high_demo_rounds: int = 3
    """Rounds of ``high_demo_via``'s imitation: the first follows the route, each later
    one the copy so far, all labelled with the route's sub-goals (DAgger)."""
    high_demo_episodes: int = 2000
    """Train-stream episodes per round of ``high_demo_via``'s imitation."""
    high_demo_epochs: int = 8
    """Passes over all the sub-goals gathered so far in each round's fit of
    ``high_demo_via``'s imitation (16 and 24 fit closer, and succeed no more: README)."""

    subgoal_pace: bool = True
    """The sub-goal also sets the pace: it is where the robot should be when the option's
    steps run out, so the low level's speed is capped at ``v_pref`` times the sub-goal's
    distance over the distance the option could cover (the 5 m disc, or the goal's
    distance when nearer; ``hrlnav.policy.option_pace``). The high level can then slow
    the robot down, which ORCA needs in a converging crowd: on circle (200 val episodes,
    0.2 m margin) the ORCA baseline succeeds 0.515 at full speed and 0.995 at 0.5 m/s for
    its first 6 s. Off: the spec's low level, always free to drive at full speed. Mono
    ignores it."""

    high_gamma: float = 0.0
    """Discount of a bootstrapped high level, per option: its critic's target becomes
    ``R + high_gamma * Critic_target(s', Actor(s'))`` with ``s'`` the next option's start
    (none after the episode ends). 0 is the spec's one-step scheme, which cannot see
    that a collision also ends every later option's reward, so it has little reason to
    wait for a crowd to pass."""
    goal_snap_distance: float = 2.0
    """Hierarchical: an option that begins with the final goal nearer than this (m) aims
    at the goal itself, at full pace. A learned sub-goal near the goal tends to lie past
    it, and the option ends at the sub-goal, so the robot can circle its goal until time
    runs out: on circle (500 val episodes) the previous round's hierarchy timed out 0.028
    without the snap and 0.002 with 2 m. 0: the high level decides every option. Mono
    ignores it."""

    high_episode_return: bool = False
    """With ``high_gamma``: the critic's target is the option's discounted return to the
    end of its episode, the option rewards the episode actually earned, instead of a
    bootstrap from the target critic. Slower to propagate than a bootstrap, but nothing
    the critic overrates feeds back into its own targets."""

    high_collision_reward: float = 0.0
    """Added to the option reward of an option that ended in a collision (0: the spec's
    reward, where a collision costs the high level only the CloseDist of its last
    steps, a few tenths, about what one option of full progress earns)."""
    high_timeout_reward: float = 0.0
    """Added to the option reward of the option that ran into the time limit (0: the
    spec's reward, where running out of time costs the high level nothing, so a critic
    that has learned to fear collisions can settle on waiting until time runs out)."""

    val_every: int = 50_000
    """Environment steps between validations on the val stream."""
    val_episodes: int = 500
    """Episodes per validation (seeds 0.. of the val stream). ``best.pt`` is the best of
    several validations, so fewer episodes make it overstate: on circle the best of
    100-episode validations read 0.72 and the same actors scored 0.58 on 500."""
    checkpoint_every: int = 50_000
    """Environment steps between checkpoints."""
    fresh_seeds_after_checkpoint: bool = True
    """After a checkpoint the worlds restart at the train stream's next unused seed. False:
    at the seeds after the previous restart's, as every run before this setting did: the
    episodes after each checkpoint then replay seeds the run had already trained on (the
    shipped policies trained that way)."""

    @classmethod
    def of_saved(cls, values: dict[str, Any], source: str) -> "TrainConfig":
        """The config a run saved (checkpoint or policy file), with settings it predates
        at their old values (``SETTINGS_BEFORE_THEY_EXISTED``)."""
        return cls().updated({**SETTINGS_BEFORE_THEY_EXISTED, **values}, source)

    @classmethod
    def field_types(cls) -> dict[str, type]:
        hints = typing.get_type_hints(cls)
        return {f.name: hints[f.name] for f in dataclasses.fields(cls)}

    def updated(self, values: dict[str, Any], source: str, typed: bool = False) -> "TrainConfig":
        """A copy with ``values`` applied; unknown names, wrong types and values out of
        range raise ``ValueError`` naming ``source``, the field and what it may be.
        ``typed``: the values come from a TOML file, where a string is never a number."""
        types = self.field_types()
        out = dataclasses.replace(self)
        for name, value in values.items():
            if name not in types:
                raise ValueError(f"{source}: unknown setting {name!r}; known: {', '.join(types)}")
            setattr(out, name, _coerce(name, value, types[name], source, typed))
        try:
            out.validate()
        except ValueError as e:
            raise ValueError(f"{source}: {e}") from None
        return out

    def validate(self) -> None:
        """Every field's type and range (``RANGES``, ``CHOICES``), then the rules that tie
        fields together; ``ValueError`` naming the field, its value and what it may be."""
        for name, kind in self.field_types().items():
            value = getattr(self, name)
            _check_type(name, value, kind)
            if name in CHOICES and value not in CHOICES[name]:
                raise ValueError(f"{name} must be {' or '.join(CHOICES[name])}, got {value!r}")
            if name in RANGES and value is not None:
                RANGES[name].check(name, value, integer=_base(kind) is int)
        if self.high_demo_via and self.policy != "hrl":
            raise ValueError("high_demo_via demonstrates sub-goals: it needs policy hrl")
        demo_seeds = self.high_demo_rounds * self.high_demo_episodes + self.high_demo_starts
        if demo_seeds > DEMO_SEEDS:
            raise ValueError(f"high_demo_rounds * high_demo_episodes + high_demo_starts must be <= {DEMO_SEEDS:,} "
                             f"(the demonstration's share of the run's train seeds), got {demo_seeds:,}")
        if self.high_self_imitation and self.high_gamma > 0 and not self.high_episode_return:
            raise ValueError("high_self_imitation needs returns the episodes earned: high_gamma 0 or "
                             "high_episode_return, not a bootstrapped high level")
        if self.high_episode_return and self.high_gamma == 0:
            raise ValueError("high_episode_return needs high_gamma > 0: with 0 the return is the option reward")

    def to_toml(self) -> str:
        return "".join(toml_line(name, value) for name, value in dataclasses.asdict(self).items())

    @classmethod
    def from_toml(cls, path: Path) -> "TrainConfig":
        return cls().updated(read_toml(path), str(path), typed=True)

    @classmethod
    def from_toml_text(cls, text: str, source: str = "config") -> "TrainConfig":
        return cls().updated(parse_toml(text, source), source, typed=True)


def toml_line(name: str, value: Any) -> str:
    """One setting as a TOML line (None, which TOML lacks, as a comment)."""
    if value is None:
        return f"# {name} = (none: the default rule)\n"
    if isinstance(value, bool):
        return f"{name} = {'true' if value else 'false'}\n"
    if isinstance(value, str):  # JSON's escapes are TOML's: a path with quotes stays one string
        return f"{name} = {json.dumps(value)}\n"
    return f"{name} = {value!r}\n"


def read_toml(path: Path) -> dict[str, Any]:
    """A TOML file's settings, unchecked (``TrainConfig.updated`` checks them)."""
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise ValueError(f"cannot read config {path}: {e}") from e
    return parse_toml(text, str(path))


def parse_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{source} is not valid TOML: {e}") from e


def _coerce(name: str, value: Any, kind: Any, source: str, typed: bool = False) -> Any:
    """Converts a command-line string, or checks a TOML or Python value, to the field's
    type. ``typed``: ``value`` comes from a file that has types of its own (TOML), so a
    string is no number there (``tau = "0.1"`` is a mistake, not a float)."""
    allowed = typing.get_args(kind) or (kind,)
    if value is None or (isinstance(value, str) and value.lower() == "none"):
        if type(None) in allowed:
            return None
        raise ValueError(f"{source}: {name} cannot be none")
    base = _base(kind)
    try:
        if isinstance(value, str) and base is not str:
            if typed:
                raise ValueError
            if base is bool:
                if value.lower() not in ("true", "false"):
                    raise ValueError
                return value.lower() == "true"
            if base is int:
                try:
                    return int(value)
                except ValueError:
                    number = float(value)  # 3e5 is an integer too
                    if not number.is_integer():
                        raise
                    return int(number)
            return float(value)
        if base is bool:
            if not isinstance(value, bool):
                raise ValueError
            return value
        if base is int:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    (isinstance(value, float) and not value.is_integer()):
                raise ValueError
            return int(value)
        if base is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError
            return float(value)
        if isinstance(value, os.PathLike):
            return os.fspath(value)
        if not isinstance(value, str):
            raise ValueError
        return value
    except (ValueError, TypeError, OverflowError):
        kind_of = f" ({_toml_kind(value)})" if not isinstance(value, (int, float)) else ""
        raise ValueError(f"{source}: {name} must be {base.__name__}, got {value!r}{kind_of}") from None


def _toml_kind(value: Any) -> str:
    """What a TOML value is, in TOML's words."""
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, datetime.datetime):
        return "a date-time"
    if isinstance(value, datetime.date):
        return "a date"
    if isinstance(value, datetime.time):
        return "a time"
    return type(value).__name__
