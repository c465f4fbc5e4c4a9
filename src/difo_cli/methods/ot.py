"""OT: imitation from observation with Sinkhorn distances (Papagiannis & Li, 2022), as the
DIFO paper's baseline (official notes §3.8).

There is no discriminator. When an agent episode ends, its transitions x_t = [ŝ_t, ŝ'_t]
(t = 1..T, ŝ the frozen expert-range normalised state) are matched against K expert
trajectories y_j = [ŝ_j, ŝ_{j+1}] (j = 1..N_k) drawn from the demos:

    C_k[t, j] = 1 − ⟨x_t, y_j⟩ / (‖x_t‖ ‖y_j‖)                          (cosine cost)
    P_k = argmin_{P ∈ U(1/T, 1/N_k)} ⟨P, C_k / max C_k⟩ − ε H(P)      (log-domain Sinkhorn, POT)
    c_k[t] = Σ_j P_k[t, j] C_k[t, j],   total_k = Σ_t c_k[t]           (transport cost)
    k* = argmin_k total_k,   r_t = −reward_scale · c_{k*}[t]

with uniform marginals, ε = ``sinkhorn_reg`` (0.01) and at most ``sinkhorn_iters`` (1000)
iterations. As the authors do, the max-scaled cost only sets the plan (so ε is relative to the
largest cost of the pair); the transport cost and the reward use the unscaled cosine cost.
The plan's rows sum to 1/T, so total_k is a mean cost in [0, 2] and a step's reward scales as
1/T (about −100·total/T), as in the authors' code. The rewards are written once into SAC's
replay buffer (they are fixed: nothing is learnt, checkpoints hold the policy alone), and SAC
trains on them with the recipe's SAC settings.

Departures from the authors' code (difo/baselines/ot/ot.py), and why:

- **Episodes end when they end.** The authors collect one episode per env and reward all envs'
  rollouts together, which is right only if every env's episode ends at the same step (official
  notes §6). Here :class:`OTReplayBuffer` records each env's open episode as SB3 adds its rows,
  queues an episode when *its* env reports done (SB3 passes the true final s' there), and
  :class:`OTReward` rewards every queued episode at the end of the round. A boolean mask marks
  rows whose OT reward is written, and :meth:`OTReplayBuffer.sample` draws only from those, so
  SAC never trains on a row without its reward. The env reward SB3 hands to ``add`` is never
  stored (the row holds NaN until the OT reward replaces it), so the true reward cannot reach
  SAC even by mistake. Until the first episode ends there are no rewarded rows and
  :class:`OTSAC` skips its updates (Walker's first 1000 steps).
- **The round schedule** is the other SAC baselines' (``n_envs × train_freq`` steps, then
  ``gradient_steps`` updates), not the authors' "one episode per env, then as many updates as
  steps", so every SAC method here runs on the same loop.
- **Inputs** are the frozen expert-range normalised states (``make_normalizer(obs,
  demos.obs_pairs())``, rewards/normalizers.py), where the authors use raw states: a cosine cost
  measures angles from the origin, so on raw coordinates it depends on where the task puts its
  origin and is dominated by the largest-magnitude features; the expert-range map centres
  every feature on the experts' range and gives each the same scale.
- **Expert trajectories** are drawn without replacement (all of them when there are fewer than
  ``n_expert_samples``), from a seeded generator saved in resume points; the authors'
  ``np.random.choice`` draws with replacement from the global RNG, so with few demos (5 on
  OpenMicrowave) it compares fewer distinct trajectories.
- **A resumed run** starts fresh episodes (engine/resume.py): an episode cut by the resume can
  never end, so its rows stay unrewarded and are never sampled.
- **Vector observations only.** On CarRacing the authors embed frames with a DINOv2 ViT-g/14
  from torch hub; no pretrained encoder can be downloaded here, so pixel tasks are refused.

The cost and the Sinkhorn iterations run in float64 on the run's device through POT's torch
backend; one episode costs K Sinkhorn solves of T × N_k, once per episode, outside SAC's
gradient loop. The authors call POT's log-domain solver; difo's default is POT's plain one
(``sinkhorn_method``), which gives the same plan here: the scaled cost is in [0, 1] and ε is
0.01, so the Gibbs kernel's smallest entry is e^−100 ≈ 4e−44, far inside float64's range, and
the log domain buys no stability. On this CPU a 300 × 300 solve took 0.23 s instead of 0.80 s
(torch backend; POT's NumPy log-domain solver took 5.8 s), the same total cost to 1e−16.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar, Literal, cast

import numpy as np
import ot as pot
import torch
from pydantic import Field
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecEnv

from difo_cli.data import DemoSet
from difo_cli.engine.context import TrainContext
from difo_cli.engine.online import OnlineTrainer
from difo_cli.engine.recording import Recorder
from difo_cli.engine.resume import replay_state, restore_replay
from difo_cli.engine.reward_sources import RewardSource
from difo_cli.engine.settings import MethodSettings
from difo_cli.rewards.normalizers import StateNormalizer, make_normalizer
from difo_cli.rl.agents import AgentClasses, SACConfig, derived_seed, make_vec_env
from difo_cli.rl.backends import build_agent, sac

OT_STREAM = 0x07  # derived_seed(seed, OT_STREAM) seeds the expert-trajectory draws


class OTConfig(MethodSettings):
    rl_algos: ClassVar[tuple[str, ...]] = ("sac",)

    name: Literal["ot"] = "ot"
    reward_scale: Annotated[float, Field(gt=0)] = Field(
        default=100.0, description="r_t = −reward_scale · (transport cost of step t).")
    n_expert_samples: Annotated[int, Field(gt=0)] = Field(
        default=10, description="Expert trajectories compared with each agent episode (the closest "
        "gives the reward).")
    sinkhorn_reg: Annotated[float, Field(gt=0)] = Field(
        default=0.01, description="Entropic regularisation ε, relative to the pair's largest cost.")
    sinkhorn_iters: Annotated[int, Field(gt=0)] = 1000
    sinkhorn_method: Literal["sinkhorn", "sinkhorn_log"] = Field(
        default="sinkhorn", description="POT's solver: the plain scaling iterations, or the "
        "authors' log-domain ones (the same plan here, 5–50× slower on a CPU).")
    sinkhorn_stop_thr: Annotated[float, Field(ge=0)] = Field(
        default=1e-9, description="POT's marginal-error threshold for stopping early (its default).")


# --------------------------------------------------------------------------- the objective

def cosine_cost(x: torch.Tensor, y: torch.Tensor, eps: float = 1e-12) -> torch.Tensor:
    """(T, F), (N, F) → (T, N): 1 − cos(x_t, y_j); a zero row counts as orthogonal to all."""
    xn = x / x.norm(dim=1, keepdim=True).clamp_min(eps)
    yn = y / y.norm(dim=1, keepdim=True).clamp_min(eps)
    return 1.0 - xn @ yn.T


def transport_costs(agent: torch.Tensor, expert: torch.Tensor, reg: float, n_iters: int,
                    stop_thr: float = 1e-9, method: str = "sinkhorn") -> torch.Tensor:
    """Per-agent-step transport cost c[t] = Σ_j P[t, j] C[t, j] (T,), with P the entropic plan
    between uniform marginals for the max-scaled cost, as the authors compute it."""
    cost = cosine_cost(agent, expert)
    top = cost.max()
    scaled = cost / top if float(top) > 0 else cost  # identical directions everywhere: all zero
    a = torch.full((len(agent),), 1.0 / len(agent), dtype=cost.dtype, device=cost.device)
    b = torch.full((len(expert),), 1.0 / len(expert), dtype=cost.dtype, device=cost.device)
    with warnings.catch_warnings():  # an unconverged plan after n_iters is what the authors use too
        warnings.simplefilter("ignore")
        plan = pot.sinkhorn(a, b, scaled, reg, method=method, numItermax=n_iters,
                            stopThr=stop_thr, warn=False)
    return (plan * cost).sum(dim=1)


@dataclass(frozen=True)
class OTResult:
    """One episode's rewards (T,), the chosen expert's total transport cost and its index."""

    rewards: np.ndarray
    total_cost: float
    expert_index: int


def ot_rewards(agent: torch.Tensor, experts: list[torch.Tensor], config: OTConfig) -> OTResult:
    """Rewards of one agent episode (T, F) against candidate expert trajectories (N_k, F):
    −reward_scale · the per-step costs of the one with the lowest total (the first on ties)."""
    per_step = [transport_costs(agent, e, config.sinkhorn_reg, config.sinkhorn_iters,
                                config.sinkhorn_stop_thr, config.sinkhorn_method) for e in experts]
    totals = torch.stack([c.sum() for c in per_step]).cpu().numpy()
    best = int(np.argmin(totals))
    rewards = (-config.reward_scale * per_step[best]).cpu().numpy()
    return OTResult(rewards, float(totals[best]), best)


class OTRewarder:
    """The demos as normalised transition rows, and the seeded draws of the trajectories each
    agent episode is compared with."""

    def __init__(self, config: OTConfig, demos: DemoSet, normalizer: StateNormalizer, seed: int,
                 device: str) -> None:
        self.config, self.device = config, device
        self.normalizer = normalizer.to(device=device, dtype=torch.float64)
        self.experts = [self.rows(t.obs[:-1], t.obs[1:]) for t in demos.trajectories]
        self.generator = np.random.Generator(np.random.PCG64(seed))

    @torch.no_grad()
    def rows(self, obs: np.ndarray, next_obs: np.ndarray) -> torch.Tensor:
        """(T, D), (T, D) states → (T, 2D) rows [ŝ, ŝ'] in float64 on the device."""
        def norm(x: np.ndarray) -> torch.Tensor:
            return self.normalizer(torch.as_tensor(np.asarray(x), device=self.device).to(torch.float64))
        return torch.cat([norm(obs), norm(next_obs)], dim=1)

    def draw(self) -> np.ndarray:
        """Indices of the expert trajectories for the next episode (distinct)."""
        k = min(self.config.n_expert_samples, len(self.experts))
        return self.generator.choice(len(self.experts), size=k, replace=False)

    @torch.no_grad()
    def episode(self, obs: np.ndarray, next_obs: np.ndarray) -> OTResult:
        """The OT rewards of one finished episode's (s, s') rows."""
        drawn = self.draw()
        result = ot_rewards(self.rows(obs, next_obs), [self.experts[i] for i in drawn], self.config)
        return OTResult(result.rewards, result.total_cost, int(drawn[result.expert_index]))

    def state(self) -> dict[str, Any]:
        return {"generator": self.generator.bit_generator.state}

    def restore(self, state: dict[str, Any]) -> None:
        self.generator.bit_generator.state = state["generator"]


# --------------------------------------------------------------------------- the replay buffer

@dataclass
class Episode:
    """One env's episode: its first row's add count (row ``start % buffer_size``) and its
    (s, s') rows, kept here as well so that a wrap-around cannot corrupt the OT cost."""

    env: int
    start: int
    obs: list[np.ndarray] = field(default_factory=list)
    next_obs: list[np.ndarray] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.obs)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.stack(self.obs), np.stack(self.next_obs)


