"""Hostile input, class by class (issue 13): every bad input gets exit code 2 and one line that
names the culprit, never a traceback, and leaves the runs and datasets roots byte-identical.

Nothing here trains: every refusal happens before a run directory exists, so each case takes
milliseconds (the demo sets are small synthetic ones written by the fixtures)."""

from __future__ import annotations

import hashlib
import json
import pickle
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml
from conftest import ROOT, SMOKE
from typer.testing import CliRunner

from difo_cli import data, recipes
from difo_cli.cli import app
from difo_cli.data import DemoSet, Trajectory
from difo_cli.errors import DataError, RecipeError

SINE = SMOKE / "sine-difo.yaml"
POINTMAZE = SMOKE / "pointmaze-difo.yaml"
runner = CliRunner()


# --------------------------------------------------------------------------- helpers


def snapshot(*roots: Path) -> dict[str, str]:
    """Every path under ``roots`` with a hash of its bytes (folders too): two equal snapshots
    mean nothing was written, renamed or left behind."""
    out = {}
    for root in roots:
        if not root.exists():
            continue
        for p in sorted(root.rglob("*")):
            out[str(p)] = "dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def invoke(*args: str) -> tuple[int, str]:
    result = runner.invoke(app, list(args))
    return result.exit_code, result.output


def assert_refused(args: list[str], culprit: str, roots: tuple[Path, ...], code: int = 2) -> str:
    """Run the CLI; exit ``code``, one line naming ``culprit``, no traceback, no write."""
    before = snapshot(*roots)
    exit_code, out = invoke(*args)
    flat = " ".join(out.split())
    assert exit_code == code, out
    assert "Traceback" not in out and 'File "' not in out, out
    assert culprit in flat, out
    lines = [ln for ln in out.splitlines() if ln.strip()]
    assert len(lines) <= 4, out  # one line; a terminal may wrap it
    assert len(out) < 1500, out[:2000]  # bounded, whatever the input
    assert snapshot(*roots) == before
    return flat


def sine_traj(rng: np.random.Generator, n: int = 20) -> Trajectory:
    s = rng.uniform(0, 1, (n, 1)).astype(np.float32)
    return Trajectory(obs=np.concatenate([s[:1], s]), acts=np.zeros((n, 1), np.float32))


@pytest.fixture(scope="module")
def roots(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, Path]]:
    """A datasets root with a small Sine set (difo/sine/expert.npz) and a runs root."""
    base = tmp_path_factory.mktemp("bad")
    datasets, runs = base / "datasets", base / "runs"
    rng = np.random.default_rng(0)
    demos = DemoSet(tuple(sine_traj(rng) for _ in range(4)), {"task": "sine", "env_id": "difo/Sine-v0"})
    data.save_npz(demos, datasets / "difo" / "sine" / "expert.npz")
    runs.mkdir()
    yield datasets, runs


def train_args(roots: tuple[Path, Path], recipe: Path = SINE, *sets: str) -> list[str]:
    datasets, runs = roots
    out = ["train", str(recipe), "--datasets", str(datasets), "--runs", str(runs)]
    for s in sets:
        out += ["--set", s]
    return out


# --------------------------------------------------------------------------- demo files


def _npz(path: Path, **arrays: Any) -> Path:
    np.savez(path, **arrays)
    return path


def _sine_obs(n: int = 3, t: int = 5) -> np.ndarray:
    return np.random.default_rng(1).uniform(0, 1, (n, t + 1, 1)).astype(np.float32)


def _truncated_npz(tmp: Path) -> Path:
    good = _npz(tmp / "good.npz", obs=_sine_obs())
    (tmp / "truncated.npz").write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    return tmp / "truncated.npz"


def _object_npz(tmp: Path) -> Path:
    ragged = np.empty(2, dtype=object)
    ragged[0], ragged[1] = np.zeros((3, 1)), np.zeros((4, 1))
    np.savez(tmp / "objects.npz", obs=ragged, allow_pickle=True)
    return tmp / "objects.npz"


