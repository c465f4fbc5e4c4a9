"""Pixel tasks: observation layout, experts, the 2D discriminator and one training round each."""

from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import ROOT, SMOKE, run_episode

from difo_cli import recipes
from difo_cli.data import ObsSpace, load_demos
from difo_cli.diffusion.unet2d import ConditionalUNet2D, center_crop, random_crop, random_resized_crop
from difo_cli.envs.collect import EXPERTS
from difo_cli.envs.registry import get_task, make_env
from difo_cli.methods.difo import DifoConfig, DifoDiscriminator
from difo_cli.methods.registry import METHODS
from difo_cli.rewards.nets import TransitionBatch
from difo_cli.rewards.normalizers import PixelNormalizer
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import train

LAYOUTS = {"carracing": (2, 64, 64), "drawer": (3, 64, 64)}


@pytest.fixture(autouse=True)
def one_torch_thread():
    """Small convolutions on 2 cores: a second thread only contends (6× slower measured)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_env_gives_stacked_uint8_frames_channel_first(name: str) -> None:
    spec = get_task(name)
    env = make_env(spec)
    try:
        assert env.observation_space.shape == LAYOUTS[name] == spec.obs_shape
        assert env.observation_space.dtype == np.uint8
        first, _ = env.reset(seed=3)
        obs, *_ = env.step(env.action_space.sample())
        assert first.shape == obs.shape == LAYOUTS[name] and obs.dtype == np.uint8
        assert obs.std() > 0  # a real rendering
        again, _ = make_env(spec).reset(seed=3)
        assert np.array_equal(first, again)  # seeded resets are reproducible
    finally:
        env.close()


def test_carracing_stack_holds_the_previous_frame_oldest_first() -> None:
    env = make_env(get_task("carracing"))
    obs, _ = env.reset(seed=0)
    assert np.array_equal(obs[0], obs[1])  # the reset frame fills the stack
    for _ in range(30):
        prev = obs
        obs, *_ = env.step(np.array([0.0, 1.0, 0.0], np.float32))
    assert np.array_equal(obs[0], prev[1])
    env.close()


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_shipped_pixel_demos_are_uint8_frames(name: str) -> None:
    spec = get_task(name)
    demos = load_demos(spec.dataset_id, ROOT / "datasets", spec.flatten, spec.collect_command)
    pairs = demos.obs_pairs()
    assert pairs.obs.dtype == np.uint8 and pairs.obs.shape[1:] == LAYOUTS[name]
    assert demos.metadata["task"] == name
    if name == "carracing":
        assert demos.trajectories[0].rews.sum() >= 900  # type: ignore[union-attr]
        assert demos.metadata["kept_rate"] >= 0.9 and demos.metadata["n_attempted"] >= 50
    else:
        assert len(pairs.obs) == 100 and demos.trajectories[0].success


def run_expert(name: str, seeds: range) -> list[tuple[float, bool]]:
    """(return, success at the last step) of the task's expert on fresh env seeds."""
    env = make_env(get_task(name))
    expert = EXPERTS[name](env, np.random.default_rng(0))
    episodes = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        expert.reset()
        ep = run_episode(env, obs, expert.act)
        episodes.append((ep.total_reward, bool(ep.info.get("is_success", False))))
    env.close()
    return episodes


def test_drawer_expert_closes_the_drawer() -> None:
    assert [success for _, success in run_expert("drawer", range(100, 103))] == [True, True, True]


def test_drawer_hand_starts_anywhere_in_its_box_reproducibly() -> None:
    """The paper randomizes the robot's initial pose; Meta-World alone starts the hand at one."""
    from difo_cli.envs.drawer import DrawerCloseEnv

    def hand_starts(env: DrawerCloseEnv, seeds: list[int]) -> np.ndarray:
        starts = []
        for seed in seeds:
            env.reset(seed=seed)
            starts.append(env.state[:3].copy())
        return np.array(starts)

    low, high = np.array([-0.1, 0.6, 0.2]), np.array([0.1, 0.6, 0.25])
    boxed, fixed = DrawerCloseEnv(hand_init_range=(low, high)), DrawerCloseEnv()
    try:
        starts = hand_starts(boxed, list(range(6)))
        assert np.all(starts >= low - 0.01) and np.all(starts <= high + 0.01)
        assert np.ptp(starts[:, 0]) > 0.05 and np.ptp(starts[:, 2]) > 0.02
        assert np.allclose(hand_starts(boxed, [2]), starts[2])  # seeded: the same start again
        assert np.ptp(hand_starts(fixed, [0, 1, 2]), axis=0).max() < 1e-3
    finally:
        boxed.close()
        fixed.close()


