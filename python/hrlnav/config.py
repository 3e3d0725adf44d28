"""``TrainConfig``: every knob of ``hrlnav train`` in one place, filled from the
defaults, then a TOML file, then command-line flags, and saved with the run."""

from __future__ import annotations

import dataclasses
import json
import math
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
    ``seed * 1_000_000``)."""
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

    def updated(self, values: dict[str, Any], source: str) -> "TrainConfig":
        """A copy with ``values`` applied; unknown names and wrong types raise
        ``ValueError`` naming the field and ``source``."""
        types = self.field_types()
        out = dataclasses.replace(self)
        for name, value in values.items():
            if name not in types:
                raise ValueError(f"{source}: unknown setting {name!r}; known: {', '.join(types)}")
            setattr(out, name, _coerce(name, value, types[name], source))
        out.validate()
        return out

    def validate(self) -> None:
        if self.scene not in ("squeeze", "circle", "square", "concentric"):
            raise ValueError(f"scene must be squeeze, circle, square or concentric, got {self.scene!r}")
        if self.policy not in ("hrl", "mono"):
            raise ValueError(f"policy must be hrl or mono, got {self.policy!r}")
        for name in ("steps", "num_envs", "batch_size", "replay_size", "high_batch_size", "high_replay_size",
                     "val_every", "checkpoint_every", "torch_threads"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        for name in ("orca_safety_margin", "orca_imminent_horizon", "goal_snap_distance", "high_via_spread"):
            value = getattr(self, name)
            if not (value >= 0 and math.isfinite(value)):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")
        if not 0 <= self.high_via_share <= 1:
            raise ValueError(f"high_via_share must be in [0, 1], got {self.high_via_share}")
        for name in ("high_actor_starts", "high_actor_search"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not (self.high_search_spread > 0 and math.isfinite(self.high_search_spread)):
            raise ValueError(f"high_search_spread must be finite and > 0, got {self.high_search_spread}")
        if self.high_prior_toward not in ("straight", "start"):
            raise ValueError(f"high_prior_toward must be straight or start, got {self.high_prior_toward!r}")
        if not (self.high_demo_via >= 0 and math.isfinite(self.high_demo_via)):
            raise ValueError(f"high_demo_via must be finite and >= 0, got {self.high_demo_via}")
        if self.high_demo_via and self.policy != "hrl":
            raise ValueError("high_demo_via demonstrates sub-goals: it needs policy hrl")
        for name in ("high_demo_rounds", "high_demo_episodes", "high_demo_epochs"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.high_demo_side not in DEMO_SIDES:
            raise ValueError(f"high_demo_side must be {' or '.join(DEMO_SIDES)}, got {self.high_demo_side!r}")
        if not self.high_demo_switch >= 0:
            raise ValueError(f"high_demo_switch must be >= 0 (inf: never), got {self.high_demo_switch}")
        if not 0 <= self.high_demo_bearing < 90:
            raise ValueError(f"high_demo_bearing must be in [0, 90) degrees, got {self.high_demo_bearing}")
        if self.high_demo_loss not in DEMO_LOSSES:
            raise ValueError(f"high_demo_loss must be {' or '.join(DEMO_LOSSES)}, got {self.high_demo_loss!r}")
        if self.high_demo_starts < 0:
            raise ValueError(f"high_demo_starts must be >= 0, got {self.high_demo_starts}")
        demo_seeds = self.high_demo_rounds * self.high_demo_episodes + self.high_demo_starts
        if demo_seeds > DEMO_SEEDS:
            raise ValueError(f"high_demo_rounds * high_demo_episodes + high_demo_starts must be <= {DEMO_SEEDS:,} "
                             f"(the demonstration's share of the run's train seeds), got {demo_seeds:,}")
        if not (self.high_self_imitation >= 0 and math.isfinite(self.high_self_imitation)):
            raise ValueError(f"high_self_imitation must be finite and >= 0, got {self.high_self_imitation}")
        if self.high_self_imitation and self.high_gamma > 0 and not self.high_episode_return:
            raise ValueError("high_self_imitation needs returns the episodes earned: high_gamma 0 or "
                             "high_episode_return, not a bootstrapped high level")
        if self.high_episode_return and self.high_gamma == 0:
            raise ValueError("high_episode_return needs high_gamma > 0: with 0 the return is the option reward")
        if not 0 <= self.high_gamma < 1:
            raise ValueError(f"high_gamma must be in [0, 1), got {self.high_gamma}")
        if not 0 < self.gamma < 1:
            raise ValueError(f"gamma must be in (0, 1), got {self.gamma}")

    def to_toml(self) -> str:
        return "".join(toml_line(name, value) for name, value in dataclasses.asdict(self).items())

    @classmethod
    def from_toml(cls, path: Path) -> "TrainConfig":
        return cls().updated(read_toml(path), str(path))

    @classmethod
    def from_toml_text(cls, text: str, source: str = "config") -> "TrainConfig":
        return cls().updated(parse_toml(text, source), source)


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


def _coerce(name: str, value: Any, kind: Any, source: str) -> Any:
    """Converts a TOML or command-line value to the field's type."""
    allowed = typing.get_args(kind) or (kind,)
    if value is None or (isinstance(value, str) and value.lower() == "none"):
        if type(None) in allowed:
            return None
        raise ValueError(f"{source}: {name} cannot be none")
    base = next(t for t in allowed if t is not type(None))
    try:
        if base is bool:
            if isinstance(value, str):
                if value.lower() not in ("true", "false"):
                    raise ValueError
                return value.lower() == "true"
            if not isinstance(value, bool):
                raise ValueError
            return value
        if base is int:
            if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
                raise ValueError
            return int(value)
        if base is float:
            if isinstance(value, bool):
                raise ValueError
            return float(value)
        return str(value)
    except ValueError:
        raise ValueError(f"{source}: {name} must be {base.__name__}, got {value!r}") from None
