"""Demonstrations: trajectories, the state-only view of them, and their files.

On disk a demo set is a Minari dataset (arrow format) with difo's own metadata under the
``difo`` key, or a plain ``.npz`` (``allow_pickle=False``) of per-trajectory observations.
Learning-from-observation methods only ever see :class:`ObsPairs`; actions stay in the
:class:`Trajectory` for BC and for checks.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

import numpy as np

from difo_cli.errors import DataError
from difo_cli.files import atomic_dir, atomic_save_npz

FORMAT_VERSION = 1
Flatten = Callable[[Any], np.ndarray]
ArrayT = TypeVar("ArrayT", bound=Any)  # a NumPy array or a torch tensor


@dataclass(frozen=True)
class ObsSpace:
    """What the networks see: vector states (D,), or stacked frames (n·C, H, W) with the
    newest frame's ``frame_channels`` channels last."""

    shape: tuple[int, ...]
    frame_channels: int = 0

    @property
    def is_pixels(self) -> bool:
        return len(self.shape) == 3

    @property
    def newest_frame_shape(self) -> tuple[int, ...]:
        """What DIFO denoises: the whole next state, or the newest frame of it."""
        return (self.frame_channels, *self.shape[1:]) if self.is_pixels else self.shape

    def newest_frame(self, x: ArrayT) -> ArrayT:
        return x[:, -self.frame_channels :] if self.is_pixels else x

    def joint_shape(self, n_inputs: int) -> tuple[int, ...]:
        """The shape of ``n_inputs`` observations concatenated along dim 1 (features or channels)."""
        return (n_inputs * self.shape[0], *self.shape[1:])


@dataclass(frozen=True)
class Trajectory:
    """One episode: ``obs`` has one more row than ``acts``/``rews``."""

    obs: np.ndarray
    acts: np.ndarray | None = None
    rews: np.ndarray | None = None
    terminal: bool = False
    success: bool | None = None

    def __post_init__(self) -> None:
        if self.obs.ndim < 2 or len(self.obs) < 2:
            raise DataError(f"a trajectory needs at least 2 observations, got shape {self.obs.shape}")
        n = len(self.obs) - 1
        for name in ("acts", "rews"):
            arr = getattr(self, name)
            if arr is not None and len(arr) != n:
                raise DataError(f"trajectory {name} has {len(arr)} rows for {n} transitions")

    def __len__(self) -> int:
        return len(self.obs) - 1


class ObsPairs(NamedTuple):
    """State-only transitions: ``obs`` (N, *S), ``next_obs`` (N, *S), ``dones`` (N,)."""

    obs: np.ndarray
    next_obs: np.ndarray
    dones: np.ndarray


@dataclass(frozen=True)
class DemoSet:
    trajectories: tuple[Trajectory, ...]
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.trajectories:
            raise DataError("a demo set needs at least one trajectory")
        shapes = {t.obs.shape[1:] for t in self.trajectories}
        if len(shapes) != 1:
            raise DataError(f"trajectories disagree on observation shape: {sorted(shapes)}")

    @property
    def obs_shape(self) -> tuple[int, ...]:
        return tuple(self.trajectories[0].obs.shape[1:])

    @property
    def has_actions(self) -> bool:
        return all(t.acts is not None for t in self.trajectories)

    @property
    def n_transitions(self) -> int:
        return sum(len(t) for t in self.trajectories)

    def obs_pairs(self) -> ObsPairs:
        """All (s, s') pairs; ``dones`` marks the last pair of a terminal trajectory."""
        obs = np.concatenate([t.obs[:-1] for t in self.trajectories])
        next_obs = np.concatenate([t.obs[1:] for t in self.trajectories])
        dones = np.concatenate(
            [np.eye(1, len(t), len(t) - 1, dtype=bool)[0] & t.terminal for t in self.trajectories]
        )
        return ObsPairs(obs, next_obs, dones)

    def take(self, n: int | None) -> DemoSet:
        if n is None:
            return self
        if n > len(self.trajectories):
            raise DataError(
                f"asked for {n} trajectories but the demo set has {len(self.trajectories)}; "
                f"lower demos.n_trajectories or collect more with `difo collect --episodes {n}`"
            )
        return replace(self, trajectories=self.trajectories[:n])

    def without_actions(self) -> DemoSet:
        return replace(self, trajectories=tuple(replace(t, acts=None) for t in self.trajectories))


