"""The authors' MinMaxNorm as a recipe option (``method.state_normalizer: authors-minmax``).

It starts at [0, 1], widens to every batch the discriminator trains on and is frozen at reward
time (official notes §1.3); a run's checkpoint carries the widened range, and the analysis
commands load it back into the same map.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from conftest import ROOT

from difo_cli import recipes
from difo_cli.data import ObsSpace
from difo_cli.errors import RecipeError
from difo_cli.methods.registry import METHODS
from difo_cli.rewards.nets import TransitionBatch
from difo_cli.rewards.normalizers import StateNormalizer, WideningMinMaxNormalizer, make_normalizer
from difo_cli.workflows.analysis import load_discriminator
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import train

SMOKE = ROOT / "recipes" / "smoke" / "sine-difo.yaml"


def test_range_starts_at_unit_interval_widens_in_train_mode_only_and_never_narrows() -> None:
    norm = WideningMinMaxNormalizer((3,)).eval()
    assert torch.allclose(norm(torch.tensor([[0.0, 0.5, 1.0]])), torch.tensor([[-1.0, 0.0, 1.0]]))
    outside = torch.tensor([[2.0, -1.0, 0.5]])
    assert torch.allclose(norm(outside), torch.tensor([[3.0, -3.0, 0.0]])), "eval: frozen, unclamped"
    norm.train()
    z = norm(torch.cat([outside, torch.zeros(1, 3)]))
    # The ranges are now [0, 2], [-1, 1], [0, 1]: the batch that widened them lies inside.
    assert torch.allclose(z, torch.tensor([[1.0, -1.0, 0.0], [-1.0, 0.0, -1.0]]))
    norm(torch.full((4, 3), 0.5))
    assert torch.allclose(norm.center - norm.half_range, torch.tensor([0.0, -1.0, 0.0]))
    assert torch.allclose(norm.center + norm.half_range, torch.tensor([2.0, 1.0, 1.0]))


def test_make_normalizer_picks_the_map_and_refuses_it_for_pixels() -> None:
    vector = ObsSpace((4,))
    assert type(make_normalizer(vector, None)) is StateNormalizer
    assert isinstance(make_normalizer(vector, None, "authors-minmax"), WideningMinMaxNormalizer)
    with pytest.raises(ValueError, match="state_normalizer 'authors-minmax' is for vector states"):
        make_normalizer(ObsSpace((3, 64, 64)), None, "authors-minmax")


def test_difo_widens_on_its_training_batches_not_at_reward_time(datasets_root: Path) -> None:
    recipe = recipes.load(SMOKE, ["method.state_normalizer=authors-minmax"])
    norm = make_normalizer(ObsSpace((1,)), None, recipe.method.state_normalizer)
    model = METHODS["difo"].build(recipe.method, ObsSpace((1,)), norm)
    far = torch.full((8, 1), 7.0)
    model.eval()
    with torch.no_grad():
        model.reward(far, far)
    assert norm.center.item() == 0.5 and norm.half_range.item() == 0.5, "reward time must not widen"
    model.train()
    expert = TransitionBatch(torch.full((8, 1), -3.0), torch.full((8, 1), -2.0))
    model.loss(expert, TransitionBatch(far, far))
    assert (norm.center - norm.half_range).item() == -3.0
    assert (norm.center + norm.half_range).item() == 7.0


def test_a_run_with_the_authors_map_checkpoints_and_reloads_its_widened_range(
        datasets_root: Path, tmp_path: Path) -> None:
    # PointMaze's positions and velocities leave [0, 1] (Sine's states all lie in it).
    recipe = recipes.load(ROOT / "recipes" / "smoke" / "pointmaze-difo.yaml", [
        "torch_threads=1", "method.state_normalizer=authors-minmax", "budget.env_steps=320",
        "eval.every=320", "log_every=160"])
    run, _ = train(resolve(recipe, datasets_root), 0, tmp_path, "pytest")
    assert run.recipe().method.state_normalizer == "authors-minmax"
    _task, demos, model = load_discriminator(run, "last", datasets_root)
    norm = model.normalizer
    assert isinstance(norm, WideningMinMaxNormalizer) and not norm.training
    lo, hi = norm.center - norm.half_range, norm.center + norm.half_range
    assert (lo < 0).any() and (hi > 1).any(), "the checkpoint holds the initial range"
    # It widened to what it trained on: the expert's start state lies inside every feature's range.
    start = torch.as_tensor(demos.obs_pairs().obs[0])
    assert ((lo <= start + 1e-5) & (start <= hi + 1e-5)).all()


def test_depo_and_pixel_tasks_refuse_the_widening_map_before_any_run_is_made(tmp_path: Path) -> None:
    smoke = ROOT / "recipes" / "smoke"
    with pytest.raises(RecipeError, match=r"sine-depo.yaml .*: key 'method.state_normalizer': "
                                          r"Input should be 'expert-range'"):
        recipes.load(smoke / "sine-depo.yaml", ["method.state_normalizer=authors-minmax"])
    drawer = recipes.load(smoke / "drawer-difo.yaml", ["method.state_normalizer=authors-minmax"])
    with pytest.raises(RecipeError, match=r"recipe smoke-drawer-difo: key 'method.state_normalizer': "
                                          r"'authors-minmax' maps vector states, and task drawer"):
        train(resolve(drawer, ROOT / "datasets"), 0, tmp_path / "runs", "pytest")
    assert not (tmp_path / "runs").exists()