class OTReplayBuffer(ReplayBuffer):
    """SAC's replay buffer, with the per-env episode bookkeeping OT needs: SB3 stores its rows
    (with NaN for the env's reward), finished episodes queue up for :meth:`take_finished`, their
    OT rewards arrive through :meth:`write_rewards`, and :meth:`sample` draws uniformly from the
    rows whose reward has been written."""

    last_reward_mean: torch.Tensor | float = float("nan")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.optimize_memory_usage:
            raise ValueError("OTReplayBuffer keeps next_observations; optimize_memory_usage is not supported")
        self.rewarded = np.zeros((self.buffer_size, self.n_envs), dtype=bool)
        self.n_rewarded = 0
        self.n_added = 0  # add() calls so far: the row of add number c is c % buffer_size
        self.open = [Episode(i, 0) for i in range(self.n_envs)]
        self.finished: list[Episode] = []

    def add(self, obs: np.ndarray, next_obs: np.ndarray, action: np.ndarray, reward: np.ndarray,
            done: np.ndarray, infos: list[dict[str, Any]]) -> None:
        row = self.pos
        self.n_rewarded -= int(self.rewarded[row].sum())
        self.rewarded[row] = False  # a wrap-around replaces whatever was rewarded there
        # The env's reward is never stored: the row holds NaN until its OT reward is written.
        super().add(obs, next_obs, action, np.full(self.n_envs, np.nan, np.float32), done, infos)
        for i in range(self.n_envs):
            episode = self.open[i]
            episode.obs.append(np.array(self.observations[row, i]))
            episode.next_obs.append(np.array(self.next_observations[row, i]))
            if done[i]:
                self.finished.append(episode)
                self.open[i] = Episode(i, self.n_added + 1)
        self.n_added += 1

    def take_finished(self) -> list[Episode]:
        """The episodes that ended since the last call, in the order they ended."""
        done, self.finished = self.finished, []
        return done

    def rows_of(self, episode: Episode) -> tuple[np.ndarray, np.ndarray]:
        """The buffer rows of ``episode``'s steps, and which still hold them (not overwritten)."""
        counts = episode.start + np.arange(len(episode))
        return counts % self.buffer_size, counts >= self.n_added - self.buffer_size

    def write_rewards(self, episode: Episode, rewards: np.ndarray) -> None:
        """Store an episode's OT rewards in the rows it still holds and mark them sampleable."""
        rows, alive = self.rows_of(episode)
        rows = rows[alive]
        self.rewards[rows, episode.env] = rewards[alive]
        self.n_rewarded += int((~self.rewarded[rows, episode.env]).sum())
        self.rewarded[rows, episode.env] = True

    def abandon_open_episodes(self) -> None:
        """Forget the episodes in progress (their envs restart): their rows are never rewarded."""
        self.open = [Episode(i, self.n_added) for i in range(self.n_envs)]

    def sample(self, batch_size: int, env: Any = None) -> ReplayBufferSamples:
        """``batch_size`` rows drawn uniformly, with replacement, from the rewarded ones (SB3's
        global NumPy RNG, as SB3's own draws)."""
        if env is not None:
            raise ValueError("OTReplayBuffer needs raw observations; do not use VecNormalize")
        if self.n_rewarded == 0:
            raise RuntimeError("no replay row has its OT reward yet; nothing can be sampled")
        upper = self.buffer_size if self.full else self.pos
        flat_mask = self.rewarded[:upper].reshape(-1)
        if 2 * self.n_rewarded < len(flat_mask):  # mostly unrewarded (early on): pick from the list
            rewarded = np.flatnonzero(flat_mask)
            picks = rewarded[np.random.randint(0, len(rewarded), size=batch_size)]
        else:  # rejection: uniform over the filled rows, keep the rewarded (≥ half of the draws)
            kept: list[np.ndarray] = []
            n_kept = 0
            while n_kept < batch_size:
                candidates = np.random.randint(0, len(flat_mask), size=2 * batch_size)
                kept.append(candidates[flat_mask[candidates]])
                n_kept += len(kept[-1])
            picks = np.concatenate(kept)[:batch_size]
        return self.samples_at(picks // self.n_envs, picks % self.n_envs)

    def samples_at(self, rows: np.ndarray, envs: np.ndarray) -> ReplayBufferSamples:
        """The batch of the given (row, env) cells, as SB3's ``_get_samples`` builds it."""
        data = (
            self.observations[rows, envs],
            self.actions[rows, envs],
            self.next_observations[rows, envs],
            (self.dones[rows, envs] * (1 - self.timeouts[rows, envs])).reshape(-1, 1),
            self.rewards[rows, envs].reshape(-1, 1),
        )
        samples = ReplayBufferSamples(*tuple(map(self.to_torch, data)))
        self.last_reward_mean = samples.rewards.mean()
        return samples

    # ----------------------------------------------------------------- resume points

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        arrays, replay = replay_state(self)
        upper = self.buffer_size if self.full else self.pos
        arrays["ot/rewarded"] = self.rewarded[:upper]
        episodes = [*self.open, *self.finished]
        for k, episode in enumerate(episodes):
            obs, next_obs = (episode.arrays() if len(episode) else
                             (np.zeros((0, *self.obs_shape), self.observations.dtype),) * 2)
            arrays[f"ot/episode{k}/obs"], arrays[f"ot/episode{k}/next_obs"] = obs, next_obs
        state = {**replay, "n_added": self.n_added, "n_rewarded": self.n_rewarded,
                 "episodes": [[e.env, e.start] for e in episodes], "n_open": len(self.open),
                 "last_reward_mean": float(self.last_reward_mean)}
        return arrays, state

    def restore(self, arrays: dict[str, np.ndarray], state: dict[str, Any]) -> None:
        restore_replay(self, arrays, state)
        mask = arrays["ot/rewarded"]
        self.rewarded[:] = False
        self.rewarded[: len(mask)] = mask
        self.n_added, self.n_rewarded = state["n_added"], state["n_rewarded"]
        episodes = []
        for k, (env, start) in enumerate(state["episodes"]):
            obs, next_obs = arrays[f"ot/episode{k}/obs"], arrays[f"ot/episode{k}/next_obs"]
            episodes.append(Episode(env, start, list(obs), list(next_obs)))
        n_open = state["n_open"]
        self.open, self.finished = episodes[:n_open], episodes[n_open:]
        self.last_reward_mean = state["last_reward_mean"]


class OTSAC(SAC):
    """SB3's SAC, which skips its updates while no replay row has an OT reward yet (before the
    first episode ends) instead of sampling rows without one."""

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        buffer = self.replay_buffer
        if isinstance(buffer, OTReplayBuffer) and buffer.n_rewarded == 0:
            return
        super().train(gradient_steps, batch_size)


# --------------------------------------------------------------------------- the reward source

class OTReward(RewardSource):
    """SAC on OT rewards: at the end of each round, every episode that ended in it is rewarded
    (before SAC's updates), and the round's OT statistics are kept for the metrics row."""

    def __init__(self, venv: VecEnv, rl: SACConfig, rewarder: OTRewarder, seed: int, device: str) -> None:
        classes = AgentClasses(sac_class=OTSAC)
        agent = cast(OTSAC, build_agent(rl, venv, seed, device, OTReplayBuffer, classes))
        if not isinstance(agent.replay_buffer, OTReplayBuffer):
            raise TypeError("OT needs its SAC with an OTReplayBuffer")
        self.agent, self.venv, self.rewarder = agent, venv, rewarder
        self.buffer: OTReplayBuffer = agent.replay_buffer
        self.sums = {"episodes": 0, "steps": 0, "reward": 0.0, "cost": 0.0}

    def learned_reward_stats(self) -> tuple[float, float]:
        return float(self.buffer.last_reward_mean), float("nan")

    def after_round(self) -> None:
        for episode in self.buffer.take_finished():
            result = self.rewarder.episode(*episode.arrays())
            self.buffer.write_rewards(episode, result.rewards)
            self.sums["episodes"] += 1
            self.sums["steps"] += len(result.rewards)
            self.sums["reward"] += float(result.rewards.sum())
            self.sums["cost"] += result.total_cost

    def metrics(self) -> dict[str, Any]:
        """The OT statistics of the episodes rewarded since the last call: how many, their mean
        per-step reward and their mean total transport cost (to the chosen expert trajectory)."""
        s = self.sums
        n, steps = s["episodes"], s["steps"]
        row = {"ot/episodes_rewarded": n,
               "ot/reward_mean": s["reward"] / steps if steps else float("nan"),
               "ot/transport_cost_mean": s["cost"] / n if n else float("nan")}
        self.sums = {"episodes": 0, "steps": 0, "reward": 0.0, "cost": 0.0}
        return row

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        arrays, state = self.buffer.state()
        return arrays, {**state, "rewarder": self.rewarder.state(), "sums": dict(self.sums)}

    def restore(self, arrays: dict[str, np.ndarray], state: dict[str, Any]) -> None:
        """Continue from a resume point. A resumed run's envs start fresh episodes, so the ones
        in progress at the resume point can never end: they are abandoned (their rows are never
        rewarded, never sampled), or the next episode would be stitched onto them."""
        self.buffer.restore(arrays, state)
        self.buffer.abandon_open_episodes()
        self.rewarder.restore(state["rewarder"])
        self.sums = dict(state["sums"])


class OTTrainer(OnlineTrainer):
    def __init__(self, config: OTConfig, ctx: TrainContext) -> None:
        rl = sac(ctx.rl, "ot")
        obs = ctx.task.obs_space  # vector states: MethodInfo.vector_only is checked before a run starts
        normalizer = make_normalizer(obs, ctx.demos.obs_pairs())
        assert isinstance(normalizer, StateNormalizer)
        rewarder = OTRewarder(config, ctx.demos, normalizer, derived_seed(ctx.seed, OT_STREAM), ctx.device)
        self.ot_source = OTReward(make_vec_env(ctx.task, rl.n_envs, ctx.seed), rl, rewarder,
                                  ctx.seed, ctx.device)
        super().__init__(ctx, Recorder(ctx), self.ot_source)

    def extra_metrics(self) -> dict[str, Any]:
        return self.ot_source.metrics()