# --------------------------------------------------------------------------- writing


def save_minari(
    demos: DemoSet, path: Path, dataset_id: str, observation_space: Any, action_space: Any,
    force: bool = False,
) -> None:
    """Write ``demos`` as a Minari arrow dataset at ``path`` (atomically)."""
    from minari import __version__ as minari_version
    from minari.data_collector.episode_buffer import EpisodeBuffer
    from minari.dataset.minari_storage import MinariStorage

    def write(tmp: Path) -> None:
        tmp.mkdir()
        storage = MinariStorage.new(
            (tmp / "data").resolve(),  # absolute: Minari 0.5.4 mis-joins relative paths
            observation_space=observation_space, action_space=action_space,
            data_format="arrow",
        )
        buffers = []
        for i, t in enumerate(demos.trajectories):
            n = len(t)
            acts = t.acts if t.acts is not None else np.zeros((n, *action_space.shape), np.float32)
            rews = t.rews if t.rews is not None else np.zeros(n)
            buffers.append(EpisodeBuffer(
                id=i, observations=list(t.obs), actions=list(acts), rewards=list(map(float, rews)),
                terminations=[False] * (n - 1) + [t.terminal],
                truncations=[False] * (n - 1) + [not t.terminal], infos={},
            ))
        storage.update_episodes(buffers)
        meta = dict(demos.metadata, format_version=FORMAT_VERSION,
                    episode_success=[t.success for t in demos.trajectories],
                    has_actions=demos.has_actions)
        storage.update_metadata({
            "dataset_id": dataset_id, "minari_version": minari_version,
            "algorithm_name": str(meta.get("expert", "unknown")),
            "description": f"difo expert demonstrations for task {meta.get('task')}",
            "difo": json.dumps(meta),
        })

    if path.exists() and not force:
        raise DataError(f"{path} already exists; pass --force to overwrite it")
    atomic_dir(path, write)


def save_npz(demos: DemoSet, path: Path, force: bool = False) -> None:
    """Write ``demos`` as an ``.npz`` of per-trajectory arrays plus a JSON metadata string."""
    if path.exists() and not force:
        raise DataError(f"{path} already exists; pass --force to overwrite it")
    arrays: dict[str, np.ndarray] = {}
    lengths = {len(t) for t in demos.trajectories}
    stack = len(lengths) == 1
    has_rews = all(t.rews is not None for t in demos.trajectories)
    if stack:
        arrays["obs"] = np.stack([t.obs for t in demos.trajectories])
        if demos.has_actions:
            arrays["acts"] = np.stack([t.acts for t in demos.trajectories])  # type: ignore[misc]
        if has_rews:
            arrays["rews"] = np.stack([t.rews for t in demos.trajectories])  # type: ignore[misc]
    else:
        for i, t in enumerate(demos.trajectories):
            arrays[f"obs_{i}"] = t.obs
            if t.acts is not None:
                arrays[f"acts_{i}"] = t.acts
            if t.rews is not None:
                arrays[f"rews_{i}"] = t.rews
    arrays["terminal"] = np.array([t.terminal for t in demos.trajectories])
    arrays["success"] = np.array([bool(t.success) for t in demos.trajectories])
    arrays["metadata"] = np.array(json.dumps(dict(demos.metadata, format_version=FORMAT_VERSION)))
    atomic_save_npz(path, arrays)


