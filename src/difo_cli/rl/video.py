"""Evaluation videos: a policy's episodes rendered on a separate ``rgb_array`` env, as mp4."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np
from stable_baselines3.common.type_aliases import PolicyPredictor

from difo_cli.envs.registry import TaskSpec, make_env
from difo_cli.errors import RunError


def record_videos(agent: PolicyPredictor, spec: TaskSpec, out_dir: Path, prefix: str, n_episodes: int,
                  deterministic: bool, seed: int) -> list[Path]:
    """Write ``<prefix>-ep<i>.mp4`` for each episode (first frame after reset, one per step)."""
    probe = make_env(spec)
    modes = probe.metadata.get("render_modes", [])
    probe.close()
    if "rgb_array" not in modes:
        raise RunError(f"task '{spec.name}' has no rgb_array rendering, so --video cannot record it")
    env = make_env(spec, render_mode="rgb_array")
    fps = int(env.metadata.get("render_fps") or 30)
    paths = []
    try:
        for i in range(n_episodes):
            obs, _ = env.reset(seed=seed + i)
            frames = [_frame(env.render())]
            done = False
            while not done:
                action, _ = agent.predict(obs, deterministic=deterministic)
                obs, _, term, trunc, _ = env.step(action)
                frames.append(_frame(env.render()))
                done = term or trunc
            path = out_dir / f"{prefix}-ep{i}.mp4"
            _write_mp4(frames, path, fps)
            paths.append(path)
    finally:
        env.close()
    return paths


def _frame(frame: object) -> np.ndarray:
    assert isinstance(frame, np.ndarray) and frame.ndim == 3, "rgb_array renders H×W×3 frames"
    return frame


def _write_mp4(frames: list[np.ndarray], path: Path, fps: int) -> None:
    """Encode to a temporary file beside ``path``, then rename (never half a video)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".tmp-{os.getpid()}-{path.name}")
    height, width = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter.fourcc(*"mp4v"), fps, (width, height))
    try:
        for frame in frames:
            writer.write(cv2.cvtColor(np.ascontiguousarray(frame), cv2.COLOR_RGB2BGR))
    finally:
        writer.release()
    os.replace(tmp, path)