NPZ_CASES = {
    "truncated": (_truncated_npz, "not a readable .npz"),
    "object arrays": (_object_npz, "pickled (object) arrays"),
    "metadata not JSON": (lambda t: _npz(t / "m.npz", obs=_sine_obs(), metadata=np.array("{task: sine")),
                          "its metadata is not JSON"),
    "metadata not an object": (lambda t: _npz(t / "m2.npz", obs=_sine_obs(), metadata=np.array("[1, 2]")),
                               "not an object"),
    "NaN observations": (lambda t: _npz(t / "nan.npz", obs=np.where(_sine_obs() > 0.5, np.nan, 0.0)),
                         "trajectory 0: observations contain NaN or inf"),
    "inf in obs_<i>": (lambda t: _npz(t / "inf.npz", obs_0=np.array([[0.1], [np.inf], [0.2]])),
                       "observations contain NaN or inf"),
    "one observation": (lambda t: _npz(t / "one.npz", obs=_sine_obs(t=0)),
                        "trajectory 0: a trajectory needs at least 2 observations"),
    "flat obs": (lambda t: _npz(t / "flat.npz", obs=np.zeros(10)), "'obs' has shape (10,)"),
    "strings": (lambda t: _npz(t / "str.npz", obs_0=np.array([["a"], ["b"]])),
                "observations do not fit the task"),
    "no obs": (lambda t: _npz(t / "none.npz", x=np.zeros(3)), "no 'obs' or 'obs_<i>' arrays"),
    "bad index": (lambda t: _npz(t / "idx.npz", obs_x=np.zeros((3, 1))), "obs_<i> with an integer"),
    "acts mismatch": (lambda t: _npz(t / "acts.npz", obs=_sine_obs(), acts=np.zeros((2, 5, 1))),
                      "'acts' has 2 trajectories, 'obs' has 3"),
    "terminal mismatch": (lambda t: _npz(t / "term.npz", obs=_sine_obs(), terminal=np.zeros(7, bool)),
                          "'terminal' must be 3 booleans"),
    "wrong width": (lambda t: _npz(t / "w.npz", obs=np.zeros((2, 4, 3))), "features, task 'sine' expects 1"),
    "empty": (lambda t: _npz(t / "e.npz", obs=np.zeros((0, 4, 1))), "at least one trajectory"),
    "not a zip": (lambda t: _write(t / "x.npz", b"hello, not numpy"), "not an .npz (no zip header"),
}


@pytest.mark.parametrize("case", list(NPZ_CASES), ids=list(NPZ_CASES))
def test_bad_npz_demos_are_refused_before_a_run_exists(case: str, roots: tuple[Path, Path],
                                                       tmp_path: Path) -> None:
    make, message = NPZ_CASES[case]
    path = make(tmp_path)
    flat = assert_refused(train_args(roots, SINE, f"demos.dataset={path}"), message, (*roots, tmp_path))
    assert str(path) in flat


def _small_minari(path: Path, meta: dict[str, Any] | None, n_eps: int = 3) -> Path:
    rng = np.random.default_rng(2)
    trajs = tuple(Trajectory(obs=rng.normal(size=(11, 8)).astype(np.float32),
                             acts=rng.uniform(-1, 1, (10, 2)).astype(np.float32)) for _ in range(n_eps))
    data.save_minari(DemoSet(trajs, meta or {}), path, "test/pointmaze/x-v0",
                     gym.spaces.Box(-np.inf, np.inf, (8,)), gym.spaces.Box(-1, 1, (2,)))
    return path


def test_truncated_minari_episode_is_refused(roots: tuple[Path, Path], tmp_path: Path) -> None:
    ds = _small_minari(tmp_path / "mini", {"task": "pointmaze", "env_id": "PointMaze_MediumDense-v3"})
    (arrow,) = (ds / "data" / "1").glob("*.arrow")
    arrow.write_bytes(arrow.read_bytes()[:100])
    assert_refused(train_args(roots, POINTMAZE, f"demos.dataset={ds}"),
                   "cannot read its episodes", (*roots, tmp_path))


def test_minari_metadata_not_json_is_refused(roots: tuple[Path, Path], tmp_path: Path) -> None:
    ds = _small_minari(tmp_path / "mini", None)
    meta_path = ds / "data" / "metadata.json"
    meta = json.loads(meta_path.read_text())
    meta["difo"] = "{not json"
    meta_path.write_text(json.dumps(meta))
    assert_refused(train_args(roots, POINTMAZE, f"demos.dataset={ds}"), "its metadata is not JSON",
                   (*roots, tmp_path))


# --------------------------------------------------------------------------- demos of another task


def test_demos_of_another_task_with_the_same_width_are_refused(roots: tuple[Path, Path]) -> None:
    """The shipped pointmaze-umaze demos (8-d, like pointmaze's) for the pointmaze task."""
    umaze = ROOT / "datasets" / "difo" / "pointmaze-umaze" / "expert-v0"
    flat = assert_refused(train_args(roots, POINTMAZE, f"demos.dataset={umaze}"),
                          "its metadata names task 'pointmaze-umaze'", roots)
    assert "demos.allow_other_task: true" in flat


def test_npz_of_another_env_is_refused_and_allowed_when_asked(roots: tuple[Path, Path],
                                                              tmp_path: Path) -> None:
    from difo_cli.workflows.inputs import load_task_demos

    meta = np.array(json.dumps({"env_id": "Other-v0"}))
    path = _npz(tmp_path / "other.npz", obs=_sine_obs(), metadata=meta)
    assert_refused(train_args(roots, SINE, f"demos.dataset={path}"), "its metadata names env 'Other-v0'",
                   (*roots, tmp_path))
    recipe = recipes.load(SINE, [f"demos.dataset={path}", "demos.allow_other_task=true"])
    _, demos = load_task_demos(recipe, roots[0])
    assert len(demos.trajectories) == 3