# --------------------------------------------------------------------------- reading


def resolve(ref: str, root: Path) -> Path:
    """A recipe's ``demos.dataset``: an existing path, else a Minari id under ``root``."""
    as_path = Path(ref)
    if as_path.exists():
        return as_path
    return root / ref


def load_demos(ref: str, root: Path, flatten: Flatten, hint: str) -> DemoSet:
    """Load a demo set and flatten its observations with the task's ``flatten``.

    ``hint`` is the command that creates the set, shown when it is missing.
    """
    path = resolve(ref, root)
    if path.suffix == ".npz" and path.is_file():
        return _load_npz(path, flatten)
    if (path / "data" / "metadata.json").is_file():
        return _load_minari(path, flatten)
    raise DataError(f"demo set '{ref}' not found (looked at {path}); create it with `{hint}`")


def _flat(flatten: Flatten, obs: Any, where: Path) -> np.ndarray:
    try:
        out = np.asarray(flatten(obs))
    except (KeyError, ValueError, TypeError) as err:
        raise DataError(f"{where}: observations do not fit the task ({err}); point "
                        "demos.dataset at demos recorded for this task") from None
    return out


def _load_npz(path: Path, flatten: Flatten) -> DemoSet:
    try:
        z = np.load(path, allow_pickle=False)
    except ValueError as err:
        raise DataError(f"{path}: not a plain .npz ({err}); save arrays without pickled objects") from None
    with z:
        keys = set(z.files)
        meta = json.loads(str(z["metadata"])) if "metadata" in keys else {}
        if "obs" in keys:
            obs_list: Sequence[np.ndarray] = list(z["obs"])
            acts_list = list(z["acts"]) if "acts" in keys else [None] * len(obs_list)
            rews_list = list(z["rews"]) if "rews" in keys else [None] * len(obs_list)
        else:
            idx = sorted(int(k[4:]) for k in keys if k.startswith("obs_"))
            if not idx:
                raise DataError(f"{path}: no 'obs' or 'obs_<i>' arrays; see README 'Demo files'")
            obs_list = [z[f"obs_{i}"] for i in idx]
            acts_list = [z[f"acts_{i}"] if f"acts_{i}" in keys else None for i in idx]
            rews_list = [z[f"rews_{i}"] if f"rews_{i}" in keys else None for i in idx]
        n = len(obs_list)
        terminal = z["terminal"] if "terminal" in keys else np.zeros(n, bool)
        success = z["success"] if "success" in keys else [None] * n
        trajs = tuple(
            Trajectory(obs=_flat(flatten, o, path), acts=a, rews=r, terminal=bool(terminal[i]),
                       success=None if success[i] is None else bool(success[i]))
            for i, (o, a, r) in enumerate(zip(obs_list, acts_list, rews_list, strict=True))
        )
    return DemoSet(trajs, meta)


def _load_minari(path: Path, flatten: Flatten) -> DemoSet:
    from minari import MinariDataset

    try:
        ds = MinariDataset(path / "data")
    except Exception as err:  # Minari raises several types for a damaged directory
        raise DataError(f"{path}: cannot read the Minari dataset ({err})") from None
    raw_meta = ds.storage.metadata.get("difo")
    meta = json.loads(raw_meta) if isinstance(raw_meta, str) else {}
    has_actions = meta.get("has_actions", True)
    ep_success = meta.get("episode_success")
    trajs = []
    for i, ep in enumerate(ds.iterate_episodes()):
        terminal = bool(np.asarray(ep.terminations)[-1])
        success = None if ep_success is None else ep_success[i]
        trajs.append(Trajectory(
            obs=_flat(flatten, ep.observations, path),
            acts=np.asarray(ep.actions, np.float32) if has_actions else None,
            rews=np.asarray(ep.rewards, np.float64), terminal=terminal, success=success,
        ))
    return DemoSet(tuple(trajs), meta)
