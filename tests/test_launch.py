"""Launching runs with real processes: parallel seeds (one killed), kill and resume, sweeps,
and a real local Ray cluster."""

import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import ROOT, SMOKE

from difo_cli.runfiles.rundir import RunDir


def difo(*args: str) -> list[str]:
    return [sys.executable, "-m", "difo_cli.cli", *args]


def workers_of(pid: int) -> dict[int, int]:
    """seed -> pid of the launcher's worker processes, read from the log file each holds open."""
    found = {}
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    for child in map(int, children):
        try:
            targets = [os.readlink(fd) for fd in Path(f"/proc/{child}/fd").iterdir() if fd.is_symlink()]
        except OSError:  # an fd closed, or the child ended, while we looked: look again next time
            continue
        for target in targets:
            if "/logs/s" in target and target.endswith(".log"):
                found[int(Path(target).name[1:].split("-")[0])] = child
    return found


@pytest.mark.slow
def test_parallel_seeds_survive_a_killed_worker(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    cmd = difo("train", str(SMOKE / "sine-difo.yaml"), "--seeds", "2", "--start-seed", "5",
               "--jobs", "2", "--runs", str(runs), "--set", "budget.env_steps=2048",
               "--set", "eval.every=512")
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 120
    workers: dict[int, int] = {}
    while time.monotonic() < deadline and (len(workers) < 2 or len(list(runs.glob("*/*/metrics.jsonl"))) < 2):
        time.sleep(0.2)
        workers = workers_of(proc.pid)
    assert set(workers) == {5, 6}, "both seeds should run at once"  # and both have started training
    os.kill(workers[6], signal.SIGKILL)
    out, _ = proc.communicate(timeout=300)

    assert proc.returncode == 1, out
    assert "seed 6 failed: worker died (exit code -9)" in out and "/logs/s6-" in out
    by_seed = {run.meta()["seed"]: run for run in RunDir.find(runs)}
    assert by_seed[5].meta()["status"] == "finished"
    assert by_seed[5].metrics()[-1]["env_steps"] >= 2048  # the survivor ran its whole budget
    # a log line per evaluation, not per progress report: Sine's NaN success never equals itself
    evaluations = (by_seed[5].path / "eval.csv").read_text().splitlines()[1:]
    logged = [line for line in out.splitlines() if re.match(r"seed 5 +[\d,]+ env steps  eval ", line)]
    assert len(logged) == len(evaluations) == 4, out
    # killed mid-run: never marked finished, and `difo runs` shows it stopped
    assert by_seed[6].meta()["status"] == "running" and by_seed[6].status() == "stopped"
    code = subprocess.run(difo("runs", str(runs)), cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "COLUMNS": "250"})
    assert code.returncode == 0 and "finished" in code.stdout and "2,048/2,048" in code.stdout
    logs = sorted((runs / "smoke-sine-difo" / "logs").iterdir())
    assert [log.name.split("-")[0] for log in logs] == ["s5", "s6"]
    assert "seed 5:" in logs[0].read_text()


PPO = "rl={algo: ppo, n_envs: 4, n_steps: 64, batch_size: 64, n_epochs: 2, net_arch: [32, 32]}"
# (smoke recipe, extra overrides, budget unit, budget, checkpoint.every, eval.every, kill past)
RESUMABLE = {
    "sac": ("sine-difo", [], "env_steps", 4096, 1024, 512, 1600),
    "ppo": ("sine-difo", [PPO], "env_steps", 4096, 1024, 512, 1600),
    "bco": ("sine-bco", [], "env_steps", 8192, 2048, 1024, 3000),
    "bc": ("sine-bc", ["log_every=250"], "batches", 6000, 1500, 750, 2000),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", list(RESUMABLE))
def test_killed_run_resumes_to_its_budget_without_duplicate_rows(case: str, tmp_path: Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    name, extra, unit, budget, every, eval_every, kill_past = RESUMABLE[case]
    runs = tmp_path / "runs"
    overrides = [f"budget.{unit}={budget}", f"checkpoint.every={every}", f"eval.every={eval_every}",
                 "torch_threads=1", *extra]  # one thread: the other pytest worker has the other core
    cmd = difo("train", str(SMOKE / f"{name}.yaml"), "--runs", str(runs),
               *[a for o in overrides for a in ("--set", o)])
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300  # generous: a loaded 2-core machine took over 120 s here
    while (time.monotonic() < deadline and proc.poll() is None
           and not list(runs.glob("*/*/checkpoints/resume/state.json"))):
        time.sleep(0.05)
    found = [p.parents[2] for p in runs.glob("*/*/checkpoints/resume/state.json")]
    assert len(found) == 1, f"{len(found)} resume points (training exit code {proc.poll()})"
    (run_path,) = found
    run = RunDir(run_path)
    while time.monotonic() < deadline and run.metrics()[-1][unit] < kill_past:
        time.sleep(0.02)  # past the resume point, so there are rows to roll back
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert run.meta()["status"] == "running" and run.status() == "stopped"
    assert run.metrics()[-1][unit] < budget

    done = subprocess.run(difo("train", "--resume", str(run_path)), cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    meta = run.meta()
    assert meta["status"] == "finished" and len(meta["resumed"]) == 1
    steps = [r[unit] for r in run.metrics()]
    assert steps == sorted(set(steps)) and steps[-1] == budget  # continuous, no duplicates
    eval_steps = list(range(eval_every, budget + 1, eval_every))
    assert [int(r[unit]) for r in run.evals()] == eval_steps
    events = EventAccumulator(str(run_path / "tb"))
    events.Reload()
    assert [e.step for e in events.Scalars("eval/return_mean")] == eval_steps
    assert not [p for p in run_path.rglob("*") if p.name.startswith(".tmp")]
    again = subprocess.run(difo("train", "--resume", str(run_path)), cwd=ROOT, capture_output=True,
                           text=True)
    assert again.returncode == 2 and "has finished" in again.stderr


@pytest.mark.slow
def test_sweep_killed_midway_finishes_when_run_again(tmp_path: Path) -> None:
    """A 2 × 2 sweep (grid value × seeds) on two workers; the whole process group is killed
    once resume points exist; running the sweep again resumes or skips every point."""
    runs = tmp_path / "runs"
    spec = tmp_path / "sweep.yaml"
    spec.write_text(f"""format_version: 1
name: tiny
recipes: [{SMOKE / 'sine-difo.yaml'}]
grid:
  method.bce_weight: [0.1, 1.0]
  budget.env_steps: [3072]
  checkpoint.every: [1024]
seeds: [0, 1]
""")
    cmd = difo("sweep", str(spec), "--jobs", "2", "--runs", str(runs))
    first = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list(runs.glob("*/*/checkpoints/resume/state.json"))) < 2:
        time.sleep(0.1)
    os.killpg(first.pid, signal.SIGKILL)  # the machine goes down: launcher and workers at once
    first.wait()
    while time.monotonic() < deadline and any(r.status() == "running" for r in RunDir.find(runs)):
        time.sleep(0.1)  # the orphaned workers take a moment to die
    stopped = {r.path for r in RunDir.find(runs) if r.status() == "stopped"}
    assert stopped  # (under a loaded CPU one run may have finished before the kill)

    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600,
                           env={**os.environ, "COLUMNS": "250"})
    assert again.returncode == 0, again.stdout + again.stderr
    assert f"({len(stopped)} resumed)" in again.stdout
    names = {"smoke-sine-difo-bce_weight0.1-every1024",
             "smoke-sine-difo-bce_weight1.0-every1024"}
    assert {p.name for p in runs.iterdir()} == names
    for run in RunDir.find(runs):
        assert run.status() == "finished" and run.recipe().budget.env_steps == 3072
        steps = [r["env_steps"] for r in run.metrics()]
        assert steps == sorted(set(steps)) and steps[-1] == 3072
    assert len(RunDir.find(runs)) == 4 and stopped <= {r.path for r in RunDir.find(runs)}  # in place
    third = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120,
                           env={**os.environ, "COLUMNS": "250"})
    assert third.returncode == 0 and "4 runs: 0 to run (0 resumed), 4 finished already" in third.stdout