@pytest.mark.parametrize(("spec_id", "accepted"), [
    ("PointMaze_Medium-v3", True),  # D4RL/pointmaze/medium-v2: same maze, sparse reward: loads
    ("PointMaze_MediumDense-v3", True),
    ("PointMaze_UMaze-v3", False),  # D4RL/pointmaze/umaze-v2: another maze
    ("AntMaze_Medium-v4", False),
])
def test_minari_env_spec_of_the_same_family_loads(spec_id: str, accepted: bool,
                                                  roots: tuple[Path, Path], tmp_path: Path) -> None:
    from difo_cli.workflows.inputs import load_task_demos

    ds = _small_minari(tmp_path / "d4rl", None)  # external: no difo metadata
    meta_path = ds / "data" / "metadata.json"
    meta = json.loads(meta_path.read_text())
    meta["env_spec"] = gym.envs.registration.EnvSpec(spec_id, entry_point="x:y").to_json()
    meta_path.write_text(json.dumps(meta))
    recipe = recipes.load(POINTMAZE, [f"demos.dataset={ds}"])
    if accepted:
        _, demos = load_task_demos(recipe, roots[0])
        assert demos.env_spec_id == spec_id
    else:
        with pytest.raises(DataError, match=f"Minari env spec is '{spec_id}'"):
            load_task_demos(recipe, roots[0])
        allowed = recipes.load(POINTMAZE, [f"demos.dataset={ds}", "demos.allow_other_task=true"])
        load_task_demos(allowed, roots[0])


# --------------------------------------------------------------------------- numeric options

RUN = "{run}"
NUMERIC = [
    (["train", str(SINE), "--seeds", "0"], "--seeds 0: give at least 1"),
    (["train", str(SINE), "--seeds", "-1"], "--seeds -1: give at least 1"),
    (["train", str(SINE), "--seed", "-1"], "--seed -1: give 0 to"),
    (["train", str(SINE), "--seed", str(2**40)], f"--seed {2**40}: give 0 to"),
    (["train", str(SINE), "--seeds", "2", "--start-seed", "-3"], "--start-seed -3"),
    (["train", str(SINE), "--jobs", "0"], "--jobs 0: give at least 1"),
    (["train", str(SINE), "--set", "seeds=[-1]"], "key 'seeds.0'"),
    (["collect", "sine", "--episodes", "0"], "--episodes 0: give at least 1"),
    (["collect", "sine", "--seed", "-5"], "--seed -5"),
    (["collect", "s" * 100_000], "not a task name"),
    (["train", str(SINE), "--set", "x" * 100_000], "expected key=value"),
    (["eval", RUN, "--episodes", "0"], "--episodes 0: give at least 1"),
    (["eval", RUN, "--video", "--video-episodes", "0"], "--video-episodes 0"),
    (["eval", RUN, "--checkpoint", "../../etc"], "--checkpoint '../../etc': choose"),
    (["generate", RUN, "--denoising-steps", "0"], "--denoising-steps 0: give at least 1"),
    (["generate", RUN, "--trajectories", "0"], "--trajectories 0"),
    (["generate", RUN, "--length", "-2"], "--length -2"),
    (["plot-reward", RUN, "--grid", "0"], "--grid 0: give at least 2"),
    (["plot-reward", RUN, "--samples", "0"], "--samples 0: give at least 1"),
    (["reward-stability", RUN, "--samples", "0"], "--samples 0: give at least 1"),
    (["reward-stability", RUN, "--transitions", "0"], "--transitions 0: give at least 1"),
    (["reward-stability", RUN, "--repeats", "1"], "--repeats 1: give at least 2"),
    (["reward-stability", RUN, "--checkpoint", "at-x"], "--checkpoint 'at-x'"),
    (["sweep", str(ROOT / "recipes" / "sweeps" / "loss-ratio.yaml"), "--jobs", "0", "--dry-run"],
     "--jobs 0: give at least 1"),
    (["plot", RUN, "--metric", "x" * 5000], "--metric 'xxxx"),
    (["train", str(SINE), "--start-seed", "3"], "--start-seed S goes with --seeds N"),
    (["train", "--resume", RUN, "--seeds", "2"], "give no RECIPE, --seed(s)"),
    (["eval", RUN, "--video-episodes", "3"], "--video-episodes N goes with --video"),
    (["train", str(SINE), "--address", "x:1"], "--address is the Ray cluster's"),
    (["plot", RUN, "--out", "{runs}"], "is a folder"),
]


