"""``python benchmarks/bench.py train``: it times the config it says it times."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SMALL = ["--seconds", "0.01", "--rounds", "2", "--threads", "1", "--set", "num_envs=2", "--set", "learning_starts=64"]
SMALL += ["--set", "high_batch_size=4", "--set", "batch_size=8"]


@pytest.fixture
def bench_main():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench import main

    yield main
    sys.path.remove(str(ROOT / "benchmarks"))


def test_the_train_benchmark_times_a_recipe_at_its_scene_and_update_rate(bench_main, capsys):
    recipe = ROOT / "configs" / "square-hrl.toml"  # the shipped square hierarchy's
    bench_main(["train", "--config", str(recipe), *SMALL])
    head, low = capsys.readouterr().out.splitlines()[:2]
    assert head.startswith("training step costs, square, 2 worlds, cpu, torch threads 1")
    assert str(recipe) in head
    assert low.endswith("0.25 per env-step")  # the recipe's rate, not the default's 0.03125


def test_the_train_benchmark_without_a_recipe_times_the_defaults_on_circle(bench_main, capsys):
    bench_main(["train", *SMALL])
    lines = capsys.readouterr().out.splitlines()
    head, low, total = lines[0], lines[1], lines[-1]
    assert head.startswith("training step costs, circle, 2 worlds, cpu, torch threads 1")
    assert "per part, median of 2 rounds" in head
    assert low.endswith("0.03125 per env-step")
    lowest, highest = (float(r.replace(",", "")) for r in total.split("(rounds: ")[1].rstrip(")").split("-"))
    assert 0 < lowest <= float(total.split("-> ")[1].split()[0].replace(",", "")) <= highest


def test_the_train_benchmark_refuses_no_rounds_by_name(bench_main):
    with pytest.raises(ValueError, match="rounds must be >= 1, got 0"):
        bench_main(["train", "--rounds", "0"])


def test_the_train_benchmark_on_cuda_without_a_gpu_is_refused_by_name(bench_main):
    import torch

    if torch.cuda.is_available():
        pytest.skip("this machine has a GPU: the bench would time it")
    with pytest.raises(ValueError, match="device 'cuda' asked for, but torch sees no CUDA GPU"):
        bench_main(["train", "--device", "cuda", *SMALL])
