"""The CUDA path (``device: auto`` on a machine with a GPU): skipped where no CUDA device is
visible (CI, this project's CPU machines); ``benchmarks/gpu_check.sh`` runs it on a GPU, with
every discriminator's separation test on CUDA (tests/test_methods.py, ``[cuda-…]``)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from conftest import ROOT, SMOKE

from difo_cli import recipes
from difo_cli.envs.registry import get_task
from difo_cli.runfiles.rundir import load_tensors
from difo_cli.workflows.evaluation import evaluate_run
from difo_cli.workflows.process import resolve_device
from difo_cli.workflows.spec import resolve, resolve_precision
from difo_cli.workflows.training import train

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device visible")


def test_auto_picks_cuda_and_bf16_for_vector_tasks_on_a_recent_card() -> None:
    assert resolve_device("auto") == "cuda"
    recent = torch.cuda.get_device_capability()[0] >= 8 and torch.cuda.is_bf16_supported()
    assert resolve_precision("auto", "cuda", get_task("sine")) == ("bf16" if recent else "fp32")
    assert resolve_precision("auto", "cuda", get_task("drawer")) == "fp32"  # pixels stay fp32


@pytest.mark.parametrize("method", ["difo", "gaifo", "bc"])
def test_a_run_trains_on_cuda_and_its_weights_load_on_a_cpu(method: str, tmp_path: Path) -> None:
    recipe = recipes.load(SMOKE / f"sine-{method}.yaml", ["device=auto"])
    spec = resolve(recipe, ROOT / "datasets")
    assert spec.device == "cuda"
    run, result = train(spec, 0, tmp_path, "pytest")
    assert run.meta()["status"] == "finished" and run.meta()["device"] == "cuda"
    assert result.n_episodes == recipe.eval.episodes
    weights = load_tensors(run.checkpoint_file("last", "policy.pt"), "cpu")
    assert all(t.device.type == "cpu" for t in weights.values() if isinstance(t, torch.Tensor))
    again = evaluate_run(run, recipe.eval.episodes, "last", recipe.eval.deterministic, 0)
    assert again.n_episodes == recipe.eval.episodes
