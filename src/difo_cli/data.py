"""Demonstrations: trajectories, the state-only view of them, and their files.

On disk a demo set is a Minari dataset (arrow format) with difo's own metadata under the
``difo`` key, or a plain ``.npz`` (``allow_pickle=False``) of per-trajectory observations.
Learning-from-observation methods only ever see :class:`ObsPairs`; actions stay in the
:class:`Trajectory` for BC and for checks.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

import numpy as np

from difo_cli.errors import DataError, clip, shorten
from difo_cli.runfiles.files import atomic_dir, atomic_save_npz

FORMAT_VERSION = 1
MAX_NPZ_BYTES = 16 * 2**30  # uncompressed: a compressed .npz bomb would otherwise fill memory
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
    env_spec_id: str | None = None  # a Minari dataset's env spec id, when it records one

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


def _serialisable(env_spec: Any) -> Any:
    """``env_spec`` if Minari can store it as JSON (and so rebuild the env from the dataset),
    else None."""
    if env_spec is None:
        return None
    try:
        env_spec.to_json()
    except (TypeError, ValueError):
        return None
    return env_spec


def save_minari(
    demos: DemoSet, path: Path, dataset_id: str, observation_space: Any, action_space: Any,
    force: bool = False, env_spec: Any = None,
) -> None:
    """Write ``demos`` as a Minari arrow dataset at ``path`` (atomically).

    The dataset records ``env_spec`` (the task env's, wrappers included, from the caller), so
    ``MinariDataset.recover_environment()`` rebuilds the task's env; a spec that does not
    serialise is left out.
    """
    from minari import __version__ as minari_version
    from minari.data_collector.episode_buffer import EpisodeBuffer
    from minari.dataset.minari_storage import MinariStorage

    spec = _serialisable(env_spec)

    def write(tmp: Path) -> None:
        tmp.mkdir()
        storage = MinariStorage.new(
            (tmp / "data").resolve(),  # absolute: Minari 0.5.4 mis-joins relative paths
            observation_space=observation_space, action_space=action_space, env_spec=spec,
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
    try:
        if as_path.exists():
            return as_path
        (root / ref).exists()
    except (OSError, ValueError) as err:
        raise DataError(f"demos.dataset {shorten(ref)}: not a usable path ({err}); give a Minari id "
                        "or the path of a demo file") from None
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
    raise DataError(f"demo set '{clip(ref, 200)}' not found (looked at {clip(str(path), 300)}); "
                    f"create it with `{hint}`")


def _flat(flatten: Flatten, obs: Any, where: Path) -> np.ndarray:
    try:
        out = np.asarray(flatten(obs))
    except (KeyError, ValueError, TypeError, IndexError, AttributeError) as err:
        raise DataError(f"{where}: observations do not fit the task ({clip(str(err), 200)}); point "
                        "demos.dataset at demos recorded for this task") from None
    return out


def _trajectory(where: Path, i: int, obs: np.ndarray, acts: Any, rews: Any, terminal: bool,
                success: bool | None) -> Trajectory:
    """One checked trajectory: numeric, finite observations (and actions), at least one
    transition; a DataError naming the file and the trajectory otherwise."""
    arrays = {"observations": obs, "actions": acts, "rewards": rews}
    for name, arr in arrays.items():
        if arr is None:
            continue
        arr = np.asarray(arr)
        if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == np.bool_):
            raise DataError(f"{where}: trajectory {i}: {name} are {arr.dtype}, not numbers; save "
                            "numeric arrays")
        if name != "rewards" and np.issubdtype(arr.dtype, np.inexact) and not np.isfinite(arr).all():
            bad = int(np.argwhere(~np.isfinite(arr))[0][0])
            raise DataError(f"{where}: trajectory {i}: {name} contain NaN or inf (first at row "
                            f"{bad}); drop or repair that trajectory")
    try:
        return Trajectory(obs=obs, acts=None if acts is None else np.asarray(acts),
                          rews=None if rews is None else np.asarray(rews), terminal=terminal,
                          success=success)
    except DataError as err:
        raise DataError(f"{where}: trajectory {i}: {err}; every trajectory needs at least one "
                        "transition (2 observations) and matching actions/rewards") from None


def _metadata_json(raw: Any, where: Path) -> dict[str, Any]:
    """The JSON metadata string of a demo set (a JSON object), or a DataError naming it."""
    try:
        meta = json.loads(str(raw))
    except (json.JSONDecodeError, RecursionError) as err:
        raise DataError(f"{where}: its metadata is not JSON ({clip(str(err), 120)}); store a JSON "
                        "object string, or drop the metadata") from None
    if not isinstance(meta, dict):
        raise DataError(f"{where}: its metadata is JSON {type(meta).__name__}, not an object; store "
                        "a JSON object string, or drop the metadata")
    return meta


def _load_npz(path: Path, flatten: Flatten) -> DemoSet:
    with open(path, "rb") as f:
        magic = f.read(4)
    if magic != b"PK\x03\x04" and magic != b"PK\x05\x06":  # a zip (an empty one: end record only)
        raise DataError(f"{path}: not an .npz (no zip header: the file is damaged or of another "
                        "format); save the demos with np.savez or `difo collect`")
    try:
        with zipfile.ZipFile(path) as zf:
            unpacked = sum(info.file_size for info in zf.infolist())
        if unpacked > MAX_NPZ_BYTES:
            raise DataError(f"{path}: unpacks to {unpacked / 2**30:.1f} GiB, more than the "
                            f"{MAX_NPZ_BYTES / 2**30:.0f} GiB a demo set may hold; is this the right file?")
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except DataError:
        raise
    except ValueError as err:
        if "pickle" in str(err):
            raise DataError(f"{path}: holds pickled (object) arrays, which difo never loads; save "
                            "numeric arrays with np.savez(..., allow_pickle=False)") from None
        raise DataError(f"{path}: not a readable .npz ({clip(str(err), 120)}); re-create it, e.g. "
                        "with `difo collect`") from None
    except Exception as err:  # BadZipFile, EOFError, zlib.error, OSError: damaged or not an npz
        raise DataError(f"{path}: not a readable .npz ({type(err).__name__}: {clip(str(err), 120)}); "
                        "the file is damaged or truncated; re-create it, e.g. with `difo collect`") from None
    if not isinstance(arrays, dict) or not arrays:  # np.load of a lone .npy returns an array
        raise DataError(f"{path}: not an .npz of named arrays; see README 'Demo files'")
    keys = set(arrays)
    meta = _metadata_json(arrays["metadata"], path) if "metadata" in keys else {}
    if "obs" in keys:
        stacked = arrays["obs"]
        if stacked.ndim < 3:
            raise DataError(f"{path}: 'obs' has shape {stacked.shape}; it must be (N, T+1, *state): "
                            "N trajectories of T+1 observations")
        obs_list: Sequence[np.ndarray] = list(stacked)
        acts_list = list(arrays["acts"]) if "acts" in keys else [None] * len(obs_list)
        rews_list = list(arrays["rews"]) if "rews" in keys else [None] * len(obs_list)
    else:
        try:
            idx = sorted(int(k[4:]) for k in keys if k.startswith("obs_"))
        except ValueError:
            raise DataError(f"{path}: array names must be obs_<i> with an integer i; see README "
                            "'Demo files'") from None
        if not idx:
            raise DataError(f"{path}: no 'obs' or 'obs_<i>' arrays; see README 'Demo files'")
        obs_list = [arrays[f"obs_{i}"] for i in idx]
        acts_list = [arrays.get(f"acts_{i}") for i in idx]
        rews_list = [arrays.get(f"rews_{i}") for i in idx]
    n = len(obs_list)
    for name, lst in (("acts", acts_list), ("rews", rews_list)):
        if len(lst) != n:
            raise DataError(f"{path}: '{name}' has {len(lst)} trajectories, 'obs' has {n}; save one "
                            "row per trajectory")
    flags = {}
    for name in ("terminal", "success"):
        if name in keys:
            arr = arrays[name].reshape(-1)
            if len(arr) != n or not (arr.dtype == np.bool_ or np.issubdtype(arr.dtype, np.number)):
                raise DataError(f"{path}: '{name}' must be {n} booleans, one per trajectory "
                                f"(got {arr.dtype} {arrays[name].shape})")
            flags[name] = [bool(v) for v in arr]
    terminal = flags.get("terminal", [False] * n)
    success: list[bool | None] = list(flags["success"]) if "success" in flags else [None] * n
    trajs = tuple(
        _trajectory(path, i, _flat(flatten, o, path), a, r, terminal[i], success[i])
        for i, (o, a, r) in enumerate(zip(obs_list, acts_list, rews_list, strict=True))
    )
    return _demo_set(path, trajs, meta)


def _demo_set(where: Path, trajs: tuple[Trajectory, ...], meta: dict[str, Any],
              env_spec_id: str | None = None) -> DemoSet:
    try:
        return DemoSet(trajs, meta, env_spec_id)
    except DataError as err:
        raise DataError(f"{where}: {err}; see README 'Demo files'") from None


def _load_minari(path: Path, flatten: Flatten) -> DemoSet:
    from minari import MinariDataset

    try:
        ds = MinariDataset(path / "data")
        raw_meta = ds.storage.metadata.get("difo")
        raw_spec = ds.storage.metadata.get("env_spec")
    except Exception as err:  # Minari raises several types for a damaged directory
        raise DataError(f"{path}: cannot read the Minari dataset ({clip(str(err), 160)})") from None
    meta = _metadata_json(raw_meta, path) if isinstance(raw_meta, str) else {}
    env_spec_id = None
    if isinstance(raw_spec, str):
        try:
            spec = json.loads(raw_spec)
            env_spec_id = str(spec["id"]) if isinstance(spec, dict) and spec.get("id") else None
        except json.JSONDecodeError:
            raise DataError(f"{path}: the Minari metadata's env_spec is not JSON; re-create the "
                            "dataset") from None
    has_actions = meta.get("has_actions", True)
    ep_success = meta.get("episode_success")
    trajs: list[Trajectory] = []
    try:
        for i, ep in enumerate(ds.iterate_episodes()):
            terminations = np.asarray(ep.terminations).reshape(-1)
            terminal = bool(terminations[-1]) if len(terminations) else False
            success = (None if not isinstance(ep_success, list) or i >= len(ep_success)
                       else None if ep_success[i] is None else bool(ep_success[i]))
            trajs.append(_trajectory(
                path, i, _flat(flatten, ep.observations, path),
                np.asarray(ep.actions, np.float32) if has_actions else None,
                np.asarray(ep.rewards, np.float64), terminal, success))
    except DataError:
        raise
    except Exception as err:  # ArrowInvalid on a truncated file, OSError, KeyError, ...
        raise DataError(f"{path}: cannot read its episodes (after {len(trajs)}: {type(err).__name__}: "
                        f"{clip(str(err), 200)}); the dataset is damaged or truncated; re-create "
                        "it with `difo collect` or restore it") from None
    return _demo_set(path, tuple(trajs), meta, env_spec_id)
