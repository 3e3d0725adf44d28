"""Evaluation metrics on hand-made episodes, and the harness on real ones."""

import json

import pytest
import torch

from hrlnav.baselines.orca import OrcaPolicy
from hrlnav.evaluation.evaluate import Episode, Report, evaluate, wilson_interval
from hrlnav.hrl.config import TrainConfig
from hrlnav.sim import Guard


def episode(seed, outcome, time=10.0, energy=30.0, min_distance=0.1, steps=40, discomfort=4):
    return Episode(
        seed=seed,
        outcome=outcome,
        time=time,
        energy=energy,
        path_length=8.0,
        min_distance=min_distance,
        steps=steps,
        discomfort_steps=discomfort,
    )


def test_rates_times_and_energy_follow_spec_section_5():
    eps = [
        episode(0, "success", time=8.0, energy=20.0),
        episode(1, "success", time=10.0, energy=40.0),
        episode(2, "collision", time=3.0, energy=99.0, min_distance=-0.1),
        episode(3, "timeout", time=25.0),
    ]
    s = Report("orca", "circle", 8.0, "test", False, eps).summary()
    assert s["success"]["rate"] == 0.5 and s["collision"]["rate"] == 0.25 and s["timeout"]["rate"] == 0.25
    assert s["nav_time"] == 9.0, "navigation time counts successful episodes only"
    assert s["energy"] == {"min": 20.0, "mean": 30.0, "max": 40.0}, "over successes"
    assert s["min_distance"] == pytest.approx((0.1 + 0.1 - 0.1 + 0.1) / 4)
    assert s["discomfort_share"] == pytest.approx(16 / 160)


def test_wilson_interval_matches_known_values_and_stays_in_range():
    lo, hi = wilson_interval(48, 50)
    assert lo == pytest.approx(0.8654, abs=1e-4) and hi == pytest.approx(0.9890, abs=1e-4)
    assert wilson_interval(0, 500)[0] == pytest.approx(0.0) and wilson_interval(500, 500)[1] == pytest.approx(1.0)
    assert wilson_interval(500, 500)[0] > 0.99


def test_the_table_states_the_visibility_setting():
    r = Report("hrl", "square", 8.0, "test", True, [episode(0, "success")])
    assert "visible to humans" in r.table() and "invisible" not in r.table()
    assert "invisible to humans" in Report("hrl", "square", 8.0, "test", False, [episode(0, "success")]).table()
    assert json.loads(r.to_json())["summary"]["robot_visible"] is True


def test_the_report_does_not_depend_on_how_many_envs_run_it():
    one = evaluate(OrcaPolicy(), "circle", episodes=12, num_envs=1)
    seven = evaluate(OrcaPolicy(), "circle", episodes=12, num_envs=7)
    assert [e.seed for e in one.episodes] == list(range(12))
    assert one.episodes == seven.episodes


def test_a_learned_policy_s_report_is_the_same_bits_for_any_batch_size_and_thread_count():
    import torch

    from hrlnav.policies import shipped_policy

    threads = torch.get_num_threads()
    reports = []
    try:
        for num_envs, torch_threads in ((1, 1), (7, 2), (13, 1), (13, 2)):
            torch.set_num_threads(torch_threads)
            report = evaluate(shipped_policy("hrl", "square"), "square", episodes=13, num_envs=num_envs)
            reports.append(report.to_json())
    finally:
        torch.set_num_threads(threads)
    assert all(r == reports[0] for r in reports), "episode metrics moved with the batch or the threads"


def test_the_command_line_report_does_not_depend_on_omp_threads(tmp_path):
    import os
    import subprocess
    import sys

    outputs = []
    for threads in ("1", "2"):
        path = tmp_path / f"threads{threads}.json"
        subprocess.run(
            [sys.executable, "-m", "hrlnav.cli", "eval", "--scene", "square", "--episodes", "7", "--json", str(path)],
            check=True,
            capture_output=True,
            env={**os.environ, "OMP_NUM_THREADS": threads},
        )
        outputs.append(path.read_bytes())
    assert outputs[0] == outputs[1]


def test_orca_crosses_an_empty_scene_every_time():
    r = evaluate(OrcaPolicy(), "squeeze", episodes=20, humans=0).summary()
    assert r["success"]["rate"] == 1.0
    # 8 m at 1 m/s in 0.25 s steps, landing within 0.3 m of the goal: 7.75 or 8.0 s.
    assert 7.7 <= r["nav_time"] <= 8.0
    assert r["energy"]["mean"] == pytest.approx(r["nav_time"] / 0.25, rel=0.05), "1 m/s for every step"


def test_bad_episode_count_is_refused():
    with pytest.raises(ValueError, match="episodes"):
        evaluate(OrcaPolicy(), "circle", episodes=0)


def test_a_policy_runs_under_its_own_guard():
    bare = evaluate(OrcaPolicy(Guard.bare()), "circle", episodes=40)
    padded = evaluate(OrcaPolicy(Guard(orca_safety_margin=0.3)), "circle", episodes=40)
    unguarded = evaluate(OrcaPolicy(Guard(protect=False)), "circle", episodes=40)
    rate = lambda r: r.summary()["collision"]["rate"]  # noqa: E731
    assert rate(padded) < rate(bare) < rate(unguarded)
    assert padded.summary()["protection"] == (
        "ORCA protection with a 0.3 m margin, scaled by each human's speed, contact within 0.5 s ruled out"
    )
    assert "no ORCA protection" in unguarded.table()


