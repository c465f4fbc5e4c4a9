import pytest
import torch

from difo_cli.diffusion.mlp_unet import ConditionalMLPUNet, sinusoidal_embedding


@pytest.mark.parametrize("units", [(32, 32), (64, 64, 64), (16, 32, 64, 128)])
def test_output_shape_matches_input(units: tuple[int, ...]) -> None:
    net = ConditionalMLPUNet(x_dim=7, cond_dim=7, emb_dim=16, units=units)
    x, s = torch.randn(5, 7), torch.randn(5, 7)
    out = net(x, torch.randint(0, 1000, (5,)), torch.tensor([0, 1, 0, 1, 1]), s)
    assert out.shape == (5, 7)


def test_blocks_per_unit_list() -> None:
    net = ConditionalMLPUNet(x_dim=8, cond_dim=8, emb_dim=16, units=(256, 256, 256))
    assert len(net.down) == 2 and len(net.up) == 2  # official notes §1.2


def test_label_and_condition_change_the_prediction() -> None:
    torch.manual_seed(0)
    net = ConditionalMLPUNet(x_dim=3, cond_dim=3, emb_dim=16, units=(32, 32))
    x, t, s = torch.randn(4, 3), torch.full((4,), 500), torch.randn(4, 3)
    zeros, ones = torch.zeros(4, dtype=torch.long), torch.ones(4, dtype=torch.long)
    assert not torch.allclose(net(x, t, zeros, s), net(x, t, ones, s))
    assert not torch.allclose(net(x, t, zeros, s), net(x, t, zeros, s + 1))


def test_sinusoidal_embedding_halves() -> None:
    e = sinusoidal_embedding(torch.tensor([0, 10]), 8)
    assert e.shape == (2, 8)
    torch.testing.assert_close(e[0], torch.tensor([0.0] * 4 + [1.0] * 4))
