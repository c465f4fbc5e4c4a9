import math

import pytest
import torch

from difo_cli.diffusion.schedule import NoiseSchedule, cosine_betas


def test_cosine_betas_match_closed_form() -> None:
    betas = cosine_betas(1000)

    def abar(tau: float) -> float:
        return math.cos((tau + 0.008) / 1.008 * math.pi / 2) ** 2

    for i in (0, 1, 499, 998):
        assert betas[i].item() == pytest.approx(1 - abar((i + 1) / 1000) / abar(i / 1000), rel=1e-12)
    assert betas[-1].item() == pytest.approx(0.999)  # the cap
    assert torch.all(betas[1:] >= betas[:-1])


def test_matches_diffusers_squaredcos_cap_v2() -> None:
    diffusers = pytest.importorskip("diffusers")
    ref = diffusers.DDPMScheduler(num_train_timesteps=1000, beta_schedule="squaredcos_cap_v2")
    ours = NoiseSchedule(1000)
    torch.testing.assert_close(ours.alphas_cumprod, ref.alphas_cumprod.float(), rtol=1e-5, atol=1e-7)
    x0, noise = torch.randn(16, 5), torch.randn(16, 5)
    t = torch.randint(0, 1000, (16,))
    torch.testing.assert_close(ours.add_noise(x0, noise, t), ref.add_noise(x0, noise, t))


def test_add_noise_endpoints() -> None:
    s = NoiseSchedule(1000)
    x0, noise = torch.ones(4, 3), torch.randn(4, 3)
    early = s.add_noise(x0, noise, torch.zeros(4, dtype=torch.long))
    late = s.add_noise(x0, noise, torch.full((4,), 999))
    assert torch.allclose(early, x0, atol=0.02)  # almost no noise at t = 0
    assert torch.allclose(late, noise, atol=1e-3)  # almost pure noise at t = T − 1


def test_sample_timesteps_range() -> None:
    torch.manual_seed(0)
    t = NoiseSchedule(1000).sample_timesteps(10_000, 250, 750, torch.device("cpu"))
    # every value of [250, 750) is drawn (10,000 draws of 500 values miss one with p ≈ 1e-6), 750 never
    assert t.min() == 250 and t.max() == 749 and len(t.unique()) == 500 and t.dtype == torch.long


@pytest.mark.parametrize("n_steps", [None, 50])
def test_ancestral_step_matches_diffusers(n_steps: int | None) -> None:
    diffusers = pytest.importorskip("diffusers")
    ref = diffusers.DDPMScheduler(num_train_timesteps=1000, beta_schedule="squaredcos_cap_v2")
    ref.set_timesteps(n_steps or 1000)
    ours = NoiseSchedule(1000)
    steps = ours.timesteps(n_steps)
    assert steps == ref.timesteps.tolist()
    torch.manual_seed(0)
    x, eps = torch.randn(4, 3) * 2, torch.randn(4, 3)
    for t, prev in [(steps[0], steps[1]), (steps[len(steps) // 2], steps[len(steps) // 2 + 1]),
                    (steps[-1], -1)]:
        gen = torch.Generator().manual_seed(1)
        expected = ref.step(eps, t, x, generator=gen).prev_sample
        noise = torch.randn(4, 3, generator=torch.Generator().manual_seed(1))
        torch.testing.assert_close(ours.step(eps, t, prev, x, noise), expected, rtol=1e-4, atol=1e-5)


def test_sampling_recovers_a_known_point() -> None:
    s = NoiseSchedule(1000)
    target = torch.tensor([0.3, -0.5])

    def oracle(x_t: torch.Tensor, t: torch.Tensor) -> torch.Tensor:  # the exact ε for x0 = target
        a = s.sqrt_alphas_cumprod[t][:, None]
        return (x_t - a * target) / s.sqrt_one_minus_alphas_cumprod[t][:, None]

    out = s.sample(oracle, (16, 2), torch.device("cpu"), n_steps=100)
    torch.testing.assert_close(out, target.expand(16, 2), atol=1e-3, rtol=0)