def test_a_runs_guard_comes_from_its_saved_config():
    of_run = lambda saved: TrainConfig.of_saved(saved, "test").guard  # noqa: E731
    assert of_run({"protect": False, "orca_safety_margin": 0.2}) == Guard(False, 0.2, False, 0.0)
    assert of_run({"protect": True}) == Guard.bare(), "runs from before the margin trained with the spec's guard"
    assert of_run({"orca_safety_margin": 0.4, "orca_margin_scales_with_speed": True}) == Guard(True, 0.4, True, 0.0)
    assert of_run({"orca_imminent_horizon": 0.5}).orca_imminent_horizon == 0.5
    assert OrcaPolicy().guard == TrainConfig().guard, "the baseline shares the learned policies' default guard"


def test_a_guard_that_scales_its_margin_says_so_and_differs_from_a_fixed_one():
    fixed = evaluate(
        OrcaPolicy(Guard(True, 0.4, orca_margin_scales_with_speed=False, orca_imminent_horizon=0.0)),
        "square",
        episodes=100,
        stream="val",
    ).summary()
    scaled = evaluate(
        OrcaPolicy(Guard(True, 0.4, orca_margin_scales_with_speed=True, orca_imminent_horizon=0.0)),
        "square",
        episodes=100,
        stream="val",
    ).summary()
    assert scaled["protection"] == "ORCA protection with a 0.4 m margin, scaled by each human's speed"
    assert fixed["protection"] == "ORCA protection with a 0.4 m margin"
    assert scaled["timeout"]["rate"] < fixed["timeout"]["rate"], "standing humans no longer wall the robot off"


def test_a_bad_guard_value_on_the_command_line_is_named_not_a_traceback():
    import subprocess
    import sys

    for command in ("eval", "render"):
        for flag, value in (
            ("--orca-safety-margin", "-1"),
            ("--orca-imminent-horizon", "-1"),
            ("--orca-safety-margin", "1e200"),
        ):
            out = subprocess.run(
                [sys.executable, "-m", "hrlnav.cli", command, "--policy", "orca", "--scene", "squeeze", flag, value],
                capture_output=True,
                text=True,
            )
            name = flag[2:].replace("-", "_")
            assert out.returncode != 0 and f"{name} must be" in out.stderr and f"got {value}" in out.stderr, out.stderr
            assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_a_report_that_cannot_be_written_is_named_not_a_traceback(tmp_path):
    import subprocess
    import sys

    target = tmp_path / "missing" / "report.json"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "hrlnav.cli",
            "eval",
            "--policy",
            "orca",
            "--scene",
            "squeeze",
            "--episodes",
            "1",
            "--json",
            str(target),
        ],
        capture_output=True,
        text=True,
    )
    assert out.returncode != 0 and f"cannot write {target}: No such file or directory" in out.stderr, out.stderr
    assert "Traceback" not in out.stderr


def test_eval_reaches_any_world_setting_and_its_json_is_enough_to_rerun_it(tmp_path):
    import hashlib
    import subprocess
    import sys

    from hrlnav.policies import SHIPPED

    out = tmp_path / "r.json"
    argv = ["eval", "--scene", "circle", "--episodes", "3", "--humans", "7", "--world", "human_v_pref=0.8"]
    done = subprocess.run(
        [sys.executable, "-m", "hrlnav.cli", *argv, "--json", str(out)], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    record = json.loads(out.read_text())["record"]
    assert record["world"]["humans"] == 7 and record["world"]["human_v_pref"] == 0.8
    assert record["world"]["scene"] == "circle" and record["world"]["dt"] == 0.25, "every setting, as numbers"
    assert record["guard"]["orca_imminent_horizon"] == 0.5, "the shipped hierarchy's guard"
    assert record["seeds"] == {"stream": "test", "first": 0, "last": 2}
    shipped = SHIPPED / "circle-hrl.pt"
    assert record["policy_file"] == {"path": str(shipped), "sha256": hashlib.sha256(shipped.read_bytes()).hexdigest()}
    assert record["hrlnav_version"] and record["units"]["nav_time"] == "s"
    assert record["machine"]["torch"] == torch.__version__ and record["machine"]["torch_cpu_capability"]
    summary = json.loads(out.read_text())["summary"]
    assert set(summary["energy"]) == {"min", "mean", "max"}


@pytest.mark.parametrize(
    "flags, message",
    [
        (["--world", "humans"], "--world takes KEY=VALUE"),
        (["--world", "size=4"], "use --size"),
        (["--world", "no_such_setting=1"], "no_such_setting"),
        (["--humans", "-1"], "humans"),
        (["--world", "orca_safety_margin=0.1"], "guard.orca_safety_margin"),  # the guard's, not the world's
    ],
)
def test_bad_world_flags_are_named(flags, message):
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-m", "hrlnav.cli", "eval", "--episodes", "2", "--policy", "orca", *flags],
        capture_output=True,
        text=True,
    )
    assert done.returncode != 0 and message in done.stderr and "Traceback" not in done.stderr, done.stderr


def test_a_probe_on_every_step_sees_each_step_and_changes_no_episode():
    from hrlnav.policies.harness import episode_worlds, run_episodes

    def played(on_step=None):
        sim = episode_worlds(OrcaPolicy(), "circle", episodes=6, stream="test", num_envs=3)
        return run_episodes(OrcaPolicy(), sim, 6, on_step=on_step)

    seen: list[int] = []
    probed = played(lambda actions, info: seen.append(len(actions)))
    assert probed == played()
    assert set(seen) == {3}
    assert len(seen) >= max(e.steps for e in probed)
