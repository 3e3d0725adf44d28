"""``hrlnav export --format onnx``: the shipped hierarchy, mono and ppo-laser policies as
ONNX files that onnxruntime runs to the torch actors' actions on real worlds, named as
docs/export.md says, refused in one line where a method has no actor, and written whole
or not at all."""

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import onnx
import onnxruntime
import pytest

from hrlnav import atomic
from hrlnav.cli import main
from hrlnav.policies import LearnedPolicy, infer, load_policy_file, replan_mask
from hrlnav.policies.onnx_export import INPUTS, SIDECAR, TOLERANCE, export_onnx, onnx_inputs
from hrlnav.sim.batch import BatchSim

SHIPPED = Path(__file__).resolve().parents[1] / "python" / "hrlnav" / "policies"


@pytest.fixture(scope="module")
def hrl_export(tmp_path_factory) -> Path:
    """The shipped circle hierarchy exported through the command line."""
    out = tmp_path_factory.mktemp("onnx") / "circle-hrl"
    main(["export", "--checkpoint", str(SHIPPED / "circle-hrl.pt"), "--out", str(out), "--format", "onnx"])
    return out


@pytest.fixture(scope="module")
def mono_export(tmp_path_factory) -> Path:
    """The shipped square mono policy exported as one file."""
    out = tmp_path_factory.mktemp("onnx") / "square-mono.onnx"
    export_onnx(SHIPPED / "square-mono.pt", out)
    return out


@pytest.fixture(scope="module")
def ppo_export(tmp_path_factory) -> Path:
    """The shipped squeeze ppo-laser policy exported into a folder."""
    out = tmp_path_factory.mktemp("onnx") / "squeeze-ppo-laser"
    export_onnx(SHIPPED / "squeeze-ppo-laser.pt", out)
    return out


def session(path: Path) -> onnxruntime.InferenceSession:
    return onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])


def worst_differences(policy, sessions: dict, scene: str, worlds: int = 6, steps: int = 40) -> dict[str, float]:
    """The largest difference per level between the ONNX files (``sessions`` by level) and
    the torch actors, over ``steps`` steps of ``worlds`` test worlds played by ``policy``:
    the high level on each new option's goal-frame observation, the low one every step."""
    sim = BatchSim(scene, worlds, stream="test", seed=0, **policy.guard.sim_settings())
    obs = sim.reset()
    replan = np.ones(worlds, bool)
    worst = dict.fromkeys(sessions, 0.0)
    options = 0
    for _ in range(steps):
        if replan.any():
            if "high" in sessions:
                goal_frame = sim.observe()
                (subgoal,) = sessions["high"].run(["subgoal"], onnx_inputs(goal_frame))
                want = infer(policy.high, goal_frame)
                worst["high"] = max(worst["high"], float(np.abs(subgoal - want)[replan].max()))
                options += int(replan.sum())
            policy.begin_options(sim, replan)  # renders ``obs`` in the new sub-goals' frames
        (velocity,) = sessions["low"].run(["velocity"], onnx_inputs(obs))
        want = infer(policy.low, obs) if isinstance(policy, LearnedPolicy) else policy.act(sim, obs)
        worst["low"] = max(worst["low"], float(np.abs(velocity - want).max()))
        obs, _, terminated, truncated, info = sim.step(policy.act(sim, obs), local=True)
        replan = replan_mask(terminated, truncated, info)
    assert "high" not in sessions or options > worlds, "some options ended and were replanned on the way"
    return worst


def test_a_hierarchy_exports_two_files_that_act_as_its_torch_actors(hrl_export):
    sessions = {level: session(hrl_export / f"{level}.onnx") for level in ("high", "low")}
    worst = worst_differences(load_policy_file(SHIPPED / "circle-hrl.pt"), sessions, "circle")
    assert max(worst.values()) <= TOLERANCE, worst


def test_a_mono_policy_exports_one_file_that_acts_as_its_torch_actor(mono_export):
    assert sorted(p.name for p in mono_export.parent.iterdir()) == ["square-mono.json", "square-mono.onnx"]
    worst = worst_differences(load_policy_file(SHIPPED / "square-mono.pt"), {"low": session(mono_export)}, "square")
    assert worst["low"] <= TOLERANCE, worst


