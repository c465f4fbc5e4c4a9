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


def test_label_condition_and_timestep_change_the_prediction() -> None:
    torch.manual_seed(0)
    net = ConditionalMLPUNet(x_dim=3, cond_dim=3, emb_dim=16, units=(32, 32))
    x, t, s = torch.randn(4, 3), torch.full((4,), 500), torch.randn(4, 3)
    zeros, ones = torch.zeros(4, dtype=torch.long), torch.ones(4, dtype=torch.long)
    assert not torch.allclose(net(x, t, zeros, s), net(x, t, ones, s))
    assert not torch.allclose(net(x, t, zeros, s), net(x, t, zeros, s + 1))
    assert not torch.allclose(net(x, t, zeros, s), net(x, t - 400, zeros, s))  # and the timestep


def test_sinusoidal_embedding_halves() -> None:
    """Frequencies 10000^(−i/3), i = 0..3, from 1 down to 1e-4: sin(10·f) then cos(10·f)."""
    e = sinusoidal_embedding(torch.tensor([0, 10]), 8)
    assert e.shape == (2, 8)
    torch.testing.assert_close(e[0], torch.tensor([0.0] * 4 + [1.0] * 4))
    expected = torch.tensor([-0.544021, 0.447671, 0.021543, 0.001, -0.839072, 0.894198, 0.999768, 1.0])
    torch.testing.assert_close(e[1], expected, atol=1e-5, rtol=0)


@pytest.mark.parametrize("emb_dim", [7, 15])
def test_odd_emb_dim_is_refused_with_its_name(emb_dim: int) -> None:
    with pytest.raises(ValueError, match=f"emb_dim {emb_dim} must be even"):
        ConditionalMLPUNet(x_dim=3, cond_dim=3, emb_dim=emb_dim, units=(32, 32))
    with pytest.raises(ValueError, match="must be even"):
        sinusoidal_embedding(torch.tensor([0, 10]), emb_dim)
    net = ConditionalMLPUNet(x_dim=3, cond_dim=3, emb_dim=emb_dim + 1, units=(32, 32))  # even: fine
    out = net(torch.randn(2, 3), torch.tensor([0, 999]), torch.tensor([0, 1]), torch.randn(2, 3))
    assert out.shape == (2, 3)


def test_a_conditional_denoiser_refuses_a_missing_condition() -> None:
    net = ConditionalMLPUNet(x_dim=3, cond_dim=3, emb_dim=16, units=(32, 32))
    with pytest.raises(ValueError, match="pass cond"):
        net(torch.randn(2, 3), torch.tensor([0, 1]), torch.tensor([0, 1]))