@pytest.fixture
def ray_cluster(tmp_path: Path) -> Iterator[tuple[str, dict[str, str]]]:
    """A real single-node Ray cluster with token authentication, started and stopped here."""
    ray_bin = shutil.which("ray", path=str(Path(sys.executable).parent)) or shutil.which("ray")
    if ray_bin is None:
        pytest.skip("the ray command is not installed (pip install ray)")
    token = tmp_path / "ray-token"
    token.write_text(secrets.token_hex(32))
    env = {**os.environ, "RAY_AUTH_TOKEN_PATH": str(token), "RAY_USAGE_STATS_ENABLED": "0"}
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    started = subprocess.run([ray_bin, "start", "--head", "--num-cpus", "2", "--port", str(port),
                              "--include-dashboard", "false", "--disable-usage-stats"],
                             env=env, capture_output=True, text=True, timeout=120)
    if started.returncode != 0:
        pytest.skip(f"a local Ray instance could not start here: {started.stderr.strip()[-300:]}")
    try:
        yield f"127.0.0.1:{port}", env
    finally:
        subprocess.run([ray_bin, "stop", "--force"], env=env, capture_output=True, timeout=120)


@pytest.mark.slow
def test_ray_launcher_runs_seeds_as_ray_tasks(ray_cluster: tuple[str, dict[str, str]],
                                              tmp_path: Path) -> None:
    from difo_cli import recipes
    from difo_cli.workflows.spec import resolve
    from difo_cli.workflows.training import train

    address, env = ray_cluster
    runs = tmp_path / "runs"
    done = subprocess.run(difo("train", str(SMOKE / "sine-difo.yaml"), "--seeds", "2", "--launcher", "ray",
                               "--address", address, "--runs", str(runs)),
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    by_seed = {run.meta()["seed"]: run for run in RunDir.find(runs)}
    assert set(by_seed) == {0, 1} and all(r.meta()["status"] == "finished" for r in by_seed.values())
    assert all(r.meta()["pid"] != os.getpid() for r in by_seed.values())  # ran in Ray's workers
    assert len(list((runs / "smoke-sine-difo" / "logs").iterdir())) == 2
    local, _ = train(resolve(recipes.load(SMOKE / "sine-difo.yaml"), ROOT / "datasets"), 0,
                     tmp_path / "local", "pytest")
    assert by_seed[0].evals() and [r["return_mean"] for r in by_seed[0].evals()] == pytest.approx(
        [r["return_mean"] for r in local.evals()])  # same seed, same numbers, wherever it ran


def test_resume_without_a_resume_point_leaves_the_run_as_it_was(tmp_path: Path) -> None:
    from difo_cli import recipes
    from difo_cli.workflows.spec import resolve
    from difo_cli.workflows.training import train

    run, _ = train(resolve(recipes.load(SMOKE / "sine-difo.yaml"), ROOT / "datasets"), 0, tmp_path,
                   "pytest")
    shutil.rmtree(run.checkpoint_dir("resume"))  # as a run that failed before its first resume point
    run.update_meta(status="failed")
    done = subprocess.run(difo("train", "--resume", str(run.path)), cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 2 and "no resume point" in done.stderr and "checkpoint.every" in done.stderr
    assert run.meta()["status"] == "failed" and "resumed" not in run.meta()