def test_a_ppo_laser_policy_exports_its_mean_action_with_its_inputs_computed_in_the_graph(ppo_export):
    assert sorted(p.name for p in ppo_export.iterdir()) == ["low.onnx", SIDECAR]
    policy = load_policy_file(SHIPPED / "squeeze-ppo-laser.pt")
    worst = worst_differences(policy, {"low": session(ppo_export / "low.onnx")}, "squeeze")
    assert worst["low"] <= TOLERANCE, worst


def test_the_files_name_their_inputs_and_outputs_and_take_any_batch(hrl_export):
    for level, output in (("high", "subgoal"), ("low", "velocity")):
        model = onnx.load(hrl_export / f"{level}.onnx")
        assert (
            [i.name for i in model.graph.input]
            == list(INPUTS)
            == [
                "laser",
                "target",
                "robot_velocity",
                "goal_distance",
            ]
        )
        assert [o.name for o in model.graph.output] == [output]
        for value in [*model.graph.input, *model.graph.output]:
            dims = value.type.tensor_type.shape.dim
            assert dims[0].dim_param and not dims[0].dim_value, f"{value.name}: axis 0 is the batch, of any size"
            assert value.type.tensor_type.elem_type == onnx.TensorProto.FLOAT
        assert {p.key: p.value for p in model.metadata_props}["hrlnav.level"] == level
    low = session(hrl_export / "low.onnx")
    policy = load_policy_file(SHIPPED / "circle-hrl.pt")
    sim = BatchSim("circle", 70, stream="val", seed=3)
    obs = sim.reset()
    (all_rows,) = low.run(["velocity"], onnx_inputs(obs))
    (one_row,) = low.run(["velocity"], onnx_inputs({k: v[5:6] for k, v in obs.items()}))
    np.testing.assert_allclose(one_row[0], all_rows[5], atol=TOLERANCE, rtol=0)
    np.testing.assert_allclose(all_rows, infer(policy.low, obs), atol=TOLERANCE, rtol=0)


def test_the_sidecar_describes_the_layout_the_guard_and_the_source(hrl_export):
    sidecar = json.loads((hrl_export / SIDECAR).read_text())
    source = SHIPPED / "circle-hrl.pt"
    assert sidecar["source"]["sha256"] == hashlib.sha256(source.read_bytes()).hexdigest()
    policy = load_policy_file(source)
    assert sidecar["guard"] == {
        "protect": policy.guard.protect,
        "orca_safety_margin": policy.guard.orca_safety_margin,
        "orca_margin_scales_with_speed": policy.guard.orca_margin_scales_with_speed,
        "orca_imminent_horizon": policy.guard.orca_imminent_horizon,
    }
    assert sidecar["options"]["paced"] == policy.rule.paced
    assert sidecar["options"]["goal_snap_distance"] == policy.rule.goal_snap_distance
    for name in ("opening_distance", "opening_wait", "opening_time"):
        assert sidecar["options"][name] == getattr(policy.rule, name)
    assert [i["name"] for i in sidecar["inputs"]] == list(INPUTS)
    assert [i["shape"] for i in sidecar["inputs"]] == [["batch", 9, 360], ["batch", 2], ["batch", 2], ["batch", 1]]
    levels = {level["name"]: level for level in sidecar["levels"]}
    assert (levels["high"]["frame"], levels["low"]["frame"]) == ("goal", "subgoal")
    assert (levels["high"]["output"]["radius"], levels["low"]["output"]["radius"]) == (5.0, 1.0)
    for level in levels.values():
        data = (hrl_export / level["file"]).read_bytes()
        assert level["sha256"] == hashlib.sha256(data).hexdigest()


