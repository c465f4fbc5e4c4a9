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
from difo_cli.engine.adversarial import AdversarialTrainer
from difo_cli.rl.agents import SACConfig
from difo_cli.rl.relabel import RelabelingReplayBuffer
from difo_cli.workflows.spec import resolve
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
    spec = resolve(recipe, datasets_root, "cpu")
    trainer = make_trainer(spec, 0)
    assert isinstance(trainer, AdversarialTrainer)
    buffer = trainer.source.agent_transitions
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
        spec = resolve(recipe, datasets_root, "cpu")
        torch.manual_seed(0)
        trainers[precision] = make_trainer(spec, 0)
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


@pytest.mark.parametrize(("fast", "task", "want"), [(True, "sine", "bf16"), (False, "sine", "fp32"),
                                                    (True, "drawer", "fp32")])
def test_auto_precision_is_bf16_only_for_vector_tasks_where_bf16_is_fast(
    fast: bool, task: str, want: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    from difo_cli.envs.registry import get_task
    from difo_cli.workflows import spec as spec_module

    monkeypatch.setattr(spec_module, "fast_bf16", lambda device: fast)
    assert spec_module.resolve_precision("auto", "cpu", get_task(task)) == want
    for explicit in ("fp32", "bf16"):
        assert spec_module.resolve_precision(explicit, "cpu", get_task(task)) == explicit


def test_a_run_records_its_precision_and_resumes_with_it(datasets_root: Path, tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    from difo_cli.workflows import spec as spec_module
    from difo_cli.workflows import training

    monkeypatch.setattr(spec_module, "fast_bf16", lambda device: True)
    recipe = recipes.load(SMOKE / "sine-difo.yaml", ["budget.env_steps=128", "eval.every=128",
                                                     "checkpoint.every=64"])
    run, _ = training.train(resolve(recipe, datasets_root), 0, tmp_path, "pytest")
    assert recipe.precision == "auto" and run.meta()["precision"] == "bf16"
    seen: list[str] = []
    monkeypatch.setattr(spec_module, "fast_bf16", lambda device: False)  # another machine
    real = training.make_trainer

    def spy(*args: Any, **kwargs: Any) -> Any:
        trainer = real(*args, **kwargs)
        seen.append(trainer.ctx.precision)
        raise RuntimeError("stop after building")

    monkeypatch.setattr(training, "make_trainer", spy)
    run.update_meta(status="failed")
    with pytest.raises(RuntimeError, match="stop after building"):
        training.resume(run, datasets_root, "pytest")
    assert seen == ["bf16"]


@pytest.mark.slow
def test_a_compiled_discriminator_gives_the_eager_rewards_and_trains(datasets_root: Path) -> None:
    trainers = {}
    for compiled in (False, True):
        recipe = recipes.load(SMOKE / "sine-difo.yaml", [f"compile={str(compiled).lower()}",
                                                         "precision=fp32", "budget.env_steps=64"])
        spec = resolve(recipe, datasets_root, "cpu")
        torch.manual_seed(0)
        trainers[compiled] = make_trainer(spec, 0)
    obs = torch.rand(256, 1)
    next_obs = (obs + 0.1 * torch.randn(256, 1)).clamp(0, 1)
    rewards = {}
    for compiled, trainer in trainers.items():
        assert isinstance(trainer, AdversarialTrainer)
        torch.manual_seed(1)
        rewards[compiled] = trainer.reward(obs, next_obs, torch.zeros(256))
    torch.testing.assert_close(rewards[True], rewards[False], rtol=1e-4, atol=1e-5)
    compiled_nets = [getattr(net, "_compiled_call_impl", None) is not None
                     for trainer in trainers.values() for net in trainer.discriminator.children()]
    assert not any(compiled_nets[: len(compiled_nets) // 2]) and all(compiled_nets[len(compiled_nets) // 2:])
    assert trainers[True].learn().n_episodes > 0
    for trainer in trainers.values():
        trainer.close()
