"""The ``hrlnav`` command line.

``hrlnav train``: hierarchical (or mono) DDPG into a run folder; ``--resume`` continues,
``--branch`` starts a new run from a checkpoint with other settings.
``hrlnav eval``: a policy on a fixed test set, SPEC section 5's table.
``hrlnav table N``: the paper's Table N (1-3) rerun on the shipped policies.
``hrlnav render``: one episode as a trajectory figure (PNG, PDF or SVG) and an animation
(GIF or MP4).
``hrlnav export``: a run's actors as a small file to ship under ``hrlnav/policies``, or
(``--format onnx``) as ONNX files to run without Python (``hrlnav.policies.onnx_export``).
``hrlnav plot``: training curves of run folders, several runs on one figure (PNG and PDF).
``hrlnav clone-route``: a scripted route copied into a hierarchy's high actor
(``hrlnav.baselines.route``).
``hrlnav sweep``: scenes x methods x seeds, each trained, exported and evaluated, as Ray
tasks on this machine or a cluster; ``hrlnav sweep-report``: their mean and spread over
seeds (``hrlnav.sweeps``, docs/sweeps.md).
``hrlnav demo``: ORCA circle crossing, printed step by step, so a fresh install can be
checked by eye: every agent should arrive and the smallest gap should stay >= 0.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from hrlnav.sim.batch import SCENES
from hrlnav.sim.orca import Simulator


def demo(agents: int, radius: float, steps: int) -> int:
    """Circle crossing with a keep-right bias; returns the process exit code."""
    sim = Simulator(0.1)
    angles = 2 * math.pi * np.arange(agents) / agents + 0.02 * np.sin(7 * np.arange(agents))
    starts = radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    goals = -starts
    for p in starts:
        sim.add_agent(p)
    c, s = math.cos(0.3), math.sin(0.3)
    keep_right = np.array([[c, -s], [s, c]])
    print(f"ORCA demo: {agents} agents cross a circle of radius {radius} m (dt 0.1 s)")
    print(f"{'time s':>7} {'min gap m':>10} {'mean dist to goal m':>20}")
    min_gap_overall = math.inf
    for k in range(1, steps + 1):
        to_goal = goals - sim.positions()
        dist = np.linalg.norm(to_goal, axis=1, keepdims=True)
        pref = np.where(dist > 1.0, to_goal / np.maximum(dist, 1e-12), to_goal)
        pref = np.where(dist > 1.0, pref @ keep_right.T, pref)
        sim.set_pref_velocities(pref)
        sim.step()
        p = sim.positions()
        d = np.linalg.norm(p[:, None] - p[None], axis=2) + np.eye(agents) * 1e9
        gap = d.min() - 0.6
        min_gap_overall = min(min_gap_overall, gap)
        if k % 50 == 0 or k == steps:
            mean_goal = np.linalg.norm(goals - p, axis=1).mean()
            print(f"{k * 0.1:>7.1f} {gap:>10.3f} {mean_goal:>20.3f}")
    arrived = int(np.sum(np.linalg.norm(goals - sim.positions(), axis=1) < 0.05))
    ok = arrived == agents and min_gap_overall > -1e-6
    print(f"arrived: {arrived}/{agents}, smallest gap: {min_gap_overall:.3f} m -> {'OK' if ok else 'FAILED'}")
    return 0 if ok else 1


def load_policy(
    kind: str | None,
    checkpoint: str | None,
    scene: str,
    guard_changes: dict | None = None,
    guarded: bool = False,
    device: str = "cpu",
):
    """The policy to evaluate: the ORCA baseline, the shipped ``kind`` (default hrl), or
    the file ``checkpoint``, which says what it holds (``kind``, when given, must agree),
    under its own guard (with ``guarded``, the hierarchy's: ``Guard()``) with
    ``guard_changes`` (``Guard`` fields) applied; a hierarchy's or mono's actors run on
    ``device``."""

    from hrlnav.devices import torch_device
    from hrlnav.policies import HIERARCHICAL_KINDS, LearnedPolicy, load_policy_file, shipped_file, shipped_policy
    from hrlnav.sim.guard import Guard

    if kind in ("orca", "wait-go", "oracle") and checkpoint is not None:
        raise SystemExit(f"error: --checkpoint is for learned policies, not {kind}")
    if checkpoint is None:
        kind = kind or "hrl"
        policy = shipped_policy(kind, scene)
    else:
        policy = load_policy_file(Path(checkpoint))
    # A route copy's file is a hierarchy's (run.policy hrl): --policy route asks for one.
    if kind is not None and kind != policy.name and not (kind in HIERARCHICAL_KINDS and policy.name == "hrl"):
        source = checkpoint or f"the shipped {shipped_file(kind, scene).name}"
        raise SystemExit(f"error: {source} holds a {policy.name} policy, not {kind} (leave out --policy to run it)")
    if device != "cpu":
        if not isinstance(policy, LearnedPolicy):
            raise SystemExit(f"error: --device is for hrl, route and mono policies; {policy.name} runs on the CPU")
        policy.to(torch_device(device))
    if guarded:
        policy.guard = Guard()
    if guard_changes:  # the world checks the values when the policy runs
        policy.guard = dataclasses.replace(policy.guard, **guard_changes)
    return policy


def add_world_flags(parser: argparse._ActionsContainer) -> None:
    """``--humans`` and ``--world`` on ``parser`` (a parser or one of its groups)."""
    parser.add_argument("--humans", type=int, help="humans in the world (default: the scene's)")
    parser.add_argument(
        "--world",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any other BatchSim world setting, e.g. human_v_pref=1.5 (repeatable)",
    )


def world_value(text: str) -> Any:
    """A ``--world`` value as TOML reads it (an integer, a float, true/false, an array
    such as ``obstacles``' rings), else True/False in any case, else the text itself."""
    import tomllib

    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return {"true": True, "false": False}.get(text.lower(), text)


def world_pairs(items: list[str], own_flags: tuple[str, ...]) -> dict[str, Any]:
    """``--world KEY=VALUE`` items as settings by name; a KEY that is one of ``own_flags``
    (the command's own flags, by setting name) is refused with that flag."""
    world: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise SystemExit(f"error: --world takes KEY=VALUE (a BatchSim setting), got {item!r}")
        if key in own_flags:
            raise SystemExit(f"error: --world {key}=...: use --{key.replace('_', '-')}")
        world[key] = world_value(value)
    return world


def world_flags(args: argparse.Namespace) -> dict[str, Any]:
    """The world settings of ``--world KEY=VALUE`` and ``--humans N``: ``BatchSim``
    keywords, checked as a training config's ``[world]`` is (``World.check``)."""
    from hrlnav.hrl.config import World

    settings = world_pairs(args.world, ("scene", "size", "robot_visible", "stream", "seed", "humans"))
    if args.humans is None and not settings:
        return {}
    scene = getattr(args, "scene", "circle")  # table: every scene takes the same keywords
    world = World(scene, getattr(args, "size", 8.0), humans=args.humans, settings=settings)
    try:
        world.check()
    except ValueError as bad:
        raise SystemExit(f"error: {bad}") from None
    return {**({} if args.humans is None else {"humans": args.humans}), **settings}


def episode_world(args: argparse.Namespace) -> dict[str, Any]:
    """The world ``eval`` and ``render`` play in, as ``evaluate``'s and ``record_episode``'s
    keywords: size, stream, visibility and the ``--humans`` / ``--world`` settings."""
    return {"size": args.size, "stream": args.stream, "robot_visible": args.robot_visible, **world_flags(args)}


def policy_file(kind: str | None, checkpoint: str | None, scene: str) -> dict[str, str] | None:
    """The file a policy was read from, with its digest (None for the scripted ones)."""
    from hrlnav.evaluation.evaluate import file_record
    from hrlnav.policies.learned import shipped_file

    path = Path(checkpoint) if checkpoint is not None else shipped_file(kind or "hrl", scene)
    return file_record(path) if path.exists() else None


def guard_flags(args: argparse.Namespace) -> dict:
    """The guard flags of ``eval`` and ``render`` that were given."""
    given = {"orca_safety_margin": args.orca_safety_margin, "orca_imminent_horizon": args.orca_imminent_horizon}
    return {name: value for name, value in given.items() if value is not None}


class _Help(argparse.HelpFormatter):
    """Help that names each flag's type as its value (``INT``, ``FLOAT``; choices as
    ``{a,b}``, as argparse does) and shows its default. The two methods are the ones
    argparse's own ``ArgumentDefaultsHelpFormatter`` and ``MetavarTypeHelpFormatter`` change."""

    def _get_default_metavar_for_optional(self, action: argparse.Action) -> str:
        return {int: "INT", float: "FLOAT"}.get(action.type, action.dest.upper())  # type: ignore[call-overload]

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if not action.option_strings or self.unset(action) or "(default" in text:
            return text
        return f"{text} (default: %(default)s)"

    @staticmethod
    def unset(action: argparse.Action) -> bool:
        """Whether a flag's default is no value worth showing (off, none, empty)."""
        return action.default is None or action.default is False or action.default in ([], argparse.SUPPRESS)


#: The groups of ``hrlnav train --help`` and ``clone-route --help``, by config section.
SECTION_TITLES = {"low": "low level", "high": "high level", "ppo": "PPO"}


def setting_text(value: Any) -> str:
    """A setting's value as a flag takes it: true/false, none, a number or text."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "none"
    return f"{value:g}" if isinstance(value, float) else str(value)


def setting_metavar(name: str, field_type: Any, kind) -> str:
    """What a config flag takes: its choices (``kind.CHOICES``) or its type's name."""
    import typing

    if name in kind.CHOICES:
        return "{" + ",".join(kind.CHOICES[name]) + "}"
    base = next(t for t in (typing.get_args(field_type) or (field_type,)) if t is not type(None))
    return {bool: "{true,false}", int: "INT", float: "FLOAT"}.get(base, "TEXT")


def add_config_flags(parser: argparse.ArgumentParser, kind) -> None:
    """One ``--flag`` per field of ``kind`` (``TrainConfig``, ``RouteConfig``), in a group
    per section: the field's flat name (``kind.flat_name``), its type or choices, and its
    docstring with its default as the help. ``run.policy`` is left to the command, which
    names the method with it."""
    from hrlnav.hrl.config import field_docs

    defaults, types, flats = kind(), kind.field_types(), kind.flat_names()
    for section, section_type in kind.sections().items():
        docs = field_docs(section_type)
        about = " ".join((section_type.__doc__ or "").split()).split(". ")[0].rstrip(".").replace("``", "")
        prefixed = [f for f, name in flats.items() if name.startswith(section + ".") and f != name.split(".")[1]]
        how = f"; --{section}-NAME sets its NAME" if prefixed else ""
        group = parser.add_argument_group(
            f"{SECTION_TITLES.get(section, section)} ([{section}] of --config)", f"{about}{how}.".replace("%", "%%")
        )
        for flat, name in flats.items():
            if not name.startswith(section + ".") or name == "run.policy":
                continue
            if name == "world.mix":  # an array of tables: no flag writes it well
                continue
            if name == "world.settings":
                mix = "; a mix of worlds is the --config file's [world] mix, docs/worlds.md" if kind.MIXES else ""
                group.add_argument(
                    "--world",
                    dest=name,
                    action="append",
                    metavar="KEY=VALUE",
                    help="any other BatchSim world setting, e.g. human_v_pref=1.5 (repeatable; adds to "
                    f"the --config file's [world] settings{mix}) (default: none)",
                )
                continue
            doc = docs.get(name.split(".")[1], "").replace("``", "").rstrip(".")
            group.add_argument(
                "--" + flat.replace("_", "-"),
                dest=name,
                default=None,
                metavar=setting_metavar(name, types[name], kind),
                help=f"{doc} (default: {setting_text(defaults.get(name))})".replace("%", "%%"),
            )


def given_flags(args: argparse.Namespace, kind) -> dict:
    """The config flags that were given, by ``section.field`` (``--world``'s as a table)."""
    flags = {k: v for k, v in vars(args).items() if k in kind.field_types() and v is not None}
    if "world.settings" in flags:
        world = kind.sections()["world"]
        own = tuple(f.name for f in dataclasses.fields(world) if f.name != "mix")  # no --mix: World.check names it
        flags["world.settings"] = world_pairs(flags["world.settings"], own)
    return flags


def cmd_train(args: argparse.Namespace) -> None:
    from hrlnav.hrl.config import TrainConfig
    from hrlnav.methods import method

    chosen = method(args.method)
    kind, trainer = chosen.config_class(), chosen.trainer_module()
    flags = given_flags(args, kind)
    on = {"device": args.device} if args.device != "cpu" else {}
    if on and kind is not TrainConfig:
        raise SystemExit(f"error: --device is for hrl and mono runs; {args.method} trains on the CPU")
    if args.resume and args.branch:
        raise SystemExit("error: --resume continues a run and --branch starts a new one from it; pick one")
    if args.branch:
        if kind is not TrainConfig:
            raise SystemExit(f"error: --branch is for hrl and mono runs, not {args.method}")
        if args.out is None:
            raise SystemExit("error: --branch needs --out runs/NEW for the new run")
        trainer.branch(Path(args.branch), Path(args.out), flags, Path(args.config) if args.config else None)
        return
    if args.resume:
        unknown = set(flags) - {"run.steps", "run.policy"}
        if unknown or args.config:
            raise SystemExit(
                "error: --resume continues a run as configured, so only --steps may change; "
                "--branch RUN --out NEW starts a new run from it with other settings"
            )
        trainer.resume(Path(args.resume), flags.get("run.steps"), **on)
        return
    if args.out is None:
        raise SystemExit("error: --out runs/NAME is required (or --resume runs/NAME)")
    config = kind.from_toml(Path(args.config)) if args.config else kind()
    config = config.updated({**flags, "run.policy": args.method}, "command line")
    trainer.train(config, Path(args.out), **on)


def train_method(argv: list[str]) -> str:
    """The method a ``train`` command line names, which decides its flags: ``--policy``,
    else its ``--config`` file's ``[run] policy``, else the ``--resume`` run's, else ``hrl``."""
    from hrlnav.hrl.config import read_toml
    from hrlnav.methods import run_policy, saved_policy

    pre = argparse.ArgumentParser(add_help=False)
    for flag in ("--policy", "--config", "--resume", "--branch"):
        pre.add_argument(flag)
    known, _ = pre.parse_known_args(argv)
    if known.policy:
        return known.policy
    if known.config:
        return saved_policy(read_toml(Path(known.config)))
    if known.resume:
        return run_policy(Path(known.resume))
    if known.branch:
        return run_policy(Path(known.branch), file_ok=True)
    return "hrl"


def cmd_clone_route(args: argparse.Namespace) -> None:
    from hrlnav.baselines.route import RouteConfig, clone

    config = RouteConfig.from_toml(Path(args.config)) if args.config else RouteConfig()
    clone(config.updated(given_flags(args, RouteConfig), "command line"), Path(args.out))


def write_text(path: str, text: str) -> None:
    """Writes a report whole or not at all."""
    from hrlnav.atomic import write_atomic

    write_atomic(path, lambda tmp: Path(tmp).write_text(text))


def cmd_eval(args: argparse.Namespace) -> None:
    from hrlnav.evaluation.evaluate import evaluate

    policy = load_policy(args.policy, args.checkpoint, args.scene, guard_flags(args), args.guarded, args.device)
    report = evaluate(policy, args.scene, episodes=args.episodes, **episode_world(args))
    if args.policy is not None:
        # hrl-mix's and route's files hold hierarchies, which name themselves hrl.
        report.policy = args.policy
    report.policy_file = policy_file(args.policy, args.checkpoint, args.scene)
    print(report.table())
    if args.json:
        write_text(args.json, report.to_json())


def cmd_table(args: argparse.Namespace) -> None:
    from hrlnav.evaluation.tables import format_table, read_results, run_table, select_cells, to_json

    methods = tuple(args.row) if args.row else None
    columns = tuple(args.column) if args.column else None
    if args.saved:
        run_flags = {
            "--episodes": args.episodes is not None,
            "--robot-visible": args.robot_visible,
            "--humans": args.humans is not None,
            "--world": bool(args.world),
        }
        given = [flag for flag, set_ in run_flags.items() if set_]
        if given:
            raise SystemExit(f"error: --from prints saved cells as they ran; {', '.join(given)} would run new ones")
        results, robot_visible, world = read_results(args.number, args.saved)
        results = select_cells(args.number, results, methods, columns)
    else:
        robot_visible, world = args.robot_visible, world_flags(args)
        results = run_table(
            args.number,
            episodes=500 if args.episodes is None else args.episodes,
            robot_visible=robot_visible,
            methods=methods,
            world=world,
            columns=columns,
            on_cell=lambda done, total, cell, s: print(
                f"[{done}/{total}] {cell.column}, {cell.method}: success {s['success']['rate']:.3f}",
                file=sys.stderr,
                flush=True,
            ),
        )
    print(format_table(args.number, results, robot_visible, world))
    if args.json:
        write_text(args.json, to_json(args.number, results))


def render_paths(out: str, figure_format: str, animation_format: str) -> tuple[Path, Path]:
    """The figure's and the animation's files for ``--out`` (a path without extension),
    checked before the episode is played."""
    from hrlnav.evaluation.render import ANIMATION_FORMATS, FIGURE_FORMATS, check_target

    stem = Path(out)
    if stem.suffix.lower().lstrip(".") in FIGURE_FORMATS + ANIMATION_FORMATS:
        raise ValueError(
            f"--out takes a path without extension, got {out!r}; pick the formats with "
            f"--format {'|'.join(FIGURE_FORMATS)} and --animation {'|'.join(ANIMATION_FORMATS)}"
        )
    figure = stem.with_name(f"{stem.name}.{figure_format}")
    animation = stem.with_name(f"{stem.name}.{animation_format}")
    check_target(figure, FIGURE_FORMATS)
    check_target(animation, ANIMATION_FORMATS)
    return figure, animation


def cmd_render(args: argparse.Namespace) -> None:
    from hrlnav.evaluation.render import draw_animation, draw_figure, record_episode

    figure, animation = render_paths(args.out, args.format, args.animation)
    policy = load_policy(args.policy, args.checkpoint, args.scene, guard_flags(args), args.guarded, args.device)
    traj = record_episode(policy, args.scene, seed=args.seed, **episode_world(args))
    draw_figure(traj, figure)
    draw_animation(traj, animation)
    print(f"wrote {figure} and {animation}")


def cmd_plot(args: argparse.Namespace) -> None:
    from hrlnav.evaluation.plots import plot

    png, pdf = plot(args.runs, args.out)
    print(f"wrote {png} and {pdf}")


def cmd_export(args: argparse.Namespace) -> None:
    from hrlnav.hrl.config import TrainConfig
    from hrlnav.methods import export_run
    from hrlnav.policies import BASELINE_KINDS

    if args.format == "onnx":
        _export_onnx(args)
        return
    deployment = dict(_setting(text) for text in args.deploy)
    kind, meta = export_run(Path(args.checkpoint), Path(args.out), deployment)
    if kind in BASELINE_KINDS:
        scene = meta["config"]["world"]["scene"]
        print(
            f"wrote {args.out}: {kind} on {scene}, {meta['env_steps']} env-steps, "
            f"validation success {meta['val_success']}"
        )
        return
    c = TrainConfig.of_saved(meta["config"], args.checkpoint)
    settings = ", ".join(f"{k} = {v}" for k, v in meta["deployment"].items())
    deployed = f", deployed with {settings}" if settings else ""
    print(
        f"wrote {args.out}: {c.run.policy} on {c.world.scene}, {meta['env_steps']} env-steps, "
        f"validation success {meta['val_success']}{deployed}"
    )


def _export_onnx(args: argparse.Namespace) -> None:
    from hrlnav.policies.onnx_export import export_onnx
    from hrlnav.sim.guard import Guard

    if args.deploy:
        raise SystemExit(
            "error: --deploy is for --format pt; an ONNX export records its source file's guard and "
            "sub-goal rule in its sidecar, so export a .pt with --deploy and then that file as ONNX"
        )
    written = export_onnx(Path(args.checkpoint), Path(args.out))
    sidecar = written.sidecar
    print(
        f"wrote {', '.join(map(str, written.files))}: {sidecar['policy']} on {sidecar['scene']} as ONNX, to run under "
        f"{Guard(**sidecar['guard']).describe()}"
    )


def cmd_sweep(args: argparse.Namespace) -> None:
    from hrlnav.sweeps.runner import run_sweep
    from hrlnav.sweeps.spec import load_sweep

    sweep = load_sweep(Path(args.file))
    out = Path(args.out) if args.out else Path("runs") / sweep.name
    try:
        outcome = run_sweep(sweep, out, address=args.address, cpus=args.cpus)
    except KeyboardInterrupt:
        print(f"\nsweep stopped; the same command resumes it: hrlnav sweep {args.file} --out {out}", file=sys.stderr)
        sys.exit(130)
    if outcome.failed:
        raise SystemExit(
            f"error: {len(outcome.failed)} of {len(sweep.trials)} trials failed ({', '.join(outcome.failed)}); "
            f"the same command retries them"
        )


def cmd_sweep_report(args: argparse.Namespace) -> None:
    from hrlnav.sweeps.report import collect, format_markdown, to_json

    cells = collect(Path(args.folder), shipped=args.shipped)
    print(format_markdown(Path(args.folder), cells))
    if args.json:
        write_text(args.json, to_json(Path(args.folder), cells))


def _setting(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise ValueError(f"--deploy takes NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


class _Parser(argparse.ArgumentParser):
    """Command-line mistakes as one line, as every other error of ``main`` is; help with
    types and defaults (``_Help``), for every subcommand (argparse makes them of this class)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _Help)
        super().__init__(*args, **kwargs)

    def add_argument(self, *args: Any, **kwargs: Any) -> argparse.Action:
        """A flag without a help text still shows its default (argparse skips a flag's
        help line, default included, when it has no text)."""
        kwargs.setdefault("help", "")
        action = super().add_argument(*args, **kwargs)
        if not action.help and action.option_strings and not _Help.unset(action):
            action.help = "(default: %(default)s)"
        return action

    def error(self, message: str):
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")


def main(argv: list[str] | None = None) -> None:
    from hrlnav.baselines.route import RouteConfig
    from hrlnav.devices import DEVICES
    from hrlnav.evaluation.render import ANIMATION_FORMATS, FIGURE_FORMATS
    from hrlnav.hrl.config import Guard
    from hrlnav.methods import METHODS, method
    from hrlnav.policies import BASELINE_KINDS

    argv = sys.argv[1:] if argv is None else argv
    try:
        trained = train_method(argv[1:]) if argv[:1] == ["train"] else "hrl"
        train_config = method(trained).config_class()
    except (ValueError, OSError) as bad:
        raise SystemExit(f"error: {' '.join(str(bad).split())}") from None

    parser = _Parser(prog="hrlnav", description="Robot navigation among moving people.")
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser(
        "train",
        help="train a policy: the hierarchy (hrl), mono, or a learned baseline",
        usage="%(prog)s (--out RUN | --resume RUN | --branch RUN --out NEW)\n"
        "                    [--policy NAME] [--config TOML] [options]",
        description=f"Trains --policy into a run folder. The settings below are {trained}'s, with "
        f"{train_config.__name__}'s defaults (a --config file's or a resumed run's values come "
        "before the flags); hrlnav train --policy NAME --help lists another method's.",
    )
    t.set_defaults(method=trained)
    t.add_argument("--out", metavar="RUN", help="run folder (config.toml, progress.csv, checkpoint.pt, best.pt)")
    t.add_argument("--resume", metavar="RUN", help="continue the run in this folder (only --steps may change)")
    t.add_argument(
        "--branch",
        metavar="RUN",
        help="start a new run (--out) from this run's checkpoint (a folder or checkpoint file), with "
        "its settings changed by --config and flags; --steps counts its steps too",
    )
    t.add_argument(
        "--policy",
        dest="run.policy",
        choices=list(METHODS),
        help="hrl: two levels; mono: the low level alone, aimed at the goal; or a learned baseline "
        "(default: the --config file's [run] policy, the resumed run's, else hrl)",
    )
    t.add_argument(
        "--config",
        metavar="TOML",
        help=f"file with {train_config.__name__}'s sections "
        f"({', '.join(f'[{name}]' for name in train_config.sections())}); flags override it",
    )
    t.add_argument(
        "--device",
        choices=DEVICES,
        default="cpu",
        help="where torch runs (hrl, mono; auto: cuda when present); only cpu gives the same bits every run",
    )
    add_config_flags(t, train_config)
    for name, helptext in (("eval", "evaluate a policy on the test set"), ("render", "draw one episode")):
        e = sub.add_parser(name, help=helptext, usage="%(prog)s [--policy NAME] [--checkpoint PATH] [options]")
        which = e.add_argument_group("policy")
        which.add_argument(
            "--policy",
            choices=["hrl", "route", "hrl-mix", "mono", *BASELINE_KINDS, "wait-go", "orca", "oracle"],
            metavar="NAME",
            help="hrl, route (the concentric hierarchy whose high actor began as a scripted route's copy), hrl-mix "
            "(one hierarchy trained on a mix of scenes and crowds, for any scene), mono, "
            f"{', '.join(BASELINE_KINDS)} (the learned baselines, SPEC 7), wait-go (stand still for the "
            "scene's wait, then straight for the goal), orca, or oracle (plans with the crowd's future: an "
            "upper reference) (default: what --checkpoint holds, else hrl)",
        )
        which.add_argument(
            "--checkpoint",
            metavar="PATH",
            help="a policy file, a run's checkpoint, or a run folder (its best.pt) (default: the shipped policy)",
        )
        which.add_argument(
            "--device",
            choices=DEVICES,
            default="cpu",
            help="where a hierarchy's or mono's actors run (auto: cuda when present); only cpu gives the same "
            "bits on every run",
        )
        world = e.add_argument_group("world")
        world.add_argument("--scene", default="circle", choices=SCENES, help="the scene")
        world.add_argument("--size", type=float, default=8.0, help="scene size in metres")
        world.add_argument("--stream", default="test", choices=["train", "val", "test"], help="the episodes' seeds")
        world.add_argument("--robot-visible", action="store_true", help="humans see the robot (default: they do not)")
        add_world_flags(world)
        guard = e.add_argument_group("guard", "The policy's ORCA protection: its own unless changed here.")
        guard.add_argument(
            "--guarded",
            action="store_true",
            help="the hierarchy's guard instead of the policy's own (the learned baselines' own is none, "
            "as they trained)",
        )
        guard.add_argument(
            "--orca-safety-margin",
            type=float,
            help="this ORCA margin (m) instead of the policy's own (learned policies: the one "
            f"they trained with; orca: {Guard().orca_safety_margin:g})",
        )
        guard.add_argument(
            "--orca-imminent-horizon",
            type=float,
            help="contact this many seconds ahead ruled out, instead of the policy's own horizon "
            f"(0: plain ORCA; orca: {Guard().orca_imminent_horizon:g})",
        )
        if name == "eval":
            e.add_argument("--episodes", type=int, default=500, help="test episodes (seeds 0.. of --stream)")
            e.add_argument("--json", metavar="PATH", help="also write the report and every episode here")
        else:
            e.add_argument("--seed", type=int, default=0)
            e.add_argument(
                "--out", default="episode", help="output path without extension (OUT.png and OUT.gif by default)"
            )
            e.add_argument(
                "--format", choices=FIGURE_FORMATS, default="png", help="the trajectory figure's file format"
            )
            e.add_argument(
                "--animation",
                choices=ANIMATION_FORMATS,
                default="gif",
                help="the animation's file format (mp4 needs imageio-ffmpeg: pip install 'hrlnav[video]')",
            )
    tb = sub.add_parser(
        "table", help="rerun one of the paper's Tables 1-3 on the shipped policies, or the resilience grid"
    )
    tb.add_argument(
        "number",
        type=lambda text: int(text) if text.isdigit() else text,
        choices=[1, 2, 3, "resilience"],
        metavar="{1,2,3,resilience}",
        help="the paper's table, or resilience: every row in denser, varied and never-clearing crowds",
    )
    tb.add_argument("--episodes", type=int, help="test episodes per cell (default: 500)")
    tb.add_argument("--json", metavar="PATH", help="also write every cell's summary here")
    tb.add_argument(
        "--from",
        dest="saved",
        action="append",
        metavar="JSON",
        help="print the cells that earlier --json files saved instead of running any (repeatable: a table "
        "run in parts by --row and --column prints as one run; --row and --column then pick among them)",
    )
    table_world = tb.add_argument_group("world")
    table_world.add_argument("--robot-visible", action="store_true", help="humans see the robot (default: they do not)")
    add_world_flags(table_world)
    tb.add_argument(
        "--row",
        action="append",
        metavar="METHOD",
        help="only this row (repeatable; e.g. --row sarl --row 'sarl, guarded'); default: every row",
    )
    tb.add_argument(
        "--column",
        action="append",
        metavar="COLUMN",
        help="only this column (repeatable; e.g. --column 'circle, 20 humans'); default: every column",
    )
    d = sub.add_parser("demo", help="ORCA circle-crossing demo")
    d.add_argument("--agents", type=int, default=20)
    d.add_argument("--radius", type=float, default=8.0)
    d.add_argument("--steps", type=int, default=1200)
    r = sub.add_parser("clone-route", help="copy a scripted route into a hierarchy's high actor (concentric)")
    r.add_argument("--out", required=True, help="run folder (config.toml, demo.csv, best.pt)")
    r.add_argument(
        "--config",
        help="TOML file with RouteConfig's sections ([world], [guard], [high], [route], [run]); flags override it",
    )
    add_config_flags(r, RouteConfig)
    x = sub.add_parser("export", help="write a run's actors as a small inference file")
    x.add_argument("--checkpoint", required=True, help="best.pt or checkpoint.pt of a run")
    x.add_argument(
        "--out",
        required=True,
        help="e.g. python/hrlnav/policies/circle-hrl.pt; with --format onnx a folder, or FILE.onnx for a "
        "one-level policy (mono, ppo-laser)",
    )
    x.add_argument(
        "--format",
        choices=["pt", "onnx"],
        default="pt",
        help="pt: float16 torch weights for hrlnav itself; onnx: each level's actor as an ONNX file with a "
        "JSON sidecar, to run without Python (hrl, route, mono, ppo-laser; needs hrlnav[onnx]; docs/export.md)",
    )
    x.add_argument(
        "--deploy",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="run the policy with this setting instead of the one it trained with (repeatable; "
        "protect, orca_safety_margin, orca_margin_scales_with_speed, orca_imminent_horizon, "
        "goal_snap_distance, or their section.field names; "
        "high.opening_distance, high.opening_wait, high.opening_time)",
    )
    sw = sub.add_parser(
        "sweep",
        help="train scenes x methods x seeds on Ray, each exported and evaluated (docs/sweeps.md)",
        description="Runs a sweep file's trials as Ray tasks, each asking for its torch threads in CPUs; a "
        "finished trial is kept, an unfinished one resumes from its checkpoint.",
    )
    sw.add_argument("file", metavar="SWEEP.toml", help="the sweep file (e.g. sweeps/table1.toml)")
    sw.add_argument("--out", help="the sweep folder, one run folder per trial (default: runs/NAME, NAME the file's)")
    sw.add_argument(
        "--address",
        metavar="ADDRESS",
        help="join the Ray cluster at this address (HEAD:6379, see ray start --head; auto: the one ray start "
        "started on this machine) instead of starting a Ray here for the sweep",
    )
    sw.add_argument(
        "--cpus", type=int, metavar="N", help="CPUs of the Ray started here (default: all of this machine's)"
    )
    sr = sub.add_parser("sweep-report", help="mean and spread over seeds of a sweep folder's trials")
    sr.add_argument("folder", metavar="runs/NAME", help="a sweep folder (hrlnav sweep --out)")
    sr.add_argument("--json", help="also write the report here")
    sr.add_argument(
        "--shipped",
        action="store_true",
        help="also evaluate each cell's shipped policy (policies/SCENE-METHOD.pt) on the same test episodes",
    )
    pl = sub.add_parser(
        "plot",
        help="draw run folders' training curves on one figure",
        description="Validation success, validation collision and the training return against env steps, "
        "one panel each, a line per run, from each run folder's progress.csv; written as PNG and PDF.",
    )
    pl.add_argument("runs", nargs="+", metavar="RUN", help="a run folder (holding progress.csv)")
    pl.add_argument("--out", default="curves", help="output path without extension (.png and .pdf)")
    args = parser.parse_args(argv)
    commands = {
        "export": cmd_export,
        "plot": cmd_plot,
        "train": cmd_train,
        "eval": cmd_eval,
        "table": cmd_table,
        "render": cmd_render,
        "clone-route": cmd_clone_route,
        "sweep": cmd_sweep,
        "sweep-report": cmd_sweep_report,
    }
    if args.command in commands:
        from hrlnav.runs import Interrupted, checkpoint_file

        try:
            if getattr(args, "checkpoint", None) is not None:  # a run folder stands for its best.pt
                args.checkpoint = str(checkpoint_file(Path(args.checkpoint)))
            commands[args.command](args)
        except (ValueError, OSError) as e:  # bad input, or a file that cannot be written: one line
            raise SystemExit(f"error: {' '.join(str(e).split())}") from None
        except Interrupted as stop:  # Ctrl-C or SIGTERM: the run checkpointed; say how to go on
            print(f"{stop}; continue it with: hrlnav train --resume {stop.out}", file=sys.stderr)
            sys.exit(128 + stop.signum)
    elif args.command == "demo":
        sys.exit(demo(args.agents, args.radius, args.steps))


if __name__ == "__main__":
    main()