def one_line_error(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as stop:
        main(argv)
    message = stop.value.code if isinstance(stop.value.code, str) else capsys.readouterr().err
    assert message.startswith("error: ") and "\n" not in message.strip() and "Traceback" not in message, message
    return message


def test_a_method_without_an_actor_and_a_bad_format_are_refused_in_one_line(tmp_path, capsys):
    out = tmp_path / "x"
    export = ["export", "--out", str(out), "--checkpoint"]
    message = one_line_error([*export, str(SHIPPED / "circle-sarl.pt"), "--format", "onnx"], capsys)
    assert "sarl policy, which has no ONNX export" in message and "hrl, route, mono, ppo-laser" in message
    message = one_line_error([*export, str(SHIPPED / "circle-hrl.pt"), "--format", "tflite"], capsys)
    assert "invalid choice: 'tflite'" in message
    message = one_line_error(
        [*export, str(SHIPPED / "circle-hrl.pt"), "--format", "onnx", "--deploy", "protect=0"], capsys
    )
    assert "--deploy is for --format pt" in message
    message = one_line_error(
        ["export", "--checkpoint", str(SHIPPED / "circle-hrl.pt"), "--out", str(out) + ".onnx", "--format", "onnx"],
        capsys,
    )
    assert "a hierarchy is two ONNX files" in message
    assert list(tmp_path.iterdir()) == [], "a refused export writes nothing, not even its folder"


def test_an_export_without_the_onnx_extra_says_what_to_install(tmp_path, capsys, monkeypatch):
    import importlib.util

    find_spec = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "onnxscript" else find_spec(name, *a)
    )
    argv = ["export", "--checkpoint", str(SHIPPED / "circle-mono.pt"), "--out", str(tmp_path / "x"), "--format", "onnx"]
    assert "needs onnxscript: pip install 'hrlnav[onnx]'" in one_line_error(argv, capsys)
    assert list(tmp_path.iterdir()) == []


def test_a_write_that_fails_midway_leaves_the_earlier_export_whole(hrl_export, tmp_path, monkeypatch, capsys):
    out = tmp_path / "export"
    out.mkdir()
    before = {name: f"the earlier {name}".encode() for name in ("high.onnx", "low.onnx", SIDECAR)}
    for name, data in before.items():
        (out / name).write_bytes(data)
    # Reuse the models already exported (tracing is what takes the time); they are still
    # checked against torch, then the disk "fills up" as the second file is flushed.
    models = {level: onnx.load(hrl_export / f"{level}.onnx") for level in ("high", "low")}
    monkeypatch.setattr("hrlnav.policies.onnx_export.onnx_model", lambda level, example, properties: models[level.name])
    flushes, real_fsync = [], os.fsync

    def fsync(fd: int) -> None:
        flushes.append(fd)
        if len(flushes) == 2:
            raise OSError(28, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(atomic.os, "fsync", fsync)
    message = one_line_error(
        ["export", "--checkpoint", str(SHIPPED / "circle-hrl.pt"), "--out", str(out), "--format", "onnx"], capsys
    )
    assert "No space left on device" in message
    assert len(flushes) == 2, "the first file was staged, the second failed"
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before, "every earlier file as it was, no temporaries"


def test_files_written_together_replace_nothing_until_all_are_flushed(tmp_path):
    first, second = tmp_path / "a", tmp_path / "b"
    first.write_text("old a")

    def fail(tmp: str) -> None:
        Path(tmp).write_text("half")
        raise OSError("the disk is full")

    with pytest.raises(OSError, match="the disk is full"):
        atomic.write_atomic_together({first: lambda tmp: Path(tmp).write_text("new a"), second: fail})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"] and first.read_text() == "old a"
    atomic.write_atomic_together(
        {first: lambda tmp: Path(tmp).write_text("new a"), second: lambda tmp: Path(tmp).write_text("b")}
    )
    assert (first.read_text(), second.read_text()) == ("new a", "b")


def test_a_graph_that_does_not_act_as_the_policy_is_refused_before_anything_is_written(tmp_path, monkeypatch):
    from hrlnav.policies import onnx_export

    def swapped(self, laser, target, robot_velocity, goal_distance):  # the two 2-vectors mixed up
        return self.actor(laser, onnx_export.torch.cat([robot_velocity, target, goal_distance], dim=1))

    monkeypatch.setattr(onnx_export.ActorGraph, "forward", swapped)
    with pytest.raises(ValueError, match="the ONNX low actor differs from torch's by .* nothing was written"):
        export_onnx(SHIPPED / "circle-mono.pt", tmp_path / "mono")
    assert list(tmp_path.iterdir()) == []
