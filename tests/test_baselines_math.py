"""The baselines' objectives and rewards, written out (GAIfO, WAIfO)."""

import pytest
import torch
import torch.nn.functional as F

from difo_cli.data import ObsSpace
from difo_cli.methods.gaifo import GaifoConfig, GaifoDiscriminator
from difo_cli.methods.waifo import WaifoConfig, WaifoCritic
from difo_cli.rewards.nets import TransitionBatch
from difo_cli.rewards.normalizers import StateNormalizer


def batch(n: int, shift: float = 0.0) -> TransitionBatch:
    g = torch.Generator().manual_seed(int(shift * 10))
    return TransitionBatch(torch.rand(n, 2, generator=g) + shift, torch.rand(n, 2, generator=g) + shift)


def test_gaifo_bce_and_softplus_reward() -> None:
    torch.manual_seed(0)
    d = GaifoDiscriminator(GaifoConfig(hidden=[16]), ObsSpace((2,)), StateNormalizer((2,)))
    e, a = batch(8), batch(8, 1.0)
    loss, _ = d.loss(e, a)
    logits = torch.cat([d.logits_expert_is_high(e.obs, e.next_obs),
                        d.logits_expert_is_high(a.obs, a.next_obs)])
    expected = F.binary_cross_entropy_with_logits(logits, torch.cat([torch.ones(8), torch.zeros(8)]))
    torch.testing.assert_close(loss, expected)
    torch.testing.assert_close(d.reward(a.obs, a.next_obs),
                               F.softplus(d.logits_expert_is_high(a.obs, a.next_obs)))


def test_waifo_loss_and_reward_by_hand() -> None:
    """A linear critic f(x) = 3·x₀ + 1 on x = (s, s'), ε = 0.5 (so 1/(4ε) = 0.5), three pairs:

    pair  x_E            x_A            f_E  f_A  ‖x_E − x_A‖  f_E − f_A − cost  hinge²
    1     (1, 0, 0, 0)   (0, 0, 0, 0)   4    1    1             2                 4
    2     (0, 0, 0, 0)   (0, 0, 0, 1)   1    1    1            −1                 0
    3     (0, 0, 0, 0)   (2, 0, 0, 0)   1    7    2            −8                 0

    regulariser = 0.5 · (4 + 0 + 0) / 3 = 2/3; E_E f − E_A f = 2 − 3 = −1;
    total = −(−1) + 2/3 = 5/3. Without the hinge the regulariser would be 0.5 · 69 / 3, with the
    hinge the other way round 0.5 · 16 / 3, and with the Wasserstein term's sign reversed the
    total would be −1/3."""
    critic = WaifoCritic(WaifoConfig(hidden=[8], epsilon=0.5), ObsSpace((2,)), StateNormalizer((2,)))
    linear = torch.nn.Linear(4, 1)
    with torch.no_grad():
        linear.weight.copy_(torch.tensor([[3.0, 0.0, 0.0, 0.0]]))
        linear.bias.fill_(1.0)
    critic.net = linear
    expert = TransitionBatch(torch.tensor([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]]), torch.zeros(3, 2))
    agent = TransitionBatch(torch.tensor([[0.0, 0.0], [0.0, 0.0], [2.0, 0.0]]),
                            torch.tensor([[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]]))
    loss, stats = critic.loss(expert, agent)
    assert stats["disc/regulariser"] == pytest.approx(2 / 3)
    assert stats["disc/wasserstein"] == pytest.approx(-1.0)
    assert loss.item() == pytest.approx(5 / 3) and stats["disc/loss"] == pytest.approx(5 / 3)
    # the policy's reward is f itself: high where the critic says "expert"
    torch.testing.assert_close(critic.reward(expert.obs, expert.next_obs), torch.tensor([4.0, 1.0, 1.0]))
    torch.testing.assert_close(critic.reward(agent.obs, agent.next_obs), torch.tensor([1.0, 1.0, 7.0]))
