"""Runs that survive faults (issue 32), with real processes, signals and files: SIGTERM and
Ctrl-C stop a run at a resume point; a full disk (``RLIMIT_FSIZE``: writes past it fail with
EFBIG, and Python ignores SIGXFSZ) is one line that loses nothing finished; a damaged newest
resume point falls back to the one before; two writers never share a run directory."""

from __future__ import annotations

import ctypes
import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from conftest import ROOT, SMOKE
from test_launch import difo, workers_of
from typer.testing import CliRunner

from difo_cli import recipes
from difo_cli.cli import app
from difo_cli.errors import RunError
from difo_cli.runfiles import stopping
from difo_cli.runfiles.layout import untimed as comparable
from difo_cli.runfiles.rundir import RunDir
from difo_cli.workflows import training
from difo_cli.workflows.spec import resolve

DATASETS = ROOT / "datasets"
SINE = SMOKE / "sine-difo.yaml"
FIXED = ["torch_threads=1", "precision=fp32"]  # the same numbers in every process


def sets(*overrides: str) -> list[str]:
    return [a for o in [*FIXED, *overrides] for a in ("--set", o)]


def wait_for(condition: Callable[[], bool], what: str, timeout: float = 180) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


def stopped(pid: int) -> bool:
    """Every thread of ``pid`` stopped (SIGSTOP takes effect after ``kill`` returns)."""
    tasks = list(Path(f"/proc/{pid}/task").glob("*/stat"))
    return bool(tasks) and all(t.read_text().rsplit(")", 1)[1].split()[0] == "T" for t in tasks)


def to_main_thread(pid: int, signum: int) -> None:
    """Send ``signum`` to the main thread of ``pid`` (tgkill), where Python runs its handlers.
    Sent to the process, a signal may be taken by another thread, whose C handler then runs
    late enough for the main thread to reach a safe point in between."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.tgkill(pid, pid, signum) != 0:
        raise OSError(ctypes.get_errno(), f"tgkill({pid}, {signum})")


def last_step(runs: Path) -> int:
    """The newest metrics row's env steps of the one run under ``runs`` (0: none yet)."""
    found = list(runs.glob("*/*/metrics.jsonl"))
    lines = found[0].read_text().splitlines() if found else []
    return json.loads(lines[-1])["env_steps"] if lines else 0


# --------------------------------------------------------------------------- signals


def test_a_first_signal_asks_and_a_second_or_the_deadline_stops_at_once() -> None:
    import threading

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers need the main thread; a SIGTERM here would end the test process")
    with stopping.stop_on_signals(grace_s=30):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.05)
        assert stopping.requested() == signal.SIGTERM  # asked, nothing raised: training goes on
        with pytest.raises(stopping.RunStopped) as second:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
        assert second.value.why == "a second signal" and second.value.exit_code == 130
    assert stopping.requested() is None and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL

    with stopping.stop_on_signals(grace_s=0.2), pytest.raises(stopping.RunStopped) as late:
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # no safe point comes
    assert "no safe point within 0.2 s" in late.value.why and late.value.step is None

    class Flag:  # what a launcher sets for its workers (a multiprocessing.Value)
        value = 0

    flag = Flag()
    with stopping.stop_on_signals(grace_s=30):
        stopping.watch(flag, poll_s=0.01)
        flag.value = signal.SIGTERM
        wait_for(lambda: stopping.requested() == signal.SIGTERM, "the watcher", 5)
        os.kill(os.getpid(), signal.SIGTERM)  # the session's own SIGTERM, beside the launcher's
        time.sleep(0.05)  # ... is not a second signal
        assert stopping.at_safe_point(96).step == 96