@pytest.mark.slow
def test_carracing_expert_finishes_laps_above_the_kept_return() -> None:
    returns = [ret for ret, _ in run_expert("carracing", range(100, 102))]
    assert min(returns) >= get_task("carracing").min_return  # type: ignore[operator]


@pytest.mark.slow
def test_pixel_difo_separates_expert_frames_from_random_frames() -> None:
    """Fixed data: the shipped drawer transitions against uniform-noise frames."""
    torch.manual_seed(0)
    spec = get_task("drawer")
    frames = torch.as_tensor(np.load(ROOT / "datasets" / spec.dataset_id, allow_pickle=False)["obs"][0])
    s, s_next = frames[:-1], frames[1:]
    disc = DifoDiscriminator(DifoConfig(unet_channels=[4, 8], unet_layers_per_block=1, condition_crop=4),
                             ObsSpace(spec.obs_shape, 3), PixelNormalizer())
    optimizer = torch.optim.Adam(disc.parameters(), lr=1e-3)
    g = torch.Generator().manual_seed(0)

    def noise(n: int) -> torch.Tensor:
        return torch.randint(0, 256, (n, *spec.obs_shape), dtype=torch.uint8, generator=g)

    for _ in range(60):
        idx = torch.randint(0, len(s), (16,), generator=g)
        loss, _ = disc.loss(TransitionBatch(s[idx], s_next[idx]), TransitionBatch(noise(16), noise(16)))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    disc.eval()
    with torch.no_grad():
        expert_reward, noise_reward = disc.reward(s, s_next), disc.reward(noise(100), noise(100))
    assert (expert_reward > noise_reward.median()).float().mean() >= 0.95


@pytest.mark.parametrize("name", [n for n, m in METHODS.items() if m.discriminator_cls is not None])
def test_every_discriminator_scores_pixel_transitions(name: str) -> None:
    config = recipes.load(ROOT / "recipes" / "drawer" / f"{name}.yaml").method
    disc = METHODS[name].build(config, get_task("drawer").obs_space, PixelNormalizer())
    obs = torch.randint(0, 256, (4, 3, 64, 64), dtype=torch.uint8)
    loss, stats = disc.loss(TransitionBatch(obs, obs), TransitionBatch(obs.flip(0), obs.flip(0)))
    loss.backward()
    assert torch.isfinite(loss) and stats
    grads = [p.grad for p in disc.parameters() if p.requires_grad]
    assert grads and all(g is not None for g in grads)
    # the pixels reach the loss through every convolution (the condition encoder's included)
    convs = {n: m for n, m in disc.named_modules() if isinstance(m, torch.nn.Conv2d)}
    still = [n for n, m in convs.items() if m.weight.grad is None or not m.weight.grad.abs().sum() > 0]
    assert convs and not still, still
    disc.eval()
    with torch.no_grad():
        assert disc.reward(obs, obs).shape == (4,)


@pytest.mark.parametrize("recipe", ["drawer-difo", "drawer-gaifo",  # CarRacing's rounds take ~10 s each
                                    pytest.param("carracing-difo", marks=pytest.mark.slow),
                                    pytest.param("carracing-gaifo", marks=pytest.mark.slow)])
def test_one_training_round_on_a_pixel_task(recipe: str, tmp_path: Path) -> None:
    loaded = recipes.load(SMOKE / f"{recipe}.yaml")
    run, result = train(resolve(loaded, ROOT / "datasets"), 0, tmp_path, "pytest")
    assert run.meta()["status"] == "finished"
    rows = run.metrics()
    assert rows[-1]["env_steps"] == 64 and "disc/loss" in rows[-1]
    assert np.isfinite(rows[-1]["train/learned_reward_mean"])
    assert len(run.evals()) == 1 and np.isfinite(result.return_mean)
    assert run.checkpoint_file("last", "discriminator.pt").is_file()


def small_unet(cond_shape: tuple[int, int, int] | None, crop: int = 0) -> ConditionalUNet2D:
    return ConditionalUNet2D((1, 64, 64), cond_shape, (4, 8), 4, 1, 16, condition_crop=crop)


