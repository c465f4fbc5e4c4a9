"""The SB3 glue: independent env seeds and observation normalisation inside the policy."""

from __future__ import annotations

import numpy as np
import torch

from difo_cli.engine.resume import agent_state, restore_agent
from difo_cli.envs.registry import get_task
from difo_cli.rl.agents import PPOConfig, RunningObsNorm, SACConfig, derived_seed, make_vec_env
from difo_cli.rl.backends import build_agent

SINE = get_task("sine")
SMALL_SAC = SACConfig(net_arch=[16, 16], n_envs=4, learning_starts=32, buffer_size=2_000, batch_size=32,
                      train_freq=4, gradient_steps=2)


def first_obs(seed: int) -> np.ndarray:
    venv = make_vec_env(SINE, 8, seed)
    build_agent(SMALL_SAC.model_copy(update={"n_envs": 8}), venv, seed, "cpu")  # SB3 reseeds here
    obs = venv.reset()[:, 0]
    venv.close()
    return obs


def test_runs_with_neighbouring_seeds_share_no_env_stream() -> None:
    # SB3's own seed + i would give run 1's env i the stream of run 0's env i + 1.
    a, b = first_obs(0), first_obs(1)
    assert len(set(a.tolist())) == 8 and not set(a.tolist()) & set(b.tolist())
    np.testing.assert_array_equal(a, first_obs(0))  # still reproducible
    assert derived_seed(0, 1) != derived_seed(1, 1) != derived_seed(0, 2)


def test_policy_standardises_observations_from_the_batches_it_learns_on() -> None:
    venv = make_vec_env(SINE, 4, 0)
    agent = build_agent(SMALL_SAC, venv, 0, "cpu")
    actor_norm, critic_norm = agent.actor.features_extractor, agent.critic.features_extractor
    assert isinstance(actor_norm, RunningObsNorm) and isinstance(critic_norm, RunningObsNorm)
    agent.learn(400)
    stored = agent.replay_buffer.observations[: agent.replay_buffer.pos, :, 0]
    # The buffer keeps raw states in [0, 1] (the discriminator relabels from them) ...
    assert stored.min() >= 0 and stored.max() <= 1 and stored.std() > 0.2
    # ... and the statistics follow them: Sine's states are uniform on [0, 1].
    assert abs(float(critic_norm.running_mean[0]) - stored.mean()) < 0.05
    assert abs(float(critic_norm.running_var[0]) - stored.var()) < 0.02
    torch.testing.assert_close(agent.critic_target.features_extractor.running_mean, critic_norm.running_mean)
    count = float(actor_norm.running_count)
    agent.predict(np.array([[0.3]], np.float32))
    assert float(actor_norm.running_count) == count  # acting does not move the statistics
    z = actor_norm.eval()(torch.tensor([[float(actor_norm.running_mean[0])], [1e6]]))
    torch.testing.assert_close(z, torch.tensor([[0.0], [10.0]]))  # centred; clipped at 10
    venv.close()


def test_statistics_travel_with_the_policy_state() -> None:
    venv = make_vec_env(SINE, 4, 0)
    agent = build_agent(SMALL_SAC, venv, 0, "cpu")
    agent.learn(200)
    fresh = build_agent(SMALL_SAC, make_vec_env(SINE, 4, 0), 1, "cpu")
    restore_agent(fresh, agent_state(agent))
    torch.testing.assert_close(fresh.actor.features_extractor.running_mean,
                               agent.actor.features_extractor.running_mean)
    obs = np.linspace(0, 1, 9, dtype=np.float32)[:, None]
    np.testing.assert_array_equal(fresh.predict(obs, deterministic=True)[0],
                                  agent.predict(obs, deterministic=True)[0])
    plain = build_agent(SMALL_SAC.model_copy(update={"normalize_obs": False}), venv, 0, "cpu")
    assert not isinstance(plain.actor.features_extractor, RunningObsNorm)


def test_ppo_samples_actions_with_the_initial_std_it_is_given() -> None:
    venv = make_vec_env(SINE, 4, 0)
    obs = torch.full((4000, 1), 0.5)
    for log_std in (0.0, -1.0):
        config = PPOConfig(net_arch=[8], n_steps=8, batch_size=32, log_std_init=log_std)
        agent = build_agent(config, venv, 0, "cpu")
        with torch.no_grad():
            sampled = agent.policy(obs)[0]  # the rollout's actions, before SB3 clips them to the bounds
        assert abs(float(sampled.std()) - np.exp(log_std)) < 0.05 * np.exp(log_std)
    venv.close()


def test_a_supervised_policy_is_no_rl_algorithm_and_starts_as_ppo_would_build_it() -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.base_class import BaseAlgorithm

    from difo_cli.rl.agents import SupervisedPolicyConfig

    config = SupervisedPolicyConfig(net_arch=[16, 16], n_envs=2)
    agent = build_agent(config, make_vec_env(SINE, 2, 3), 3, "cpu")
    assert not isinstance(agent, BaseAlgorithm) and not hasattr(agent, "learn")
    # The policy PPO builds from the same seed (how BC's and BCO's policies were hosted before):
    # the same weights, so the same runs.
    kwargs = {"net_arch": [16, 16], "optimizer_kwargs": {"fused": True}, "activation_fn": torch.nn.Tanh,
              "features_extractor_class": RunningObsNorm}
    ppo = PPO("MlpPolicy", make_vec_env(SINE, 2, 3), n_steps=2, batch_size=2, policy_kwargs=kwargs, seed=3,
              verbose=0)
    ours, theirs = agent.policy.state_dict(), ppo.policy.state_dict()
    assert ours.keys() == theirs.keys() and all(torch.equal(ours[k], theirs[k]) for k in ours)
    obs = agent.get_env().reset()
    assert agent.predict(obs, deterministic=True)[0].shape == (2, *agent.get_env().action_space.shape)
