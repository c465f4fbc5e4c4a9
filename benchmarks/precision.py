"""bf16 vs fp32 rewards of a trained discriminator (issue 14, parity evidence (a)).

For each run: 4,096 expert transitions (its demos) and 4,096 agent transitions (its ``last``
policy rolled out stochastically on 8 envs) get rewards from the run's discriminator in fp32
and under bf16 autocast with the same (t, ε) draws, and in fp32 once more with fresh draws —
the reward's own sampling noise, the yardstick for the bf16 difference. Also times one
4,096-row reward pass in each precision, side by side.

    python benchmarks/precision.py ~/difo-runs/pointmaze-difo/pointmaze__difo__s*
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch
from scipy.stats import spearmanr

from difo_cli.envs.rollout import rollout_pairs
from difo_cli.runfiles.rundir import RunDir
from difo_cli.workflows.analysis import load_discriminator
from difo_cli.workflows.evaluation import load_policy

ROOT = Path(__file__).resolve().parents[1]
N = 4096


def agent_transitions(run: RunDir, seed: int) -> tuple[np.ndarray, np.ndarray]:
    agent = load_policy(run, "last", n_envs=8, seed=seed)
    venv = agent.get_env()
    assert venv is not None
    try:
        pairs = rollout_pairs(venv, lambda o: agent.predict(o, deterministic=False)[0], N // 8)
    finally:
        venv.close()
    return pairs.obs, pairs.next_obs


def rewards(model: torch.nn.Module, obs: torch.Tensor, nxt: torch.Tensor, bf16: bool, seed: int
            ) -> torch.Tensor:
    torch.manual_seed(seed)
    with torch.no_grad(), torch.autocast("cpu", torch.bfloat16, enabled=bf16):
        return model.reward(obs, nxt).float()  # type: ignore[operator]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"{'run':<44} {'rows':>6} {'spearman':>9} {'|bf16−fp32|':>12} {'|fp32−fp32′|':>13} "
          f"{'ratio':>6} {'fp32 ms':>8} {'bf16 ms':>8}")
    for path in args.runs:
        run = RunDir(path)
        _task, demos, model = load_discriminator(run, "last", ROOT / "datasets")
        pairs = demos.obs_pairs()
        pick = np.random.default_rng(0).choice(len(pairs.obs), N, replace=len(pairs.obs) < N)
        sets = {"expert": (pairs.obs[pick], pairs.next_obs[pick]), "agent": agent_transitions(run, 0)}
        for label, (o, n) in sets.items():
            obs, nxt = torch.as_tensor(o), torch.as_tensor(n)
            r32, r16, again = (rewards(model, obs, nxt, False, 1), rewards(model, obs, nxt, True, 1),
                               rewards(model, obs, nxt, False, 2))
            diff, noise = (r16 - r32).abs().mean().item(), (again - r32).abs().mean().item()
            rho = spearmanr(r32.numpy(), r16.numpy()).statistic
            times = {}
            for bf16 in (False, True):
                rewards(model, obs, nxt, bf16, 3)
                start = time.perf_counter()
                for _ in range(5):
                    rewards(model, obs, nxt, bf16, 3)
                times[bf16] = (time.perf_counter() - start) / 5 * 1000
            print(f"{path.name + ' ' + label:<44} {N:>6} {rho:9.4f} {diff:12.4f} {noise:13.4f} "
                  f"{diff / noise:6.2f} {times[False]:8.1f} {times[True]:8.1f}")


if __name__ == "__main__":
    main()
