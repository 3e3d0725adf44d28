"""``--device cpu|cuda|auto``: CPU is the default and the same bits as ever; ``auto``
falls back to it without a GPU; ``cuda`` without one is refused in one line; where a GPU
is present, training and evaluation run there."""

import subprocess
import sys

import pytest
import torch

from hrlnav.devices import torch_device
from hrlnav.hrl.trainer import Trainer
from test_training import tiny, weights

GPU = torch.cuda.is_available()


def hrlnav(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hrlnav.cli", *args], capture_output=True, text=True, timeout=300)


def test_device_names():
    assert torch_device("cpu") == torch.device("cpu")
    assert torch_device("auto") == torch.device("cuda" if GPU else "cpu")
    with pytest.raises(ValueError, match="device must be one of cpu, cuda, auto, got 'gpu'"):
        torch_device("gpu")


@pytest.mark.skipif(GPU, reason="a GPU is present")
def test_cuda_without_a_gpu_is_a_one_line_error(tmp_path):
    for argv in (
        ["eval", "--episodes", "2", "--device", "cuda"],
        ["train", "--device", "cuda", "--out", str(tmp_path / "r")],
    ):
        done = hrlnav(*argv)
        assert done.returncode != 0 and done.stderr.strip().count("\n") == 0
        assert "torch sees no CUDA GPU" in done.stderr
    assert not (tmp_path / "r").exists() or not any((tmp_path / "r").iterdir())


@pytest.mark.skipif(GPU, reason="auto picks the GPU where there is one")
def test_auto_without_a_gpu_trains_the_cpu_run_bit_for_bit(tmp_path):
    runs = {}
    for device in ("cpu", "auto"):
        trainer = Trainer(tiny(steps=400), tmp_path / device, device=device)
        trainer.run()
        runs[device] = weights(trainer)
    assert all(torch.equal(a, b) for a, b in zip(runs["cpu"], runs["auto"]))


@pytest.mark.skipif(not GPU, reason="needs a CUDA GPU")
def test_training_and_evaluation_run_on_the_gpu(tmp_path):
    trainer = Trainer(tiny(steps=400), tmp_path / "gpu", device="cuda")
    trainer.run()
    assert all(p.is_cuda for p in trainer.actor.parameters())
    done = hrlnav(
        "eval", "--checkpoint", str(tmp_path / "gpu" / "checkpoint.pt"), "--episodes", "4", "--device", "cuda"
    )
    assert done.returncode == 0, done.stderr
