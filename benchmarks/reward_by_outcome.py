"""What a trained policy is rewarded for (issue 29): a run's checkpoint (its policy and its
discriminator), the policy sampled as in training (or its mean action, ``--deterministic``), and
the learned reward per episode step of the episodes that end in success beside those that do
not, with the demos' own reward per step.

    python benchmarks/reward_by_outcome.py RUN --checkpoint at-40pct --episodes 48

A discriminator that rewards its successful episodes less than its failed ones pushes the policy
away from success however well it separates demo from agent frames; one that rewards them more
leaves the failure to the RL side. Prints one row per block of episode steps.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from difo_cli.rl.reward_wrapper import LearnedRewardVecEnv
from difo_cli.runfiles.rundir import RunDir
from difo_cli.workflows.analysis import load_discriminator
from difo_cli.workflows.evaluation import agent_envs, load_policy
from difo_cli.workflows.process import seed_everything

ROOT = Path(__file__).resolve().parents[1]


@dataclass
class Episode:
    rewards: np.ndarray  # the learned reward of each step
    success: bool  # at its end, as training counts it
    first_success: int | None  # the first step whose info says success


def rollouts(run: RunDir, checkpoint: str, episodes: int, n_envs: int, seed: int,
             deterministic: bool = False) -> tuple[list[Episode], np.ndarray]:
    """(the first ``episodes`` episodes to finish, the demos' reward per step of their
    trajectories, averaged over them)."""
    _, demos, model = load_discriminator(run, checkpoint, ROOT / "datasets")
    agent = load_policy(run, checkpoint, n_envs, seed)
    device = str(next(model.parameters()).device)

    def reward(obs: torch.Tensor, next_obs: torch.Tensor, terminals: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            return model.reward(obs, next_obs, terminals).float()

    # The wrapper training uses with PPO: the same next state at an episode's end, the same terminals.
    venv = LearnedRewardVecEnv(agent_envs(agent), reward, 1, device)
    done: list[Episode] = []
    running: list[list[float]] = [[] for _ in range(n_envs)]
    first: list[int | None] = [None] * n_envs
    obs = venv.reset()
    try:
        while len(done) < episodes:
            actions, _ = agent.predict(obs, deterministic=deterministic)
            obs, rewards, dones, infos = venv.step(actions)
            for i, r in enumerate(rewards):
                running[i].append(float(r))
                if first[i] is None and infos[i].get("is_success", False):
                    first[i] = len(running[i]) - 1
                if dones[i]:
                    done.append(Episode(np.asarray(running[i]), bool(infos[i].get("is_success", False)),
                                        first[i]))
                    running[i], first[i] = [], None
    finally:
        venv.close()
    demo = [reward(*(torch.as_tensor(a, device=device) for a in (t.obs[:-1], t.obs[1:])),
                   torch.zeros(len(t.obs) - 1, device=device)).cpu().numpy() for t in demos.trajectories]
    length = min(len(d) for d in demo)
    return done[:episodes], np.mean([d[:length] for d in demo], axis=0)


def block_means(episodes: list[np.ndarray], block: int, horizon: int) -> list[float]:
    """The mean reward per step over ``episodes`` in each block of ``block`` steps (NaN: none)."""
    out = []
    for start in range(0, horizon, block):
        values = [v for e in episodes for v in e[start:start + block]]
        out.append(float(np.mean(values)) if values else float("nan"))
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run", type=Path)
    parser.add_argument("--checkpoint", default="last")
    parser.add_argument("--episodes", type=int, default=48)
    parser.add_argument("--envs", type=int, default=8)
    parser.add_argument("--block", type=int, default=10, help="episode steps per row")
    parser.add_argument("--seed", type=int, default=12345)
    parser.add_argument("--deterministic", action="store_true",
                        help="the policy's mean action, as evaluation runs it")
    args = parser.parse_args()
    torch.set_num_threads(1)
    seed_everything(args.seed)  # the sampled actions and the reward's noise
    run = RunDir.open(args.run)
    episodes, demo = rollouts(run, args.checkpoint, args.episodes, args.envs, args.seed,
                              args.deterministic)
    won = [e.rewards for e in episodes if e.success]
    lost = [e.rewards for e in episodes if not e.success]
    firsts = [e.first_success for e in episodes if e.success and e.first_success is not None]
    horizon = max(len(e.rewards) for e in episodes)
    actions = "mean" if args.deterministic else "sampled"
    print(f"{run.path.name} {args.checkpoint} ({actions} actions): {len(episodes)} episodes, "
          f"{len(won)} successful ({len(won) / len(episodes):.0%}, first success at step "
          f"{np.median(firsts) if firsts else float('nan'):.0f}, median); reward per step, mean over "
          f"the episode: successful {np.mean(np.concatenate(won)) if won else float('nan'):.3f}, "
          f"failed {np.mean(np.concatenate(lost)) if lost else float('nan'):.3f}, demos {demo.mean():.3f}")
    columns = [block_means(won, args.block, horizon), block_means(lost, args.block, horizon),
               block_means([demo], args.block, horizon)]
    print(f"{'steps':>9} {'successful':>10} {'failed':>10} {'demos':>10}")
    for b, row in enumerate(zip(*columns, strict=True)):
        print(f"{b * args.block:>4}-{min((b + 1) * args.block, horizon) - 1:<4} "
              + " ".join(f"{v:10.3f}" for v in row))


if __name__ == "__main__":
    main()
