"""AIRLfO's shaped logit f = g(s) + γ·(1 − d)·h(s') − h(s), checked against hand-computed values."""

import torch
from torch import nn

from difo_cli.data import ObsSpace
from difo_cli.methods.airlfo import AirlfoConfig, AirlfoDiscriminator
from difo_cli.rewards.nets import TransitionBatch
from difo_cli.rewards.normalizers import StateNormalizer


def linear(weights: list[float]) -> nn.Linear:
    layer = nn.Linear(len(weights), 1)
    with torch.no_grad():
        layer.weight.copy_(torch.tensor([weights]))
        layer.bias.zero_()
    return layer


def airlfo(gamma: float) -> AirlfoDiscriminator:
    d = AirlfoDiscriminator(AirlfoConfig(gamma=gamma, hidden=[4], potential_hidden=[4]), ObsSpace((2,)),
                            StateNormalizer((2,)))  # identity map: centre 0, half-range 1
    d.g, d.h = linear([2.0, 0.0]), linear([1.0, 1.0])  # g(s) = 2·s₀, h(s) = s₀ + s₁
    return d


def test_shaped_logit_and_terminal_mask_match_hand_computation() -> None:
    d = airlfo(gamma=0.9)
    obs = torch.tensor([[1.0, 2.0], [1.0, 2.0], [-1.0, 0.5]])
    next_obs = torch.tensor([[3.0, 1.0], [3.0, 1.0], [0.0, 2.0]])
    terminals = torch.tensor([0.0, 1.0, 0.0])
    # row 0: 2·1 + 0.9·(3 + 1) − (1 + 2) = 2.6; row 1 ends the episode: 2 − 3 = −1;
    # row 2: 2·(−1) + 0.9·2 − (−0.5) = 0.3
    expected = torch.tensor([2.6, -1.0, 0.3])
    torch.testing.assert_close(d.logits_expert_is_high(obs, next_obs, terminals), expected)
    torch.testing.assert_close(d.reward(obs, next_obs, terminals), expected)
    # Unknown terminals mean "no terminal": h(s') is kept on every row.
    torch.testing.assert_close(d.reward(obs, next_obs), torch.tensor([2.6, 2.6, 0.3]))


def test_loss_uses_both_sides_terminal_flags() -> None:
    d = airlfo(gamma=0.5)
    s, s_next = torch.tensor([[0.0, 0.0]]), torch.tensor([[4.0, 0.0]])  # f = 0.5·4·(1 − d)
    expert = TransitionBatch(s, s_next, torch.tensor([0.0]))
    agent = TransitionBatch(s, s_next, torch.tensor([1.0]))
    loss, stats = d.loss(expert, agent)
    # logits: expert 2.0 (label 1), agent 0.0 (label 0, masked): BCE = (softplus(−2) + softplus(0)) / 2
    bce = (torch.nn.functional.softplus(torch.tensor(-2.0)) + torch.log(torch.tensor(2.0))) / 2
    torch.testing.assert_close(loss, bce)
    assert stats["disc/expert_accuracy"] == 1.0
