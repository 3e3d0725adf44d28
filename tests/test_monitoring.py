"""What a run shows while it trains: TensorBoard scalars under the one vocabulary of
``hrlnav.runs`` (each trainer family's tiny run), its config as hparams, and
``hrlnav plot``'s curves of run folders."""

import csv
from pathlib import Path

import numpy as np
import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from tensorboard.plugins.hparams import plugin_data_pb2

import hrlnav.hrl.trainer
from hrlnav.baselines import ppo_laser
from hrlnav.baselines.value import trainer as value_trainer
from hrlnav.cli import main
from hrlnav.evaluation.plots import PANELS, figure, read_run
from hrlnav.hrl.trainer import Trainer
from hrlnav.runs import (
    BEST_VAL_TAG,
    HPARAM_METRICS,
    HRL_TAGS,
    PPO_TAGS,
    RECENT_EPISODES,
    RUN_TAGS,
    VALUE_TAGS,
    IntervalMeans,
    ProgressLog,
    RecentEpisodes,
)
from test_ppo_laser import tiny as tiny_ppo
from test_training import tiny
from test_value_baselines import tiny as tiny_value


@pytest.fixture(scope="module")
def hrl_run(tmp_path_factory) -> Path:
    """A tiny hierarchy run with a row every ~40 env steps and validations at 100, 200, 240."""
    run = tmp_path_factory.mktemp("hrl") / "hrl"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(hrlnav.hrl.trainer, "LOG_EVERY", 40)
        t = Trainer(tiny(steps=240, checkpoint_every=1000, val_every=100, seed=3), run)
        t.run()
    assert t.updates > 0 and t.high_updates > 4 and t.episodes > 0
    return run