def test_2d_denoiser_refuses_a_missing_or_unexpected_condition() -> None:
    x, t, labels = torch.randn(2, 1, 64, 64), torch.tensor([0, 500]), torch.tensor([0, 1])
    cond = torch.randn(2, 3, 64, 64)
    conditional = small_unet((3, 64, 64), crop=4)
    assert conditional(x, t, labels, cond).shape == x.shape
    with pytest.raises(ValueError, match="built with a condition shape: pass cond"):
        conditional(x, t, labels, None)
    unconditional = small_unet(None)
    assert unconditional(x, t, labels, None).shape == x.shape
    with pytest.raises(ValueError, match="built without a condition shape: cond must be None"):
        unconditional(x, t, labels, cond)


def test_condition_crop_is_a_translation_of_each_image() -> None:
    """difo's crop is a random shift (a fixed-size window at a per-image offset, never resized),
    not the authors' RandomResizedCrop; centred when not random."""
    x = torch.arange(2 * 3 * 8 * 8, dtype=torch.float32).view(2, 3, 8, 8).repeat(16, 1, 1, 1)
    torch.manual_seed(0)
    out = random_crop(x, 2)
    assert out.shape == (32, 3, 6, 6)
    offsets = set()
    for image, crop in zip(x, out, strict=True):
        (found,) = [(dy, dx) for dy in range(3) for dx in range(3)
                    if torch.equal(crop, image[:, dy:dy + 6, dx:dx + 6])]
        offsets.add(found)
    assert len(offsets) > 1  # offsets are drawn per image
    torch.testing.assert_close(center_crop(x, 2), x[..., 1:7, 1:7])


def test_the_authors_crop_zooms_one_region_for_the_whole_batch() -> None:
    """``resized`` is the authors' RandomResizedCrop: every image of a batch gets the same region
    (a per-image draw would differ), regions vary in size (a zoom, not a shift: a ramp's crop
    spans a share of its range) and come back at (H − margin) × (W − margin)."""
    ramp = torch.linspace(0, 1, 64).repeat(64, 1)  # 0 at the left edge, 1 at the right
    x = torch.stack([ramp, ramp.T])[None].repeat(8, 1, 1, 1)
    torch.manual_seed(0)
    spans = []
    for _ in range(40):
        out = random_resized_crop(x, 10)
        assert out.shape == (8, 2, 54, 54)
        assert torch.equal(out, out[:1].expand_as(out))  # one region for all 8 images
        spans.append(float(out[0, 0].max() - out[0, 0].min()))
    assert min(spans) < 0.5 < max(spans)  # small regions zoomed in, large ones nearly whole

    net = ConditionalUNet2D((1, 64, 64), (2, 64, 64), (4, 8), 4, 1, 16, condition_crop=10,
                            crop_mode="resized").eval()
    whole = net._crop(x, random=False)  # at reward time: the whole frame, resized
    assert whole.shape == (8, 2, 54, 54) and float(whole[0, 0].max() - whole[0, 0].min()) > 0.95
    torch.testing.assert_close(net._crop(x, random=False), whole)


@pytest.mark.parametrize("time_scale_shift", ["default", "scale_shift"])
def test_the_embedding_reaches_the_first_level_only_as_a_scale_and_shift(time_scale_shift: str) -> None:
    """The authors' small net (4 channels in 4 GroupNorm groups at its first level) adds the
    time + label + state embedding before a GroupNorm that subtracts each channel's mean, which
    removes it: the first level's output is the same for both labels and any t. Applied as a
    scale and shift after the norm (``scale_shift``), it changes that output (issue 29)."""
    torch.manual_seed(0)
    net = ConditionalUNet2D((1, 64, 64), (2, 64, 64), (4, 8, 16), 4, 1, 16,
                            time_scale_shift=time_scale_shift).eval()
    block = net.unet.down_blocks[0].resnets[0]
    seen: list[torch.Tensor] = []
    block.register_forward_hook(lambda _m, _i, out: seen.append(out.detach()))
    x, cond = torch.randn(4, 1, 64, 64), torch.rand(4, 2, 64, 64) * 2 - 1
    with torch.no_grad():
        for label, t in ((0, 100), (1, 100), (0, 900)):
            net(x, torch.full((4,), t), torch.full((4,), label), cond)
    label_change = (seen[0] - seen[1]).abs().max().item()
    time_change = (seen[0] - seen[2]).abs().max().item()
    if time_scale_shift == "default":
        assert label_change < 1e-4 and time_change < 1e-4, (label_change, time_change)  # eps only
    else:
        assert label_change > 1e-2 and time_change > 1e-3, (label_change, time_change)
