"""The adversarial SAC round: one reward pass for the round's batches, and no host–device
synchronisation in difo's part of it (issue 14)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
import torch

from difo_cli import recipes
from difo_cli.methods.adversarial import AdversarialTrainer
from difo_cli.rl.agents import SACConfig
from difo_cli.rl.relabel import RelabelingReplayBuffer
from difo_cli.workflows.inputs import load_task_demos
from difo_cli.workflows.training import make_trainer

SMOKE = Path(__file__).resolve().parents[1] / "recipes" / "smoke"
SYNCS = ("item", "tolist", "numpy", "cpu", "__float__", "__int__", "__bool__")


@contextmanager
def counting_syncs() -> Iterator[list[str]]:
    """Every call that makes the host wait for a tensor's value."""
    seen: list[str] = []
    originals = {name: getattr(torch.Tensor, name) for name in SYNCS}

    def counted(name: str) -> Any:
        def call(self: torch.Tensor, *args: Any, **kwargs: Any) -> Any:
            seen.append(name)
            return originals[name](self, *args, **kwargs)
        return call

    try:
        for name in SYNCS:
            setattr(torch.Tensor, name, counted(name))
        yield seen
    finally:
        for name, original in originals.items():
            setattr(torch.Tensor, name, original)


@pytest.mark.parametrize("method", ["difo", "gaifo", "waifo", "airlfo", "difo-uncond"])
def test_one_reward_pass_per_round_and_no_syncs(method: str, datasets_root: Path) -> None:
    recipe = recipes.load(SMOKE / f"sine-{method}.yaml", ["budget.env_steps=256", "eval.every=100000"])
    task, demos = load_task_demos(recipe, datasets_root)
    trainer = make_trainer(recipe, task, demos, 0, "cpu", None, None)
    assert isinstance(trainer, AdversarialTrainer)
    buffer = trainer.agent_transitions
    assert isinstance(buffer, RelabelingReplayBuffer) and buffer.reward_fn is not None
    calls: list[int] = []
    reward_fn = buffer.reward_fn

    def counted(o: torch.Tensor, n: torch.Tensor, d: torch.Tensor) -> torch.Tensor:
        calls.append(len(o))
        return reward_fn(o, n, d)

    buffer.reward_fn = counted
    trainer.learn()
    rl = recipe.rl
    assert isinstance(rl, SACConfig)
    rounds_trained = trainer.agent._n_updates // rl.gradient_steps
    assert rounds_trained > 5 and calls == [rl.gradient_steps * rl.batch_size] * rounds_trained
    with counting_syncs() as syncs:
        stats = trainer.train_discriminator()
        buffer.prepare_round(rl.gradient_steps, rl.batch_size)
        batches = [buffer.sample(rl.batch_size) for _ in range(rl.gradient_steps)]
    assert syncs == [], f"host syncs in a round: {sorted(set(syncs))}"
    assert all(isinstance(v, torch.Tensor) and v.dim() == 0 for v in stats.values())
    assert len(batches) == rl.gradient_steps
    trainer.close()


def test_bf16_precision_runs_the_discriminator_under_autocast(datasets_root: Path) -> None:
    trainers = {}
    for precision in ("fp32", "bf16"):
        recipe = recipes.load(SMOKE / "sine-difo.yaml", [f"precision={precision}", "budget.env_steps=64"])
        task, demos = load_task_demos(recipe, datasets_root)
        torch.manual_seed(0)
        trainers[precision] = make_trainer(recipe, task, demos, 0, "cpu", None, None)
    obs = torch.rand(512, 1)
    next_obs = (obs + 0.1 * torch.randn(512, 1)).clamp(0, 1)
    rewards = {}
    for precision, trainer in trainers.items():
        assert isinstance(trainer, AdversarialTrainer)
        torch.manual_seed(1)  # the same (t, ε) draws
        rewards[precision] = trainer.reward(obs, next_obs, torch.zeros(512))
    r32, r16 = rewards["fp32"], rewards["bf16"]
    assert r16.dtype == torch.float32 and not torch.equal(r16, r32)  # bf16 matmuls did run
    torch.testing.assert_close(r16, r32, rtol=0.05, atol=0.02)
    trainers["bf16"].learn()
    stats = trainers["bf16"].train_discriminator()
    assert all(v.dtype == torch.float32 for v in stats.values())
    for trainer in trainers.values():
        trainer.close()
