"""The ``difo`` commands: each declares its options, checks them and hands over to the library
(or to :mod:`difo_cli.cli.training` / :mod:`difo_cli.cli.results`). Heavy modules (torch, SB3,
the envs) are imported inside the commands that need them, so ``difo --help`` stays quick."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, cast

import typer

from difo_cli.cli import results, training
from difo_cli.cli.boundary import OneLineUsageErrors, user_errors
from difo_cli.cli.checks import (
    check_checkpoint,
    check_launcher,
    check_out,
    check_plot_choices,
    check_range,
    check_root,
    check_seed,
    check_seed_options,
    check_task,
    extension_budget,
)
from difo_cli.cli.options import AddressOpt, DatasetsOpt, JsonOpt, LauncherOpt, RunsOpt, command_line, given
from difo_cli.cli.progress import expert_training_printer
from difo_cli.cli.render import (
    console,
    print_collected,
    print_existing_demos,
    print_json,
    print_rows,
    print_table,
    table,
)
from difo_cli.errors import DifoError

# MuJoCo tasks render headless (videos, pixel tasks) unless the user chose another backend.
os.environ.setdefault("MUJOCO_GL", "egl")

app = typer.Typer(help="Imitation learning from observation: collect demos, train DIFO, evaluate.",
                  no_args_is_help=True, add_completion=False, cls=OneLineUsageErrors)


@app.command()
def tasks(as_json: JsonOpt = False) -> None:
    """List the tasks, their envs, horizons and paper demo counts."""
    with user_errors():
        from difo_cli.envs.registry import TASKS

        columns = ("task", "env id", "state", "horizon", "metric", "demos", "description")
        rows = [(t.name, t.env_id, t.obs_label, str(t.horizon), t.metric, str(t.n_demos), t.description)
                for t in TASKS.values()]
        print_rows(columns, rows, as_json, wrap=("description",))


@app.command()
def methods(as_json: JsonOpt = False) -> None:
    """List the methods a recipe's ``method.name`` can choose."""
    with user_errors():
        from difo_cli.methods.registry import METHODS

        if as_json:
            print_json([{"method": m.name, "reads expert actions": m.uses_expert_actions,
                         "description": m.description} for m in METHODS.values()])
            return
        print_rows(("method", "reads expert actions", "description"),
                   [(m.name, "yes (privileged)" if m.uses_expert_actions else "no", m.description)
                    for m in METHODS.values()], wrap=("description",))


