"""DIFO's discriminator: logit and reward forms, paired noise, and that it learns to separate."""

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from difo_cli.data import ObsPairs, ObsSpace
from difo_cli.methods.difo import DifoConfig, DifoDiscriminator
from difo_cli.rewards.nets import TransitionBatch
from difo_cli.rewards.normalizers import StateNormalizer


def make(dim: int = 2, **kw: object) -> DifoDiscriminator:
    torch.manual_seed(0)
    cfg = DifoConfig(emb_dim=32, units=[64, 64], **kw)  # type: ignore[arg-type]
    return DifoDiscriminator(cfg, ObsSpace((dim,)), StateNormalizer((dim,)))


def expert_next(s: torch.Tensor) -> torch.Tensor:
    return torch.sin(3 * s) * 0.5


def batches(n: int, gen: torch.Generator) -> tuple[TransitionBatch, TransitionBatch]:
    """Expert s' = f(s); agent s' random, at least 0.25 off the expert curve in each feature."""
    s_e = torch.rand(n, 2, generator=gen) * 2 - 1
    s_a = torch.rand(n, 2, generator=gen) * 2 - 1
    sign = torch.where(torch.rand(n, 2, generator=gen) < 0.5, -1.0, 1.0)
    off = (0.25 + 0.75 * torch.rand(n, 2, generator=gen)) * sign
    return TransitionBatch(s_e, expert_next(s_e)), TransitionBatch(s_a, expert_next(s_a) + off)


def test_logit_is_scaled_loss_difference_and_reward_is_softplus() -> None:
    d = make(logit_scale=7.0)
    obs, nxt = torch.randn(6, 2), torch.randn(6, 2)
    torch.manual_seed(1)
    la, le = d.denoising_losses(obs, nxt, 250, 750)
    torch.manual_seed(1)
    logits = d.logits_expert_is_high(obs, nxt)
    torch.testing.assert_close(logits, 7.0 * (la - le))
    torch.manual_seed(1)
    torch.testing.assert_close(d.reward(obs, nxt), F.softplus(7.0 * (la - le)))
    assert torch.all(d.reward(obs, nxt) > 0)  # −log(1 − D) is positive


def test_paired_noise_cancels_when_labels_are_indistinguishable() -> None:
    for paired, expect_zero in ((True, True), (False, False)):
        d = make(paired_noise=paired)
        with torch.no_grad():
            d.denoiser.label_embedding.weight[1] = d.denoiser.label_embedding.weight[0]
        logits = d.logits_expert_is_high(torch.randn(32, 2), torch.randn(32, 2))
        assert torch.allclose(logits, torch.zeros(32), atol=1e-5) == expect_zero


def test_loss_terms() -> None:
    d = make(bce_weight=0.3, mse_weight=2.0)
    expert, agent = batches(16, torch.Generator().manual_seed(0))
    torch.manual_seed(3)
    total, tensors = d.loss(expert, agent)
    stats = {k: float(v) for k, v in tensors.items()}
    assert total.item() == pytest.approx(2.0 * stats["disc/mse"] + 0.3 * stats["disc/bce"], rel=1e-5)
    assert stats["disc/mse"] == pytest.approx(stats["disc/loss_expert_label_on_expert"])
    for zero in ("bce_weight", "mse_weight"):  # either term may be switched off (Fig. 7)
        d0 = make(**{zero: 0.0})
        torch.manual_seed(3)
        t0, s0 = d0.loss(expert, agent)
        other = float(s0["disc/mse"]) if zero == "bce_weight" else 0.1 * float(s0["disc/bce"])
        assert t0.item() == pytest.approx(other, rel=1e-5)


def test_the_authors_batch_mean_of_l_mse_counts_agent_rows_as_zero() -> None:
    """``mse_average: batch`` is the authors' L_MSE: a mean over every row of the batch, the agent
    rows zero (or their L^A with ``mse_on_agent``); on difo's equal halves it is half the
    expert-row mean, so the paper's λ_MSE with it is ``mse_weight 0.5`` over expert rows."""
    expert, agent = batches(16, torch.Generator().manual_seed(0))
    for on_agent in (False, True):
        torch.manual_seed(3)
        total, tensors = make(mse_average="batch", mse_on_agent=on_agent).loss(expert, agent)
        stats = {k: float(v) for k, v in tensors.items()}
        agent_part = stats["disc/loss_agent_label_on_agent"] if on_agent else 0.0
        assert stats["disc/mse"] == pytest.approx(
            (stats["disc/loss_expert_label_on_expert"] + agent_part) / 2, rel=1e-5)
        torch.manual_seed(3)
        half, _ = make(mse_weight=0.5, mse_on_agent=on_agent).loss(expert, agent)
        assert total.item() == pytest.approx(half.item(), rel=1e-5)


def test_n_reward_samples_averages_logits() -> None:
    d = make(n_reward_samples=5)
    obs, nxt = torch.randn(3, 2), torch.randn(3, 2)
    torch.manual_seed(2)
    la, le = d.denoising_losses(obs.repeat(5, 1), nxt.repeat(5, 1), 250, 750)
    torch.manual_seed(2)
    expected = (10.0 * (la - le)).view(5, 3).mean(0)
    torch.testing.assert_close(d.logits_expert_is_high(obs, nxt), expected)


