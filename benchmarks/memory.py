"""B3: peak resident memory of a DIFO run with its full replay buffer.

SB3 allocates the replay buffer lazily (untouched pages cost nothing), so a short run would
under-report. This writes every page of the buffer before training, as a full 1M-transition
buffer would, then trains a few rounds and reports the process's peak RSS.

    python benchmarks/memory.py recipes/pointmaze.yaml
"""

from __future__ import annotations

import argparse
import resource
from pathlib import Path

from difo_cli import recipes
from difo_cli.workflows.process import seed_everything
from difo_cli.workflows.spec import resolve
from difo_cli.workflows.training import make_trainer


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("recipe", type=Path)
    parser.add_argument("--steps", type=int, default=3_200)
    args = parser.parse_args()
    recipe = recipes.load(args.recipe, [f"budget.env_steps={args.steps}", "eval.episodes=1",
                                        f"eval.every={10 * args.steps}"])
    spec = resolve(recipe, Path("datasets"))
    seed_everything(0)
    trainer = make_trainer(spec, 0)
    buf = trainer.agent.replay_buffer  # type: ignore[union-attr]
    arrays = [buf.observations, buf.next_observations, buf.actions, buf.rewards, buf.dones,
              buf.timeouts]
    for a in arrays:
        a.fill(0)  # commit every page, as a full buffer would
    buffer_mb = sum(a.nbytes for a in arrays) / 2**20
    trainer.learn()
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"recipe {args.recipe}: replay buffer {recipe.rl.buffer_size:,} transitions "
          f"= {buffer_mb:.0f} MiB; peak RSS {peak_mb:.0f} MiB ({peak_mb / 1024:.2f} GiB)")


if __name__ == "__main__":
    main()
