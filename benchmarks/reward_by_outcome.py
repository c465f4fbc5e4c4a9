"""What a trained policy is rewarded for (issue 29): a run's checkpoint (its policy and its
discriminator), the policy sampled as in training, and the learned reward per episode step of
the episodes that end in success beside those that do not, with the demos' own reward per step.

    python benchmarks/reward_by_outcome.py RUN --checkpoint at-40pct --episodes 48

A discriminator that rewards its successful episodes less than its failed ones pushes the policy
away from success however well it separates demo from agent frames; one that rewards them more
leaves the failure to the RL side. Prints one row per block of episode steps.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from difo_cli.rl.agents import make_vec_env
from difo_cli.runs import RunDir
from difo_cli.workflows.analysis import load_discriminator
from difo_cli.workflows.evaluation import load_policy
from difo_cli.workflows.inputs import task_of

ROOT = Path(__file__).resolve().parents[1]


def rollouts(run: RunDir, checkpoint: str, episodes: int, n_envs: int, seed: int
             ) -> tuple[list[np.ndarray], list[bool], np.ndarray]:
    """(each finished episode's reward per step, whether it ended in success, the demos'
    reward per step, by step of their trajectories, averaged over them)."""
    _, demos, model = load_discriminator(run, checkpoint, ROOT / "datasets")
    agent = load_policy(run, checkpoint, 1, seed)
    device = str(next(model.parameters()).device)
    venv = make_vec_env(task_of(run.recipe()), n_envs, seed)

    def reward(obs: np.ndarray, next_obs: np.ndarray, terminals: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            r = model.reward(torch.as_tensor(obs, device=device), torch.as_tensor(next_obs, device=device),
                             torch.as_tensor(terminals, device=device))
        return r.float().cpu().numpy()

    rewards: list[np.ndarray] = []
    success: list[bool] = []
    running: list[list[float]] = [[] for _ in range(n_envs)]
    obs = np.asarray(venv.reset())
    try:
        while len(rewards) < episodes:
            actions, _ = agent.predict(obs, deterministic=False)
            new_obs, _, dones, infos = venv.step(actions)
            next_obs = np.array(new_obs, copy=True)
            terminals = np.zeros(n_envs, np.float32)
            for i in np.flatnonzero(dones):
                next_obs[i] = infos[i]["terminal_observation"]
                terminals[i] = not infos[i].get("TimeLimit.truncated", False)
            for i, r in enumerate(reward(obs, next_obs, terminals)):
                running[i].append(float(r))
                if dones[i]:
                    rewards.append(np.asarray(running[i]))
                    success.append(bool(infos[i].get("is_success", False)))
                    running[i] = []
            obs = np.asarray(new_obs)
    finally:
        venv.close()
        agent_env = agent.get_env()
        if agent_env is not None:
            agent_env.close()
    demo = [reward(t.obs[:-1], t.obs[1:], np.zeros(len(t.obs) - 1, np.float32)) for t in demos.trajectories]
    length = min(len(d) for d in demo)
    return rewards[:episodes], success[:episodes], np.mean([d[:length] for d in demo], axis=0)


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
    args = parser.parse_args()
    torch.set_num_threads(1)
    run = RunDir.open(args.run)
    rewards, success, demo = rollouts(run, args.checkpoint, args.episodes, args.envs, args.seed)
    won = [r for r, s in zip(rewards, success, strict=True) if s]
    lost = [r for r, s in zip(rewards, success, strict=True) if not s]
    horizon = max(len(r) for r in rewards)
    print(f"{run.path.name} {args.checkpoint}: {len(rewards)} episodes, {len(won)} successful "
          f"({len(won) / len(rewards):.0%}); reward per step, mean over the episode: successful "
          f"{np.mean(np.concatenate(won)) if won else float('nan'):.3f}, failed "
          f"{np.mean(np.concatenate(lost)) if lost else float('nan'):.3f}, demos {demo.mean():.3f}")
    columns = [block_means(won, args.block, horizon), block_means(lost, args.block, horizon),
               block_means([demo], args.block, horizon)]
    print(f"{'steps':>9} {'successful':>10} {'failed':>10} {'demos':>10}")
    for b, row in enumerate(zip(*columns, strict=True)):
        print(f"{b * args.block:>4}-{min((b + 1) * args.block, horizon) - 1:<4} "
              + " ".join(f"{v:10.3f}" for v in row))


if __name__ == "__main__":
    main()