@pytest.mark.slow
def test_sigterm_stops_a_run_at_a_resume_point_and_resume_goes_on(tmp_path: Path) -> None:
    """SIGTERM mid-run (no resume point was due): one line, exit 143, status stopped, a resume
    point where it stopped. The rows up to there are an uninterrupted run's, as every resume
    guarantees; resumed twice from that point, the rows are the same, on to the budget."""
    overrides = ["budget.env_steps=768", "checkpoint.every=100000", "eval.every=256"]
    runs = tmp_path / "runs"
    proc = subprocess.Popen(difo("train", str(SINE), "--runs", str(runs), *sets(*overrides)), cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: last_step(runs) >= 320 or proc.poll() is not None, "rows past 320 steps")
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    (run,) = RunDir.find(runs)
    stopped_at = json.loads((run.checkpoint_dir("resume") / "state.json").read_text())["step"]
    assert proc.returncode == 143, out + err
    assert err.count("stopped:") == 1 and f"at step {stopped_at:,}, resume point written there" in err
    assert f"difo train --resume {run.path}" in " ".join(err.split())
    assert run.meta()["status"] == "stopped" and run.status() == "stopped"
    assert 320 <= stopped_at < 768 and run.metrics()[-1]["env_steps"] <= stopped_at
    listed = CliRunner().invoke(app, ["runs", str(runs)], env={"COLUMNS": "250"})
    assert "stopped" in listed.output

    twin = RunDir(Path(shutil.copytree(run.path, tmp_path / "twin" / run.path.name)))
    whole, _ = training.train(resolve(recipes.load(SINE, [*FIXED, *overrides]), DATASETS), 0,
                              tmp_path / "whole", "pytest")
    done = subprocess.run(difo("train", "--resume", str(run.path)), cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    training.resume(twin, DATASETS, "pytest")

    steps = [r["env_steps"] for r in run.metrics()]
    assert steps == list(range(64, 769, 64)) and run.meta()["status"] == "finished"
    before = [r for r in whole.metrics() if r["env_steps"] <= stopped_at]
    assert comparable(run.metrics())[: len(before)] == comparable(before)
    assert comparable([r for r in run.evals() if r["env_steps"] <= stopped_at]) == comparable(
        [r for r in whole.evals() if r["env_steps"] <= stopped_at])
    assert comparable(run.metrics()) == comparable(twin.metrics())
    assert comparable(run.evals()) == comparable(twin.evals())


@pytest.mark.slow
def test_a_second_signal_stops_at_once(tmp_path: Path) -> None:
    """SIGINT and SIGTERM delivered together (the process frozen while both are sent): the
    first asks for a stop, the second stops it at once, with no new resume point."""
    runs = tmp_path / "runs"
    proc = subprocess.Popen(difo("train", str(SINE), "--runs", str(runs),
                                 *sets("budget.env_steps=4096", "checkpoint.every=100000")),
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: last_step(runs) >= 128 or proc.poll() is not None, "the first rows")
    os.kill(proc.pid, signal.SIGSTOP)
    wait_for(lambda: stopped(proc.pid), "the process to stop", timeout=10)
    to_main_thread(proc.pid, signal.SIGINT)
    to_main_thread(proc.pid, signal.SIGTERM)
    os.kill(proc.pid, signal.SIGCONT)  # both are handled at once: SIGINT first, then SIGTERM
    out, err = proc.communicate(timeout=60)
    (run,) = RunDir.find(runs)
    assert proc.returncode == 143, out + err
    assert "(a second signal), no new resume point" in err and "train it again" in err
    assert run.meta()["status"] == "stopped" and not run.has_resume_point()


PPO_SINE = ("rl={algo: ppo, n_envs: 4, n_steps: 16, batch_size: 32, n_epochs: 2, "
            "net_arch: [32, 32], disc_buffer_size: 1000}")  # rollouts of 64 env steps


@pytest.mark.parametrize(("during", "held"), [("rollout", 0), ("rollout", 256), ("update", 256),
                                              ("update", 320)])
def test_a_ppo_run_stopped_between_safe_points_writes_the_point_it_holds(
        during: str, held: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A PPO round lasts minutes on the pixel tasks, and its only safe point is the rollout's
    start (here every 64 env steps). SIGTERM in the rollout from ``held`` stops the run at once;
    in the update after it (which outlasts the grace), when the grace runs out. Either way the
    run stops at a resume point at ``held``, the one it held, though none was due on the
    schedule; its copy of the last checkpoint is the evaluation's at 256, also when the round
    from 320 evaluated again at 384 before the stop. Resumed, the rows up to ``held`` are an
    uninterrupted run's, and the run goes on to its budget. Stopped in the first rollout, it
    stops at once with nothing to keep, as at the first safe point."""
    import threading

    from stable_baselines3 import PPO

    from difo_cli.rl.reward_wrapper import LearnedRewardVecEnv

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers need the main thread")
    recipe = recipes.load(SINE, [*FIXED, PPO_SINE, "budget.env_steps=512", "checkpoint.every=100000",
                                 "eval.every=128"])
    whole, _ = training.train(resolve(recipe, DATASETS), 0, tmp_path / "whole", "pytest")

    if during == "rollout":
        step_wait, vec_steps = LearnedRewardVecEnv.step_wait, [0]

        def stepping(self: LearnedRewardVecEnv) -> Any:
            vec_steps[0] += 1
            if vec_steps[0] == (held + 24) // 4:  # 4 envs: env step held + 24, mid-rollout
                os.kill(os.getpid(), signal.SIGTERM)
            return step_wait(self)

        monkeypatch.setattr(LearnedRewardVecEnv, "step_wait", stepping)
    else:
        update = PPO.train

        def updating(self: PPO) -> None:
            if self.num_timesteps == held + 64:  # the update after the rollout from held
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(5)
            update(self)

        monkeypatch.setattr(PPO, "train", updating)
    start = time.monotonic()
    with stopping.stop_on_signals(grace_s=30 if during == "rollout" else 0.5), \
            pytest.raises(stopping.RunStopped) as stop:
        training.train(resolve(recipe, DATASETS), 0, tmp_path / "runs", "pytest")
    monkeypatch.undo()
    (run,) = RunDir.find(tmp_path / "runs")
    assert run.meta()["status"] == "stopped"
    if held == 0:
        assert stop.value.step is None and stop.value.why == "before its first step"
        assert time.monotonic() - start < 25 and not run.has_resume_point()
        return
    resume = run.checkpoint_dir("resume")
    assert stop.value.step == held and time.monotonic() - start < 25, stop.value.message
    assert json.loads((resume / "state.json").read_text())["step"] == held
    assert json.loads((resume / "last" / "trainer_state.json").read_text())["env_steps"] == 256

    training.resume(run, DATASETS, "pytest")
    steps = [r["env_steps"] for r in run.metrics()]
    assert steps == list(range(64, 513, 64)) and run.meta()["status"] == "finished"
    before = [r for r in whole.metrics() if r["env_steps"] <= held]
    assert comparable(run.metrics())[: len(before)] == comparable(before)
    # The first row after it reports the PPO update before the resume point, as the whole run's.
    resumed, uninterrupted = ({k: v for k, v in rows[len(before)].items() if k.startswith("ppo/")}
                              for rows in (run.metrics(), whole.metrics()))
    assert resumed and resumed == uninterrupted


@pytest.mark.slow
def test_sigterm_to_one_seed_under_jobs_stops_that_seed_only(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    proc = subprocess.Popen(difo("train", str(SINE), "--seeds", "2", "--jobs", "2", "--runs", str(runs),
                                 *sets("budget.env_steps=2048", "checkpoint.every=100000")),
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "COLUMNS": "250"})
    workers: dict[int, int] = {}

    def both_training() -> bool:
        workers.update(workers_of(proc.pid))
        rows = [p for p in runs.glob("*/*/metrics.jsonl") if p.read_text()]
        return proc.poll() is not None or (len(workers) == 2 and len(rows) == 2)

    wait_for(both_training, "both seeds training")
    os.kill(workers[1], signal.SIGTERM)
    out, _ = proc.communicate(timeout=300)
    by_seed = {run.seed(): run for run in RunDir.find(runs)}
    step = json.loads((by_seed[1].checkpoint_dir("resume") / "state.json").read_text())["step"]
    flat = " ".join(out.split())
    assert proc.returncode == 1, out  # the launcher itself was not stopped
    assert f"seed 1 stopped: {by_seed[1].path} by SIGTERM at step {step:,}" in flat
    assert f"difo train --resume {by_seed[1].path}" in flat
    assert by_seed[0].meta()["status"] == "finished" and by_seed[1].meta()["status"] == "stopped"


@pytest.mark.slow
def test_ctrl_c_stops_a_sweep_and_a_second_sweep_of_it_is_refused(tmp_path: Path) -> None:
    """Ctrl-C reaches the launcher and its workers (one process group): each worker writes a
    resume point and stops; the sweep says how to go on, exits 130, and running it again
    resumes every stopped run in place. While it runs, the same sweep started again is refused."""
    runs = tmp_path / "runs"
    spec = tmp_path / "sweep.yaml"
    spec.write_text(f"format_version: 1\nname: tiny\nrecipes: [{SINE}]\n"
                    "grid: {budget.env_steps: [8192], checkpoint.every: [100000]}\nseeds: [0, 1]\n")
    cmd = difo("sweep", str(spec), "--jobs", "2", "--runs", str(runs), *sets())
    first = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             start_new_session=True, env={**os.environ, "COLUMNS": "250"})
    wait_for(lambda: first.poll() is not None or len([p for p in runs.glob("*/*/metrics.jsonl")
                                                      if p.read_text()]) == 2, "both runs training")
    second = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert second.returncode == 2 and "is being swept already, by pid" in second.stderr, second.stderr
    assert f"pid {first.pid} " in second.stderr and len(RunDir.find(runs)) == 2

    os.killpg(first.pid, signal.SIGINT)  # what Ctrl-C in its terminal does
    out, _ = first.communicate(timeout=120)
    flat = " ".join(out.split())
    stopped = [r for r in RunDir.find(runs) if r.meta()["status"] == "stopped"]
    assert first.returncode == 130, out
    assert stopped and flat.count("by SIGINT at step") == len(stopped)  # (a loaded CPU may finish one)
    assert "continue the sweep:" in flat and all(r.has_resume_point() for r in stopped)

    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600,
                           env={**os.environ, "COLUMNS": "250"})
    assert again.returncode == 0, again.stdout + again.stderr
    assert f"({len(stopped)} resumed)" in again.stdout
    for run in RunDir.find(runs):
        steps = [r["env_steps"] for r in run.metrics()]
        assert run.meta()["status"] == "finished" and steps == sorted(set(steps)) and steps[-1] == 8192
    assert len(RunDir.find(runs)) == 2


# --------------------------------------------------------------------------- a full disk


@pytest.mark.slow
def test_a_full_disk_while_a_resume_point_is_written_keeps_the_one_before(tmp_path: Path) -> None:
    """Past the first resume point the file-size limit drops below a resume point's state.pt
    (rows and checkpoints still fit): one line naming it, exit 2; the previous resume point and
    every row are whole, and --resume continues once the limit is gone."""
    runs = tmp_path / "runs"
    proc = subprocess.Popen(difo("train", str(SINE), "--runs", str(runs),
                                 *sets("budget.env_steps=1536", "checkpoint.every=512", "eval.every=512")),
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: bool(list(runs.glob("*/*/checkpoints/resume/state.json"))) or proc.poll() is not None,
             "the first resume point")
    (run,) = RunDir.find(runs)
    assert (run.checkpoint_dir("resume") / "state.pt").stat().st_size > 300_000  # what will not fit
    resource.prlimit(proc.pid, resource.RLIMIT_FSIZE, (200_000, 200_000))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    assert err.startswith("error: ") and err.count("\n") <= 3, err
    flat = " ".join(err.split())
    assert f"{run.checkpoint_dir('resume') / 'state.pt'}: cannot write it (file too large" in flat
    assert f"difo train --resume {run.path}" in flat
    assert run.meta()["status"] == "failed" and run.check_resume_point() is None
    assert json.loads((run.checkpoint_dir("resume") / "state.json").read_text())["step"] == 512
    assert not [p for p in run.path.rglob("*") if p.name.startswith(".tmp")]
    run.metrics()  # every line whole

    done = subprocess.run(difo("train", "--resume", str(run.path)), cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert [r["env_steps"] for r in run.metrics()] == list(range(64, 1537, 64))


FULL_DISK_SCRIPT = """
import json, resource, sys, torch
from pathlib import Path
from difo_cli import recipes
from difo_cli.errors import WriteError
from difo_cli.runfiles.rundir import RunDir

run = RunDir.create(Path(sys.argv[1]), recipes.load(Path(sys.argv[2])), 0, "pytest", "cpu")
row = {"env_steps": 64, "train/return_mean": -0.5}
run.append_metrics(row)
run.append_eval({"env_steps": 64, "return_mean": 0.0, "return_std": 0.0, "success_rate": 0.0,
                 "length_mean": 1.0, "wall_s": 1.0})
run.save_checkpoint("best", {"policy": {"w": torch.zeros(10)}}, {"env_steps": 64})
before = {p.name: p.read_bytes() for p in [run.path / "metrics.jsonl", run.path / "eval.csv"]}
limit = (run.path / "metrics.jsonl").stat().st_size + 20
resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
errors = []
for write in (lambda: run.append_metrics({**row, "env_steps": 128, "pad": "x" * 200}),
              lambda: run.append_eval({"env_steps": 128, "return_mean": 1.0 / 3, "return_std": 1.0 / 3,
                                       "success_rate": 0.0, "length_mean": 1.0 / 3, "wall_s": 1.0 / 3}),
              lambda: run.save_checkpoint("best", {"policy": {"w": torch.zeros(100_000)}}, {})):
    try:
        write()
        errors.append(None)
    except WriteError as err:
        errors.append(str(err))
print(json.dumps({"run": str(run.path), "errors": errors,
                  "same": all((run.path / n).read_bytes() == b for n, b in before.items())}))
"""


def test_a_full_disk_while_rows_and_checkpoints_are_written_keeps_every_whole_file(tmp_path: Path) -> None:
    """A metrics row, an eval row and a checkpoint that do not fit under the file-size limit:
    each a WriteError naming the file; the files keep what they held, with no half line, and
    the checkpoint written before is the one there."""
    done = subprocess.run([sys.executable, "-c", FULL_DISK_SCRIPT, str(tmp_path / "runs"), str(SINE)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout.splitlines()[-1])
    run = RunDir(Path(got["run"]))
    metrics, evals, best = got["errors"]
    assert metrics.startswith(f"{run.path / 'metrics.jsonl'}: cannot write it (file too large")
    assert evals.startswith(f"{run.path / 'eval.csv'}: cannot write it (file too large")
    assert best.startswith(f"{run.checkpoint_dir('best') / 'policy.pt'}: cannot write it (file too large")
    assert got["same"] and [r["env_steps"] for r in run.metrics()] == [64] and len(run.evals()) == 1
    import torch

    assert torch.load(run.checkpoint_dir("best") / "policy.pt")["w"].shape == (10,)
    assert not [p for p in run.path.rglob("*") if p.name.startswith(".tmp")]


def _limit_files_to_4_kb() -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))


def test_a_full_disk_while_a_dataset_is_written(tmp_path: Path) -> None:
    datasets = tmp_path / "datasets"
    done = subprocess.run(difo("collect", "sine", "--episodes", "2000", "--datasets", str(datasets)),
                          cwd=ROOT, capture_output=True, text=True, timeout=120,
                          preexec_fn=_limit_files_to_4_kb)
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr.startswith(f"error: {datasets / 'difo' / 'sine' / 'expert.npz'}: cannot write it "
                                  "(file too large"), done.stderr
    assert [p for p in datasets.rglob("*") if p.is_file()] == []


# --------------------------------------------------------------------------- damaged resume points


@pytest.fixture(scope="module")
def resumable(tmp_path_factory: pytest.TempPathFactory) -> RunDir:
    """A run with resume points at 256 (previous) and 512 (newest) that failed at its end, 640,
    as it wrote the resume point there."""
    from difo_cli.engine.recording import Recorder

    def fail(*_: Any) -> None:
        raise RuntimeError("a failure at the end of training")

    recipe = recipes.load(SINE, [*FIXED, "budget.env_steps=640", "checkpoint.every=256", "eval.every=256"])
    root = tmp_path_factory.mktemp("resumable")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(Recorder, "save_last_resume_point", fail)
        with pytest.raises(RuntimeError, match="end of training"):
            training.train(resolve(recipe, DATASETS), 0, root, "pytest")
    (run,) = RunDir.find(root)
    assert run.status() == "failed"
    return run


def copy_of(run: RunDir, where: Path) -> RunDir:
    return RunDir(Path(shutil.copytree(run.path, where / run.path.name)))


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


DAMAGE = {
    "truncated arrays": ("arrays.npz", _truncate, "arrays.npz: BadZipFile"),
    "truncated best copy": ("best/policy.pt", _truncate, "best/policy.pt: damaged"),
    "not a resume point": ("state.json", lambda p: p.write_text('{"step": 512, "x": 1}'),
                           "state.json: not a resume point's state (no 'recorder')"),
}


@pytest.mark.parametrize("case", list(DAMAGE))
def test_a_damaged_newest_resume_point_falls_back_to_the_one_before(resumable: RunDir, tmp_path: Path,
                                                                   case: str) -> None:
    run = copy_of(resumable, tmp_path)
    filename, damage, what = DAMAGE[case]
    assert json.loads((run.checkpoint_dir("resume") / "state.json").read_text())["step"] == 512
    assert json.loads((run.checkpoint_dir("resume-previous") / "state.json").read_text())["step"] == 256
    damage(run.checkpoint_dir("resume") / filename)
    done = CliRunner().invoke(app, ["train", "--resume", str(run.path), "--datasets", str(DATASETS)])
    flat = " ".join(done.output.split())
    assert done.exit_code == 0, done.output
    assert f"note: {run.checkpoint_dir('resume')}/{what}" in flat
    previous = run.checkpoint_dir("resume-previous")
    assert f"resuming from the resume point before it ({previous}, at step 256)" in flat
    steps = [r["env_steps"] for r in run.metrics()]
    assert steps == list(range(64, 641, 64)) and run.meta()["status"] == "finished"
    assert (run.checkpoint_dir("resume-damaged") / filename).exists()  # set aside to look at
    assert run.check_resume_point() is None  # the newest is whole again (at 640, the end)


def test_no_usable_resume_point_is_one_line_and_writes_nothing(resumable: RunDir, tmp_path: Path) -> None:
    from test_bad_inputs import assert_refused

    run = copy_of(resumable, tmp_path)
    _truncate(run.checkpoint_dir("resume") / "state.pt")
    (run.checkpoint_dir("resume-previous") / "state.json").write_text("{")
    out = assert_refused(["train", "--resume", str(run.path), "--datasets", str(DATASETS)],
                         "no usable resume point", (tmp_path,))
    assert "resume/state.pt: damaged" in out and "resume-previous/state.json: not JSON" in out


# --------------------------------------------------------------------------- two writers


def test_runs_started_in_the_same_second_get_their_own_directories(tmp_path: Path) -> None:
    first = RunDir._new_dir(tmp_path, "sine__difo__s0__20260101-000000")
    second = RunDir._new_dir(tmp_path, "sine__difo__s0__20260101-000000")
    assert first != second and second.name.endswith("-2") and first.is_dir() and second.is_dir()


def test_a_run_another_process_writes_is_refused(resumable: RunDir, tmp_path: Path) -> None:
    run = copy_of(resumable, tmp_path)
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import sys, time
        from pathlib import Path
        from difo_cli.runfiles.rundir import RunDir
        RunDir(Path({str(run.path)!r})).lock()
        print("locked", flush=True)
        time.sleep(120)
        """)], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "locked"
        meta = run.meta()
        with pytest.raises(RunError, match=f"is being written by pid {holder.pid} on "):
            training.resume(run, DATASETS, "pytest")
        assert run.meta() == meta and run.writer() is not None
    finally:
        holder.kill()
        holder.wait()
    assert run.writer() is None  # the lock went with its process


@pytest.mark.slow
def test_two_trains_of_one_seed_at_once_write_their_own_runs_and_say_so(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    cmd = difo("train", str(SINE), "--runs", str(runs), *sets("budget.env_steps=1024"))
    procs = [subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    found = RunDir.find(runs)
    assert len(found) == 2 and all(r.meta()["status"] == "finished" for r in found)
    notes = " ".join(" ".join(err.split()) for _, err in outs)
    assert "note: seed 0 of smoke-sine-difo is being trained already, by pid" in notes
    assert all(comparable(r.metrics()) == comparable(found[0].metrics()) for r in found)