def test_discriminator_separates_expert_from_random_transitions() -> None:
    gen = torch.Generator().manual_seed(0)
    d = make(bce_weight=0.1)
    opt = torch.optim.Adam(d.parameters(), lr=1e-3)
    expert, agent = batches(64, gen)
    torch.manual_seed(0)
    _, first = d.loss(expert, agent)
    for _ in range(400):
        e, a = batches(64, gen)
        loss, _ = d.loss(e, a)
        opt.zero_grad()
        loss.backward()
        opt.step()
    e, a = batches(2000, gen)
    with torch.no_grad():  # classify with the mean logit of 8 reward-time draws of (t, ε)
        torch.manual_seed(1)
        le = torch.stack([d.logits_expert_is_high(*e) for _ in range(8)]).mean(0)
        la = torch.stack([d.logits_expert_is_high(*a) for _ in range(8)]).mean(0)
        _, last = d.loss(e, a)
    accuracy = ((le > 0).float().mean() + (la < 0).float().mean()) / 2
    assert accuracy > 0.9
    assert last["disc/loss_expert_label_on_expert"] < 0.5 * first["disc/loss_expert_label_on_expert"]
    # the expert-like transition earns more reward than the off-distribution one
    assert d.reward(*e).mean() > d.reward(*a).mean()


def test_normalizer_maps_expert_range_to_unit_box() -> None:
    obs = np.array([[0.0, 5.0], [2.0, 5.0]], np.float32)
    norm = StateNormalizer.from_pairs(ObsPairs(obs, obs + 1, np.zeros(2, bool)))
    out = norm(torch.tensor([[0.0, 5.0], [3.0, 6.0]]))
    torch.testing.assert_close(out[:, 0], torch.tensor([-1.0, 1.0]))
    torch.testing.assert_close(out[:, 1], torch.tensor([-1.0, 1.0]))  # s in {5}, s' in {6}: [5, 6]
    torch.testing.assert_close(norm.inverse(out), torch.tensor([[0.0, 5.0], [3.0, 6.0]]))


def test_normalizer_floors_still_features_and_clamps_far_values() -> None:
    # Feature 0 spans [0, 2] (half-range 1), feature 1 [0, 4] (2), feature 2 barely moves (1e-5).
    obs = np.array([[0.0, 0.0, 3.0], [2.0, 4.0, 3.00002]], np.float32)
    norm = StateNormalizer.from_pairs(ObsPairs(obs, obs, np.zeros(2, bool)))
    # The still feature's half-range is 0.1 × the moving features' median half-range (1.5).
    torch.testing.assert_close(norm.half_range[2], torch.tensor(0.15))
    out = norm(torch.tensor([[1.0, 2.0, 3.075], [100.0, -100.0, 1000.0]]))
    torch.testing.assert_close(out[0], torch.tensor([0.0, 0.0, 0.4999]), atol=1e-3, rtol=0)
    torch.testing.assert_close(out[1], torch.tensor([5.0, -5.0, 5.0]))  # clamped to ±5


def test_normalizer_floor_comes_from_the_moving_features_when_most_are_still() -> None:
    # Microwave's case (issue 29): most features barely move, so the median of all half-ranges
    # is a still feature's; the floor must come from the two that move (half-ranges 1 and 3).
    still = np.full(5, 7.0, np.float32)
    obs = np.stack([np.r_[0.0, 0.0, still], np.r_[2.0, 6.0, still + 1e-5]]).astype(np.float32)
    norm = StateNormalizer.from_pairs(ObsPairs(obs, obs, np.zeros(2, bool)))
    torch.testing.assert_close(norm.half_range[:2], torch.tensor([1.0, 3.0]))
    torch.testing.assert_close(norm.half_range[2:], torch.full((5,), 0.2))
    # A 3 mm knock of a still feature is a small step, not the clamp.
    assert norm(torch.as_tensor(obs[1:] + 0.003)).abs()[0, 2:].max() < 0.1


def test_difo_uncond_denoises_the_joint_transition_without_a_state_condition() -> None:
    from difo_cli.methods.difo_uncond import DifoUncondConfig, DifoUncondDiscriminator

    d = DifoUncondDiscriminator(DifoUncondConfig(emb_dim=16, units=[32, 32]), ObsSpace((3,)),
                                StateNormalizer((3,)))
    obs, nxt = torch.randn(4, 3), torch.randn(4, 3)
    x0, cond = d.diffusion_inputs(obs, nxt)
    assert x0.shape == (4, 6) and cond is None and d.denoiser.condition_mlp is None
    assert (d.config.bce_weight, d.config.mse_weight, d.config.logit_scale) == (1.0, 0.0, 1.0)
    torch.manual_seed(0)
    la, le = d.denoising_losses(obs, nxt, 250, 750)
    torch.manual_seed(0)
    # Trained with scale 1, rewarded with 10 (the paper's table: logit scale 1, λσ 10).
    torch.testing.assert_close(d.reward(obs, nxt), F.softplus(10 * (la - le)))
    torch.manual_seed(0)
    torch.testing.assert_close(d.logits_expert_is_high(obs, nxt), 10 * (la - le))
