"""BCO(α): behavioural cloning from observation (Torabi et al., IJCAI 2018).

State-only: the expert's actions are never read. Each iteration

1. the current stochastic policy collects n_new = ⌈α·|expert transitions|⌉ transitions of its
   own (at least one step per env; the randomly initialised policy in the first iteration);
2. an inverse dynamics model I(s, s') → a, an MLP of width ``inverse_hidden``, is trained by
   MSE on *all* the agent's transitions so far, for ``inverse_steps`` steps (n_new when unset);
3. I labels every expert pair, â = I(s_E, s'_E), and the policy is fitted by BC on (s_E, â)
   for ``bc_batches`` batches (n_new when unset), with BC's loss (``methods/bc.py``);

until ``budget.env_steps`` transitions have been collected.

Where this differs from the authors' code (official notes §3.4), on purpose: n_new stays
α·|expert| in every iteration (theirs is overwritten by the whole-episode count of the first
one, so α stops mattering); the configured inverse width is honoured (theirs is always 64);
its RNG follows the run seed. The inverse model's inputs are the frozen expert-range map of
s and s' (as the discriminators'), and it is trained on the actions the env received (clipped
to the action space), which are the ones an expert's transitions can reveal.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
import torch
import torch.nn.functional as F
from pydantic import Field
from torch import nn

from difo_cli.data import ObsSpace
from difo_cli.engine.context import ResumePoint, TrainContext
from difo_cli.engine.recording import RESUME_STREAM, Recorder, mean_or_nan
from difo_cli.engine.settings import MethodSettings
from difo_cli.methods.bc import BCFitter
from difo_cli.rewards.nets import input_net
from difo_cli.rewards.normalizers import Normalizer, make_normalizer
from difo_cli.rl.agents import derived_seed, make_vec_env
from difo_cli.rl.backends import build_agent, supervised
from difo_cli.rl.evaluation import EvalResult


class BCOConfig(MethodSettings):
    rl_algos: ClassVar[tuple[str, ...]] = ("supervised",)

    name: Literal["bco"] = "bco"
    alpha: Annotated[float, Field(gt=0)] = Field(
        default=1.0, description="New agent transitions per iteration, as a fraction of the expert's."
    )
    inverse_hidden: list[Annotated[int, Field(gt=0)]] = Field(default=[64, 64])
    inverse_lr: Annotated[float, Field(gt=0)] = 1e-4
    inverse_batch_size: Annotated[int, Field(gt=0)] = 32
    inverse_steps: Annotated[int, Field(gt=0)] | None = None
    buffer_size: Annotated[int, Field(gt=0)] = 1_000_000
    lr: Annotated[float, Field(gt=0)] = 3e-4
    batch_size: Annotated[int, Field(gt=0)] = 128
    bc_batches: Annotated[int, Field(gt=0)] | None = None
    ent_weight: Annotated[float, Field(ge=0)] = 1e-4
    l2_weight: Annotated[float, Field(ge=0)] = 1e-3

    def buffer_capacity(self, total: int, n_envs: int) -> int:
        """No more rows than the run can fill."""
        return min(self.buffer_size, total + n_envs)

    def sized_by_budget(self, total: int, n_envs: int) -> str | None:
        if self.buffer_capacity(total, n_envs) < self.buffer_size:
            return (f"method.buffer_size ({self.buffer_size:,}): the agent buffer was sized to the "
                    f"budget ({self.buffer_capacity(total, n_envs):,} rows) when the run started")
        return None


class InverseDynamics(nn.Module):
    """I(s, s') → a on expert-range-normalised states (on pixels: s and s' stacked as channels
    into the conv trunk, the authors' image variant)."""

    def __init__(self, obs: ObsSpace, act_dim: int, hidden: list[int], normalizer: Normalizer) -> None:
        super().__init__()
        self.normalizer = normalizer
        self.net = input_net(obs, 2, hidden, act_dim)

    def forward(self, obs: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([self.normalizer(obs), self.normalizer(next_obs)], dim=1))


class AgentTransitionBuffer:
    """The agent's own (s, a, s') in a ring of ``capacity`` rows, on ``device``; pixels stay uint8."""

    def __init__(self, capacity: int, obs: ObsSpace, act_dim: int, device: str) -> None:
        obs_dtype = torch.uint8 if obs.is_pixels else torch.float32
        self.obs = torch.zeros(capacity, *obs.shape, dtype=obs_dtype, device=device)
        self.acts = torch.zeros(capacity, act_dim, device=device)
        self.next_obs = torch.zeros(capacity, *obs.shape, dtype=obs_dtype, device=device)
        self.capacity, self.pos, self.full = capacity, 0, False

    def add(self, obs: np.ndarray, acts: np.ndarray, next_obs: np.ndarray) -> None:
        idx = (self.pos + torch.arange(len(obs))) % self.capacity
        for store, rows in ((self.obs, obs), (self.acts, acts), (self.next_obs, next_obs)):
            store[idx.to(store.device)] = torch.as_tensor(rows, dtype=store.dtype, device=store.device)
        self.full = self.full or self.pos + len(obs) >= self.capacity
        self.pos = (self.pos + len(obs)) % self.capacity

    def size(self) -> int:
        return self.capacity if self.full else self.pos


def fit_inverse_dynamics(
    model: InverseDynamics, optimizer: torch.optim.Optimizer, buffer: AgentTransitionBuffer,
    n_steps: int, batch_size: int, generator: torch.Generator,
) -> float:
    """``n_steps`` MSE steps on uniform minibatches of the buffer; the mean loss."""
    total = 0.0
    for _ in range(n_steps):
        idx = torch.randint(0, buffer.size(), (batch_size,), generator=generator).to(buffer.obs.device)
        loss = F.mse_loss(model(buffer.obs[idx], buffer.next_obs[idx]), buffer.acts[idx])
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        total += loss.item()
    return total / max(n_steps, 1)


def r2_score(pred: torch.Tensor, target: torch.Tensor) -> float:
    """Coefficient of determination over all action dimensions together."""
    residual = (pred - target).pow(2).sum()
    spread = (target - target.mean(dim=0)).pow(2).sum()
    return float(1 - residual / spread.clamp_min(1e-12))


class BCOTrainer:
    def __init__(self, config: BCOConfig, ctx: TrainContext) -> None:
        self.config, self.total_steps, self.seed = config, ctx.schedule.total, ctx.seed
        rl = supervised(ctx.rl, "bco")
        n_envs, device = rl.n_envs, ctx.device
        self.venv = make_vec_env(ctx.task, n_envs, ctx.seed)
        self.agent = build_agent(rl, self.venv, ctx.seed, device)
        pairs = ctx.demos.obs_pairs()
        self.expert_obs = torch.as_tensor(pairs.obs, device=device)
        self.expert_next_obs = torch.as_tensor(pairs.next_obs, device=device)
        obs = ctx.task.obs_space
        act_dim = int(np.prod(self.venv.action_space.shape or (1,)))
        self.inverse = InverseDynamics(obs, act_dim, list(config.inverse_hidden),
                                       make_normalizer(obs, pairs)).to(device)
        self.inverse_optimizer = torch.optim.Adam(self.inverse.parameters(), lr=config.inverse_lr, fused=True)
        self.buffer = AgentTransitionBuffer(config.buffer_capacity(self.total_steps, n_envs), obs, act_dim,
                                            device)
        self.fitter = BCFitter(self.agent.policy, config.lr, config.ent_weight,
                               config.l2_weight)
        self.generator = torch.Generator().manual_seed(ctx.seed)
        self.n_envs = n_envs
        self.steps_per_env = max(1, math.ceil(config.alpha * len(pairs.obs) / n_envs))
        self.recorder = Recorder(ctx)
        self.episode_returns: list[float] = []
        self.episode_successes: list[float] = []
        self.episodes_before = 0  # episodes finished before a resume (their returns are not kept)
        self.iterations = 0
        self.last_stats: dict[str, float] = {}
        self._obs = self.venv.reset()

    def collect(self, n_steps_per_env: int) -> None:
        """Roll out the stochastic policy; s' of a finished episode is its terminal observation."""
        for _ in range(n_steps_per_env):
            acts, _ = self.agent.policy.predict(self._obs, deterministic=False)  # type: ignore[arg-type]
            new_obs, _, dones, infos = self.venv.step(acts)
            next_obs = np.array(new_obs, copy=True)
            for i in np.flatnonzero(dones):
                next_obs[i] = infos[i]["terminal_observation"]
                self.episode_returns.append(float(infos[i]["episode"]["r"]))
                if "is_success" in infos[i]:
                    self.episode_successes.append(float(infos[i]["is_success"]))
            self.buffer.add(np.asarray(self._obs), np.asarray(acts).reshape(len(acts), -1), next_obs)
            self._obs = new_obs

    def iteration(self) -> dict[str, float]:
        """Collect, refit the inverse model, relabel the expert, refit the policy."""
        n_new = self.steps_per_env * self.n_envs
        self.collect(self.steps_per_env)
        inverse_loss = fit_inverse_dynamics(
            self.inverse, self.inverse_optimizer, self.buffer, self.config.inverse_steps or n_new,
            self.config.inverse_batch_size, self.generator,
        )
        with torch.no_grad():
            inferred = self.inverse(self.expert_obs, self.expert_next_obs)
        stats = self.fitter.fit(self.expert_obs, inferred, self.config.bc_batches or n_new,
                                self.config.batch_size, self.generator)
        return {"bco/inverse_loss": inverse_loss, "bco/buffer_size": float(self.buffer.size()), **stats}

    # ----------------------------------------------------------------- what the recorder reads

    def checkpoint_modules(self) -> dict[str, nn.Module]:
        return {"policy": self.agent.policy, "inverse_dynamics": self.inverse}

    def train_stats(self) -> tuple[float, float]:
        return mean_or_nan(self.episode_successes[-100:]), mean_or_nan(self.episode_returns[-100:])

    def metrics_row(self) -> dict[str, Any]:
        success, ret = self.train_stats()
        return {"train/success_rate": success, "train/return_mean": ret,
                "train/episodes": self.episodes_before + len(self.episode_returns),
                "bco/iterations": self.iterations, **self.last_stats}

    def resume_point(self) -> ResumePoint:
        b = self.buffer
        tensors = {
            "policy": self.agent.policy.state_dict(), "optimizer": self.fitter.optimizer.state_dict(),
            "inverse": self.inverse.state_dict(), "inverse_optimizer": self.inverse_optimizer.state_dict(),
            "generator": self.generator.get_state(), "episode_returns": self.episode_returns[-100:],
            "episode_successes": self.episode_successes[-100:],
        }
        arrays = {"buffer/obs": b.obs.cpu().numpy(), "buffer/acts": b.acts.cpu().numpy(),
                  "buffer/next_obs": b.next_obs.cpu().numpy()}
        n_episodes = self.episodes_before + len(self.episode_returns)
        state = {"iterations": self.iterations, "n_episodes": n_episodes, "buffer_pos": b.pos,
                 "buffer_full": b.full}
        return ResumePoint(tensors, arrays, state)

    def restore(self) -> int:
        """Continue from the sink's resume point; returns the env steps done."""
        tensors, arrays, state = self.recorder.load_resume_point()
        self.agent.policy.load_state_dict(tensors["policy"])
        self.fitter.optimizer.load_state_dict(tensors["optimizer"])
        self.inverse.load_state_dict(tensors["inverse"])
        self.inverse_optimizer.load_state_dict(tensors["inverse_optimizer"])
        self.generator.set_state(tensors["generator"])
        b = self.buffer
        for name in ("obs", "acts", "next_obs"):
            getattr(b, name).copy_(torch.as_tensor(arrays[f"buffer/{name}"]))
        b.pos, b.full = state["buffer_pos"], state["buffer_full"]
        # Only the last 100 episodes feed the train/ statistics; the count stays exact.
        self.episode_returns = list(tensors["episode_returns"])
        self.episode_successes = list(tensors["episode_successes"])
        self.episodes_before = state["n_episodes"] - len(self.episode_returns)
        self.iterations = int(state["iterations"])
        steps = int(state["step"])
        self.venv.seed(derived_seed(self.seed, RESUME_STREAM, steps))  # fresh episodes, reproducibly
        self._obs = self.venv.reset()
        return steps

    def learn(self, resume: bool = False) -> EvalResult:
        steps = self.restore() if resume else 0
        while steps < self.total_steps:
            self.last_stats = self.iteration()
            steps, self.iterations = steps + self.steps_per_env * self.n_envs, self.iterations + 1
            self.recorder.after_round(steps, self, done=steps >= self.total_steps)
        if self.recorder.last_eval is None:
            raise RuntimeError("budget.env_steps must be positive")
        return self.recorder.last_eval

    def close(self) -> None:
        self.venv.close()
        self.recorder.close()
