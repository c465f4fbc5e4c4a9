"""The baselines' objectives and rewards, written out (GAIfO, WAIfO)."""

import torch
import torch.nn.functional as F

from difo_cli.data import ObsSpace
from difo_cli.methods.base import StateNormalizer, TransitionBatch
from difo_cli.methods.gaifo import GaifoConfig, GaifoDiscriminator
from difo_cli.methods.waifo import WaifoConfig, WaifoCritic


def batch(n: int, shift: float = 0.0) -> TransitionBatch:
    g = torch.Generator().manual_seed(int(shift * 10))
    return TransitionBatch(torch.rand(n, 2, generator=g) + shift, torch.rand(n, 2, generator=g) + shift)


def test_gaifo_bce_and_softplus_reward() -> None:
    torch.manual_seed(0)
    d = GaifoDiscriminator(GaifoConfig(hidden=[16]), ObsSpace((2,)), StateNormalizer((2,)))
    e, a = batch(8), batch(8, 1.0)
    loss, _ = d.loss(e, a)
    logits = torch.cat([d.logits_expert_is_high(*e), d.logits_expert_is_high(*a)])
    expected = F.binary_cross_entropy_with_logits(logits, torch.cat([torch.ones(8), torch.zeros(8)]))
    torch.testing.assert_close(loss, expected)
    torch.testing.assert_close(d.reward(*a), F.softplus(d.logits_expert_is_high(*a)))


def test_waifo_hinge_regulariser_only_penalises_violations() -> None:
    critic = WaifoCritic(WaifoConfig(hidden=[8], epsilon=0.5), ObsSpace((2,)), StateNormalizer((2,)))
    e, a = batch(6), batch(6, 2.0)
    with torch.no_grad():  # a constant critic satisfies f(x_E) − f(x_A) ≤ cost everywhere
        for p in critic.net.parameters():
            p.zero_()
    loss, stats = critic.loss(e, a)
    assert stats["disc/regulariser"] == 0.0 and loss.item() == 0.0
    with torch.no_grad():  # a critic that separates by far more than the transport cost
        critic.net[-1].bias.fill_(0.0)
        critic.net[-1].weight.fill_(0.0)
        critic.net[0].weight.fill_(0.0)
        critic.net[0].bias.fill_(1.0)
        critic.net[-1].weight[0, 0] = 1.0
    x_e, x_a = critic.features(*e), critic.features(*a)
    f_e = critic.net(x_e).squeeze(-1)
    f_a = critic.net(x_a).squeeze(-1)
    gap = torch.relu(f_e - f_a - (x_e - x_a).norm(dim=-1)).pow(2).mean() / (4 * 0.5)
    _, stats = critic.loss(e, a)
    assert abs(stats["disc/regulariser"] - gap.item()) < 1e-6
    torch.testing.assert_close(critic.reward(*e), critic.logits_expert_is_high(*e))
