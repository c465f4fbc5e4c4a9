"""Pixel networks: the Nature-DQN conv trunk and the conditional 2D U-Net denoiser.

The denoiser is diffusers' ``UNet2DModel`` built from a config (the paper used diffusers; no
weights are downloaded). Its class-embedding slot, in ``identity`` mode, takes any vector the
width of the time embedding and adds it to the time embedding, which every ResNet block
receives. difo puts label_table(c) + encoder(s) there, so the label and the state condition
every block, as in the authors' ``UNet2DConditionRewardNet`` (official notes §1.8), without
its unused cross-attention projection. The mid block has no attention (the authors' has none
either; at 16×16 it would only cost time). The model runs in channels-last memory format:
its convolutions have 4–16 channels, and oneDNN ran a training step 1.5× faster that way on
this CPU (5.3 s against 3.5 s for 256 rows, one thread).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


def nature_conv(in_channels: int) -> nn.Sequential:
    """Convs 32/64/64 with kernels 8/4/3 and strides 4/2/1, ReLU, flattened (official notes §3)."""
    return nn.Sequential(
        nn.Conv2d(in_channels, 32, 8, stride=4), nn.ReLU(),
        nn.Conv2d(32, 64, 4, stride=2), nn.ReLU(),
        nn.Conv2d(64, 64, 3, stride=1), nn.ReLU(), nn.Flatten(),
    )


class ConvEncoder(nn.Module):
    """(B, C, H, W) floats → (B, out_dim): the conv trunk, then one linear layer."""

    def __init__(self, in_shape: tuple[int, int, int], out_dim: int) -> None:
        super().__init__()
        self.conv = nature_conv(in_shape[0])
        with torch.no_grad():
            n_flat = self.conv(torch.zeros(1, *in_shape)).shape[1]
        self.linear = nn.Linear(n_flat, out_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.linear(self.conv(x))


def random_crop(x: torch.Tensor, margin: int) -> torch.Tensor:
    """Each image of (B, C, H, W) cropped to (H − margin, W − margin) at its own random offset."""
    b, c, h, w = x.shape
    dy = torch.randint(0, margin + 1, (b,), device=x.device)
    dx = torch.randint(0, margin + 1, (b,), device=x.device)
    rows = dy[:, None] + torch.arange(h - margin, device=x.device)
    cols = dx[:, None] + torch.arange(w - margin, device=x.device)
    batch = torch.arange(b, device=x.device)[:, None, None, None]
    channel = torch.arange(c, device=x.device)[None, :, None, None]
    return x[batch, channel, rows[:, None, :, None], cols[:, None, None, :]]


def random_resized_crop(x: torch.Tensor, margin: int, scale: tuple[float, float] = (0.08, 1.0),
                        ratio: tuple[float, float] = (3 / 4, 4 / 3)) -> torch.Tensor:
    """The authors' augmentation (official notes §1.8): one region for the whole batch, of a
    random share ``scale`` of the area and aspect ratio ``ratio`` (log-uniform), resized to
    (H − margin, W − margin); after 10 misses, the largest centred region within ``ratio``
    (torchvision's ``RandomResizedCrop`` rule)."""
    h, w = x.shape[-2:]
    for _ in range(10):
        area = h * w * float(torch.empty(1).uniform_(*scale))
        aspect = math.exp(float(torch.empty(1).uniform_(math.log(ratio[0]), math.log(ratio[1]))))
        ch, cw = round(math.sqrt(area / aspect)), round(math.sqrt(area * aspect))
        if 0 < ch <= h and 0 < cw <= w:
            top = int(torch.randint(0, h - ch + 1, (1,)))
            left = int(torch.randint(0, w - cw + 1, (1,)))
            break
    else:
        aspect = min(max(w / h, ratio[0]), ratio[1])
        ch, cw = (h, round(h * aspect)) if w / h > aspect else (round(w / aspect), w)
        top, left = (h - ch) // 2, (w - cw) // 2
    return resize(x[..., top : top + ch, left : left + cw], margin, (h, w))


def resize(x: torch.Tensor, margin: int, full: tuple[int, int]) -> torch.Tensor:
    """``x`` resized (bilinear, antialiased) to (H − margin, W − margin) of the ``full`` frame."""
    return F.interpolate(x, size=(full[0] - margin, full[1] - margin), mode="bilinear",
                         align_corners=False, antialias=True)


def center_crop(x: torch.Tensor, margin: int) -> torch.Tensor:
    top = margin // 2
    return x[..., top : top + x.shape[-2] - margin, top : top + x.shape[-1] - margin]


class ConditionalUNet2D(nn.Module):
    """Predicts the noise in ``x_t`` (B, C_x, H, W) given t (B,), label (B,) and, unless
    ``cond_shape`` is None, a condition image (B, C_s, H, W).

    ``time_scale_shift`` is how each ResNet block takes the embedding (diffusers'
    ``resnet_time_scale_shift``): ``default`` adds its projection to the features *before* the
    block's second GroupNorm, as the authors' net does; ``scale_shift`` applies it as a FiLM
    scale and shift *after* that norm. With the authors' small net the first level has 4 channels
    in 4 groups, so the norm subtracts each channel's mean and removes an added per-channel
    embedding entirely (and most of it at the 8- and 16-channel levels, 2 and 4 channels a
    group): at initialisation the output barely depends on t or the label (issue 29,
    ``docs/benchmarks.md``).

    ``condition_crop`` > 0 takes the condition to (H − ``condition_crop``) × (W −
    ``condition_crop``), randomly in training (and at reward time too with ``crop_at_reward``,
    as the authors do), so rewards stay deterministic by default. ``crop_mode`` is how:

    - ``translate`` (difo's default): a window of that size at a random offset per image, never
      rescaled (a random shift, as in DrQ, but cropping instead of padding), so the condition
      keeps its pixel scale; centred when not random.
    - ``resized``: the authors' (official notes §1.8), torchvision's ``RandomResizedCrop`` — a
      region of 8–100 % of the area, aspect 3/4–4/3, resized to that size (on a 64 × 64 frame a
      scale-0.08 region is an 18 × 18 patch blown up to 54 × 54), one region for the whole
      batch; the whole frame resized when not random.
    """

    def __init__(
        self, x_shape: tuple[int, int, int], cond_shape: tuple[int, int, int] | None,
        block_channels: tuple[int, ...], groups: int, layers_per_block: int, cond_dim: int,
        condition_crop: int = 0, crop_at_reward: bool = False, time_scale_shift: str = "default",
        crop_mode: str = "translate",
    ) -> None:
        super().__init__()
        from diffusers import UNet2DModel  # 3 s to import: only when a pixel model is built

        emb_dim = 4 * block_channels[0]  # diffusers' time-embedding width
        n = len(block_channels)
        self.unet = UNet2DModel(
            sample_size=x_shape[1], in_channels=x_shape[0], out_channels=x_shape[0],
            block_out_channels=block_channels, down_block_types=("DownBlock2D",) * n,
            up_block_types=("UpBlock2D",) * n, layers_per_block=layers_per_block,
            norm_num_groups=groups, class_embed_type="identity", add_attention=False,
            resnet_time_scale_shift=time_scale_shift,
        )
        self.label_table = nn.Embedding(2, emb_dim)
        if crop_mode not in ("translate", "resized"):
            raise ValueError(f"crop_mode must be translate or resized, not {crop_mode!r}")
        self.crop, self.crop_at_reward, self.crop_mode = condition_crop, crop_at_reward, crop_mode
        self.condition: nn.Module | None = None
        if cond_shape is not None:
            c, h, w = cond_shape
            self.condition = nn.Sequential(
                ConvEncoder((c, h - condition_crop, w - condition_crop), cond_dim), nn.ReLU(),
                nn.Linear(cond_dim, emb_dim), nn.LayerNorm(emb_dim),
            )
        self.to(memory_format=torch.channels_last)  # type: ignore[call-overload]

    def forward(
        self, x_t: torch.Tensor, t: torch.Tensor, labels: torch.Tensor, cond: torch.Tensor | None
    ) -> torch.Tensor:
        emb = self.label_table(labels)
        if (self.condition is None) != (cond is None):
            raise ValueError("this denoiser was built with a condition shape: pass cond"
                             if cond is None else
                             "this denoiser was built without a condition shape: cond must be None")
        if self.condition is not None and cond is not None:
            if self.crop:
                cond = self._crop(cond, random=self.training or self.crop_at_reward)
            emb = emb + self.condition(cond.contiguous(memory_format=torch.channels_last))
        x_t = x_t.contiguous(memory_format=torch.channels_last)
        return self.unet(x_t, t, class_labels=emb).sample  # type: ignore[operator]

    def _crop(self, cond: torch.Tensor, random: bool) -> torch.Tensor:
        if self.crop_mode == "resized":
            full = (cond.shape[-2], cond.shape[-1])
            return random_resized_crop(cond, self.crop) if random else resize(cond, self.crop, full)
        return random_crop(cond, self.crop) if random else center_crop(cond, self.crop)