@pytest.fixture
def fake_run(roots: tuple[Path, Path]) -> Path:
    """A run directory with the smoke Sine recipe, a finished meta.json and no checkpoints."""
    run = roots[1] / "smoke-sine-difo" / "sine__difo__s0__20260101-000000"
    if not run.exists():
        run.mkdir(parents=True)
        recipe = recipes.load(SINE).model_copy(update={"seeds": [0]})
        (run / "recipe.yaml").write_text(recipes.dump(recipe))
        (run / "meta.json").write_text(json.dumps({"seed": 0, "status": "finished", "command": "x"}))
    return run


@pytest.mark.parametrize(("args", "message"), NUMERIC, ids=[" ".join(a[:1] + a[2:])[:40] for a, _ in NUMERIC])
def test_numeric_options_are_range_checked_first(args: list[str], message: str, roots: tuple[Path, Path],
                                                 fake_run: Path) -> None:
    datasets, runs = roots
    args = [a.replace(RUN, str(fake_run)).replace("{runs}", str(runs)) for a in args]
    if args[0] in ("train", "sweep"):
        args += ["--datasets", str(datasets), "--runs", str(runs)]
    if args[0] == "collect":
        args += ["--datasets", str(datasets)]
    assert_refused(args, message, roots)


def test_npz_that_unpacks_to_too_much(roots: tuple[Path, Path], tmp_path: Path,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(data, "MAX_NPZ_BYTES", 1000)
    path = tmp_path / "big.npz"
    np.savez_compressed(path, obs=np.zeros((2, 100, 1)))
    assert_refused(train_args(roots, SINE, f"demos.dataset={path}"), "unpacks to", (*roots, tmp_path))


@pytest.mark.parametrize(("extra", "message"), [
    (["--seeds", "two"], "Invalid value for '--seeds'"),
    (["--bogus"], "No such option: --bogus"),
    (["--set"], "Option '--set' requires an argument"),
])
def test_usage_errors_are_one_line_too(extra: list[str], message: str, roots: tuple[Path, Path]) -> None:
    flat = assert_refused([*train_args(roots), *extra], message, roots)
    assert len(flat.splitlines()) == 1


def test_exits_pass_through_the_error_boundary() -> None:
    """A command's own exit code (1: some seeds failed) is not taken for an internal error."""
    import typer

    from difo_cli.cli.boundary import user_errors

    with pytest.raises(typer.Exit) as raised, user_errors():
        raise typer.Exit(1)
    assert raised.value.exit_code == 1


# --------------------------------------------------------------------------- recipe files


def _write(path: Path, text: str | bytes) -> Path:
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


BOMB = "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"{n}: &{n} [{', '.join([f'*{p}'] * 9)}]\n" for p, n in zip("abcdefgh", "bcdefghi", strict=True))


def _valid_recipe_text() -> str:
    return SINE.read_text()


RECIPE_CASES = {
    "not UTF-8": (lambda: "name: caf\xe9\n".encode("latin-1"), "not UTF-8 text"),
    "binary": (lambda: bytes(range(256)), "not UTF-8 text"),
    "duplicate key": (lambda: _valid_recipe_text() + "log_every: 5\n", "duplicate key 'log_every'"),
    "duplicate nested key": (lambda: _valid_recipe_text().replace("emb_dim: 16", "emb_dim: 16, emb_dim: 8"),
                             "duplicate key 'emb_dim'"),
    "alias bomb": (lambda: BOMB, "alias bomb"),
    "recursive alias": (lambda: "a: &a [*a]\n", "an alias refers to a node that contains it"),
    "python tag": (lambda: "a: !!python/object/apply:os.system [touch pwned]\n", "not valid YAML"),
    "deep nesting": (lambda: "[" * 20000, "nested too deeply"),
    "huge value echoed": (lambda: _valid_recipe_text() + f"log_every: '{'x' * 200_000}'\n".replace(
        "log_every", "torch_threads"), "key 'torch_threads'"),
    "too large": (lambda: "# " + "x" * 2_000_000, "too large for a recipe"),
    "a list": (lambda: "- 1\n- 2\n", "a recipe must be a YAML mapping"),
}


@pytest.mark.parametrize("case", list(RECIPE_CASES), ids=list(RECIPE_CASES))
def test_bad_recipe_files(case: str, roots: tuple[Path, Path], tmp_path: Path) -> None:
    make, message = RECIPE_CASES[case]
    path = _write(tmp_path / "r.yaml", make())
    started = time.monotonic()
    flat = assert_refused(train_args(roots, path), message, (*roots, tmp_path))
    assert time.monotonic() - started < 10
    assert str(path) in flat
    assert not (tmp_path / "pwned").exists()


def test_merge_keys_still_work_and_yaml_anchors_are_fine(tmp_path: Path) -> None:
    text = _valid_recipe_text().replace("rl: {algo: sac,", "rl: &rl {algo: sac,")
    recipe = recipes.load(_write(tmp_path / "r.yaml", text))
    assert recipe.rl.algo == "sac"
    merged = recipes.parse_yaml("base: &b {x: 1, y: 2}\nc: {<<: *b, x: 3}\n", "t")
    assert merged["c"] == {"x": 3, "y": 2}


@pytest.mark.parametrize(("override", "message"), [
    ("rl.net_arch=[1", "--set 'rl.net_arch=[1': line 1: not valid YAML"),
    ("method.units={a: 1, a: 2}", "duplicate key 'a'"),
    ("name=" + "n" * 100_000, "key 'name'"),
    ("task=" + "t" * 100_000, "key 'task'"),
    ("demos.dataset=" + "d" * 5000, "key 'demos.dataset'"),
    ('demos.dataset="a\\0b"', "key 'demos.dataset'"),
    ("demos.dataset=" + "d/" * 1000 + "x" * 300, "not found"),
])
def test_bad_override_values(override: str, message: str, roots: tuple[Path, Path]) -> None:
    assert_refused(train_args(roots, SINE, override), message, roots)


def test_duplicate_keys_in_a_sweep_spec(roots: tuple[Path, Path], tmp_path: Path) -> None:
    spec = _write(tmp_path / "s.yaml",
                  f"format_version: 1\nname: s\nrecipes: [{SINE}]\nseeds: [0]\nseeds: [1]\n")
    assert_refused(["sweep", str(spec), "--dry-run", "--runs", str(roots[1])], "duplicate key 'seeds'",
                   (*roots, tmp_path))


def test_sweep_and_parallel_seeds_check_demos_before_any_worker(roots: tuple[Path, Path],
                                                                 tmp_path: Path) -> None:
    bad = _npz(tmp_path / "nan.npz", obs=np.full((2, 3, 1), np.nan))
    spec = _write(tmp_path / "s.yaml", f"format_version: 1\nname: s\nrecipes: [{SINE}]\n"
                                       f"grid: {{demos.dataset: ['{bad}']}}\nseeds: [0, 1]\n")
    datasets, runs = roots
    assert_refused(["sweep", str(spec), "--jobs", "2", "--runs", str(runs), "--datasets", str(datasets)],
                   "observations contain NaN", (*roots, tmp_path))
    assert_refused([*train_args(roots, SINE, f"demos.dataset={bad}"), "--seeds", "2", "--jobs", "2"],
                   "observations contain NaN", (*roots, tmp_path))


def hostile_bytes(rng: np.random.Generator, valid: bytes, kind: int, noise_len: int) -> bytes:
    """Kind 0: random bytes; 1: ``valid`` with a few bytes flipped; 2: ``valid`` cut short."""
    if kind == 0:
        return rng.integers(0, 256, rng.integers(0, noise_len)).astype(np.uint8).tobytes()
    if kind == 1:
        arr = np.frombuffer(valid, np.uint8).copy()
        idx = rng.integers(0, len(arr), rng.integers(1, 8))
        arr[idx] = rng.integers(0, 256, len(idx))
        return arr.tobytes()
    return valid[: rng.integers(0, len(valid))]


def test_random_bytes_as_a_recipe(roots: tuple[Path, Path], tmp_path: Path) -> None:
    """Property: random bytes, and a real recipe with random bytes flipped or cut, always give
    exit 2 and one line (``budget.env_steps=0`` keeps any survivor from training)."""
    rng = np.random.default_rng(13)
    valid = SINE.read_bytes()
    before = snapshot(*roots)
    for i in range(60):
        blob = hostile_bytes(rng, valid, i % 3, 400)
        path = _write(tmp_path / f"r{i}.yaml", blob)
        code, out = invoke(*train_args(roots, path, "budget.env_steps=0"))
        assert code == 2, (blob, out)
        assert "Traceback" not in out and "internal error" not in out, (blob, out)
        assert out.startswith("error:") and len(out) < 1500, (blob, out)
    assert snapshot(*roots) == before


def test_random_bytes_as_an_npz(roots: tuple[Path, Path], tmp_path: Path) -> None:
    """Property: random bytes, and a real .npz cut or with bytes flipped, always give exit 2
    and one line (``demos.n_trajectories=99`` refuses any file that still loads)."""
    rng = np.random.default_rng(31)
    good = _npz(tmp_path / "good.npz", obs=_sine_obs(), terminal=np.zeros(3, bool),
                metadata=np.array(json.dumps({"task": "sine"}))).read_bytes()
    compressed = tmp_path / "c.npz"
    np.savez_compressed(compressed, obs=_sine_obs())
    sources = [good, compressed.read_bytes()]
    before = snapshot(*roots)
    for i in range(60):
        kind = i % 3
        blob = hostile_bytes(rng, sources[i % 2], kind, 600)
        if kind == 0 and i % 2:
            blob = b"PK\x03\x04" + blob  # looks like a zip
        path = _write(tmp_path / f"d{i}.npz", blob)
        code, out = invoke(*train_args(roots, SINE, f"demos.dataset={path}", "demos.n_trajectories=99"))
        assert code == 2, (i, out)
        assert "Traceback" not in out and "internal error" not in out, (i, out)
        assert out.startswith("error:") and len(out) < 1500, (i, out)
    assert snapshot(*roots) == before


# --------------------------------------------------------------------------- run directories


class _Payload:
    def __reduce__(self) -> tuple[Any, ...]:
        return (Path.touch, (Path(self.target),))  # type: ignore[attr-defined]

    target = ""


def _run_dir(runs: Path, name: str, status: str = "finished") -> Path:
    run = runs / "smoke-sine-difo" / name
    run.mkdir(parents=True)
    recipe = recipes.load(SINE).model_copy(update={"seeds": [0]})
    (run / "recipe.yaml").write_text(recipes.dump(recipe))
    (run / "meta.json").write_text(json.dumps({"seed": 0, "status": status, "command": "difo train x",
                                               "started": "2026"}))
    return run


def test_runs_lists_a_damaged_run_and_goes_on(tmp_path: Path) -> None:
    good = _run_dir(tmp_path, "sine__difo__s0__20260101-000001")
    bad = _run_dir(tmp_path, "sine__difo__s0__20260101-000002")
    (bad / "meta.json").write_text('{"seed": 0, "status": "runn')
    worse = _run_dir(tmp_path, "sine__difo__s0__20260101-000003")
    (worse / "metrics.jsonl").write_text('{"env_steps": 1}\nnot json\n')
    before = snapshot(tmp_path)
    code, out = invoke("runs", str(tmp_path))
    flat = " ".join(out.split())
    assert code == 0, out
    assert "Traceback" not in out
    assert good.name in out and "finished" in out
    assert out.count("damaged") >= 4  # two rows, two explanations
    assert f"{bad / 'meta.json'}: damaged" in flat and f"{worse / 'metrics.jsonl'}: damaged" in flat
    assert snapshot(tmp_path) == before


def test_resume_of_a_run_with_a_damaged_meta(roots: tuple[Path, Path], tmp_path: Path) -> None:
    run = _run_dir(tmp_path, "sine__difo__s0__20260101-000004", status="failed")
    (run / "meta.json").write_bytes(b"\x00\x01garbage")
    assert_refused(["train", "--resume", str(run), "--datasets", str(roots[0])],
                   f"{run / 'meta.json'}: damaged", (tmp_path, *roots))


def test_resume_with_a_damaged_resume_point_writes_nothing(roots: tuple[Path, Path], tmp_path: Path) -> None:
    run = _run_dir(tmp_path, "sine__difo__s0__20260101-000005", status="failed")
    resume = run / "checkpoints" / "resume"
    resume.mkdir(parents=True)
    (resume / "state.json").write_text(json.dumps({"step": 64}))
    (resume / "state.pt").write_bytes(b"PK\x03\x04 truncated")
    (resume / "arrays.npz").write_bytes(b"")
    assert_refused(["train", "--resume", str(run), "--datasets", str(roots[0])],
                   f"{resume / 'state.pt'}: damaged", (tmp_path, *roots))


def test_checkpoint_with_a_pickle_payload_is_refused(roots: tuple[Path, Path], tmp_path: Path) -> None:
    run = _run_dir(tmp_path, "sine__difo__s0__20260101-000006")
    last = run / "checkpoints" / "last"
    last.mkdir(parents=True)
    marker = tmp_path / "payload-ran"
    _Payload.target = str(marker)
    (last / "policy.pt").write_bytes(pickle.dumps(_Payload()))
    (last / "discriminator.pt").write_bytes(pickle.dumps(_Payload()))
    assert_refused(["eval", str(run), "--episodes", "1"], "not a plain tensor checkpoint", (tmp_path, *roots))
    assert_refused(["plot-reward", str(run), "--out", str(tmp_path / "r.png"), "--datasets", str(roots[0])],
                   f"{last / 'discriminator.pt'}: damaged", (tmp_path, *roots))
    assert not marker.exists()


def test_truncated_torch_checkpoint(roots: tuple[Path, Path], tmp_path: Path) -> None:
    import io

    import torch

    run = _run_dir(tmp_path, "sine__difo__s0__20260101-000007")
    last = run / "checkpoints" / "last"
    last.mkdir(parents=True)
    buf = io.BytesIO()
    torch.save({"w": torch.zeros(100)}, buf)
    (last / "policy.pt").write_bytes(buf.getvalue()[:300])
    assert_refused(["eval", str(run)], f"{last / 'policy.pt'}: damaged", (tmp_path, *roots))


def test_damaged_eval_csv_in_plot(tmp_path: Path) -> None:
    run = _run_dir(tmp_path, "sine__difo__s0__20260101-000008")
    (run / "eval.csv").write_text("env_steps,return_mean\n1,abc\n")
    assert_refused(["plot", str(run), "--curve", "eval", "--out", str(tmp_path / "out" / "c")],
                   f"{run / 'eval.csv'}: damaged", (tmp_path,))


def test_a_file_where_the_runs_root_should_be(roots: tuple[Path, Path], tmp_path: Path) -> None:
    runs = _write(tmp_path / "runs", "not a folder")
    assert_refused(["train", str(SINE), "--runs", str(runs), "--datasets", str(roots[0])],
                   "is a file, not a folder", (tmp_path, *roots))


@pytest.mark.parametrize("case", ["under a file", "cannot be created", "cannot be written", "env var"])
def test_roots_that_cannot_be_used_are_refused_before_any_work(roots: tuple[Path, Path], tmp_path: Path,
                                                              case: str) -> None:
    """A runs or datasets root under a file, or one that cannot be made (/proc takes no new
    folders) or written (sysfs refuses files even to root): one line naming it, exit 2, and
    the probe leaves nothing behind."""
    datasets, runs = roots
    blocker = _write(tmp_path / "blocker", "a file")
    bad = {"under a file": blocker / "runs", "cannot be created": Path("/proc/difo-runs/x"),
           "cannot be written": Path("/sys"), "env var": blocker}[case]
    why = {"under a file": f"{blocker} is a file, not a folder", "cannot be created": "cannot create it",
           "cannot be written": "cannot write in it", "env var": "is a file, not a folder"}[case]
    if case == "env var":
        before = snapshot(tmp_path, *roots)
        result = runner.invoke(app, ["train", str(SINE), "--datasets", str(datasets)],
                               env={"DIFO_RUNS": str(bad)})
        assert result.exit_code == 2 and f"--runs {bad}: {why}" in result.output, result.output
        assert snapshot(tmp_path, *roots) == before
        return
    assert_refused(["train", str(SINE), "--runs", str(bad), "--datasets", str(datasets)],
                   f"--runs {bad}: {why}", (tmp_path, *roots))
    assert_refused(["sweep", str(ROOT / "recipes" / "sweeps" / "loss-ratio.yaml"), "--runs", str(bad)],
                   f"--runs {bad}: {why}", (tmp_path, *roots))
    assert_refused(["collect", "sine", "--datasets", str(bad)], f"--datasets {bad}: {why}",
                   (tmp_path, *roots))
    assert_refused(["train", str(SINE), "--collect", "--runs", str(runs), "--datasets", str(bad)],
                   f"--datasets {bad}: {why}", (tmp_path, *roots))


# --------------------------------------------------------------------------- internal errors


def test_an_internal_error_is_one_line_and_a_log(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import difo_cli.workflows.collection

    def broken(*args: Any, **kwargs: Any) -> None:
        raise ZeroDivisionError("division by zero in some helper")

    monkeypatch.setattr(difo_cli.workflows.collection, "collect_demos", broken)
    monkeypatch.setenv("DIFO_LOG_DIR", str(tmp_path / "logs"))
    code, out = invoke("collect", "sine", "--datasets", str(tmp_path / "data"))
    assert code == 1, out
    assert "Traceback" not in out and len(out.strip().splitlines()) <= 3
    flat = " ".join(out.split())
    assert "internal error (a bug in difo" in flat and "ZeroDivisionError" in flat
    (log,) = (tmp_path / "logs").iterdir()
    assert str(log) in flat
    text = log.read_text()
    assert "Traceback" in text and "def broken" not in text and "in broken" in text
    assert not (tmp_path / "data").exists()


# --------------------------------------------------------------------------- output


def test_tables_keep_identifiers_whole_in_a_pipe() -> None:
    """CliRunner's output is not a terminal (80 columns): names are never cut."""
    code, out = invoke("tasks")
    assert code == 0
    for name in ("pointmaze-umaze", "PointMaze_UMazeDense-v3", "PointMaze_MediumDense-v3", "antmaze-noisy"):
        assert name in out, out
    assert "…" not in out
    assert any("pointmaze-umaze" in line for line in out.splitlines())  # grep finds it
    code, out = invoke("methods")
    assert code == 0 and "difo-uncond" in out and "…" not in out


def test_json_listing() -> None:
    code, out = invoke("tasks", "--json")
    rows = json.loads(out)
    assert code == 0 and {r["task"] for r in rows} >= {"pointmaze-umaze", "sine"}
    code, out = invoke("methods", "--json")
    assert next(r["method"] for r in json.loads(out)) == "difo"


def test_results_table_prints_the_whole_run_path(capsys: pytest.CaptureFixture[str]) -> None:
    from difo_cli.cli.render import print_results
    from difo_cli.rl.evaluation import EvalResult
    from difo_cli.runfiles.rundir import RunDir

    path = Path("runs/pointmaze-umaze-difo/pointmaze-umaze__difo__s0__20260101-000000")
    results = [(s, RunDir(path), EvalResult(-1.0, 0.1, 0.5, 300.0, 50)) for s in (0, 1)]
    print_results(results, "final evaluation")
    out = capsys.readouterr().out
    assert str(path) in out and "…" not in out, out


def test_runs_table_keeps_paths_and_commands(tmp_path: Path) -> None:
    run = _run_dir(tmp_path, "sine__difo__s0__20260101-000009")
    meta = json.loads((run / "meta.json").read_text())
    meta["command"] = "difo train recipes/smoke/sine-difo.yaml --set method.bce_weight=0.01 --set x=[red]"
    (run / "meta.json").write_text(json.dumps(meta))
    code, out = invoke("runs", str(tmp_path))
    assert code == 0
    assert str(run.relative_to(tmp_path)) in out and "…" not in out
    assert "bce_weight=0.01" in "".join(out.split()) and "x=[red]" in "".join(out.split()), out


# --------------------------------------------------------------------------- library level


def test_loader_errors_name_the_file(tmp_path: Path) -> None:
    path = _npz(tmp_path / "one.npz", obs=_sine_obs(t=0))
    with pytest.raises(DataError, match=str(path)):
        data.load_demos(str(path), tmp_path, lambda o: o, hint="")
    with pytest.raises(RecipeError, match="duplicate key"):
        recipes.parse_yaml("a: 1\na: 1\n", "x")
    assert yaml.safe_load("a: 1\na: 2\n") == {"a": 2}  # what PyYAML alone does


def test_a_pickled_npz_is_never_unpickled(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    _Payload.target = str(marker)
    arr = np.empty(1, dtype=object)
    arr[0] = _Payload()
    path = tmp_path / "p.npz"
    with zipfile.ZipFile(path, "w") as z:
        import io

        buf = io.BytesIO()
        np.save(buf, arr, allow_pickle=True)
        z.writestr("obs.npy", buf.getvalue())
    with pytest.raises(DataError, match="pickled"):
        data.load_demos(str(path), tmp_path, lambda o: o, hint="")
    assert not marker.exists()


@pytest.mark.parametrize(("recipe", "task", "culprit"), [
    ("depo", "drawer", "method depo takes vector states, and task drawer has pixel observations"),
    ("ot", "carracing", "the authors embed frames with a pretrained DINOv2 from torch hub"),
])
def test_a_method_difo_runs_on_vector_states_only_is_refused_on_pixels_before_anything_is_written(
        tmp_path: Path, recipe: str, task: str, culprit: str) -> None:
    """DePO and OT ran on the paper's pixel tasks; difo's do not yet: one line saying what difo
    lacks, exit 2, and no run directory or log (issue 42: they failed inside a seed before)."""
    args = ["train", str(ROOT / "recipes" / "pointmaze" / f"{recipe}.yaml"), "--set", f"task={task}",
            "--set", f"demos.dataset=difo/{task}/expert-v0", "--set", "demos.n_trajectories=1",
            "--datasets", str(ROOT / "datasets"), "--runs", str(tmp_path / "runs"), "--seeds", "2"]
    assert_refused(args, culprit, (tmp_path,))
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize(("override", "culprit"), [
    ("rl.ent_coef=auto", "key 'rl.ent_coef' is 'auto', but iq-learn builds its SAC with method.ent_coef"),
    ("rl.lr=5e-4", "key 'rl.lr' is 0.0005, but iq-learn builds its SAC with method.critic_lr"),
    ("rl.batch_size=64", "key 'rl.batch_size' is 64, but iq-learn builds its SAC with method.batch_size"),
])
def test_an_rl_key_iq_learn_would_ignore_is_refused(tmp_path: Path, override: str, culprit: str) -> None:
    """IQ-Learn builds its SAC with its own critic_lr, ent_coef and batch_size: a recipe that sets
    the rl block's to other values would be silently ignored, so it is refused in one line."""
    args = ["train", str(ROOT / "recipes" / "sine" / "iq-learn.yaml"), "--set", override,
            "--datasets", str(ROOT / "datasets"), "--runs", str(tmp_path / "runs")]
    assert_refused(args, culprit, (tmp_path,))
    assert not (tmp_path / "runs").exists()