@app.command()
def collect(
    ctx: typer.Context,
    task: Annotated[str, typer.Argument(help="Task name (see `difo tasks`).")],
    episodes: Annotated[int | None, typer.Option(help="Demos to keep (default: the paper's).")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the expert and its envs.")] = 0,
    force: Annotated[bool, typer.Option(help="Overwrite an existing dataset.")] = False,
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Run the task's expert and save its successful episodes as a demo dataset; where the task's
    set is there already (the repository ships them), check it and say what it holds."""
    with user_errors():
        from difo_cli.workflows.collection import collect_demos, existing_demos

        check_task(task)
        check_range("--episodes", episodes, 1, what="the number of demos to keep")
        check_seed("--seed", seed)
        if not force:  # the task's demos there already: read them, write nothing
            check_root("--datasets", datasets, write=False)
            found = existing_demos(task, datasets)
            if found is not None:
                print_existing_demos(*found, task)
                return
        check_root("--datasets", datasets)
        result, path = collect_demos(task, episodes, seed, force, datasets, command_line(ctx),
                                     expert_training_printer())
        print_collected(result, path)


@app.command(name="train-expert")
def train_expert(
    task: Annotated[str, typer.Argument(help="A task whose expert is an RL policy (walker, antmaze).")],
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Train the task's RL expert policy, resuming from its last checkpoint; `difo collect`
    runs this itself when the policy is missing."""
    with user_errors():
        from difo_cli.workflows.collection import train_task_expert

        check_task(task)
        check_root("--datasets", datasets)
        folder = train_task_expert(task, datasets, expert_training_printer())
        console.print(f"expert policy → {folder}")


@app.command()
def train(
    ctx: typer.Context,
    recipe_path: Annotated[Path | None, typer.Argument(metavar="RECIPE", help="Recipe YAML file.")] = None,
    resume: Annotated[Path | None, typer.Option(help=(
        "Continue this stopped run from its last resume point instead (no RECIPE); with "
        "--set budget.env_steps=N (or budget.batches=N), also a finished one, to that larger budget."
    ))] = None,
    seeds: Annotated[int | None, typer.Option(help="Run N seeds: START..START+N-1.")] = None,
    start_seed: Annotated[int, typer.Option(help="First seed for --seeds.")] = 0,
    seed: Annotated[int | None, typer.Option(help="Run this one seed.")] = None,
    jobs: Annotated[int | None, typer.Option(
        help="Seeds trained at once, each in its own process (default: one per CPU core).")] = None,
    launcher: LauncherOpt = "local",
    address: AddressOpt = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="Override: key.path=value.")] = None,
    collect_missing: Annotated[bool, typer.Option(
        "--collect", help="Collect the task's demos first if they are missing.")] = False,
    runs: RunsOpt = Path("runs"),
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Train a recipe for one or more seeds; each seed gets its own run directory."""
    with user_errors():
        check_root("--runs", runs, write=resume is None)  # a resumed run is written where it is
        check_root("--datasets", datasets, write=collect_missing)
        check_range("--jobs", jobs, 1, what="seeds trained at once")
        check_launcher(launcher, address)
        if resume is not None:
            if (recipe_path is not None or seeds is not None or seed is not None
                    or given(ctx, "start_seed") or collect_missing or launcher != "local"):
                raise DifoError("--resume RUN_DIR continues that run as it was recorded, here; give "
                                "no RECIPE, --seed(s), --start-seed, --collect or --launcher with it")
            training.resume_run(resume, datasets, command_line(ctx), extension_budget(set_ or []))
            return
        if recipe_path is None:
            raise DifoError("give a RECIPE to train, or --resume RUN_DIR")
        check_seed_options(seeds, start_seed, seed, given(ctx, "start_seed"))
        where = training.Where(runs, datasets, command_line(ctx), launcher, address, jobs)
        training.train_recipe(recipe_path, set_ or [], seeds, start_seed, seed, collect_missing, where)


@app.command()
def sweep(
    ctx: typer.Context,
    spec_path: Annotated[Path, typer.Argument(metavar="SPEC", help="Sweep spec YAML (recipes/sweeps/).")],
    jobs: Annotated[int | None, typer.Option(help="Runs at once (default: one per CPU core).")] = None,
    launcher: LauncherOpt = "local",
    address: AddressOpt = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", help="Override for every run: key.path=value (e.g. a smaller budget).")] = None,
    dry_run: Annotated[bool, typer.Option(help="Print the plan and stop.")] = False,
    status: Annotated[bool, typer.Option(help=(
        "Print where each run stands (finished, running, stopped, failed, pending; steps of its "
        "budget, recent steps/s, ETA), the totals, and what the next sweep would do; writes nothing."
    ))] = False,
    restore_from: Annotated[Path | None, typer.Option(help=(
        "Copies of record (docs/results, from difo copy-results) to put back first: each finished "
        "run the sweep needs no further that the runs root lacks is restored and skipped, not "
        "trained again (a replaced machine)."))] = None,
    runs: RunsOpt = Path("runs"),
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Run a grid of recipes × overrides × seeds; finished runs are skipped and stopped ones
    resume, so running it again after a crash finishes the sweep."""
    with user_errors():
        check_launcher(launcher, address)
        check_range("--jobs", jobs, 1, what="runs at once")
        if status and dry_run:
            raise DifoError("--status and --dry-run both only print; give one of them")
        if restore_from is not None and (status or dry_run):
            raise DifoError("--restore-from writes runs; give it without --status and --dry-run")
        check_root("--runs", runs, write=not (dry_run or status))
        check_root("--datasets", datasets, write=False)
        if restore_from is not None:
            check_root("--restore-from", restore_from, write=False)
        where = training.Where(runs, datasets, command_line(ctx), launcher, address, jobs)
        if status:
            training.print_sweep_status(spec_path, set_ or [], where)
            return
        training.run_sweep(spec_path, set_ or [], dry_run, where, restore_from)


@app.command(name="runs")
def runs_(
    root: Annotated[Path, typer.Argument(envvar="DIFO_RUNS", help=(
        "A folder of runs (default: the runs root, $DIFO_RUNS or runs)."))] = Path("runs"),
) -> None:
    """List runs: status, progress, last evaluation and the command that made each."""
    with user_errors():
        results.list_runs(root)


@app.command(name="eval")
def eval_(
    ctx: typer.Context,
    run_dir: Annotated[Path, typer.Argument(help="A run directory, or a folder of runs (all seeds).")],
    episodes: Annotated[int, typer.Option(help="Episodes per run.")] = 50,
    checkpoint: Annotated[str, typer.Option(help=(
        "last (the policy at the end of training) or best (the checkpoint with the highest "
        "ground-truth evaluation during training: oracle-selected, not a learner's choice)."))] = "last",
    deterministic: Annotated[bool, typer.Option(
        "--deterministic/--stochastic",
        help="Deterministic (mean) actions, or actions sampled from the policy as in training.")] = True,
    seed: Annotated[int, typer.Option(help="Seed of the evaluation envs.")] = 12345,
    video: Annotated[bool, typer.Option(help="Also write mp4s to <run>/videos/ (MUJOCO_GL=egl).")] = False,
    video_episodes: Annotated[int, typer.Option(help="Episodes per run to record with --video.")] = 1,
) -> None:
    """Reload runs from a checkpoint (default: last) and report return and success."""
    with user_errors():
        check_checkpoint(checkpoint)
        check_range("--episodes", episodes, 1, what="evaluation episodes per run")
        check_seed("--seed", seed)
        if video:
            check_range("--video-episodes", video_episodes, 1, what="episodes to record per run")
        elif given(ctx, "video_episodes"):
            raise DifoError("--video-episodes N goes with --video; add --video to record them")
        results.evaluate_runs(run_dir, episodes, checkpoint, deterministic, seed,
                              video_episodes if video else None)


@app.command()
def generate(
    run_dir: Annotated[Path, typer.Argument(help="A DIFO run directory.")],
    checkpoint: Annotated[str, typer.Option(
        help="last (end of training) or best (oracle: chosen by ground-truth evaluation).")] = "last",
    trajectories: Annotated[int, typer.Option(help="Trajectories to generate (vector tasks).")] = 4,
    length: Annotated[int | None, typer.Option(help="Steps per trajectory (default: horizon).")] = None,
    denoising_steps: Annotated[int | None, typer.Option(
        help="Strided DDPM with this many steps (default: all 1000).")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the sampler.")] = 0,
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Sample next states from a DIFO run's diffusion model; save arrays and a figure."""
    with user_errors():
        from difo_cli.analysis.plots import plot_generated
        from difo_cli.runfiles.rundir import RunDir
        from difo_cli.workflows.analysis import generate_from_run

        check_checkpoint(checkpoint)
        check_range("--trajectories", trajectories, 1, what="trajectories to generate")
        check_range("--length", length, 1, what="steps per trajectory")
        check_range("--denoising-steps", denoising_steps, 1, what="DDPM steps, at most the model's 1000")
        check_seed("--seed", seed)
        out = generate_from_run(RunDir.open(run_dir), checkpoint, datasets, trajectories, length,
                                denoising_steps, seed)
        png = out.with_suffix(".png")
        plot_generated(out, png)
        console.print(f"generated states → {out}\nfigure → {png}")


@app.command()
def plot(
    runs_or_globs: Annotated[list[str], typer.Argument(
        metavar="RUNS...", help="Run directories, folders of runs, or glob patterns.")],
    metric: Annotated[str, typer.Option(help="success, return, or auto (success where recorded).")] = "auto",
    out: Annotated[Path, typer.Option(help="Output stem: writes .png, .pdf, .md and .csv.")] = Path(
        "plots/curves"),
    panels: Annotated[str, typer.Option(
        help="Recipe key with one panel per value, e.g. demos.n_trajectories (Fig. 4).")] = "task",
    label: Annotated[str | None, typer.Option(
        help="Recipe key naming the curves, e.g. method.name (default: the recipe name).")] = None,
    curve: Annotated[str, typer.Option(
        help="train: the training episodes' success or return from metrics.jsonl (last 100 "
             "stochastic episodes; the paper's curves; BC, which has none, falls back to eval.csv "
             "and says so); eval: the deterministic evaluations in eval.csv.")] = "train",
    level: Annotated[list[str] | None, typer.Option(
        "--level", metavar="NAME=VALUE",
        help="A reference level drawn in every panel and listed in the table, in the metric's units "
             "(success as a fraction), e.g. --level random=0.05; repeat it. 'expert' replaces the "
             "demos' level. A folder given that holds a levels.yaml adds its levels.")] = None,
    paper: Annotated[bool, typer.Option(
        "--paper", help="Also draw the paper's curve of each method a panel shows (its mean dashed, "
                        "its band of ± 1 std over 5 seeds light, in the curve's colour; Fig. 3/4), "
                        "over the panel's x range.")] = False,
) -> None:
    """Learning curves (Fig. 3/4 layout): one panel per task, mean ± std over seeds per recipe,
    the expert dashed; plus a table of final values (the headline) and oracle best values (max
    over time, chosen by the ground-truth metric)."""
    with user_errors():
        from difo_cli.analysis import levels
        from difo_cli.analysis.curves import Metric, Source

        check_plot_choices(metric, curve)
        check_out("--out", out)
        results.plot_runs(runs_or_globs, cast("Metric", metric), out, panels, label, cast("Source", curve),
                          levels.from_options(level or []), paper)


@app.command()
def report(
    ctx: typer.Context,
    runs_or_globs: Annotated[list[str], typer.Argument(
        metavar="RUNS...", help="Run directories, folders of runs, or glob patterns.")],
    out: Annotated[Path, typer.Option(help=(
        "Folder to write: a new one, or a report written before (replaced whole).")
    )] = Path("plots/report"),
) -> None:
    """A reproduction report from run files: per task the curves beside the paper's, a table at
    the budget each recipe reached with the paper's band at the same env steps and a computed
    verdict, the levels, the declared departures and each run's provenance; an index and a CSV."""
    with user_errors():
        results.report_runs(runs_or_globs, out, command_line(ctx))


@app.command(name="copy-results")
def copy_results(
    runs_or_globs: Annotated[list[str], typer.Argument(
        metavar="RUNS...", help="Run directories, folders of runs, or glob patterns.")],
    to: Annotated[Path, typer.Option(help="Where the copies of record go: <to>/<task>/<recipe>/<run>/.")
                  ] = Path("docs/results"),
) -> None:
    """Copy runs' small files (recipe.yaml, meta.json, metrics.jsonl, eval.csv, log.txt; never
    checkpoints or buffers) to docs/results/<task>/<recipe>/<run>/, replacing an earlier copy of
    the same run, finished or not: what is committed outlives the machine."""
    with user_errors():
        check_root("--to", to)
        results.copy_run_results(runs_or_globs, to)


@app.command(name="plot-reward")
def plot_reward(
    run_dirs: Annotated[list[Path], typer.Argument(help="Runs on a 1-D task (DIFO, GAIfO, ...).")],
    out: Annotated[Path, typer.Option(help="Figure to write.")] = Path("reward.png"),
    checkpoint: Annotated[str, typer.Option(
        help="last (end of training) or best (oracle: chosen by ground-truth evaluation).")] = "last",
    grid: Annotated[int, typer.Option(help="Grid points per axis.")] = 200,
    samples: Annotated[int, typer.Option(help="Reward draws averaged per grid point.")] = 8,
    seed: Annotated[int, typer.Option(help="Seed of the reward's noise draws.")] = 0,
    denoising_steps: Annotated[int | None, typer.Option(
        help="Strided DDPM steps for DIFO's generated pairs (default: all 1000).")] = None,
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Fig. 6: expert pairs, generated pairs and each run's learned reward over (s, s')."""
    with user_errors():
        from difo_cli.analysis.plots import plot_reward as draw
        from difo_cli.runfiles.rundir import RunDir
        from difo_cli.workflows.analysis import check_reward_run, reward_landscape

        check_checkpoint(checkpoint)
        check_range("--grid", grid, 2, what="grid points per axis")
        check_range("--samples", samples, 1, what="reward draws per grid point")
        check_seed("--seed", seed)
        check_range("--denoising-steps", denoising_steps, 1, what="DDPM steps, at most the model's 1000")
        check_out("--out", out)
        runs = [RunDir.open(p) for p in run_dirs]
        for run in runs:  # all of them fit before the first writes its reward/<checkpoint>.npz
            check_reward_run(run, checkpoint, datasets)
        files = [reward_landscape(run, checkpoint, datasets, grid, samples, seed, denoising_steps)
                 for run in runs]
        titles = draw(files, out)
        console.print(f"figure → {out} (panels: {'; '.join(titles)})")


@app.command(name="reward-stability")
def reward_stability(
    run_dir: Annotated[Path, typer.Argument(help="A DIFO run directory.")],
    samples: Annotated[list[int] | None, typer.Option(
        "--samples", help="Numbers of denoising samples n (repeat the option).")] = None,
    repeats: Annotated[int, typer.Option(help="Reward computations per transition.")] = 500,
    transitions: Annotated[int, typer.Option(help="Expert transitions averaged over.")] = 4096,
    checkpoint: Annotated[str, typer.Option(
        help="last, best (oracle: chosen by ground-truth evaluation), or at-20pct … at-80pct "
             "(checkpoint.at_fractions).")] = "last",
    seed: Annotated[int, typer.Option(help="Seed of the noise draws.")] = 0,
    datasets: DatasetsOpt = Path("datasets"),
) -> None:
    """Appendix table: std/mean of the reward over repeated computations, for n = 1, 2, 5, 10."""
    with user_errors():
        from difo_cli.runfiles.rundir import RunDir
        from difo_cli.workflows.analysis import reward_stability as measure

        check_checkpoint(checkpoint, at_fractions=True)
        for n in samples or []:
            check_range("--samples", n, 1, what="denoising samples per reward")
        check_range("--repeats", repeats, 2, what="a standard deviation needs two computations")
        check_range("--transitions", transitions, 1, what="expert transitions averaged over")
        check_seed("--seed", seed)
        rows = measure(RunDir.open(run_dir), checkpoint, datasets, samples or [1, 2, 5, 10],
                       repeats, transitions, seed)
        listing = table("n", "std / mean, paired noise", "std / mean, independent noise",
                        title=f"reward over {repeats} computations, mean over {transitions} transitions")
        for n, paired, independent in rows:
            listing.add_row(str(n), f"{paired:.4f}", f"{independent:.4f}")
        print_table(listing)