@pytest.fixture(scope="module")
def value_run(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("value") / "cadrl"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(value_trainer, "LOG_EVERY", 200)
        # Stored timeouts: the tiny run's episodes all time out, and each stored one earns updates.
        t = value_trainer.train(tiny_value("cadrl", **{"value.store_timeouts": True}), run)
    assert t.episodes > 0
    return run


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("ppo") / "ppo"
    ppo_laser.train(tiny_ppo(steps=256, val_every=128, checkpoint_every=1000), run)
    return run


def scalars(run: Path) -> dict[str, list[tuple[int, float]]]:
    """Every scalar series in a run's TensorBoard events, by tag."""
    events = EventAccumulator(str(run / "tensorboard"), size_guidance={"scalars": 0})
    events.Reload()
    return {tag: [(e.step, e.value) for e in events.Scalars(tag)] for tag in events.Tags()["scalars"]}


def csv_series(run: Path, column: str) -> list[tuple[int, float]]:
    with (run / "progress.csv").open(newline="") as f:
        return [(int(row["env_steps"]), float(row[column])) for row in csv.DictReader(f) if row[column]]


def assert_tags_mirror_the_csv(run: Path, tags: dict[str, str]) -> None:
    """Each column is its tag's series, row by row; the best validation is the running max."""
    logged = scalars(run)
    missing = sorted({*RUN_TAGS.values(), *tags.values(), BEST_VAL_TAG} - set(logged))
    assert not missing, f"tags not logged: {missing}"
    for column, tag in {**RUN_TAGS, **tags}.items():
        expected = csv_series(run, column)
        assert expected, f"{column} never had a value"
        assert [s for s, _ in logged[tag]] == [s for s, _ in expected], tag
        np.testing.assert_allclose([v for _, v in logged[tag]], [v for _, v in expected], rtol=1e-6, err_msg=tag)
    val = [v for _, v in csv_series(run, "val_success")]
    np.testing.assert_allclose([v for _, v in logged[BEST_VAL_TAG]], np.maximum.accumulate(val), rtol=1e-6)


def test_a_hierarchy_run_logs_the_shared_tags_and_each_levels_losses_and_q(hrl_run):
    assert_tags_mirror_the_csv(hrl_run, HRL_TAGS)
    logged = scalars(hrl_run)
    assert not [t for t in logged if "/" not in t], "every tag sits in a namespace"
    lengths = [v for _, v in logged["train/episode_length"]]
    assert all(1 <= n <= 100 for n in lengths), "a circle episode lasts at most its 25 s of 0.25 s steps"


def test_hparams_hold_the_run_config_and_name_the_validation_metrics(hrl_run):
    events = EventAccumulator(str(hrl_run / "tensorboard"))
    events.Reload()
    content = events.PluginTagToContent("hparams")
    start = plugin_data_pb2.HParamsPluginData.FromString(content["_hparams_/session_start_info"])
    values = start.session_start_info.hparams
    assert values["run.seed"].number_value == 3 and values["low.batch_size"].number_value == 16
    assert values["world.scene"].string_value == "circle" and values["guard.protect"].string_value == "true"
    experiment = plugin_data_pb2.HParamsPluginData.FromString(content["_hparams_/experiment"]).experiment
    assert [m.name.tag for m in experiment.metric_infos] == list(HPARAM_METRICS)
    assert {h.name for h in experiment.hparam_infos} == set(values)


def test_a_value_baseline_run_logs_the_shared_tags_and_its_own(value_run):
    assert_tags_mirror_the_csv(value_run, VALUE_TAGS)


def test_a_ppo_run_logs_the_shared_tags_and_its_own(ppo_run):
    assert_tags_mirror_the_csv(ppo_run, PPO_TAGS)


def test_a_progress_column_without_a_tag_is_refused(tmp_path):
    with pytest.raises(ValueError, match="columns without a TensorBoard tag: mystery"):
        ProgressLog(tmp_path, 0, ("env_steps", "mystery"), 10, {}, {})


def test_recent_episodes_sum_rewards_but_the_autoreset_steps_and_keep_the_last_hundred():
    recent = RecentEpisodes(2)
    ended = np.array([False, False])
    recent.step(np.array([1.0, 2.0]), np.array(["none", "none"]), ended, {})
    episode = {"steps": np.array([2, 0])}
    recent.step(np.array([0.5, 2.0]), np.array(["success", "none"]), np.array([True, False]), {"episode": episode})
    recent.step(
        np.array([7.0, 1.0]),
        np.array(["reset", "collision"]),
        np.array([False, True]),
        {"episode": {"steps": np.array([0, 3])}},
    )
    assert recent.outcomes == ["success", "collision"] and recent.returns == [1.5, 5.0] and recent.lengths == [2, 3]
    assert recent.mean_return() == 3.25 and recent.mean_length() == 2.5
    assert recent.rates().success == 0.5 and recent.rates().collision == 0.5 and recent.rates().timeout == 0.0
    recent.step(np.array([4.0, 4.0]), np.array(["none", "none"]), ended, {})
    recent.restart()  # a checkpoint restarts the worlds: the running returns start over
    for _ in range(RECENT_EPISODES + 5):
        recent.step(np.array([1.0, 0.0]), np.array(["timeout", "none"]), np.array([True, False]), {"episode": episode})
    assert len(recent.outcomes) == RECENT_EPISODES and set(recent.returns) == {1.0} and recent.rates().timeout == 1.0
    again = RecentEpisodes(2)
    again.load_state_dict(recent.state_dict())
    assert again.state_dict() == recent.state_dict()
    again.load_state_dict(["success", "collision"])  # what older checkpoints kept
    assert again.rates().success == 0.5 and again.mean_return() is None


def test_interval_means_are_the_means_since_the_last_row_and_a_resume_continues_them():
    values = torch.rand(10, dtype=torch.float32)
    straight, cut = IntervalMeans(), IntervalMeans()
    for v in values[:4]:
        straight.add(loss=v)
        cut.add(loss=v)
    resumed = IntervalMeans()
    resumed.load_state_dict(cut.state_dict())  # a checkpoint between two rows
    for v in values[4:]:
        straight.add(loss=v, q=-v)
        resumed.add(loss=v, q=-v)
    means = straight.take()
    assert means == resumed.take(), "the same bits"
    assert means["loss"] == pytest.approx(float(values.double().mean()), rel=1e-12)
    assert means["q"] == pytest.approx(-float(values[4:].double().mean()), rel=1e-12)
    assert straight.take() == {}, "the next interval starts empty"
    resumed.load_state_dict({"loss": 0.5})  # older checkpoints: each loss's last value
    assert resumed.take() == {}
    resumed.values = {"loss": [0.25, torch.tensor(0.5), torch.tensor(1.0)]}  # a GPU's, kept as tensors
    assert resumed.state_dict() == {"loss": [0.25, 0.5, 1.0]} and resumed.take() == {"loss": 1.75 / 3}


# -- hrlnav plot -----------------------------------------------------------------------


def test_plot_draws_a_line_per_run_in_each_panel_and_writes_png_and_pdf(hrl_run, ppo_run, tmp_path, capsys):
    main(["plot", str(hrl_run), str(ppo_run), "--out", str(tmp_path / "curves")])
    png, pdf = tmp_path / "curves.png", tmp_path / "curves.pdf"
    assert f"wrote {png} and {pdf}" in capsys.readouterr().out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and pdf.read_bytes()[:5] == b"%PDF-"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["curves.pdf", "curves.png"], "no temporary left"

    fig = figure([read_run(hrl_run), read_run(ppo_run)])
    assert len(fig.axes) == len(PANELS)
    for ax, panel in zip(fig.axes, PANELS):
        lines = ax.get_lines()
        assert [line.get_label() for line in lines] == [str(hrl_run), str(ppo_run)], panel.column
        for line, run in zip(lines, (hrl_run, ppo_run)):
            expected = csv_series(run, panel.column)
            assert len(expected) > 0
            np.testing.assert_array_equal(line.get_xdata(), [s for s, _ in expected])
            np.testing.assert_array_equal(line.get_ydata(), [v for _, v in expected])
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == [str(hrl_run), str(ppo_run)]


def one_line_error(*argv: str) -> str:
    with pytest.raises(SystemExit) as stop:
        main(["plot", *argv])
    message = str(stop.value)
    assert message.startswith("error: ") and "\n" not in message
    return message


def test_plot_refuses_bad_runs_in_one_line_naming_them_and_writes_nothing(hrl_run, tmp_path):
    out = str(tmp_path / "out" / "curves")
    (tmp_path / "out").mkdir()
    assert f"run folder {tmp_path / 'gone'} does not exist" in one_line_error(str(tmp_path / "gone"), "--out", out)
    empty = tmp_path / "empty"
    empty.mkdir()
    assert f"{empty} holds no progress.csv" in one_line_error(str(hrl_run), str(empty), "--out", out)
    old = tmp_path / "old"
    old.mkdir()
    (old / "progress.csv").write_text("env_steps,episodes,success,collision,val_success\n100,1,1.0,0.0,0.5\n")
    message = one_line_error(str(old), "--out", out)
    assert f"{old / 'progress.csv'} has no val_collision, episode_return columns" in message
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "progress.csv").write_text("env_steps,val_success,val_collision,episode_return\n100,0.5,x,1.0\n")
    assert f"{bad / 'progress.csv'} line 2: val_collision 'x' is not a number" in one_line_error(str(bad), "--out", out)
    (bad / "progress.csv").write_text("env_steps,val_success,val_collision,episode_return\n")
    assert "has no rows yet" in one_line_error(str(bad), "--out", out)
    assert "folder" in one_line_error(str(hrl_run), "--out", str(tmp_path / "nowhere" / "curves"))
    assert "--out takes a path without extension" in one_line_error(str(hrl_run), "--out", out + ".png")
    assert list((tmp_path / "out").iterdir()) == [], "a refused plot writes nothing"
