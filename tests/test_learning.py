"""Methods learn: DIFO moves the Sine policy onto the expert curve; BC solves the U-maze."""

from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from difo_cli import recipes
from difo_cli.envs.sine import MAX_STEP, expert_curve
from difo_cli.workflows.evaluation import load_policy
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import train

pytestmark = pytest.mark.slow  # full training runs until the policy has learned: minutes


def curve_error(actions: np.ndarray, s: np.ndarray) -> float:
    return float(np.abs(np.clip(s + actions, 0, 1) - expert_curve(s)).mean())


def test_difo_policy_lands_on_the_sine_curve(tmp_path: Path) -> None:
    """The quickstart recipe at 24k of its 64k env steps (about 2 min here, not 5): already
    ~4× closer to the curve than a random policy (measured: 0.25 and 0.14 of its error, seeds
    0 and 1; 16k only just passes)."""
    recipe = recipes.load(ROOT / "recipes" / "sine.yaml",
                          ["budget.env_steps=24000", "eval.every=100000", "eval.episodes=50"])
    run, _ = train(resolve(recipe, ROOT / "datasets"), 0, tmp_path, "pytest")
    agent = load_policy(run, "last")
    s = np.linspace(0, 1, 2001, dtype=np.float32)[:, None]
    learned = curve_error(agent.predict(s, deterministic=True)[0], s)
    rng = np.random.default_rng(0)
    random_policy = curve_error(rng.uniform(-MAX_STEP, MAX_STEP, s.shape), s)
    standing_still = curve_error(np.zeros_like(s), s)
    assert learned < 0.5 * random_policy, (learned, random_policy)
    assert learned < 0.6 * standing_still, (learned, standing_still)


def test_bc_solves_pointmaze_umaze_from_the_shipped_demos(tmp_path: Path) -> None:
    """BC (privileged) on 60 U-maze expert episodes: 1,500 batches reach the goal."""
    recipe = recipes.load(ROOT / "recipes" / "pointmaze-umaze" / "bc.yaml",
                          ["budget.batches=1500", "eval.every=100000", "eval.episodes=10", "device=cpu"])
    _, result = train(resolve(recipe, ROOT / "datasets"), 0, tmp_path, "pytest")
    assert result.n_episodes == 10 and result.success_rate >= 0.8, result


def test_sac_on_the_true_reward_lands_on_the_sine_curve(tmp_path: Path) -> None:
    """The true-reward reference learns what its reward asks: SAC on Sine's own reward."""
    recipe = recipes.load(ROOT / "recipes" / "sine" / "true-reward.yaml",
                          ["budget.env_steps=16000", "eval.every=100000", "eval.episodes=50"])
    run, _ = train(resolve(recipe, ROOT / "datasets"), 0, tmp_path, "pytest")
    agent = load_policy(run, "last")
    s = np.linspace(0, 1, 2001, dtype=np.float32)[:, None]
    learned = curve_error(agent.predict(s, deterministic=True)[0], s)
    standing_still = curve_error(np.zeros_like(s), s)
    assert learned < 0.5 * standing_still, (learned, standing_still)
